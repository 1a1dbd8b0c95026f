//! Stability at the extremes: every case must stay finite, keep every particle inside the
//! domain and out of the walls, and never gain energy from nowhere (kinetic energy stays below
//! the kinetic, potential and compression energy it started with).

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::fluid_plugin::{FluidCounters, FluidSolver, Particles};
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, SolverKind};
use mazeflow::sim::scene::Scene;

/// Kinetic, compression and potential energy above the domain floor (J per metre of depth).
fn total_energy(app: &App) -> f64 {
    let world = app.world();
    let p = &world.resource::<Particles>().0;
    let params = world.resource::<FluidSolver>().params();
    let g = f64::from(-params.gravity.y);
    let m = f64::from(params.mass);
    let s = summary(app);
    s.stats.kinetic_energy + s.stats.compression_energy + p.pos.iter().map(|q| m * g * f64::from(q.y)).sum::<f64>()
}

/// Runs `seconds` and checks health and the energy bound.
fn run_checked(app: &mut App, seconds: f64, what: &str) {
    let e0 = total_energy(app);
    let n0 = app.world().resource::<Particles>().len();
    run_for(app, seconds);
    let s = summary(app);
    assert_healthy(&s, what);
    assert_eq!(s.stats.particles, n0, "{what}: particle count changed");
    assert!(
        s.stats.kinetic_energy <= 1.05 * e0 + 1e-9,
        "{what}: kinetic energy {} > initial energy {e0}",
        s.stats.kinetic_energy
    );
}

fn dam(n: usize, edit: impl FnOnce(&mut Scene)) -> App {
    app_with("dam-break", Some(n), edit)
}

#[test]
fn requested_step_ten_times_the_cfl_bound_is_substepped() {
    let mut app = dam(400, |_| {});
    let bound = {
        let params = app.world().resource::<FluidSolver>().params();
        0.25 * params.h / params.sound_speed()
    };
    app.world_mut().insert_resource(Time::<Fixed>::from_seconds(f64::from(10.0 * bound)));
    run_checked(&mut app, 0.2, "dt = 10× CFL");
    let c = app.world().resource::<FluidCounters>();
    assert!(c.substeps >= 10 * c.steps, "{} substeps for {} steps", c.substeps, c.steps);
    assert_eq!(c.capped_steps, 0);
}

#[test]
fn a_binding_substep_cap_slows_time_instead_of_exploding() {
    let app = dam(400, |s| s.physics.max_substeps = 3);
    let mut app = app;
    for _ in 0..40 {
        app.update();
    }
    let s = summary(&app);
    assert_healthy(&s, "capped");
    let c = app.world().resource::<FluidCounters>();
    assert!(c.capped_steps > 0 && c.sim_time < 40.0 / 60.0, "the cap bound and time was dropped");
}

#[test]
fn stiffness_from_1e2_to_1e8_stays_stable() {
    for k in [1e2f32, 1e4, 1e6, 1e8] {
        let seconds = if k >= 1e8 { 0.05 } else { 0.3 };
        run_checked(&mut dam(300, |s| s.physics.k_gas = k), seconds, &format!("k_gas = {k:e}"));
    }
}

#[test]
fn zero_and_very_high_viscosity_stay_stable() {
    for mu in [0.0f32, 1e4] {
        run_checked(&mut dam(300, |s| s.physics.viscosity = mu), 0.3, &format!("μ = {mu}"));
    }
}

#[test]
fn surface_tension_at_the_top_of_its_range_stays_stable() {
    let top = *Physics::BOUNDS.surface_tension.end();
    run_checked(&mut dam(300, |s| s.physics.surface_tension = top), 0.3, &format!("σ = {top}"));
}

/// The dam-break tank at its 2k-particle resolution, holding only `points`.
fn with_particles(points: &[(Vec2, Vec2)], edit: impl FnOnce(&mut Scene)) -> App {
    let scene = scene("dam-break", Some(2000), edit);
    let mut store = ParticleStore::default();
    for &(p, v) in points {
        store.push(p, v);
    }
    // The core computes the starting densities, so the energy bound counts their compression.
    let fluid = Fluid::new(&scene.physics, scene.domain, scene.walls.clone(), store);
    let mut app = app_for(&scene);
    app.world_mut().insert_resource(Particles(fluid.store));
    app
}

#[test]
fn zero_and_one_particle() {
    run_checked(&mut with_particles(&[], |_| {}), 0.2, "no particles");
    let mut app = with_particles(&[(Vec2::new(2.0, 2.0), Vec2::ZERO)], |_| {});
    run_checked(&mut app, 1.0, "one particle");
    let p = app.world().resource::<Particles>().pos[0];
    // A particle rests half a spacing off a wall, as a filled block's first row does.
    let spacing = app.world().resource::<FluidSolver>().physics().spacing;
    assert!((p.y - 0.5 * spacing).abs() < 1e-4, "it fell to the floor: {p}, spacing {spacing}");
}

