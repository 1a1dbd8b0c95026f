//! mazeflow's command line: the demo (no subcommand) and the headless runner.

use bevy::math::UVec2;
use clap::{Args, Parser, Subcommand};
use mazeflow::demo::{DemoOptions, WINDOW_RANGE};
use mazeflow::headless::{self, RunOptions};
use mazeflow::render::ViewMode;
use mazeflow::sim::maze::{
    Maze, MazeAlgorithm, MazeLayout, MazeSettings, POUR_PARTICLE_RANGE, POUR_PARTICLES, pour_scene,
};
use mazeflow::sim::scene::{Preset, Scene, SolverKind};
use mazeflow::trade;
use std::path::PathBuf;
use std::process::ExitCode;

/// Water-like SPH fluid poured through procedurally generated mazes.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// The scene the demo opens on: `maze` (the pour scene), another built-in, or a scene file.
    #[arg(long, default_value = "maze")]
    scene: String,
    /// Set the spacing so the scene's fluid blocks hold about this many particles (for the
    /// `maze` scene: how many stay live).
    #[arg(long)]
    particles: Option<usize>,
    /// The solver: wcsph or pbf (default: the scene's).
    #[arg(long)]
    solver: Option<String>,
    /// A speed/accuracy preset: fast, balanced or accurate (before --solver).
    #[arg(long)]
    preset: Option<String>,
    /// Run this many frames, print the counted frame rate and exit.
    #[arg(long)]
    frames: Option<u32>,
    /// Save a PNG of the window after the last frame (120 frames unless --frames is given), then exit.
    #[arg(long, value_name = "FILE")]
    screenshot: Option<PathBuf>,
    /// The particle view to start in: water, speed, density or pressure.
    #[arg(long, default_value = "water")]
    view: String,
    /// Start with the control panel hidden (H shows it).
    #[arg(long)]
    hide_panel: bool,
    /// Run the simulation on one thread, leaving the other core to the renderer.
    #[arg(long)]
    single_thread: bool,
    /// The window's size in logical pixels, WIDTHxHEIGHT (each 320..=7680).
    #[arg(long, default_value = "1280x800", value_name = "WxH")]
    window: String,
    /// The maze of the `maze` scene.
    #[command(flatten)]
    maze: MazeArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene without a window and report on it.
    #[command(allow_negative_numbers = true)]
    Headless {
        /// A built-in scene (maze, dam-break, hydrostatic) or a path to a scene RON file.
        #[arg(long, default_value = "maze")]
        scene: String,
        /// Simulated seconds to run.
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
        /// Set the spacing so the fluid blocks hold about this many particles.
        #[arg(long)]
        particles: Option<usize>,
        /// Print a JSON summary as the last line of stdout.
        #[arg(long)]
        json: bool,
        /// Write the final particles as CSV (x,y,vx,vy,density).
        #[arg(long)]
        dump: Option<PathBuf>,
        /// Run every pass on one thread.
        #[arg(long)]
        single_thread: bool,
        /// The solver: wcsph or pbf (default: the scene's).
        #[arg(long)]
        solver: Option<String>,
        /// A speed/accuracy preset: fast, balanced or accurate (before --solver).
        #[arg(long)]
        preset: Option<String>,
        /// The maze of the `maze` scene.
        #[command(flatten)]
        maze: MazeArgs,
    },
    /// Sweep solver, step, stiffness or iterations and particle count on the dam break; write
    /// trade.csv and trade.png (cost against error, Pareto front marked).
    Trade {
        /// Particle counts to sweep, comma-separated.
        #[arg(long, default_value = "2000,8000")]
        particles: String,
        /// Directory for trade.csv and trade.png.
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
    /// Generate a maze and print it with its statistics.
    #[command(allow_negative_numbers = true)]
    Maze {
        #[command(flatten)]
        maze: MazeArgs,
        /// ascii or json.
        #[arg(long, default_value = "ascii")]
        format: String,
    },
}

