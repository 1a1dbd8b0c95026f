//! What each command does, once its flags are parsed.

use super::{Cli, Command, DemoArgs, Format, LevelAction, MazeArgs, SceneArgs};
use crate::demo::DemoOptions;
use crate::headless::{self, RunOptions};
use crate::sim::catalog::{self, POUR, POUR_PARTICLES, pour_layout};
use crate::sim::maze::MazeSettings;
use crate::sim::play::code;
use crate::sim::play::level::{Level, MAX_LEVEL_BYTES};
use crate::sim::play::replay::{LevelRef, MAX_REPLAY_BYTES, Replay};
use crate::sim::play::sandbox::{PASSAGE, walls_fingerprint};
use crate::sim::play::session::Session;
use crate::sim::play::{daily, pack};
use crate::sim::scene::pour::{self, PourMaze};
use crate::sim::scene::{MAX_PARTICLES, PARTICLE_COUNT, Scene};
use crate::soak::{SoakOptions, soak};
use crate::trade;
use std::path::Path;

/// Runs the command `cli` asks for.
pub(super) fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        None => {
            let d = cli.demo;
            let level = level_of(&d, &cli.scene)?;
            #[cfg_attr(not(target_arch = "wasm32"), allow(unused_mut))]
            let mut opts = DemoOptions {
                window: d.window,
                frames: d.frames,
                screenshot: d.screenshot,
                view: d.view,
                hide_panel: d.hide_panel,
                single_thread: d.single_thread,
                notice: None,
                level: None,
            };
            if let Some(level) = level {
                opts.level = Some(level);
                return crate::demo::run(cli_default_scene()?, opts);
            }
            // In the browser the page's URL may carry a share code or name a level: that, or
            // the default with the panel saying why the link was refused.
            #[cfg(target_arch = "wasm32")]
            if let Some(from_url) = crate::web::link_from_url() {
                match from_url {
                    Ok(crate::web::Link::Scene(scene)) => return crate::demo::run(*scene, opts),
                    Ok(crate::web::Link::Level(level, level_ref)) => {
                        opts.level = Some((*level, Some(level_ref)));
                        return crate::demo::run(cli_default_scene()?, opts);
                    }
                    Err(why) => opts.notice = Some(format!("the link was not opened: {why}")),
                }
            }
            crate::demo::run(load(&cli.scene)?, opts)
        }
        Some(Command::Headless { scene, seconds, json, dump, single_thread }) => {
            headless_command(load(&scene)?, seconds, json, dump.as_deref(), single_thread)
        }
        Some(Command::Soak { scene, seconds, every, json, single_thread }) => {
            soak_command(load(&scene)?, scene.maze.settings()?, seconds, every, json, single_thread)
        }
        Some(Command::Level { action: LevelAction::List }) => {
            for (k, l) in pack::pack().iter().enumerate() {
                println!("{:2}. {} — {}", k + 1, l.name, l.hint);
            }
            Ok(())
        }
        Some(Command::Level { action: LevelAction::Verify { level } }) => {
            let (level, _) = named_level(&level)?;
            let max = (f64::from(level.goal.within()) * 60.0).ceil() as u64 + 120;
            let result = Session::level(&level).play(&level.solution, max).ok_or("the run did not end")?;
            println!("{}", serde_json::to_string(&result).map_err(|e| e.to_string())?);
            Ok(())
        }
        Some(Command::Replay { replay }) => replay_command(&replay),
        Some(Command::Maze { maze, code, format }) => {
            let spec = match code {
                Some(c) => code::decode(&c)?.maze,
                None => PourMaze::new(maze.settings()?, POUR_PARTICLES),
            };
            maze_command(&spec, format)
        }
        Some(Command::Trade { particles, out }) => trade_command(&particles, &out),
    }
}

/// The pack's level `n` (from 1) or a level file, with what a replay calls it.
fn named_level(name: &str) -> Result<(Level, Option<LevelRef>), String> {
    if let Ok(n) = name.trim().parse::<u32>() {
        return Ok((LevelRef::Pack(n).level()?, Some(LevelRef::Pack(n))));
    }
    let meta = std::fs::metadata(name)
        .map_err(|e| format!("cannot read {name}: {e} (a level is a number from 1 or a file)"))?;
    if meta.len() > MAX_LEVEL_BYTES as u64 {
        return Err(format!(
            "{name}: the file is {} bytes, more than the {MAX_LEVEL_BYTES} a level may be",
            meta.len()
        ));
    }
    let text = std::fs::read_to_string(name).map_err(|e| format!("cannot read {name}: {e}"))?;
    Ok((Level::from_ron(&text, name)?, None))
}

