//! mazeflow's command line: the demo (no subcommand) and the headless runner.

use clap::{Parser, Subcommand};
use mazeflow::headless::{self, RunOptions};
use mazeflow::sim::scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;

/// Water-like SPH fluid poured through procedurally generated mazes.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// The scene the demo opens on: a built-in name or a scene RON file.
    #[arg(long, default_value = "dam-break")]
    scene: String,
    /// Set the spacing so the scene's fluid blocks hold about this many particles.
    #[arg(long)]
    particles: Option<usize>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene without a window and report on it.
    #[command(allow_negative_numbers = true)]
    Headless {
        /// A built-in scene (dam-break, hydrostatic) or a path to a scene RON file.
        #[arg(long, default_value = "dam-break")]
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
    },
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
        None => load(&cli.scene, cli.particles).map(mazeflow::demo::run),
        Some(Command::Headless { scene, seconds, particles, json, dump, single_thread }) => {
            headless_command(&scene, seconds, particles, json, dump, single_thread)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// A scene by name or path, at about `particles` particles if given.
fn load(scene: &str, particles: Option<usize>) -> Result<Scene, String> {
    let mut scene = Scene::load(scene).map_err(|e| e.to_string())?;
    if let Some(n) = particles {
        scene.set_particle_count(n).map_err(|e| e.to_string())?;
    }
    Ok(scene)
}

fn headless_command(
    scene: &str,
    seconds: f64,
    particles: Option<usize>,
    json: bool,
    dump: Option<PathBuf>,
    single_thread: bool,
) -> Result<(), String> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 1e4) {
        return Err(format!("--seconds must be within (0, 10000], got {seconds}"));
    }
    let scene = load(scene, particles)?;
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
