//! Pinned fingerprints: short runs of WCSPH, `balanced` and `open` on the dam break and of the
//! pour scene through a regeneration must end on exactly these particle states, on one thread and
//! on rayon's pool, with every vector path this CPU has (the portable four lanes the browser runs,
//! AVX's encodings, and AVX-512's sixteen lanes). A replay proves a score only if the results are
//! pinned bit for bit, so a change here is a change every saved replay would see.

use mazeflow::sim::catalog::{builtin, pour_scene};
use mazeflow::sim::fluid::simd::Lanes;
use mazeflow::sim::fluid::threads::Threads;
use mazeflow::sim::maze::{Maze, MazeSettings};
use mazeflow::sim::physics::{Preset, SolverKind};
use mazeflow::sim::scene::Scene;
use mazeflow::sim::simulation::Simulation;

/// The fingerprints every build must reproduce, by run.
const PINNED: [(&str, u64); 4] = [
    ("wcsph dam break", 0x2c5f_7a68_01cd_bc85),
    ("balanced dam break", 0x2f19_04ee_8e87_b9a9),
    ("open dam break", 0x9567_cdbf_10d7_5545),
    ("pour scene through a regeneration", 0x65a7_b8e7_e664_e851),
];

/// The dam break at 1200 particles under `edit`'s settings.
fn dam_break(edit: impl FnOnce(&mut Scene)) -> Scene {
    let mut scene = builtin("dam-break").unwrap();
    scene.set_particle_count(1200).unwrap();
    edit(&mut scene);
    scene
}

/// The small pour scene of the pipeline test, and the maze it is regenerated to.
fn pour() -> (Scene, Scene) {
    let first = MazeSettings { width: 6, height: 6, threshold: 0.5, ..MazeSettings::default() };
    let second = MazeSettings { seed: 7, ..first };
    (pour_scene(&Maze::generate(&first), 1500), pour_scene(&Maze::generate(&second), 1500))
}

/// Runs `name`'s scene on `threads` with `lanes` and returns the particles' fingerprint.
fn run(name: &str, threads: Threads, lanes: Lanes) -> u64 {
    let (scene, frames, then) = match name {
        "wcsph dam break" => (dam_break(|s| s.physics.solver = SolverKind::Wcsph), 12, None),
        "balanced dam break" => (dam_break(|s| Preset::Balanced.apply(&mut s.physics)), 40, None),
        "open dam break" => (dam_break(|s| Preset::Open.apply(&mut s.physics)), 40, None),
        "pour scene through a regeneration" => {
            let (first, second) = pour();
            (first, 90, Some((45, second)))
        }
        other => panic!("no run named {other}"),
    };
    let mut sim = Simulation::from_scene(&scene);
    (sim.fluid.threads, sim.fluid.lanes) = (threads, lanes);
    for frame in 0..frames {
        if let Some((at, next)) = &then
            && frame == *at
        {
            sim.relayout(next);
        }
        sim.step(1.0 / 60.0);
    }
    sim.fluid.store.fingerprint()
}

/// Every vector path this CPU has, the portable one first.
fn paths() -> Vec<Lanes> {
    let best = Lanes::best();
    let mut paths = vec![Lanes::Portable, best.capped_at_avx(), best];
    paths.dedup();
    paths
}

#[test]
fn every_run_ends_on_its_pinned_fingerprint_on_every_path() {
    let mut wrong = Vec::new();
    for (name, pinned) in PINNED {
        for lanes in paths() {
            for threads in [Threads::Single, Threads::Rayon] {
                let got = run(name, threads, lanes);
                if got != pinned {
                    wrong.push(format!("{name} ({threads:?}, {}): {got:016x}, pinned {pinned:016x}", lanes.name()));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "the simulation's results changed:\n  {}\n\
         If every path changed alike and you meant to change the results (a new integrator, a \
         fixed bug), update PINNED in tests/determinism.rs and say in the commit why the bits \
         moved: every saved replay sees the change. If only some paths or thread counts changed, \
         they no longer agree, and that is a bug to find, not a pin to update.",
        wrong.join("\n  ")
    );
}

#[test]
fn the_paths_this_cpu_has_are_the_ones_tested() {
    // On the project's CI machine (AVX-512) all three run; elsewhere, say so.
    let paths: Vec<&str> = paths().iter().map(|l| l.name()).collect();
    println!("vector paths tested here: {}", paths.join(", "));
    if std::env::var_os("CI").is_some() {
        assert!(paths.contains(&"avx512"), "CI runs on a CPU with AVX-512F, so all three paths are tested there");
    }
    assert_eq!(paths[0], "portable");
}