/// The level `--level` or `--daily` asks the demo for.
fn level_of(d: &DemoArgs, _scene: &SceneArgs) -> Result<Option<(Level, Option<LevelRef>)>, String> {
    if let Some(name) = &d.level {
        return named_level(name).map(Some);
    }
    if d.daily {
        let day = match &d.date {
            Some(date) => daily::parse_date(date)?,
            None => daily::today(),
        };
        return Ok(Some((daily::level(day)?, Some(LevelRef::Daily(daily::format_date(day))))));
    }
    Ok(None)
}

/// The pour scene through the default maze, behind a level until it loads.
fn cli_default_scene() -> Result<Scene, String> {
    catalog::load(POUR).map_err(|e| e.to_string())
}

/// Plays a replay and prints what it comes to; a result other than the one it claims is an
/// error, as is a replay of a level that changed.
fn replay_command(input: &str) -> Result<(), String> {
    let text = if input.trim_start().starts_with("mfr") {
        input.to_string()
    } else {
        let meta =
            std::fs::metadata(input).map_err(|e| format!("cannot read {input}: {e} (a replay is a file or a code)"))?;
        if meta.len() > MAX_REPLAY_BYTES as u64 {
            return Err(format!(
                "{input}: the file is {} bytes, more than the {MAX_REPLAY_BYTES} a replay may be",
                meta.len()
            ));
        }
        std::fs::read_to_string(input).map_err(|e| format!("cannot read {input}: {e}"))?
    };
    let replay = Replay::read(&text)?;
    let result = replay.play()?;
    println!("{}", serde_json::to_string(&result).map_err(|e| e.to_string())?);
    if result != replay.result {
        return Err(format!(
            "the replay does not come to the result it claims (won {}, {:.3} s, {} stars, fingerprint {})",
            replay.result.won, replay.result.seconds, replay.result.stars, replay.result.fingerprint
        ));
    }
    Ok(())
}

/// The scene the flags describe: by name or path, at about `--particles` particles, with the
/// preset and then the solver applied, checked.
fn load(args: &SceneArgs) -> Result<Scene, String> {
    let mut scene = if let Some(c) = &args.code {
        let mut scene = code::decode(c)?.scene()?;
        if let (Some(n), Some(spec)) = (args.particles, scene.maze.as_mut()) {
            if !PARTICLE_COUNT.contains(&n) {
                return Err(format!("--particles must be within 1..={MAX_PARTICLES}, got {n}"));
            }
            spec.particles = n;
            let physics = scene.physics;
            scene = pour::build(spec);
            scene.physics = physics;
        }
        scene
    } else if args.scene == POUR {
        maze_scene(&args.maze, args.particles)?
    } else {
        let mut scene = catalog::load(&args.scene).map_err(|e| e.to_string())?;
        if let Some(n) = args.particles {
            scene.set_particle_count(n).map_err(|e| e.to_string())?;
        }
        scene
    };
    if let Some(preset) = args.preset {
        preset.apply(&mut scene.physics);
        scene.preset = Some(preset);
    }
    if let Some(solver) = args.solver {
        scene.physics.solver = solver;
    }
    scene.validate().map_err(|e| e.to_string())?;
    Ok(scene)
}

/// The pour scene through the maze the flags describe, keeping about `particles` live (3000).
fn maze_scene(args: &MazeArgs, particles: Option<usize>) -> Result<Scene, String> {
    let n = particles.unwrap_or(POUR_PARTICLES);
    if !PARTICLE_COUNT.contains(&n) {
        return Err(format!("--particles must be within 1..={MAX_PARTICLES}, got {n}"));
    }
    Ok(pour::build(&PourMaze::new(args.settings()?, n)))
}

