//! What PBF's optional terms buy, each checked against its purpose and at the top of its range:
//! vorticity confinement keeps a vortex's enstrophy up, XSPH viscosity evens out the velocities
//! of neighbours, and neither lets the fluid blow up.

use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, SolverKind};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Spacing of these tests (m).
const DX: f32 = 0.02;

/// A square box `side` m wide full of water, no gravity, PBF, with velocities from `vel` of each
/// site's offset from the centre.
fn block(side: f32, physics: Physics, vel: impl Fn(Vec2) -> Vec2) -> Fluid {
    let centre = Vec2::splat(side / 2.0);
    let mut store = ParticleStore::default();
    let n = (side / DX) as i32;
    for j in 0..n {
        for i in 0..n {
            let p = Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * DX;
            store.push(p, vel(p - centre));
        }
    }
    let physics = Physics { solver: SolverKind::Pbf, spacing: DX, gravity: Vec2::ZERO, ..physics };
    let domain = Aabb { min: Vec2::ZERO, max: Vec2::splat(side) };
    Fluid::new(&physics, domain, vec![], store)
}

/// For every particle, its neighbours within `reach` h (brute force: these stores are small).
fn neighbours(fluid: &Fluid, reach: f32) -> Vec<Vec<usize>> {
    let (pos, r2) = (&fluid.store.pos, (reach * fluid.solver.params().h).powi(2));
    (0..pos.len())
        .map(|i| (0..pos.len()).filter(|&j| j != i && pos[i].distance_squared(pos[j]) < r2).collect())
        .collect()
}

/// Enstrophy Σ ω² V, with ω the curl of a weighted least-squares fit of the velocity over 2h
/// around each particle: independent of the solver's own estimate, and smooth enough to compare.
fn enstrophy(fluid: &Fluid) -> f64 {
    let s = &fluid.store;
    let reach = 2.0 * fluid.solver.params().h;
    let mut total = 0.0;
    for (i, near) in neighbours(fluid, 2.0).iter().enumerate() {
        // Fit v_j − v_i ≈ G (x_j − x_i); ω = ∂v_y/∂x − ∂v_x/∂y.
        let (mut a, mut bx, mut by) = ([0.0f64; 3], [0.0f64; 2], [0.0f64; 2]);
        for &j in near {
            let (d, dv) = (s.pos[j] - s.pos[i], s.vel[j] - s.vel[i]);
            let w = f64::from((1.0 - d.length() / reach).powi(2));
            let (dx, dy) = (f64::from(d.x) * w.sqrt(), f64::from(d.y) * w.sqrt());
            let dv = dv * w.sqrt() as f32;
            a[0] += dx * dx;
            a[1] += dx * dy;
            a[2] += dy * dy;
            bx[0] += dx * f64::from(dv.x);
            bx[1] += dy * f64::from(dv.x);
            by[0] += dx * f64::from(dv.y);
            by[1] += dy * f64::from(dv.y);
        }
        let det = a[0] * a[2] - a[1] * a[1];
        if det.abs() < 1e-18 {
            continue;
        }
        let dvx_dy = (a[0] * bx[1] - a[1] * bx[0]) / det;
        let dvy_dx = (a[2] * by[0] - a[1] * by[1]) / det;
        total += (dvy_dx - dvx_dy).powi(2) * f64::from(DX * DX);
    }
    total
}

/// The mean over particles of how far each one's velocity is from the mean of its neighbours'.
fn velocity_spread(fluid: &Fluid) -> f64 {
    let s = &fluid.store;
    let near = neighbours(fluid, 1.0);
    let spread: f64 = near
        .iter()
        .enumerate()
        .filter(|(_, n)| !n.is_empty())
        .map(|(i, n)| {
            let mean = n.iter().map(|&j| s.vel[j]).sum::<Vec2>() / n.len() as f32;
            f64::from(s.vel[i].distance(mean))
        })
        .sum();
    spread / s.len() as f64
}

fn kinetic(fluid: &Fluid) -> f64 {
    let m = f64::from(fluid.solver.params().mass);
    fluid.store.vel.iter().map(|v| 0.5 * m * f64::from(v.length_squared())).sum()
}

/// A vortex of core radius 0.05 m spinning at up to about 0.6 m/s (Lamb–Oseen's profile), still
/// far from its centre.
fn vortex(r: Vec2) -> Vec2 {
    let (len2, core2) = (r.length_squared(), 0.05f32 * 0.05);
    if len2 < 1e-12 {
        return Vec2::ZERO;
    }
    Vec2::new(-r.y, r.x) / len2 * 0.05 * (1.0 - (-len2 / core2).exp())
}

#[test]
fn vorticity_confinement_keeps_a_vortex_spinning() {
    let run = |vorticity: f32, frames: usize| {
        let mut f = block(0.4, Physics { vorticity, ..Physics::default() }, vortex);
        let (enstrophy0, energy0) = (enstrophy(&f), kinetic(&f));
        let mut most = 0.0f64;
        for _ in 0..frames {
            f.step(1.0 / 60.0);
            most = most.max(kinetic(&f) / energy0);
        }
        (enstrophy(&f) / enstrophy0, most, f)
    };
    let (without, _, _) = run(0.0, 60);
    let (with, _, _) = run(0.2, 60);
    println!("enstrophy after 1 s: {without:.3} of the start without confinement, {with:.3} with 0.2");
    assert!(with > 1.5 * without, "confinement keeps more of the vortex: {with} against {without}");
    // At the top of its range it adds energy where there is spin, but levels off.
    let (_, most, f) = run(Physics::BOUNDS.vorticity.end().to_owned(), 180);
    let stats = f.stats();
    assert_eq!(stats.nonfinite + stats.escaped, 0);
    assert!(most < 10.0, "the kinetic energy peaked at {most} times the vortex's");
    assert!(stats.max_speed < 6.0, "fastest particle {} m/s from a 0.6 m/s vortex", stats.max_speed);
}

#[test]
fn xsph_evens_out_neighbouring_velocities() {
    let noise = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let kicks: Vec<Vec2> =
            (0..400).map(|_| Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))).collect();
        move |r: Vec2| {
            let k = ((r.x / DX + 10.0) as usize * 20 + (r.y / DX + 10.0) as usize) % kicks.len();
            kicks[k]
        }
    };
    let run = |xsph: f32| {
        let mut f = block(0.4, Physics { xsph, ..Physics::default() }, noise(3));
        let (spread0, energy0) = (velocity_spread(&f), kinetic(&f));
        for _ in 0..6 {
            f.step(1.0 / 60.0);
        }
        (velocity_spread(&f) / spread0, kinetic(&f) / energy0, f)
    };
    let (without, _, _) = run(0.0);
    let (with, _, _) = run(0.5);
    println!("velocity spread after 0.1 s: {without:.3} of the start without XSPH, {with:.3} with 0.5");
    assert!(with < 0.7 * without, "XSPH evens neighbours out: {with} against {without}");
    // At the top of its range it only takes energy out.
    let (_, energy, f) = run(1.0);
    assert_eq!(f.stats().nonfinite, 0);
    assert!(energy <= 1.0, "XSPH at 1 left {energy} of the starting kinetic energy");
}
