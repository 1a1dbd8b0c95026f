//! The window-less runner behind `mazeflow headless`: the demo's simulation plugins
//! ([`MazeflowPlugins`]) in an App with `MinimalPlugins`, stepped by hand at a fixed frame time.

use crate::plugins::MazeflowPlugins;
use crate::plugins::fluid_plugin::{FluidCounters, Particles, SimThreads, measure};
use crate::plugins::scene_plugin::{SceneSources, load_scene};
use crate::sim::fluid::stats::{FluidStats, ROBUST_FRONT, front};
use crate::sim::fluid::threads::Threads;
use crate::sim::scene::Scene;
use bevy::platform::time::Instant;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use std::time::Duration;

/// The frame time the runner requests of the fixed-step loop (s): the demo's 60 Hz.
pub const FRAME: f64 = 1.0 / 60.0;

/// What to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The scene.
    pub scene: Scene,
    /// Simulated seconds to cover.
    pub seconds: f64,
    /// Run the passes on rayon's pool.
    pub parallel: bool,
    /// Print progress to stderr.
    pub progress: bool,
}

/// The end-of-run summary `--json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Simulated seconds covered.
    pub sim_seconds: f64,
    /// Fixed steps.
    pub steps: u64,
    /// Substeps.
    pub substeps: u64,
    /// Fixed steps whose substep cap bound.
    pub capped_steps: u64,
    /// Substeps the PBF governor halved (a density or speed bound broke).
    pub governor_halvings: u64,
    /// Particle-substeps whose path touched a wall, by the independent crossing check: 0 unless
    /// water leaked through a wall.
    pub crossed: u64,
    /// Wall-clock seconds spent stepping.
    pub wall_seconds: f64,
    /// Σ particles over substeps per wall second.
    pub particle_steps_per_second: f64,
    /// The fluid's health at the end: particles, density error, speed, energies, escaped and
    /// non-finite counts (flattened into the JSON object).
    #[serde(flatten)]
    pub stats: FluidStats,
    /// Rightmost particle x (m), which a single splash decides; `null` with no particles.
    pub front_x: Option<f32>,
    /// The 99.5th percentile of the particles' x (m): the robust surge front of a dam break.
    pub front_x_p995: Option<f32>,
    /// The end state's [`fingerprint`](crate::sim::fluid::particles::ParticleStore::fingerprint),
    /// in hex: equal only for bit-identical runs.
    pub fingerprint: String,
    /// Particles emitted by sources.
    pub emitted: u64,
    /// Particles drained by sinks.
    pub drained: u64,
    /// Simulated time of the first drain (s); `null` if nothing drained.
    pub first_drain_seconds: Option<f64>,
    /// Particles drained per second over about the last second (1/s).
    pub flow_rate: f32,
}

/// A window-less App with the simulation plugins, each `update()` one 60 Hz frame.
pub fn create_app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, MazeflowPlugins::default()));
    set_frame(&mut app, FRAME);
    app.finish();
    app.cleanup();
    // The first update only starts the clocks (zero delta, no fixed step).
    app.update();
    app
}

/// Sets the frame time the app advances per `update()` (s).
fn set_frame(app: &mut App, seconds: f64) {
    let d = Duration::from_secs_f64(seconds);
    app.world_mut().resource_mut::<Time<Fixed>>().set_timestep(d);
    app.insert_resource(TimeUpdateStrategy::ManualDuration(d));
}

/// Runs `opts.scene` for `opts.seconds` simulated seconds and returns the app and summary.
pub fn run(opts: &RunOptions) -> (App, Summary) {
    let mut app = create_app();
    load_scene(app.world_mut(), &opts.scene);
    app.insert_resource(SimThreads(Threads::parallel(opts.parallel)));
    let start = Instant::now();
    let mut last_report = start;
    // Time can stall only if the state diverged (the bound collapses); stop instead of spinning.
    let max_frames = (opts.seconds / FRAME).ceil() as u64 * 4 + 16;
    for _ in 0..max_frames {
        let left = opts.seconds - app.world().resource::<FluidCounters>().sim_time;
        if left <= 1e-9 {
            break;
        }
        // The last frame covers exactly what is left, so the run ends at S, not past it. A rest
        // within rounding of a whole frame is one: the f32 steps summed fall short of S by parts
        // in 10⁷, and a frame shortened by that would not be the step the demo takes.
        if left < FRAME - 1e-6 {
            set_frame(&mut app, left);
        }
        app.update();
        if opts.progress && last_report.elapsed() >= Duration::from_secs(1) {
            last_report = Instant::now();
            let c = app.world().resource::<FluidCounters>();
            eprint!("\r  t = {:.3} / {:.3} s, {} substeps", c.sim_time, opts.seconds, c.substeps);
            let _ = std::io::stderr().flush();
        }
    }
    if opts.progress {
        eprintln!();
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let summary = summarize(app.world(), &opts.scene.name, wall_seconds);
    (app, summary)
}

/// The summary of a world's fluid after `wall_seconds` of stepping.
pub fn summarize(world: &World, scene: &str, wall_seconds: f64) -> Summary {
    let c = *world.resource::<FluidCounters>();
    let stats = measure(world);
    let particles = &world.resource::<Particles>().0;
    let sources = world.resource::<SceneSources>();
    Summary {
        scene: scene.to_string(),
        sim_seconds: c.sim_time,
        steps: c.steps,
        substeps: c.substeps,
        capped_steps: c.capped_steps,
        governor_halvings: c.halvings,
        crossed: c.crossed,
        wall_seconds,
        particle_steps_per_second: if wall_seconds > 0.0 { c.particle_steps as f64 / wall_seconds } else { 0.0 },
        stats,
        front_x: front(&particles.pos, 1.0),
        front_x_p995: front(&particles.pos, ROBUST_FRONT),
        fingerprint: format!("{:016x}", particles.fingerprint()),
        emitted: sources.emitted,
        drained: sources.drained,
        first_drain_seconds: sources.first_drain,
        flow_rate: sources.flow_rate,
    }
}

/// Writes the particles as CSV with header `x,y,vx,vy,density`.
pub fn write_csv(world: &World, path: &Path) -> std::io::Result<()> {
    let p = &world.resource::<Particles>().0;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "x,y,vx,vy,density")?;
    for i in 0..p.len() {
        writeln!(out, "{},{},{},{},{}", p.pos[i].x, p.pos[i].y, p.vel[i].x, p.vel[i].y, p.density[i])?;
    }
    out.flush()
}
