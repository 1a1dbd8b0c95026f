//! Viscosity against an analytic flow: a column of water falling under gravity between two
//! parallel walls, started from rest. Open at both ends, it carries no pressure gradient, so its
//! middle follows plane Poiseuille flow started from rest, whose exact solution is
//! u(x, t) = U (1 − x²/d²) − Σ_k 32 U (−1)^k / ((2k+1)³π³) cos((2k+1)πx/2d) e^(−(2k+1)²π²νt/4d²)
//! with U = g d²/(2ν) the developed centre speed, d the half-width. WCSPH's viscosity μ = ρν
//! is checked against it, and PBF's XSPH against the viscosity it amounts to, ν = c h²/(20 Δt)
//! (one XSPH pass per substep Δt diffuses velocity by c ½ Σ V W x² ∇²v = c h²/20 ∇²v, from
//! ∫ W r² dA = h²/5 for the 2D poly6 kernel).

use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, SolverKind};
use std::f64::consts::PI;

/// Half-width of the channel (m).
const D: f32 = 0.05;
/// Gravity (m/s²).
const G: f32 = 9.81;
/// Time at which the profile is compared (s): the fastest particles have fallen about 0.2 m
/// of the 0.5 m column, whose middle stays far from both of its ends.
const T: f32 = 0.3;
/// Bins across the channel.
const BINS: usize = 10;

/// The channel x ∈ [0.05, 0.15] m between walls from y = 0.2 m to the top of a 0.2 × 1.5 m
/// domain, with a 0.5 m column of water at rest in it.
fn channel(physics: Physics) -> Fluid {
    let dx = physics.spacing;
    let mut store = ParticleStore::default();
    let (cols, rows) = ((2.0 * D / dx).round() as i32, (0.5 / dx).round() as i32);
    for j in 0..rows {
        for i in 0..cols {
            store.push(Vec2::new(0.05 + (i as f32 + 0.5) * dx, 0.85 + (j as f32 + 0.5) * dx), Vec2::ZERO);
        }
    }
    let physics = Physics { gravity: Vec2::new(0.0, -G), ..physics };
    let domain = Aabb { min: Vec2::ZERO, max: Vec2::new(0.2, 1.5) };
    let walls = vec![
        Aabb { min: Vec2::new(0.0, 0.2), max: Vec2::new(0.05, 1.5) },
        Aabb { min: Vec2::new(0.15, 0.2), max: Vec2::new(0.2, 1.5) },
    ];
    Fluid::new(&physics, domain, walls, store)
}

/// The exact downward speed (m/s) at offset `x` (m) from the centre line at time `t` (s).
fn exact(x: f32, t: f32, nu: f32) -> f64 {
    let (x, t, nu, d) = (f64::from(x), f64::from(t), f64::from(nu), f64::from(D));
    let centre = f64::from(G) * d * d / (2.0 * nu);
    let mut u = centre * (1.0 - x * x / (d * d));
    for k in 0..60 {
        let n = f64::from(2 * k + 1);
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let decay = (-n * n * PI * PI * nu * t / (4.0 * d * d)).exp();
        u -= 32.0 * centre * sign / (n.powi(3) * PI.powi(3)) * (n * PI * x / (2.0 * d)).cos() * decay;
    }
    u
}

/// The measured mean downward speed in each of `BINS` bins across the channel, over the
/// particles within 0.1 m of the column's middle, and each bin's centre offset (m).
fn profile(fluid: &Fluid) -> Vec<(f32, f64)> {
    let s = &fluid.store;
    let inside: Vec<usize> = (0..s.len()).filter(|&i| s.pos[i].y > 0.2).collect();
    let top = inside.iter().map(|&i| s.pos[i].y).fold(f32::MIN, f32::max);
    let bottom = inside.iter().map(|&i| s.pos[i].y).fold(f32::MAX, f32::min);
    let middle = 0.5 * (top + bottom);
    let mut bins = [(0.0f64, 0u32); BINS];
    for &i in inside.iter().filter(|&&i| (s.pos[i].y - middle).abs() < 0.1) {
        let b = ((s.pos[i].x - 0.05) / (2.0 * D) * BINS as f32).floor().clamp(0.0, BINS as f32 - 1.0) as usize;
        bins[b].0 -= f64::from(s.vel[i].y);
        bins[b].1 += 1;
    }
    bins.iter()
        .enumerate()
        .map(|(b, &(sum, n))| {
            assert!(n > 0, "bin {b} empty");
            ((b as f32 + 0.5) / BINS as f32 * 2.0 * D - D, sum / f64::from(n))
        })
        .collect()
}