#[test]
fn two_particles_at_one_point_separate() {
    let at = Vec2::new(2.0, 0.02);
    let mut app = with_particles(&[(at, Vec2::ZERO), (at, Vec2::ZERO)], |_| {});
    run_checked(&mut app, 0.5, "coincident");
    let p = &app.world().resource::<Particles>().pos;
    assert!(p[0] != p[1], "they moved apart: {p:?}");
}

#[test]
fn every_particle_in_one_cell() {
    let h = {
        let app = dam(2000, |_| {});
        app.world().resource::<FluidSolver>().params().h
    };
    let pts: Vec<(Vec2, Vec2)> = (0..200)
        .map(|k| {
            let a = k as f32 * 2.399;
            (Vec2::new(2.0, 1.0) + Vec2::from_angle(a) * (0.4 * h * (k as f32 / 200.0).sqrt()), Vec2::ZERO)
        })
        .collect();
    run_checked(&mut with_particles(&pts, |_| {}), 0.5, "one cell");
}

#[test]
fn a_particle_at_1000_m_per_s_stops_at_a_zero_thickness_wall() {
    let wall = Aabb::from_corners(Vec2::new(2.5, 0.0), Vec2::new(2.5, 3.0));
    let mut app = with_particles(&[(Vec2::new(2.4, 1.5), Vec2::new(1000.0, 0.0))], |s| s.walls.push(wall));
    run_checked(&mut app, 0.3, "1000 m/s");
    let p = app.world().resource::<Particles>().pos[0];
    assert!(p.x < 2.5, "stayed on its side of the wall: {p}");
}

/// The same scene under PBF.
fn pbf(s: &mut Scene) {
    s.physics.solver = SolverKind::Pbf;
}

#[test]
fn pbf_zero_and_a_hundred_iterations_stay_stable() {
    for iterations in [0u32, 100] {
        let mut app = dam(300, |s| {
            pbf(s);
            s.physics.iterations = iterations;
        });
        run_checked(&mut app, 0.3, &format!("PBF, {iterations} iterations"));
    }
}

#[test]
fn pbf_huge_steps_stay_stable() {
    // The longest substep a scene may ask for, and frames ten times the usual length.
    let mut app = dam(400, |s| {
        pbf(s);
        s.physics.max_dt = 0.1;
    });
    app.world_mut().insert_resource(Time::<Fixed>::from_seconds(1.0 / 6.0));
    run_checked(&mut app, 1.0, "PBF, max_dt 0.1 s, 1/6 s frames");
}

#[test]
fn pbf_coincident_particles_and_one_cell_separate() {
    let at = Vec2::new(2.0, 0.02);
    let mut app = with_particles(&[(at, Vec2::ZERO), (at, Vec2::ZERO), (at, Vec2::ZERO)], pbf);
    run_checked(&mut app, 0.5, "PBF coincident");
    let p = &app.world().resource::<Particles>().pos;
    assert!(p[0] != p[1] && p[1] != p[2] && p[0] != p[2], "they moved apart: {p:?}");
    let pts: Vec<(Vec2, Vec2)> =
        (0..200).map(|k| (Vec2::new(2.0, 1.0) + Vec2::from_angle(k as f32 * 2.399) * 1e-4, Vec2::ZERO)).collect();
    run_checked(&mut with_particles(&pts, pbf), 0.5, "PBF one cell");
}

#[test]
fn pbf_water_at_1000_m_per_s_stops_at_a_thin_wall_and_the_governor_steps_in() {
    let wall = Aabb::from_corners(Vec2::new(2.5, 0.0), Vec2::new(2.5, 3.0));
    let pts: Vec<(Vec2, Vec2)> = (0..20)
        .map(|k| (Vec2::new(2.3 + 0.01 * (k % 5) as f32, 1.5 + 0.01 * (k / 5) as f32), Vec2::new(1000.0, 0.0)))
        .collect();
    let mut app = with_particles(&pts, |s| {
        pbf(s);
        s.walls.push(wall);
    });
    run_checked(&mut app, 0.3, "PBF 1000 m/s");
    let p = &app.world().resource::<Particles>().pos;
    assert!(p.iter().all(|p| p.x < 2.5), "all stayed on their side of the wall: {p:?}");
    let s = summary(&app);
    assert!(s.governor_halvings > 0, "a jump from rest to 1000 m/s is subdivided");
}

#[test]
fn the_smallest_smoothing_ratio_stays_stable_with_and_without_surface_tension() {
    // At h = dx no lattice neighbour lies within h: the lattice calibrations (pressure and
    // viscosity scales) have nothing to measure and must fall back to finite values rather
    // than divide by zero; the outline reaches past h, to 2 dx.
    for sigma in [0.0, 1.0, *Physics::BOUNDS.surface_tension.end()] {
        let what = format!("h = dx, σ = {sigma}");
        run_checked(
            &mut dam(300, |s| (s.physics.smoothing_ratio, s.physics.surface_tension) = (1.0, sigma)),
            0.3,
            &what,
        );
    }
}