/// Runs `scene` for `seconds` and reports on it.
fn headless_command(
    scene: Scene,
    seconds: f64,
    json: bool,
    dump: Option<&Path>,
    single_thread: bool,
) -> Result<(), String> {
    eprintln!("mazeflow headless: scene '{}', {seconds} s", scene.name);
    let opts = RunOptions { scene, seconds, parallel: !single_thread, progress: true };
    let (app, summary) = headless::run(&opts);
    if let Some(path) = dump {
        headless::write_csv(app.world(), path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    eprintln!(
        "{} particles, {:.3} s simulated in {:.2} s ({:.2} M particle-steps/s), {} escaped, {} non-finite",
        summary.stats.particles,
        summary.sim_seconds,
        summary.wall_seconds,
        summary.particle_steps_per_second / 1e6,
        summary.stats.escaped,
        summary.stats.nonfinite
    );
    if json {
        println!("{}", serde_json::to_string(&summary).map_err(|e| e.to_string())?);
    }
    Ok(())
}

/// Soaks `scene`, regenerating `maze` every `every` seconds, and reports.
fn soak_command(
    scene: Scene,
    maze: MazeSettings,
    seconds: f64,
    every: f64,
    json: bool,
    single_thread: bool,
) -> Result<(), String> {
    eprintln!("mazeflow soak: scene '{}', {seconds} s, a new maze every {every} s", scene.name);
    let opts = SoakOptions { scene, maze, seconds, every, parallel: !single_thread, progress: true };
    let r = soak(&opts)?;
    eprintln!(
        "{:.0} s simulated in {:.0} s: {} frames checked, {} mazes, up to {} live ({} at the end), {} emitted, {} drained, {} relocated; resident memory {:.1} MiB after the first maze, at most {:.1}, {:.1} at the end",
        r.sim_seconds,
        r.wall_seconds,
        r.frames,
        r.regenerations,
        r.max_live,
        r.live,
        r.emitted,
        r.drained,
        r.relocated,
        r.rss_first_kib as f64 / 1024.0,
        r.rss_max_kib as f64 / 1024.0,
        r.rss_end_kib as f64 / 1024.0
    );
    if json {
        println!("{}", serde_json::to_string(&r).map_err(|e| e.to_string())?);
    }
    Ok(())
}

/// Prints a maze (its toggles applied) and the statistics of the maze its walls build, as ASCII
/// art, one JSON object, or its share code.
fn maze_command(spec: &PourMaze, format: Format) -> Result<(), String> {
    spec.validate()?;
    let maze = spec.maze();
    let scene = pour::build(spec);
    let layout = pour_layout(&maze);
    let stats = maze.as_built(&layout, &scene.walls, PASSAGE).stats();
    let code = code::shortest(spec, &scene.physics);
    match format {
        Format::Code => println!("{code}"),
        Format::Json => {
            let rows = |walls: &[bool], n: usize| walls.chunks(n).map(<[bool]>::to_vec).collect::<Vec<_>>();
            let out = serde_json::json!({
                "width": maze.width,
                "height": maze.height,
                "seed": spec.settings.seed,
                "algorithm": spec.settings.algorithm,
                "entry": maze.entry,
                "exit": maze.exit,
                "horizontal": rows(&maze.horizontal, maze.width),
                "vertical": rows(&maze.vertical, maze.width + 1),
                "cell_size": layout.cell_size,
                "origin": [layout.origin.x, layout.origin.y],
                "edits": spec.edits.len(),
                "stats": stats,
                "code": code,
                "walls_fingerprint": format!("{:016x}", walls_fingerprint(&scene.walls)),
            });
            println!("{out}");
        }
        Format::Ascii => {
            print!("{maze}");
            println!(
                "solvable: {}, path {} cells (tortuosity {:.2}), {} uphill steps, {:.1} % dead ends, {:.1} % reachable, {} loops",
                stats.solvable,
                stats.path_length,
                stats.tortuosity,
                stats.uphill_steps,
                stats.dead_ends_percent,
                stats.reachable_percent,
                stats.loops
            );
        }
    }
    Ok(())
}

/// Runs the sweep and writes its CSV and plot into `out`.
fn trade_command(counts: &[usize], out: &Path) -> Result<(), String> {
    if !out.is_dir() {
        return Err(format!("--out must be an existing directory, got '{}'", out.display()));
    }
    let configs = trade::default_configs(counts)?;
    let mut rows = Vec::with_capacity(configs.len());
    for (k, config) in configs.iter().enumerate() {
        let row = trade::run(config)?;
        eprintln!(
            "[{}/{}] {:<30} {:>7.2} s wall, front error {:>5.1} %, mean density error {:>5.2} %{}",
            k + 1,
            configs.len(),
            config.label(),
            row.wall_seconds,
            100.0 * row.front_error(),
            100.0 * row.mean_density_error,
            if row.escaped > 0 { format!(", {} escaped", row.escaped) } else { String::new() }
        );
        rows.push(row);
    }
    trade::mark_pareto(&mut rows);
    let (csv, png) = (out.join("trade.csv"), out.join("trade.png"));
    trade::write_csv(&rows, &csv).map_err(|e| format!("cannot write {}: {e}", csv.display()))?;
    #[cfg(not(target_arch = "wasm32"))]
    trade::plot::plot_png(&rows, &png).map_err(|e| format!("cannot write {}: {e}", png.display()))?;
    for r in rows.iter().filter(|r| r.pareto) {
        println!("pareto: {}", r.config.label());
    }
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}
