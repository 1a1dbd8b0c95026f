//! mazeflow's command line: the demo (no subcommand), `headless`, `maze` and `trade`. Every
//! enumerated flag is a `ValueEnum` of the core's own type, the scene flags are one struct shared
//! by the demo and `headless`, and every number is checked against the bounds the core declares.
//! Bad input gets one line on stderr and exit code 2.

mod commands;

use crate::demo::WINDOW_RANGE;
use crate::sim::catalog::POUR;
use crate::sim::maze::{MazeAlgorithm, MazeSettings};
use crate::sim::physics::{Preset, SolverKind};
use crate::view::ViewMode;
use bevy::math::UVec2;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

/// Water-like SPH fluid poured through procedurally generated mazes.
#[derive(Parser, Debug)]
#[command(version, about, args_conflicts_with_subcommands = true, allow_negative_numbers = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// What to simulate.
    #[command(flatten)]
    scene: SceneArgs,
    /// How the demo window runs.
    #[command(flatten)]
    demo: DemoArgs,
}

/// The scene flags, shared by the demo and `headless`.
#[derive(Args, Debug, Clone)]
struct SceneArgs {
    /// `maze` (water poured through a generated maze), a built-in scene (dam-break,
    /// hydrostatic) or a path to a scene file.
    #[arg(long, default_value = POUR)]
    scene: String,
    /// Set the spacing so the scene's fluid blocks hold about this many particles (for the
    /// `maze` scene: how many stay live).
    #[arg(long)]
    particles: Option<usize>,
    /// A speed/accuracy preset, applied over the scene's physics.
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// The solver, overriding the scene's (and the preset's).
    #[arg(long, value_enum)]
    solver: Option<SolverKind>,
    /// A share code (`mf1-…`): its maze, edits and physics, in place of --scene.
    #[arg(long, value_name = "CODE", conflicts_with = "scene")]
    code: Option<String>,
    /// The maze of the `maze` scene.
    #[command(flatten)]
    maze: MazeArgs,
}

/// The demo window's flags.
#[derive(Args, Debug, Clone)]
struct DemoArgs {
    /// Run this many frames, print the counted frame rate and exit.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    frames: Option<u32>,
    /// Save a PNG of the window after the last frame (120 frames unless --frames is given), then exit.
    #[arg(long, value_name = "FILE.png", value_parser = png_path)]
    screenshot: Option<PathBuf>,
    /// The particle view to start in.
    #[arg(long, value_enum, default_value_t = ViewMode::Water)]
    view: ViewMode,
    /// Start with the control panel hidden (H shows it).
    #[arg(long)]
    hide_panel: bool,
    /// Run the simulation on one thread, leaving the other cores to the renderer.
    #[arg(long)]
    single_thread: bool,
    /// The window's size in logical pixels, WIDTHxHEIGHT (each 320..=7680).
    #[arg(long, default_value = "1280x800", value_name = "WxH", value_parser = window_size)]
    window: UVec2,
    /// Play a level: the pack's level N (from 1), or a level file.
    #[arg(long, value_name = "N|FILE.ron", conflicts_with_all = ["daily", "scene", "code"])]
    level: Option<String>,
    /// Play the daily maze (today's, UTC, unless --date names another day).
    #[arg(long, conflicts_with_all = ["scene", "code"])]
    daily: bool,
    /// The day of the daily maze, YYYY-MM-DD.
    #[arg(long, value_name = "YYYY-MM-DD", requires = "daily")]
    date: Option<String>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene without a window and report on it.
    #[command(allow_negative_numbers = true)]
    Headless {
        /// What to simulate.
        #[command(flatten)]
        scene: SceneArgs,
        /// Simulated seconds to run (0 < S <= 10000).
        #[arg(long, default_value_t = 1.0, value_parser = seconds)]
        seconds: f64,
        /// Print a JSON summary as the last line of stdout.
        #[arg(long)]
        json: bool,
        /// Write the final particles as CSV (x,y,vx,vy,density).
        #[arg(long, value_name = "FILE.csv")]
        dump: Option<PathBuf>,
        /// Run every pass on one thread (the results are identical).
        #[arg(long)]
        single_thread: bool,
    },
    /// Sweep solver, step, stiffness or iterations and particle count on the dam break; write
    /// trade.csv and trade.png (cost against error, Pareto front drawn).
    Trade {
        /// Particle counts to sweep, comma-separated (each 100..=200000).
        #[arg(long, value_delimiter = ',', default_value = "2000,8000", value_parser = sweep_count)]
        particles: Vec<usize>,
        /// Directory for trade.csv and trade.png.
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
    /// Run a scene for a long time with the maze regenerated at an interval, checking every
    /// frame that no particle is lost, crosses a wall, escapes or turns non-finite.
    #[command(allow_negative_numbers = true)]
    Soak {
        /// What to simulate.
        #[command(flatten)]
        scene: SceneArgs,
        /// Simulated seconds to run (0 < S <= 10000).
        #[arg(long, default_value_t = 600.0, value_parser = seconds)]
        seconds: f64,
        /// Simulated seconds between regenerations (0 < S <= 10000).
        #[arg(long, default_value_t = 0.5, value_parser = seconds)]
        every: f64,
        /// Print the report as one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Run every pass on one thread.
        #[arg(long)]
        single_thread: bool,
    },
    /// Levels: check one by running its reference solution, or list the pack.
    Level {
        #[command(subcommand)]
        action: LevelAction,
    },
    /// Play a replay (a file or a code) on its level and print what the run comes to, as JSON;
    /// it must be the result the replay claims.
    Replay {
        /// The replay file, or a replay code (`mfr1-…`).
        replay: String,
    },
    /// Generate a maze (or read one from a share code) and print it with its statistics.
    #[command(allow_negative_numbers = true)]
    Maze {
        /// The maze.
        #[command(flatten)]
        maze: MazeArgs,
        /// A share code (`mf1-…`): its maze and edits, in place of the maze flags.
        #[arg(long, value_name = "CODE")]
        code: Option<String>,
        /// How to print it.
        #[arg(long, value_enum, default_value_t = Format::Ascii)]
        format: Format,
    },
}

/// What `mazeflow level` does.
#[derive(Subcommand, Debug)]
enum LevelAction {
    /// Run a level's reference solution and print what it comes to, as JSON.
    Verify {
        /// The pack's level N (from 1), or a level file.
        level: String,
    },
    /// List the pack's levels.
    List,
}

/// How `mazeflow maze` prints.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    /// ASCII art and a line of statistics.
    Ascii,
    /// One JSON object, with the share code and the walls' fingerprint.
    Json,
    /// The share code alone.
    Code,
}

