//! Scene fuzzing: mutated built-in scenes and random ones fed through loading and a second of
//! simulation. A scene is either refused in one line (and the binary exits with code 2), or it
//! runs without a panic, a NaN, a lost particle, a particle outside free space or a path through
//! a wall. `MAZEFLOW_FUZZ_CASES=N` sets how many cases (300 by default).
//!
//! Each run is bounded so no case can take long: at most [`SIM_PARTICLES`] particles simulated,
//! and at most [`SIM_SUBSTEPS`] substeps a frame (a binding cap only drops simulated time).

use mazeflow::sim::catalog::BUILTIN_SCENES;
use mazeflow::sim::scene::Scene;
use mazeflow::sim::simulation::Simulation;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::process::Command;

/// Most particles a case simulates (more are only loaded).
const SIM_PARTICLES: usize = 3000;

/// Most substeps a frame a case runs.
const SIM_SUBSTEPS: u32 = 40;

/// Values that break careless code.
const NASTY: [&str; 16] = [
    "NaN", "inf", "-inf", "0", "-0.0", "-1", "1e30", "-1e30", "1e-30", "3.4e38", "0.0001", "1000000", "2", "0.5", "()",
    "[]",
];

/// A random number as RON text: ordinary, extreme or not finite.
fn number(rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..4) {
        0 => NASTY[rng.random_range(0..12)].to_string(),
        1 => format!("{:.3}", rng.random_range(-2.0..6.0f32)),
        _ => format!("{:.3}", rng.random_range(0.0..4.0f32)),
    }
}

/// A random rectangle, mostly inside a 4 × 3 domain.
fn rect(rng: &mut ChaCha8Rng) -> String {
    let (x, y) = (rng.random_range(-0.5..4.0f32), rng.random_range(-0.5..3.0f32));
    let (w, h) = match rng.random_range(0..4) {
        0 => (0.0, rng.random_range(0.0..2.0)),
        1 => (rng.random_range(0.0..2.0), 0.0),
        _ => (rng.random_range(0.0..1.5), rng.random_range(0.0..1.5)),
    };
    if rng.random_range(0..10) == 0 {
        return format!("(min: ({}, {}), max: ({}, {}))", number(rng), number(rng), number(rng), number(rng));
    }
    format!("(min: ({x:.3}, {y:.3}), max: ({:.3}, {:.3}))", x + w, y + h)
}

/// A random scene in the file format, with random and extreme values.
fn random_scene(rng: &mut ChaCha8Rng) -> String {
    let list = |rng: &mut ChaCha8Rng, n: usize, f: &dyn Fn(&mut ChaCha8Rng) -> String| {
        (0..rng.random_range(0..=n)).map(|_| f(rng)).collect::<Vec<_>>().join(", ")
    };
    let walls = list(rng, 12, &rect);
    let fluid = list(rng, 2, &rect);
    let emitters = list(rng, 2, &|rng| {
        let cap = if rng.random_bool(0.5) { format!("Some({})", rng.random_range(0..4000)) } else { "None".into() };
        format!(
            "(area: {}, rate: {}, velocity: ({}, {}), max_live: {cap})",
            rect(rng),
            number(rng).replace("()", "1").replace("[]", "1"),
            number(rng),
            number(rng)
        )
    });
    let sinks = list(rng, 2, &|rng| format!("(area: {})", rect(rng)));
    let fields = [
        "spacing",
        "smoothing_ratio",
        "rest_density",
        "k_gas",
        "gamma",
        "viscosity",
        "surface_tension",
        "restitution",
        "friction",
        "iterations",
        "relaxation",
        "xsph",
        "vorticity",
        "max_dt",
        "cfl",
        "min_substeps",
        "max_substeps",
    ];
    let mut physics: Vec<String> = vec![format!("spacing: {:.3}", rng.random_range(0.02..0.2f32))];
    for _ in 0..rng.random_range(0..6) {
        let f = fields[rng.random_range(0..fields.len())];
        physics.push(format!("{f}: {}", number(rng)));
    }
    if rng.random_bool(0.5) {
        physics.push(format!("solver: {}", ["wcsph", "pbf"][rng.random_range(0..2)]));
    }
    if rng.random_bool(0.3) {
        physics.push(format!("gravity: ({}, {})", number(rng), number(rng)));
    }
    let preset =
        ["", ", preset: Some(fast)", ", preset: Some(balanced)", ", preset: Some(accurate)"][rng.random_range(0..4)];
    format!(
        "(name: \"fuzz\", domain: (min: (0, 0), max: (4, 3)), fluid: [{fluid}], walls: [{walls}], emitters: [{emitters}], sinks: [{sinks}], physics: ({}){preset})",
        physics.join(", ")
    )
}

/// `text` with a few random edits: spans deleted, tokens inserted, numbers replaced.
fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for _ in 0..rng.random_range(1..4) {
        if s.is_empty() {
            break;
        }
        let at = rng.random_range(0..s.len());
        match rng.random_range(0..4) {
            0 => {
                let end = (at + rng.random_range(1..12)).min(s.len());
                s.drain(at..end);
            }
            1 => {
                let token =
                    [",", "(", ")", "[", "]", ":", "\"", "spacing: ", "walls: []", " 1e9"][rng.random_range(0..10)];
                s.splice(at..at, token.chars());
            }
            _ => {
                // Replace the number the cursor is in.
                let is_num = |c: char| c.is_ascii_digit() || c == '.' || c == '-' || c == 'e';
                if is_num(s[at]) {
                    let (mut a, mut b) = (at, at);
                    while a > 0 && is_num(s[a - 1]) {
                        a -= 1;
                    }
                    while b < s.len() && is_num(s[b]) {
                        b += 1;
                    }
                    s.splice(a..b, number(rng).chars());
                }
            }
        }
    }
    s.into_iter().collect()
}

