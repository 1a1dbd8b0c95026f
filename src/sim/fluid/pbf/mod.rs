//! Position Based Fluids (Macklin & Müller 2013) on the same store, grid and walls as WCSPH.
//!
//! One substep: predict x* = x + Δt(v + Δt g); then `iterations` Jacobi rounds of the density
//! constraint C_i = max(ρ_i/ρ₀ − 1, 0) (unilateral, so the free surface does not clump):
//! λ_i = −C_i / (Σ_k |∇_k C_i|² + ε) and Δx_i = (1/ρ₀) Σ_j m (λ_i + λ_j + s_corr) ∇W_ij, with
//! the [`coarse`] correction of the large-scale compression after the first when it is on; then
//! v = (x* − x)/Δt, XSPH viscosity and (in 2D, a scalar) vorticity confinement. Density uses
//! poly6, gradients the spiky kernel, as the paper does. Walls take part as in WCSPH: they lend
//! the density of the kernel share they hide, and that share's gradient pushes back through the
//! particle's own λ. Swept collision afterwards is still the guarantee nothing crosses a wall.
//!
//! The corrections are pair forces, and their virial over a substep's iterations is kept as a
//! pressure in pascals, so the pressure view and the hydrostatic check read PBF as they read
//! WCSPH. The λs are not used to warm-start the next substep: they hold the correction of
//! leftover compression as well as the balance of gravity, and carried over they feed back
//! like an integrator winding up (`docs/design.md`).
//!
//! Slot use in [`ParticleStore`]: `prev` holds x, `pos` x*, `acc` scratch (for the sort by
//! x*, then the velocities XSPH and vorticity write), `density` ρ, `pressure` λ during the
//! solve and p after it, `inv_density` 1/ρ and `pressure_term` the vorticity ω.
//!
//! Speed: the pair passes run over pair lists padded to whole lane groups and sorted with the
//! store by x* ([`pairs`]), four pairs at a time in glam's `Vec4`, or sixteen with AVX-512 where
//! the [`Lanes`](super::simd::Lanes) handed in allow it (the same bits); the whole substep runs inside rayon's pool.
//!
//! | file | what |
//! |---|---|
//! | [`consts`] | the constants derived from the settings, and the guards |
//! | [`governor`] | the substep the CFL bound allows, and halving a step that broke a bound |
//! | [`iterate`] | one solve: prediction, Jacobi rounds, Chebyshev, the coarse correction, the virial |
//! | [`pairs`] | the neighbour pairs, their kernel terms and the density passes over them |
//! | [`coarse`] | the coarse-grid correction |
//! | [`velocity`] | the velocity stage: v from the solve, vorticity confinement, XSPH |

pub mod coarse;
pub mod consts;
pub mod governor;
pub mod iterate;
pub mod pairs;
pub mod velocity;

pub use governor::{solve, stable_substep};
pub use pairs::PbfScratch;
pub use velocity::update_velocities;

use super::grid::SpatialHash;
use super::params::SphParams;
use super::threads::Exec;
use crate::sim::physics::Physics;
use crate::sim::walls::WallSet;
use consts::Consts;

/// What a PBF pass reads besides the store and the scratch.
#[derive(Clone, Copy)]
pub struct Ctx<'a> {
    /// Threads and lanes.
    pub exec: Exec,
    /// The parameters derived from the settings.
    pub params: &'a SphParams,
    /// The settings (within their bounds).
    pub physics: &'a Physics,
    /// The constants derived from both.
    c: &'a Consts,
    /// The neighbour grid's layout.
    pub grid: &'a SpatialHash,
    /// Walls and domain (none: no boundary terms and no coarse correction).
    pub walls: Option<&'a WallSet>,
}

/// Runs `f` with the context of a PBF pass: the constants are derived here, once a substep.
pub fn with_ctx<R>(
    exec: Exec,
    params: &SphParams,
    physics: &Physics,
    grid: &SpatialHash,
    walls: Option<&WallSet>,
    f: impl FnOnce(&Ctx) -> R,
) -> R {
    let c = Consts::new(params, physics);
    f(&Ctx { exec, params, physics, c: &c, grid, walls })
}

/// What a PBF substep measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PbfReport {
    /// Fastest particle after the velocity update (m/s).
    pub max_speed: f32,
    /// Mean compression max(ρ/ρ₀ − 1, 0) in the last iteration (1).
    pub mean_error: f32,
    /// Largest compression in the last iteration (1).
    pub max_error: f32,
    /// Times the governor halved this substep.
    pub halvings: u32,
    /// The substep actually taken (s).
    pub dt: f32,
}

#[cfg(test)]
mod tests {
    use crate::sim::catalog::{POUR_PARTICLES, builtin, pour_scene};
    use crate::sim::maze::{Maze, MazeSettings};
    use crate::sim::physics::MAX_CHEBYSHEV;
    use crate::sim::physics::{Preset, SolverKind};
    use crate::sim::simulation::Simulation;