/// The maze's settings, for `mazeflow maze` and the `maze` scene; checked against
/// [`MazeSettings::BOUNDS`].
#[derive(Args, Debug, Clone)]
struct MazeArgs {
    /// Maze random seed (0..=4294967295).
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
    /// How inner walls are chosen.
    #[arg(long, value_enum, default_value_t = MazeAlgorithm::Threshold)]
    algorithm: MazeAlgorithm,
    /// Show the raw maze: do not open a path from entry to exit.
    #[arg(long)]
    no_guarantee: bool,
}

impl MazeArgs {
    /// The generator settings these flags ask for, checked.
    fn settings(&self) -> Result<MazeSettings, String> {
        let s = MazeSettings {
            algorithm: self.algorithm,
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

/// The `--window` size: `WIDTHxHEIGHT`, each within [`WINDOW_RANGE`].
fn window_size(text: &str) -> Result<UVec2, String> {
    let bad = || format!("must be WIDTHxHEIGHT, each {}..={}", WINDOW_RANGE.start(), WINDOW_RANGE.end());
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (w.trim().parse::<u32>().map_err(|_| bad())?, h.trim().parse::<u32>().map_err(|_| bad())?);
    if !WINDOW_RANGE.contains(&w) || !WINDOW_RANGE.contains(&h) {
        return Err(bad());
    }
    Ok(UVec2::new(w, h))
}

/// A `--screenshot` path: it must name a `.png` file.
fn png_path(text: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(text);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        Ok(path)
    } else {
        Err("must name a .png file".into())
    }
}

/// The particle counts `trade` sweeps.
pub const SWEEP_COUNTS: std::ops::RangeInclusive<usize> = 100..=200_000;

/// One `trade --particles` count, within [`SWEEP_COUNTS`].
fn sweep_count(text: &str) -> Result<usize, String> {
    let bad = || format!("must be a count within {}..={}", SWEEP_COUNTS.start(), SWEEP_COUNTS.end());
    text.trim().parse().ok().filter(|n| SWEEP_COUNTS.contains(n)).ok_or_else(bad)
}

/// Most simulated seconds `headless` runs.
pub const MAX_SECONDS: f64 = 1e4;

/// `--seconds`: a positive, finite, bounded run length.
fn seconds(text: &str) -> Result<f64, String> {
    let s: f64 = text.trim().parse().map_err(|_| format!("must be a number of seconds, 0 < S <= {MAX_SECONDS}"))?;
    if s.is_finite() && s > 0.0 && s <= MAX_SECONDS {
        Ok(s)
    } else {
        Err(format!("must be within 0 < S <= {MAX_SECONDS}"))
    }
}

/// A clap error as one line: its first, with the allowed values where clap lists them.
fn one_line(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let first = rendered.lines().next().unwrap_or("error: bad arguments").to_string();
    if e.kind() == ErrorKind::InvalidValue
        && let Some(ContextValue::Strings(values)) = e.get(ContextKind::ValidValue)
    {
        return format!("{first} (expected one of {})", values.join(", "));
    }
    first
}

/// Parses the command line and runs what it asks for; the process's exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", one_line(&e));
            return ExitCode::from(2);
        }
    };
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}
