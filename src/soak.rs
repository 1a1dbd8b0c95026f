//! `mazeflow soak`: a scene run for a long time through the headless app, its maze regenerated
//! at a fixed interval, checked after every frame: the live count is exactly the fill plus what
//! was emitted less what was drained, no path crossed a wall, no particle is inside a wall,
//! outside the domain or non-finite. Memory is sampled as it runs, so a leak shows as growth.

use crate::headless::{FRAME, create_app};
use crate::plugins::fluid_plugin::{FluidCounters, Particles, SimThreads, measure};
use crate::plugins::sandbox_plugin::{MazeConfig, RegenerateMaze};
use crate::plugins::scene_plugin::{SceneSources, load_scene};
use crate::sim::fluid::threads::Threads;
use crate::sim::maze::MazeSettings;
use crate::sim::scene::Scene;
use bevy::platform::time::Instant;
use serde::Serialize;
use std::io::Write;
use std::time::Duration;

/// What to soak.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// The scene.
    pub scene: Scene,
    /// The maze regenerated (its seed moves on by one each time).
    pub maze: MazeSettings,
    /// Simulated seconds to run.
    pub seconds: f64,
    /// Simulated seconds between regenerations.
    pub every: f64,
    /// Run the passes on rayon's pool.
    pub parallel: bool,
    /// Print a progress line to stderr.
    pub progress: bool,
}

/// What a soak saw.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SoakReport {
    /// Simulated seconds covered.
    pub sim_seconds: f64,
    /// Frames run, each checked.
    pub frames: u64,
    /// Mazes regenerated.
    pub regenerations: u64,
    /// Most particles live at once.
    pub max_live: usize,
    /// Particles live at the end.
    pub live: usize,
    /// Particles emitted.
    pub emitted: u64,
    /// Particles drained.
    pub drained: u64,
    /// Particles recycled from pockets no water leaves, past the cap's allowance for them.
    pub recycled: u64,
    /// Particles moved out of walls that appeared on them.
    pub relocated: u64,
    /// Resident memory after the first regeneration (KiB; 0 where the OS does not say).
    pub rss_first_kib: u64,
    /// Most resident memory seen after that (KiB).
    pub rss_max_kib: u64,
    /// Resident memory at the end (KiB).
    pub rss_end_kib: u64,
    /// Wall-clock seconds the soak took.
    pub wall_seconds: f64,
}

/// This process's resident memory (KiB), from `/proc/self/statm`; 0 where there is none.
fn rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|p| p.parse::<u64>().ok()))
        .map_or(0, |pages| pages * 4)
}

/// Runs the soak; the first frame that breaks a check ends it with a one-line error.
pub fn soak(opts: &SoakOptions) -> Result<SoakReport, String> {
    let mut app = create_app();
    load_scene(app.world_mut(), &opts.scene);
    app.insert_resource(SimThreads(Threads::parallel(opts.parallel)));
    app.insert_resource(MazeConfig(opts.maze));
    let fill = app.world().resource::<Particles>().len() as u64;
    let frames = (opts.seconds / FRAME).round().max(1.0) as u64;
    let every = (opts.every / FRAME).round().max(1.0) as u64;
    let (start, mut shown) = (Instant::now(), Instant::now());
    let mut report = SoakReport::default();
    for frame in 1..=frames {
        if frame % every == 0 {
            let mut config = app.world_mut().resource_mut::<MazeConfig>();
            config.seed = (config.seed + 1) % (u64::from(u32::MAX) + 1);
            app.world_mut().write_message(RegenerateMaze);
            report.regenerations += 1;
        }
        app.update();
        let world = app.world();
        let (live, s, c) =
            (world.resource::<Particles>().len(), world.resource::<SceneSources>(), world.resource::<FluidCounters>());
        let stats = measure(world);
        let t = c.sim_time;
        if live as u64 + s.removed() != fill + s.emitted {
            return Err(format!(
                "at t = {t:.3} s: {live} live, but {fill} filled + {} emitted − {} removed",
                s.emitted,
                s.removed()
            ));
        }
        if c.crossed > 0 || stats.escaped > 0 || stats.nonfinite > 0 {
            return Err(format!(
                "at t = {t:.3} s: {} paths crossed a wall, {} particles escaped, {} non-finite",
                c.crossed, stats.escaped, stats.nonfinite
            ));
        }
        report.max_live = report.max_live.max(live);
        if report.regenerations == 1 && report.rss_first_kib == 0 {
            report.rss_first_kib = rss_kib();
        }
        if opts.progress && shown.elapsed() >= Duration::from_secs(1) {
            shown = Instant::now();
            let rss = rss_kib();
            report.rss_max_kib = report.rss_max_kib.max(rss);
            eprint!(
                "\r  t = {t:.0} / {:.0} s, {live} live, {} drained, {} mazes, {:.1} MiB        ",
                opts.seconds,
                s.drained,
                report.regenerations,
                rss as f64 / 1024.0
            );
            let _ = std::io::stderr().flush();
        }
        report.frames = frame;
    }
    if opts.progress {
        eprintln!();
    }
    let world = app.world();
    let (s, c) = (world.resource::<SceneSources>(), world.resource::<FluidCounters>());
    report.sim_seconds = c.sim_time;
    report.live = world.resource::<Particles>().len();
    (report.emitted, report.drained, report.relocated) = (s.emitted, s.drained, c.relocated);
    report.recycled = s.recycled;
    report.rss_end_kib = rss_kib();
    report.rss_max_kib = report.rss_max_kib.max(report.rss_end_kib);
    report.wall_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}