/// Loads `text`; a refusal must be one line, a scene must run a second cleanly. Returns whether it
/// was refused.
fn check(case: usize, text: &str) -> bool {
    let scene = match Scene::from_ron(text, "fuzz.ron") {
        Err(e) => {
            assert!(!e.0.is_empty() && !e.0.contains('\n'), "case {case}: a refusal in one line, got {e:?}\n{text}");
            return true;
        }
        Ok(scene) => scene,
    };
    let mut sim = Simulation::from_scene(&scene);
    let fill = sim.fluid.store.len();
    if fill > SIM_PARTICLES {
        return false;
    }
    let p = sim.fluid.solver.physics();
    let capped = mazeflow::sim::physics::Physics {
        max_substeps: p.max_substeps.min(SIM_SUBSTEPS),
        min_substeps: p.min_substeps.min(SIM_SUBSTEPS),
        ..*p
    };
    sim.fluid.configure(&capped);
    for frame in 0..60 {
        sim.step(1.0 / 60.0);
        let what = format!("case {case}, frame {frame}\n{text}");
        let (s, f) = (&sim.sources, &sim.fluid);
        assert_eq!(f.store.len() as u64, fill as u64 + s.emitted - s.drained, "{what}: a particle was lost");
        let stats = f.stats();
        assert_eq!(stats.nonfinite, 0, "{what}: NaN or infinity");
        assert_eq!(stats.escaped, 0, "{what}: a particle inside a wall or outside the domain");
        assert_eq!(f.counters.crossed, 0, "{what}: a path through a wall");
        if f.store.len() > SIM_PARTICLES {
            break;
        }
    }
    false
}

/// The fuzz cases: mutations of the built-ins and of random scenes, and random scenes.
fn cases(n: usize) -> Vec<String> {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    (0..n)
        .map(|k| match k % 3 {
            0 => mutate(&mut rng, BUILTIN_SCENES[k / 3 % BUILTIN_SCENES.len()].1),
            1 => {
                let base = random_scene(&mut rng);
                mutate(&mut rng, &base)
            }
            _ => random_scene(&mut rng),
        })
        .collect()
}

#[test]
fn fuzzed_scenes_are_refused_in_one_line_or_run_cleanly() {
    let n = std::env::var("MAZEFLOW_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let texts = cases(n);
    let (mut refused, mut ran) = (Vec::new(), 0);
    for (case, text) in texts.iter().enumerate() {
        if check(case, text) {
            refused.push(case);
        } else {
            ran += 1;
        }
    }
    println!("{n} cases: {} refused, {ran} loaded and run", refused.len());
    assert!(
        refused.len() > n / 10 && ran > n / 10,
        "both outcomes are exercised: {} refused, {ran} ran",
        refused.len()
    );
    // The binary refuses the same texts in one line with exit code 2.
    let dir = std::env::temp_dir().join(format!("mazeflow-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for &case in refused.iter().take(12) {
        let path = dir.join(format!("case{case}.ron"));
        std::fs::write(&path, &texts[case]).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_mazeflow"))
            .args(["headless", "--seconds", "0.05", "--scene"])
            .arg(&path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {case}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "case {case}: {err:?}");
        assert!(err.starts_with("error: ") && !err.contains("panicked"), "case {case}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A saved maze scene as the panel writes it: a maze with toggles, drawn and erased walls and a
/// moved source and drain, with physics.
fn saved_maze() -> String {
    use mazeflow::sim::geom::Aabb;
    use mazeflow::sim::maze::MazeSettings;
    use mazeflow::sim::maze::edits::{Edge, Edit};
    use mazeflow::sim::scene::pour::{self, PourMaze};
    let v = |x: f32, y: f32| glam::Vec2::new(x, y);
    let spec = PourMaze {
        edits: vec![
            Edit::Toggle(Edge::Horizontal { col: 2, row: 3 }),
            Edit::Draw(Aabb::from_corners(v(0.5, 1.0), v(1.0, 1.05))),
            Edit::Erase(Aabb::from_corners(v(1.2, 2.0), v(1.5, 2.3))),
        ],
        source: Some(v(1.0, 3.6)),
        drain: Some(v(2.0, 0.1)),
        ..PourMaze::new(MazeSettings { width: 10, height: 9, seed: 17, ..MazeSettings::default() }, 2000)
    };
    pour::build(&spec).to_ron()
}

#[test]
fn a_thousand_mutated_saved_mazes_load_whole_or_are_refused_in_one_line() {
    let text = saved_maze();
    let scene = Scene::from_ron(&text, "saved.ron").expect("the saved scene loads");
    assert!(scene.maze.is_some());
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let (mut loaded, mut refused) = (0, 0);
    for case in 0..1000 {
        let mutated = mutate(&mut rng, &text);
        match Scene::from_ron(&mutated, "mutated.ron") {
            // Whatever loads is a whole, valid scene: the checks passed and its walls are laid
            // out from its maze.
            Ok(s) => {
                s.validate().unwrap_or_else(|e| panic!("case {case}: loaded but invalid: {e}"));
                assert!(s.maze.is_some() || s.walls.is_empty(), "case {case}");
                loaded += 1;
            }
            Err(e) => {
                assert!(!e.0.contains('\n'), "case {case}: {e}");
                refused += 1;
            }
        }
    }
    println!("{loaded} loaded, {refused} refused");
    assert!(refused > 100 && loaded > 50, "{loaded} loaded, {refused} refused");
}
