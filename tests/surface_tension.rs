//! Surface tension against what it is for: a square drop with no gravity pulls itself round,
//! σ = 0 leaves it square, the drop keeps its momentum and never gains energy (kinetic,
//! compression and σ times its outline together), and a round drop's pressure follows
//! Laplace's law Δp = σ/R.

mod drops;

use drops::free_drop;
use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::fluid::{stats, wcsph};
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, SolverKind};

/// Spacing (m): the 0.3 m square is 30 × 30 particles.
const DX: f32 = 0.01;

/// [`free_drop`] at spacing dx and the default stiffness, with `viscosity` and σ.
fn drop(inside: impl Fn(Vec2) -> bool, viscosity: f32, sigma: f32) -> Fluid {
    free_drop(inside, Physics { spacing: DX, viscosity, surface_tension: sigma, ..Physics::default() })
}

/// A 0.3 m square of water (30 × 30 particles) with viscosity 1 Pa·s, as the issue tried it.
fn square_drop(sigma: f32) -> Fluid {
    drop(|p| p.x.abs() < 0.15 && p.y.abs() < 0.15, 1.0, sigma)
}

/// [`stats::roundness`] of the drop, each particle standing for dx² of water.
fn roundness(fluid: &Fluid) -> f32 {
    stats::roundness(&fluid.store.pos, DX * DX).expect("the drop has particles")
}

/// The line tension's energy, σ times the outline's length (J per metre of depth).
fn outline_energy(fluid: &Fluid) -> f64 {
    let params = fluid.solver.params();
    f64::from(params.surface_tension) * params.outline.length(&fluid.store.pos)
}