/// Runs to `T` and returns the largest departure from the exact profile over the exact centre
/// speed, and the measured speed extrapolated to the walls over the same.
fn departure(physics: Physics, nu: f32, substep: Option<f32>) -> (f64, f64) {
    let mut fluid = channel(physics);
    let steps = (T / 0.05).round() as u32;
    for _ in 0..steps {
        let taken = fluid.step(0.05);
        if let Some(dt) = substep {
            // ν = c h²/(20 Δt) holds for the substep the test sets; the CFL bound must not bind.
            assert_eq!(taken, (0.05 / dt).round() as u32, "substeps");
        }
        let s = fluid.stats();
        assert_eq!((s.nonfinite, s.escaped), (0, 0));
    }
    let measured = profile(&fluid);
    let centre = exact(0.0, T, nu);
    let worst = measured.iter().map(|&(x, u)| (u - exact(x, T, nu)).abs()).fold(0.0, f64::max) / centre;
    // A parabola through the innermost and outermost bins, at x = ±d.
    let ((x0, u0), (x1, u1)) = (measured[BINS / 2], measured[BINS - 1]);
    let curvature = (u0 - u1) / f64::from(x1 * x1 - x0 * x0);
    let at_wall = u0 - curvature * f64::from(D * D - x0 * x0);
    let at_wall = at_wall / centre;
    println!(
        "innermost bin {u0:.3} m/s against {:.3}; largest departure {:.1} %, speed at the wall {:.1} % of the centre speed",
        exact(x0, T, nu),
        100.0 * worst,
        100.0 * at_wall
    );
    (worst, at_wall)
}

#[test]
fn wcsph_viscosity_gives_the_start_up_poiseuille_profile() {
    let mu = 10.0;
    let physics = Physics { solver: SolverKind::Wcsph, spacing: 0.0025, viscosity: mu, ..Physics::default() };
    let (worst, at_wall) = departure(physics, mu / physics.rest_density, None);
    // 40 particles across: within 5 % of the centre speed everywhere (3.9 %); the walls' drag,
    // against wall fluid at rest rather than a mirror of the flow, lets the water slip at about
    // 5 % of it (8.6 % at 20 across).
    assert!(worst < 0.05, "largest departure {:.1} % of the centre speed", 100.0 * worst);
    assert!(at_wall.abs() < 0.06, "speed at the wall {:.1} % of the centre speed", 100.0 * at_wall);
}

#[test]
fn pbf_xsph_acts_as_a_viscosity_of_c_h2_over_20_dt() {
    let (c, dt) = (0.5, 1e-3);
    let physics = Physics { solver: SolverKind::Pbf, spacing: 0.005, xsph: c, max_dt: dt, ..Physics::default() };
    let nu = c * physics.h() * physics.h() / (20.0 * dt);
    let (worst, at_wall) = departure(physics, nu, Some(dt));
    // 20 particles across: within 8 % of the centre speed (7.3 %, at the walls), slipping at
    // the walls at 14 % of it: XSPH's wall drag is the walls' kernel share, not a gradient.
    assert!(worst < 0.08, "largest departure {:.1} % of the centre speed", 100.0 * worst);
    assert!(at_wall.abs() < 0.15, "speed at the wall {:.1} % of the centre speed", 100.0 * at_wall);
}
