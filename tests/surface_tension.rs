//! Surface tension against what it is for: a square drop with no gravity pulls itself round,
//! σ = 0 leaves it square, and the drop keeps its momentum and never gains energy (kinetic,
//! compression and the cohesive pair energy together).

use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::kernels::Kernels;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::fluid::stats;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, SolverKind};
use mazeflow::sim::walls::WallSet;

/// Spacing (m): the 0.3 m square is 30 × 30 particles.
const DX: f32 = 0.01;

/// A 0.3 m square of water at rest in the middle of a 1 m box, no gravity, WCSPH at the
/// default stiffness with viscosity 1 Pa·s, as the issue tried it.
fn square_drop(sigma: f32) -> Fluid {
    let mut store = ParticleStore::default();
    for j in 0..30 {
        for i in 0..30 {
            store.push(Vec2::new(0.35 + (i as f32 + 0.5) * DX, 0.35 + (j as f32 + 0.5) * DX), Vec2::ZERO);
        }
    }
    let physics = Physics {
        solver: SolverKind::Wcsph,
        spacing: DX,
        gravity: Vec2::ZERO,
        viscosity: 1.0,
        surface_tension: sigma,
        ..Physics::default()
    };
    let domain = Aabb { min: Vec2::ZERO, max: Vec2::ONE };
    Fluid::new(&physics, WallSet::for_physics(domain, vec![], &physics), store)
}

/// [`stats::roundness`] of the drop, each particle standing for dx² of water.
fn roundness(fluid: &Fluid) -> f32 {
    stats::roundness(&fluid.store.pos, DX * DX).expect("the drop has particles")
}

/// The cohesive pair energy ½ Σ_ij s u(r_ij) (J per metre of depth), by brute force.
fn cohesive_energy(fluid: &Fluid) -> f64 {
    let params = fluid.solver.params();
    let kernels = Kernels::new(params.h);
    let pos = &fluid.store.pos;
    let mut sum = 0.0f64;
    for (i, a) in pos.iter().enumerate() {
        for b in &pos[..i] {
            sum += f64::from(kernels.cohesion_potential(a.distance_squared(*b)));
        }
    }
    sum * f64::from(params.cohesion)
}

/// Kinetic, compression and cohesive energy (J per metre of depth).
fn energy(fluid: &Fluid) -> f64 {
    let s = fluid.stats();
    s.kinetic_energy + s.compression_energy + cohesive_energy(fluid)
}

/// Runs the square drop for 1 s and returns its roundness every 0.1 s, checking on the way
/// that it stays whole, keeps its momentum and gains no energy.
fn relax(sigma: f32) -> Vec<f32> {
    let mut fluid = square_drop(sigma);
    let (n, e0) = (fluid.store.len(), energy(&fluid));
    let mass = fluid.solver.params().mass;
    let mut shape = Vec::new();
    for _ in 0..10 {
        fluid.step(0.1);
        shape.push(roundness(&fluid));
        let s = fluid.stats();
        assert_eq!((s.nonfinite, s.escaped, fluid.store.len()), (0, 0, n), "σ = {sigma}: lost particles");
        let momentum: Vec2 = fluid.store.vel.iter().copied().sum::<Vec2>() * mass;
        // Pairwise forces cancel: what is left is round-off (the drop weighs 90 kg/m).
        assert!(momentum.length() < 1e-3, "σ = {sigma}: momentum {momentum}");
        // Viscosity only takes energy away; the slack is 90 kg/m moving at half a mm/s.
        let e = energy(&fluid);
        assert!(e <= e0 + 1e-4 * e0.abs() + 1e-5, "σ = {sigma}: energy {e} J/m rose from {e0} J/m");
    }
    shape
}

#[test]
fn without_tension_the_square_stays_square() {
    let shape = relax(0.0);
    assert!(shape.iter().all(|&r| r > 1.2), "{shape:?}");
}

#[test]
fn with_tension_the_square_pulls_itself_round() {
    for sigma in [2.0, 10.0] {
        let shape = relax(sigma);
        // Within 8 % of the equal-area circle by the end (a circle of these particles reads
        // 1.03 to 1.05, its outermost particle deciding), and rounder than the square (1.21 on
        // these particles) from the first tenth of a second on.
        assert!(shape.iter().all(|&r| r < 1.2), "σ = {sigma}: {shape:?}");
        assert!(shape[9] < 1.08, "σ = {sigma}: {shape:?}");
    }
}
