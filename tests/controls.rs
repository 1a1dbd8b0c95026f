//! What the demo's panel, keys and pointer can do to the simulation, checked headless through
//! the same systems and messages the demo runs: a value set from outside the bounds is clamped
//! (and the clamp written back) without a NaN or an escape, and the pointer's tools keep every
//! particle counted.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::headless::FRAME;
use mazeflow::plugins::fluid_plugin::{FluidConfig, FluidCounters, FluidSolver, Particles};
use mazeflow::plugins::scene_plugin::SceneSources;
use mazeflow::plugins::tool_plugin::UseTool;
use mazeflow::sim::fluid::stats;
use mazeflow::sim::maze::MazeSettings;
use mazeflow::sim::physics::{Physics, SolverKind};
use mazeflow::sim::tools::Tool;
use mazeflow::ui::actions::{reset_water, step_once};

#[test]
fn values_outside_the_bounds_are_clamped_for_both_solvers() {
    for solver in [SolverKind::Wcsph, SolverKind::Pbf] {
        let mut app = pour_app(MazeSettings::default(), 1500);
        run_for(&mut app, 1.0);
        let spacing = app.world().resource::<FluidConfig>().spacing;
        let d = Physics { solver, spacing, ..Physics::default() };
        let wild = [
            Physics { viscosity: f32::NAN, k_gas: f32::INFINITY, gravity: Vec2::NAN, ..d },
            Physics { viscosity: 1e30, k_gas: -5.0, surface_tension: f32::NEG_INFINITY, ..d },
            Physics { min_substeps: 0, max_substeps: u32::MAX, iterations: u32::MAX, max_dt: 1e9, ..d },
            Physics { gravity: Vec2::new(1e12, -1e12), relaxation: 0.0, xsph: -3.0, vorticity: 1e9, ..d },
        ];
        for (n, physics) in wild.into_iter().enumerate() {
            app.insert_resource(FluidConfig(physics));
            for _ in 0..10 {
                app.update();
            }
            let set = app.world().resource::<FluidConfig>().0;
            assert_eq!(set, physics.clamped(), "{solver} #{n}: the clamp is written back");
            assert_eq!(set.validate(), Ok(()), "{solver} #{n}");
            assert_eq!(*app.world().resource::<FluidSolver>().physics(), set, "{solver} #{n}: the solver uses it");
            let s = summary(&app);
            assert_healthy(&s, &format!("{solver} config #{n}"));
            assert_counted(&app, &format!("{solver} config #{n}"));
        }
    }
}

#[test]
fn a_value_within_the_bounds_reaches_the_solver_unchanged() {
    // The bug this pins: a scene's gravity passed validation and was then clamped to a lower
    // limit at the first step, so a free fall ran at half the acceleration it was set to.
    let mut app = app_with("dam-break", Some(200), |s| s.physics.gravity = Vec2::new(0.0, -900.0));
    app.update();
    let physics = *app.world().resource::<FluidSolver>().physics();
    assert_eq!(physics.gravity, Vec2::new(0.0, -900.0));
    assert_eq!(app.world().resource::<FluidConfig>().gravity, Vec2::new(0.0, -900.0));
}

/// The centre of the water now.
fn centre(app: &App) -> Vec2 {
    stats::centroid(&app.world().resource::<Particles>().pos).expect("there is water")
}

#[test]
fn pointer_tools_sent_as_messages_keep_every_particle_counted() {
    let mut app = pour_app(MazeSettings::default(), 1500);
    run_for(&mut app, 1.5);
    let at = centre(&app);
    let radius = 0.1;
    for frame in 0..60 {
        let world = app.world_mut();
        world.write_message(UseTool(Tool::Push { at, radius: 0.2, velocity: Vec2::new(30.0, 5.0) }));
        if frame % 10 == 0 {
            world.write_message(UseTool(Tool::Erase { at, radius }));
        }
        if frame % 10 == 5 {
            world.write_message(UseTool(Tool::Pour { at, radius, rate: 1500.0, seconds: FRAME as f32 }));
        }
        app.update();
        assert_counted(&app, &format!("tools, frame {frame}"));
    }
    let s = app.world().resource::<SceneSources>();
    assert!(s.erased > 0, "the eraser found water");
    assert_healthy(&summary(&app), "stir, erase and pour");
}

#[test]
fn an_eraser_removes_its_disc_and_a_pour_adds_what_its_rate_asks() {
    let mut app = app_with("dam-break", Some(2000), |_| {});
    app.update();
    let n = app.world().resource::<Particles>().len();
    let at = Vec2::new(0.5, 1.0);
    app.world_mut().write_message(UseTool(Tool::Erase { at, radius: 0.2 }));
    app.update();
    let erased = app.world().resource::<SceneSources>().erased as usize;
    assert!(erased > 50, "a 0.2 m disc in the column held {erased}");
    assert_eq!(app.world().resource::<Particles>().len(), n - erased);
    assert!(app.world().resource::<Particles>().pos.iter().all(|p| p.distance(at) >= 0.2 - 0.05));
    // Pouring into open air beside the column, a fresh spot each press: each adds what the rate
    // asks for the time held.
    let mut poured = 0;
    for k in 0..5 {
        let open = Vec2::new(1.5 + 0.4 * k as f32, 2.5);
        app.world_mut().write_message(UseTool(Tool::Pour { at: open, radius: 0.3, rate: 600.0, seconds: 0.1 }));
        app.update();
        poured = app.world().resource::<SceneSources>().emitted;
    }
    assert_eq!(poured, 300, "600 particles/s for five 0.1 s presses");
    assert_eq!(app.world().resource::<Particles>().len(), n - erased + 300);
}

#[test]
fn tools_act_while_paused_but_a_pour_needs_time_to_pass() {
    let mut app = app_with("dam-break", Some(800), |_| {});
    app.update();
    app.world_mut().resource_mut::<Time<Virtual>>().pause();
    let before = app.world().resource::<FluidCounters>().sim_time;
    app.world_mut().write_message(UseTool(Tool::Erase { at: Vec2::new(0.5, 0.5), radius: 0.2 }));
    app.world_mut().write_message(UseTool(Tool::Pour {
        at: Vec2::new(2.5, 2.5),
        radius: 0.2,
        rate: 1e4,
        seconds: 0.0,
    }));
    app.update();
    let s = app.world().resource::<SceneSources>();
    assert!(s.erased > 0 && s.emitted == 0, "erased {}, poured {}", s.erased, s.emitted);
    assert_eq!(app.world().resource::<FluidCounters>().sim_time, before, "paused: no time passes");
}

#[test]
fn reset_and_single_step() {
    let mut app = pour_app(MazeSettings::default(), 1500);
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
