//! What PBF computes with besides the settings: the constants every pass derives from them once
//! a substep, and the guards that are not settings because no scene should need to change them.

use crate::sim::fluid::params::SphParams;
use crate::sim::kernels::Kernels;
use crate::sim::physics::Physics;
use glam::Vec2;

/// Largest correction per iteration, in h: a hard cap on any one jump. A stability guard, not
/// a physical setting: a correction this large is a solve that went wrong, not one to follow.
pub const MAX_CORRECTION: f32 = 0.25;

/// Largest total correction per substep over all iterations, in h, at a full `max_dt` step
/// (scaled down with shorter steps), so no number of iterations turns into unbounded speed.
pub const TOTAL_CORRECTION: f32 = 0.5;

/// The governor redoes at half the step a solve that leaves a particle compressed past this
/// (1): twice the rest density, a state no setting means to reach.
pub const GOVERNOR_BOUND: f32 = 1.0;

/// Most times the governor halves one substep.
pub const MAX_HALVINGS: u32 = 6;

/// The shortest substep the CFL bound may ask for, as a fraction of `max_dt`; the governor may
/// halve below it at most [`MAX_HALVINGS`] times.
pub const MIN_DT_FRACTION: f32 = 64.0;

/// Plain Jacobi rounds before Chebyshev's first step (which is plain too). Extrapolating from
/// the first rounds, whose corrections are mostly the step's fresh compression rather than the
/// error the iteration is shrinking, made a tank at rest boil (`docs/measurements.md`).
pub const CHEBYSHEV_DELAY: u32 = 2;

/// The constants every pass needs, derived once per substep.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Consts {
    pub(crate) kernels: Kernels,
    /// m/ρ₀ (m²).
    pub(crate) volume: f32,
    /// ε (1/m²).
    pub(crate) epsilon: f32,
    /// 1/W(Δq) for s_corr.
    pub(crate) inv_wq: f32,
    /// s_corr's scale: k over a full lattice's Σ|∇C|², so k compares with λ = −C/Σ|∇C|² as a
    /// density error does (k = 0.1 acts like a 10 % compression at r = Δq).
    pub(crate) scorr: f32,
    /// The longest substep (s).
    pub(crate) max_dt: f32,
    /// How much of a linear field's gradient the lattice sum Σ_j (f_i + f_j)(m/ρ₀)∇W_ij
    /// recovers (1; 1 in the continuum): −2 M̄ is the lattice's Σ_j (x_i − x_j)·(m/ρ₀)∇W_ij,
    /// which the walls' hidden share lends to the virial.
    pub(crate) moment: f32,
    /// The spiky gradient's constant times m/ρ₀.
    pub(crate) grad_factor: f32,
    /// W(0): a particle's own density term, which no pair list holds.
    pub(crate) self_w: f32,
}

impl Consts {
    /// The constants of `params` and `physics` (within their bounds, as the solver keeps them).
    pub(crate) fn new(params: &SphParams, physics: &Physics) -> Self {
        let kernels = Kernels::new(params.h);
        let volume = params.mass / params.rest_density;
        // Σ|∇C|² of a full lattice (spacing from the mass: m = ρ₀ dx² / lattice sum ≈ ρ₀ dx²).
        let dx = volume.sqrt();
        let mut full = 0.0;
        let reach = (params.h / dx).ceil() as i32;
        let (mut own, mut moment) = (Vec2::ZERO, 0.0);
        for a in -reach..=reach {
            for b in -reach..=reach {
                let r = Vec2::new(a as f32, b as f32) * dx;
                let g = kernels.spiky_grad(r, r.length()) * volume;
                full += g.length_squared();
                own += g;
                // Isotropic lattice: ½ the trace of −Σ r ⊗ g.
                moment -= 0.5 * r.dot(g);
            }
        }
        full += own.length_squared();
        let wq = kernels.poly6((0.2 * params.h).powi(2));
        Self {
            kernels,
            volume,
            epsilon: physics.relaxation.max(1e-6) * full.max(1e-12),
            inv_wq: if wq > 0.0 { 1.0 / wq } else { 0.0 },
            scorr: physics.scorr.max(0.0) / full.max(1e-12),
            max_dt: positive_or(physics.max_dt, Physics::default().max_dt),
            moment: if moment > 1e-6 { moment } else { 1.0 },
            grad_factor: kernels.spiky_grad_factor() * volume,
            self_w: kernels.poly6(0.0),
        }
    }
}

/// `x` if it is a positive number, else `fallback`: the guard before dividing by a setting.
pub(crate) fn positive_or(x: f32, fallback: f32) -> f32 {
    if x.is_finite() && x > 0.0 { x } else { fallback }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::catalog::builtin;

    #[test]
    fn the_lattice_recovers_most_of_a_gradient_at_any_smoothing_ratio() {
        // The continuum recovers all of it (M̄ = 1); the lattice sum falls short, by a margin
        // that shrinks as the kernel covers more neighbours. Λ → p divides by it.
        let mut physics = builtin("hydrostatic").unwrap().physics;
        let mut last = 0.0;
        for ratio in [1.5, 2.0, 3.0, 4.0] {
            physics.smoothing_ratio = ratio;
            let params = SphParams::new(&physics);
            let m = Consts::new(&params, &physics).moment;
            assert!((0.6..=1.05).contains(&m), "ratio {ratio}: M̄ = {m}");
            assert!(m >= last - 0.02, "ratio {ratio}: M̄ = {m} after {last}");
            last = m;
        }
    }
}
