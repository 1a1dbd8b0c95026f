//! What the demo's panel, keys and pointer can do to the simulation, checked headless: no value
//! set from the panel puts a NaN into the fluid or lets water escape, and the controls keep
//! every particle counted.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::fluid::{FluidConfig, FluidCounters, Particles, Solver};
use mazeflow::headless::FRAME;
use mazeflow::maze::MazeConfig;
use mazeflow::scene::SceneSources;
use mazeflow::sim::tools::{self, Stir};
use mazeflow::ui::{reset_water, step_once};

#[test]
fn wild_panel_values_are_clamped_for_both_solvers() {
    for solver in [Solver::Wcsph, Solver::Pbf] {
        let mut app = pour_app(MazeConfig::default(), 1500);
        run_for(&mut app, 1.0);
        let wild = [
            FluidConfig { viscosity: f32::NAN, k_gas: f32::INFINITY, gravity: Vec2::NAN, ..default() },
            FluidConfig { viscosity: 1e30, k_gas: -5.0, surface_tension: f32::NEG_INFINITY, ..default() },
            FluidConfig { min_substeps: 0, max_substeps: u32::MAX, iterations: u32::MAX, max_dt: 1e9, ..default() },
            FluidConfig { gravity: Vec2::new(1e12, -1e12), relaxation: 0.0, xsph: -3.0, vorticity: 1e9, ..default() },
        ];
        for (n, config) in wild.into_iter().enumerate() {
            let spacing = app.world().resource::<FluidConfig>().spacing;
            app.insert_resource(FluidConfig { solver, spacing, ..config });
            for _ in 0..10 {
                app.update();
            }
            let set = app.world().resource::<FluidConfig>().clone();
            assert_eq!(set, set.sanitized(), "{solver:?} #{n}: the config in use is already safe");
            assert!(set.gravity.is_finite() && set.viscosity.is_finite() && set.k_gas.is_finite());
            assert!(set.min_substeps >= 1 && set.min_substeps <= set.max_substeps && set.iterations <= 100);
            let s = summary(&app);
            assert_healthy(&s, &format!("{solver:?} panel values #{n}"));
            assert_counted(&app, &format!("{solver:?} panel values #{n}"));
        }
    }
}

#[test]
fn pointer_tools_keep_every_particle_counted() {
    let mut app = pour_app(MazeConfig::default(), 1500);
    run_for(&mut app, 1.5);
    let centre = {
        let p = &app.world().resource::<Particles>().pos;
        p.iter().copied().sum::<Vec2>() / p.len() as f32
    };
    for frame in 0..60 {
        let world = app.world_mut();
        let mut particles = world.resource_mut::<Particles>();
        tools::stir(&mut particles.0, centre, 0.2, Stir::Drag(Vec2::new(30.0, 5.0)), 1.0);
        if frame % 10 == 0 {
            let erased = tools::erase(&mut particles.0, centre, 0.1) as u64;
            world.resource_mut::<SceneSources>().erased += erased;
        }
        app.update();
        assert_counted(&app, "stir and erase");
    }
    assert!(app.world().resource::<SceneSources>().erased > 0, "the eraser found water");
    assert_healthy(&summary(&app), "stir and erase");
}

#[test]
fn reset_and_single_step() {
    let mut app = pour_app(MazeConfig::default(), 1500);
    run_for(&mut app, 0.5);
    reset_water(app.world_mut());
    assert_eq!(app.world().resource::<Particles>().len(), 0);
    assert_counted(&app, "after reset");
    run_for(&mut app, 0.5);
    assert!(!app.world().resource::<Particles>().is_empty(), "the emitter pours again");
    assert_counted(&app, "pouring after reset");
    app.world_mut().resource_mut::<Time<Virtual>>().pause();
    let before = app.world().resource::<FluidCounters>().sim_time;
    app.update();
    assert_eq!(app.world().resource::<FluidCounters>().sim_time, before, "paused: no time passes");
    step_once(app.world_mut());
    let after = app.world().resource::<FluidCounters>().sim_time;
    assert!((after - before - FRAME).abs() < 1e-6, "one step is one fixed step: {before} → {after}");
    assert_counted(&app, "single step");
}