/// The maze's settings, for `mazeflow maze` and the `maze` scene.
#[derive(Args, Debug)]
struct MazeArgs {
    /// Maze random seed.
    #[arg(long, default_value_t = MazeSettings::default().seed)]
    seed: u64,
    /// Maze cells across (2..=200).
    #[arg(long, default_value_t = MazeSettings::default().width)]
    width: u32,
    /// Maze cells down (2..=200).
    #[arg(long, default_value_t = MazeSettings::default().height)]
    height: u32,
    /// Chance (0..=1) that an inner maze wall is left out.
    #[arg(long, default_value_t = MazeSettings::default().threshold)]
    threshold: f32,
    /// Added to the threshold of horizontal walls, to encourage down-flow (-1..=1).
    #[arg(long, default_value_t = MazeSettings::default().bias)]
    bias: f32,
    /// threshold (the seed's), backtracker or kruskal.
    #[arg(long, default_value = "threshold")]
    algorithm: String,
    /// Show the raw maze: do not open a path from entry to exit.
    #[arg(long)]
    no_guarantee: bool,
}

impl MazeArgs {
    /// The generator settings these flags ask for, checked.
    fn settings(&self) -> Result<MazeSettings, String> {
        let s = MazeSettings {
            algorithm: MazeAlgorithm::parse(&self.algorithm)?,
            width: self.width,
            height: self.height,
            threshold: self.threshold,
            bias: self.bias,
            seed: self.seed,
            guarantee_path: !self.no_guarantee,
        };
        s.validate()?;
        Ok(s)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            let rendered = e.render().to_string();
            eprintln!("{}", rendered.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        None => demo_options(&cli)
            .and_then(|opts| {
                load(&cli.scene, cli.particles, &cli.maze, cli.preset.as_deref(), cli.solver.as_deref())
                    .map(|scene| (scene, opts))
            })
            .and_then(|(scene, opts)| mazeflow::demo::run(scene, opts)),
        Some(Command::Headless { scene, seconds, particles, json, dump, single_thread, solver, preset, maze }) => {
            check_seconds(seconds)
                .and_then(|()| load(&scene, particles, &maze, preset.as_deref(), solver.as_deref()))
                .and_then(|scene| headless_command(scene, seconds, json, dump, single_thread))
        }
        Some(Command::Maze { maze, format }) => maze.settings().and_then(|s| maze_command(&s, &format)),
        Some(Command::Trade { particles, out }) => trade_command(&particles, &out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// Runs the sweep and writes its CSV and plot into `out`.
fn trade_command(particles: &str, out: &std::path::Path) -> Result<(), String> {
    let counts = particles
        .split(',')
        .map(|s| s.trim().parse::<usize>().ok().filter(|n| (100..=200_000).contains(n)))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| format!("--particles must be comma-separated counts within 100..=200000, got '{particles}'"))?;
    if !out.is_dir() {
        return Err(format!("--out must be an existing directory, got '{}'", out.display()));
    }
    let configs = trade::default_configs(&counts);
    let mut rows = Vec::with_capacity(configs.len());
    for (k, config) in configs.iter().enumerate() {
        let row = trade::run(config)?;
        eprintln!(
            "[{}/{}] {:<26} {:>7.2} s wall, front error {:>5.1} %, mean density error {:>5.2} %{}",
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
    trade::plot_png(&rows, &png).map_err(|e| format!("cannot write {}: {e}", png.display()))?;
    for r in rows.iter().filter(|r| r.pareto) {
        println!("pareto: {}", r.config.label());
    }
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}

/// The demo's flags, checked.
fn demo_options(cli: &Cli) -> Result<DemoOptions, String> {
    if cli.frames == Some(0) {
        return Err("--frames must be at least 1".into());
    }
    if let Some(path) = &cli.screenshot
        && !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(format!("--screenshot must name a .png file, got '{}'", path.display()));
    }
    Ok(DemoOptions {
        window: window_size(&cli.window)?,
        frames: cli.frames,
        screenshot: cli.screenshot.clone(),
        view: ViewMode::parse(&cli.view)?,
        hide_panel: cli.hide_panel,
        single_thread: cli.single_thread,
    })
}

/// The `--window` size: `WIDTHxHEIGHT`, each within [`WINDOW_RANGE`].
fn window_size(text: &str) -> Result<UVec2, String> {
    let bad = || {
        format!("--window must be WIDTHxHEIGHT, each {}..={}, got '{text}'", WINDOW_RANGE.start(), WINDOW_RANGE.end())
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (w.trim().parse::<u32>().map_err(|_| bad())?, h.trim().parse::<u32>().map_err(|_| bad())?);
    if !WINDOW_RANGE.contains(&w) || !WINDOW_RANGE.contains(&h) {
        return Err(bad());
    }
    Ok(UVec2::new(w, h))
}

/// Prints a maze and its statistics as ASCII art or one JSON object.
fn maze_command(settings: &MazeSettings, format: &str) -> Result<(), String> {
    if !matches!(format, "ascii" | "json") {
        return Err(format!("--format must be ascii or json, got '{format}'"));
    }
    let maze = Maze::generate(settings);
    let stats = maze.stats();
    let layout = MazeLayout::pour(&maze);
    if format == "json" {
        let rows = |walls: &[bool], n: usize| walls.chunks(n).map(<[bool]>::to_vec).collect::<Vec<_>>();
        let out = serde_json::json!({
            "width": maze.width,
            "height": maze.height,
            "seed": settings.seed,
            "algorithm": settings.algorithm,
            "entry": maze.entry,
            "exit": maze.exit,
            "horizontal": rows(&maze.horizontal, maze.width),
            "vertical": rows(&maze.vertical, maze.width + 1),
            "cell_size": layout.cell_size,
            "origin": [layout.origin.x, layout.origin.y],
            "stats": stats,
        });
        println!("{out}");
    } else {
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
    Ok(())
}

/// A scene by name or path, at about `particles` particles if given; `maze` is the pour scene
/// through the maze the flags describe.
fn load(
    scene: &str,
    particles: Option<usize>,
    maze: &MazeArgs,
    preset: Option<&str>,
    solver: Option<&str>,
) -> Result<Scene, String> {
    let preset = preset.map(Preset::parse).transpose()?;
    let solver = solver.map(SolverKind::parse).transpose()?;
    let mut scene = if scene == "maze" {
        maze_scene(maze, particles)?
    } else {
        let mut scene = Scene::load(scene).map_err(|e| e.to_string())?;
        if let Some(n) = particles {
            scene.set_particle_count(n).map_err(|e| e.to_string())?;
        }
        scene
    };
    if let Some(preset) = preset {
        preset.apply(&mut scene.solver);
        scene.preset = Some(preset);
    }
    if let Some(kind) = solver {
        scene.solver.kind = kind;
    }
    Ok(scene)
}

/// The pour scene through the maze the flags describe, keeping about `particles` live (3000).
fn maze_scene(args: &MazeArgs, particles: Option<usize>) -> Result<Scene, String> {
    let n = particles.unwrap_or(POUR_PARTICLES);
    if !POUR_PARTICLE_RANGE.contains(&n) {
        let (lo, hi) = (POUR_PARTICLE_RANGE.start(), POUR_PARTICLE_RANGE.end());
        return Err(format!("--particles must be within {lo}..={hi} for the maze scene, got {n}"));
    }
    let scene = pour_scene(&Maze::generate(&args.settings()?), n);
    scene.validate().map_err(|e| e.to_string())?;
    Ok(scene)
}

/// `--seconds` must be a positive, finite, bounded run length.
fn check_seconds(seconds: f64) -> Result<(), String> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= 1e4 {
        Ok(())
    } else {
        Err(format!("--seconds must be within (0, 10000], got {seconds}"))
    }
}

/// Runs `scene` for `seconds` (already checked) and reports on it.
fn headless_command(
    scene: Scene,
    seconds: f64,
    json: bool,
    dump: Option<PathBuf>,
    single_thread: bool,
) -> Result<(), String> {
    eprintln!("mazeflow headless: scene '{}', {seconds} s", scene.name);
    let opts = RunOptions { scene, seconds, parallel: !single_thread, progress: true };
    let (app, summary) = headless::run(&opts);
    if let Some(path) = &dump {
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
