//! The surface-tension measurements of `docs/measurements.md`: how a square drop with no
//! gravity approaches a circle for several σ, and the pressure inside round drops against
//! Laplace's law Δp = σ/R. Run with `cargo run --release --example capillarity`; `RADII` and
//! `SIGMAS` (comma-separated, m and N/m) replace the drops' radii and tensions, `VISCOSITY`
//! (Pa·s) and `SETTLE` (s) their viscosity and settling time.

#[path = "../tests/drops/mod.rs"]
mod drops;

use drops::free_drop;
use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::{stats, wcsph};
use mazeflow::sim::physics::Physics;

/// Spacing (m).
const DX: f32 = 0.01;
/// Viscosity of the Laplace drops (Pa·s), unless `VISCOSITY` sets it: enough to damp their
/// oscillation while they settle.
const VISCOSITY: f32 = 50.0;
/// Settling time of the Laplace drops (s), unless `SETTLE` sets it.
const SETTLE: f32 = 2.0;
/// Pressure samples per Laplace drop.
const SAMPLES: u32 = 20;

fn centroid(fluid: &Fluid) -> Vec2 {
    stats::centroid(&fluid.store.pos).expect("the drop has particles")
}

/// [`stats::roundness`] of the drop, each particle standing for dx² of water.
fn roundness(fluid: &Fluid) -> f32 {
    stats::roundness(&fluid.store.pos, DX * DX).expect("the drop has particles")
}

/// The mean over the particles within half a radius of the centre of their Tait pressure and
/// of their mechanical pressure, the pressure forces' virial (Pa). The line tension acts on
/// the outline only, so it adds nothing to either there.
fn inner_pressure(fluid: &Fluid, radius: f32) -> (f64, f64) {
    let params = fluid.solver.params();
    let s = &fluid.store;
    let c = centroid(fluid);
    let inner: Vec<usize> = (0..s.len()).filter(|&i| s.pos[i].distance(c) < 0.5 * radius).collect();
    let mean = |f: &dyn Fn(usize) -> f32| inner.iter().map(|&i| f64::from(f(i))).sum::<f64>() / inner.len() as f64;
    (mean(&|i| s.pressure[i]), mean(&|i| wcsph::pressure_virial(params, s, i)))
}

/// The comma-separated numbers in the environment variable `name`, or `default`.
fn list(name: &str, default: &[f32]) -> Vec<f32> {
    match std::env::var(name) {
        Ok(v) => {
            v.split(',').map(|x| x.trim().parse().unwrap_or_else(|_| panic!("{name}: not a number: {x}"))).collect()
        }
        Err(_) => default.to_vec(),
    }
}

fn main() {
    println!("square drop, 0.3 m, dx = {DX} m, WCSPH defaults, viscosity 1 Pa·s: roundness every 0.1 s");
    for sigma in [0.0f32, 0.5, 2.0, 10.0, 50.0] {
        let physics = Physics { spacing: DX, viscosity: 1.0, surface_tension: sigma, ..Physics::default() };
        let mut fluid = free_drop(|p| p.x.abs() < 0.15 && p.y.abs() < 0.15, physics);
        let mut line = format!("σ = {sigma:>4} N/m:");
        for _ in 0..10 {
            fluid.step(0.1);
            line += &format!(" {:.3}", roundness(&fluid));
        }
        println!("{line}");
    }
    println!();
    let (viscosity, settle) = (list("VISCOSITY", &[VISCOSITY])[0], list("SETTLE", &[SETTLE])[0]);
    println!(
        "round drops, viscosity {viscosity} Pa·s, {settle} s to settle, then the mean of {SAMPLES} samples 0.05 s apart"
    );
    println!(
        "R (m) | σ (N/m) | σ/R (Pa) | Tait pressure (Pa) | / (σ/R) | pressure-force virial (Pa) | / (σ/R) | \
         outline radius R_o = L/2π (m) | Tait / (σ/R_o) | virial / (σ/R_o)"
    );
    for radius in list("RADII", &[0.1, 0.15, 0.2]) {
        for sigma in list("SIGMAS", &[2.0, 10.0, 50.0]) {
            let physics = Physics { spacing: DX, viscosity, surface_tension: sigma, ..Physics::default() };
            let mut fluid = free_drop(|p| p.length() < radius, physics);
            fluid.step(settle);
            let (mut tait, mut virial) = (0.0, 0.0);
            for _ in 0..SAMPLES {
                fluid.step(0.05);
                let (t, v) = inner_pressure(&fluid, radius);
                tait += t / f64::from(SAMPLES);
                virial += v / f64::from(SAMPLES);
            }
            let laplace = f64::from(sigma / radius);
            let params = fluid.solver.params();
            let outline = params.outline.length(&fluid.store.pos) / std::f64::consts::TAU;
            let at_outline = f64::from(sigma) / outline;
            println!(
                "{radius} | {sigma} | {laplace:.1} | {tait:.1} | {:.3} | {virial:.1} | {:.3} | {outline:.4} | {:.3} | {:.3}",
                tait / laplace,
                virial / laplace,
                tait / at_outline,
                virial / at_outline
            );
        }
    }
}