    #[test]
    fn water_the_coarse_correction_cannot_reach_gets_the_unreached_iterations() {
        // The pour scene's channels are narrower than the coarse cells, so walls cross nearly
        // all of them: with 2 iterations alone `open` leaves the poured water compressed.
        // Mean compression over 3–5 s, without the rounds and with them.
        let compression = |unreached: u32| {
            let mut scene = pour_scene(&Maze::generate(&MazeSettings::default()), POUR_PARTICLES);
            Preset::Open.apply(&mut scene.physics);
            scene.physics.unreached_iterations = unreached;
            let mut sim = Simulation::from_scene(&scene);
            let mut sum = 0.0;
            for frame in 0..300 {
                sim.step(1.0 / 60.0);
                if frame >= 180 {
                    sum += sim.fluid.stats().mean_density_error / 120.0;
                }
            }
            sum
        };
        let (without, with) = (compression(0), compression(7));
        println!("pour scene under open: {without} with 2 iterations, {with} with up to 7");
        assert!(without > 0.02 && with < 0.005, "{without} and {with}");
    }

    /// A 1500-particle tank at rest after 3 s with `iterations`, XSPH `xsph` and Chebyshev
    /// `rho`: its mean compression and RMS speed.
    fn tank(iterations: u32, xsph: f32, rho: f32) -> (f32, f64) {
        let mut scene = builtin("hydrostatic").unwrap();
        scene.set_particle_count(1500).unwrap();
        let p = &mut scene.physics;
        (p.solver, p.iterations, p.xsph, p.chebyshev) = (SolverKind::Pbf, iterations, xsph, rho);
        let mut sim = Simulation::from_scene(&scene).fluid;
        for _ in 0..180 {
            sim.step(1.0 / 60.0);
        }
        let s = sim.stats();
        assert_eq!(s.escaped + s.nonfinite, 0, "ρ {rho}, {iterations} iterations, XSPH {xsph}");
        let mass = f64::from(sim.solver.params().mass);
        (s.mean_density_error, (2.0 * s.kinetic_energy / (mass * s.particles as f64)).sqrt())
    }

    #[test]
    fn chebyshev_holds_a_tank_closer_to_rest_density_at_the_same_cost() {
        let (plain, _) = tank(7, 0.3, 0.0);
        let (fast, v_rms) = tank(7, 0.3, 0.9);
        // At the top of its range, with many iterations and no XSPH to damp what it overshoots,
        // the water stirs (plain Jacobi at 2 iterations and no XSPH reaches 2.9 m/s RMS) but
        // stays finite and in the tank.
        let (_, stirred) = tank(100, 0.0, MAX_CHEBYSHEV);
        println!(
            "7 iterations: compression {plain:.4} plain, {fast:.4} at ρ 0.9 ({v_rms:.3} m/s RMS); \
             ρ {MAX_CHEBYSHEV} at 100 and no XSPH: {stirred:.3} m/s RMS"
        );
        assert!(fast < 0.8 * plain, "compression {fast} with Chebyshev, {plain} without");
        assert!(v_rms < 0.1, "RMS speed {v_rms} m/s");
        assert!(stirred < 1.0, "RMS speed {stirred} m/s at the top of the range");
    }

    #[test]
    fn a_tank_at_rest_stays_calm_at_high_resolution() {
        // A correction cap that does not shrink with the step turns governor halvings into
        // speed: a tank at rest then reaches several m/s at this resolution.
        let mut scene = builtin("hydrostatic").unwrap();
        scene.set_particle_count(6000).unwrap();
        scene.physics.solver = SolverKind::Pbf;
        let mut sim = Simulation::from_scene(&scene).fluid;
        for _ in 0..60 {
            sim.step(1.0 / 60.0);
        }
        // The fastest splash is chaotic (summation order alone moves it by a m/s or so): the
        // bound is for a blow-up, not for the splash.
        let fastest = sim.store.vel.iter().map(|v| v.length()).fold(0.0, f32::max);
        assert!(fastest < 3.5, "fastest particle {fastest} m/s in a tank at rest");
    }

    #[test]
    fn densities_stay_positive_and_finite_without_iterations() {
        let mut scene = builtin("dam-break").unwrap();
        scene.set_particle_count(300).unwrap();
        scene.physics.solver = SolverKind::Pbf;
        scene.physics.iterations = 0;
        let mut sim = Simulation::from_scene(&scene).fluid;
        for frame in 0..30 {
            sim.step(1.0 / 60.0);
            let s = &sim.store;
            assert!(
                s.density.iter().all(|&d| d > 0.0 && d.is_finite()),
                "frame {frame}: {:?} halvings {} n {}",
                &s.density[..5],
                sim.counters.halvings,
                s.len()
            );
            assert!(s.vel.iter().all(|v| v.is_finite()), "frame {frame}");
        }
    }
}