/// Kinetic, compression and outline energy (J per metre of depth).
fn energy(fluid: &Fluid) -> f64 {
    let s = fluid.stats();
    s.kinetic_energy + s.compression_energy + outline_energy(fluid)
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

/// A round drop of radius `radius` cut from the lattice, settled for 2 s at 50 Pa·s (to damp
/// its ringing), then sampled 10 times 0.05 s apart: the mean mechanical pressure (the
/// pressure forces' virial) of the particles within R/2 of its centre (Pa), and the radius of
/// its outline at the end, L/2π (m).
fn settled_pressure(radius: f32, sigma: f32) -> (f64, f64) {
    let mut fluid = drop(|p| p.length() < radius, 50.0, sigma);
    let n = fluid.store.len();
    fluid.step(2.0);
    let mut sum = 0.0;
    for _ in 0..10 {
        fluid.step(0.05);
        let s = &fluid.store;
        let params = fluid.solver.params();
        let c = stats::centroid(&s.pos).expect("the drop has particles");
        let inner: Vec<f64> = (0..s.len())
            .filter(|&i| s.pos[i].distance(c) < 0.5 * radius)
            .map(|i| f64::from(wcsph::pressure_virial(params, s, i)))
            .collect();
        assert!(inner.len() > 20, "R {radius} σ {sigma}: {} particles inside R/2", inner.len());
        sum += inner.iter().sum::<f64>() / inner.len() as f64;
    }
    let s = fluid.stats();
    assert_eq!((s.nonfinite, s.escaped, fluid.store.len()), (0, 0, n), "R {radius} σ {sigma}: lost particles");
    let outline = fluid.solver.params().outline.length(&fluid.store.pos);
    (sum / 10.0, outline / std::f64::consts::TAU)
}

#[test]
fn a_round_drop_holds_laplaces_pressure() {
    // Corners of the range `examples/capillarity.rs` covers (R 0.1–0.2 m, σ 2–50 N/m). The
    // tension runs along the outline through the outermost particles, about dx/2 inside the
    // radius the drop was cut to, so its radius R_o is the one Laplace's law is about.
    for (radius, sigma) in [(0.1f32, 2.0f32), (0.1, 50.0), (0.2, 10.0)] {
        let (p, outline) = settled_pressure(radius, sigma);
        let laplace = f64::from(sigma) / outline;
        println!("R {radius} m (outline {outline:.4} m), σ {sigma} N/m: {p:.2} Pa inside, σ/R_o {laplace:.2} Pa");
        assert!(
            (p / laplace - 1.0).abs() < 0.1,
            "R {radius} m (outline {outline} m), σ {sigma} N/m: {p} Pa against σ/R_o = {laplace} Pa"
        );
        assert!((outline / f64::from(radius) - 0.95).abs() < 0.05, "R {radius} m: outline radius {outline} m");
    }
}

#[test]
fn a_column_falling_at_the_top_tension_never_gains_energy() {
    // σ at the top of its range, a 0.5 × 0.75 m column collapsing in a 2 × 1.5 m tank at
    // 1 Pa·s: kinetic, compression, gravity's and the outline's energy together stay within 5 %
    // of the start. An edge of the outline appears or goes with no force paying for it, which
    // here adds 2.9 % in the first 0.1 s; viscosity then takes it down, to 6 % under the start
    // at 0.5 s. When walls counted as filling the outline's circles, edges switched on and off
    // along the floor, and the energy doubled in that first 0.1 s.
    let sigma = *Physics::BOUNDS.surface_tension.end();
    let dx = 0.025;
    let mut store = ParticleStore::default();
    for j in 0..30 {
        for i in 0..20 {
            store.push(Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * dx, Vec2::ZERO);
        }
    }
    let physics = Physics {
        solver: SolverKind::Wcsph,
        spacing: dx,
        viscosity: 1.0,
        surface_tension: sigma,
        ..Physics::default()
    };
    let domain = Aabb { min: Vec2::ZERO, max: Vec2::new(2.0, 1.5) };
    let mut fluid = Fluid::new(&physics, domain, vec![], store);
    let n = fluid.store.len();
    let energy = |fluid: &Fluid| {
        let (s, params) = (fluid.stats(), fluid.solver.params());
        let height: f64 = fluid.store.pos.iter().map(|p| f64::from(p.y)).sum();
        let gravity = f64::from(params.mass) * f64::from(-params.gravity.y) * height;
        s.kinetic_energy + s.compression_energy + gravity + outline_energy(fluid)
    };
    let e0 = energy(&fluid);
    for frame in 0..5 {
        fluid.step(0.1);
        let s = fluid.stats();
        assert_eq!((s.nonfinite, s.escaped, fluid.store.len()), (0, 0, n), "frame {frame}: lost particles");
        let e = energy(&fluid);
        assert!(e <= 1.05 * e0, "after {:.1} s: energy {e:.0} J/m, from {e0:.0} J/m", 0.1 * (frame + 1) as f64);
    }
}

#[test]
fn at_the_smallest_smoothing_ratio_the_square_still_pulls_itself_round() {
    // At h = dx the kernel's neighbours lie closer than the outline's reach, 2 dx, which the
    // force pass then gathers apart. With circles shrunk to h/2 instead, the bulk's own holes
    // counted as outline, and the drop spread across the box (its farthest particle 0.47 m
    // from the centre).
    let physics =
        Physics { spacing: DX, viscosity: 1.0, surface_tension: 10.0, smoothing_ratio: 1.0, ..Physics::default() };
    let mut fluid = free_drop(|p| p.x.abs() < 0.15 && p.y.abs() < 0.15, physics);
    let n = fluid.store.len();
    fluid.step(1.0);
    let s = fluid.stats();
    assert_eq!((s.nonfinite, s.escaped, fluid.store.len()), (0, 0, n), "lost particles");
    // 1.15 here against the square's 1.21: with no kernel neighbour at rest, the pressure
    // holds the packing loosely, and corners round more slowly than at h = 2 dx (1.0 in 1 s).
    let shape = roundness(&fluid);
    assert!(shape < 1.18, "roundness {shape} after 1 s");
}
