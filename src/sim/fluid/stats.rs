//! Whole-fluid measurements: density error, speed, energy, escapes and non-finite state.

use super::params::SphParams;
use super::particles::ParticleStore;
use crate::sim::walls::WallSet;
use glam::Vec2;
use serde::Serialize;

/// The quantile of the particles' x that [`front`] calls the robust surge front: a single
/// splash ahead of the water moves the rightmost particle, not this.
pub const ROBUST_FRONT: f32 = 0.995;

/// The `quantile` (0..=1) of the particles' x: 1 is the rightmost particle, [`ROBUST_FRONT`] a
/// front no lone splash decides. `None` with no finite particle.
pub fn front(pos: &[Vec2], quantile: f32) -> Option<f32> {
    let mut xs: Vec<f32> = pos.iter().map(|p| p.x).filter(|x| x.is_finite()).collect();
    if xs.is_empty() {
        return None;
    }
    let q = if quantile.is_finite() { quantile.clamp(0.0, 1.0) } else { 1.0 };
    let k = ((xs.len() - 1) as f32 * q).round() as usize;
    let (_, x, _) = xs.select_nth_unstable_by(k, f32::total_cmp);
    Some(*x)
}

/// The mean position of `pos`; `None` with no particle.
pub fn centroid(pos: &[Vec2]) -> Option<Vec2> {
    (!pos.is_empty()).then(|| pos.iter().copied().sum::<Vec2>() / pos.len() as f32)
}

/// How far a body of fluid is from round: the largest distance of a particle from the
/// centroid over the radius of the circle of the same area, N × `area_per_particle` (m²). A
/// square reads √(π/2) ≈ 1.25 (1.21 for a lattice's sites), a disc about 1 (0.99 for a
/// lattice's sites, 1.03 to 1.05 for a settled drop). `None` with no particle or no area.
pub fn roundness(pos: &[Vec2], area_per_particle: f32) -> Option<f32> {
    let area = pos.len() as f32 * area_per_particle;
    if !(area > 0.0 && area.is_finite()) {
        return None;
    }
    let centre = centroid(pos)?;
    let radius = (area / std::f32::consts::PI).sqrt();
    Some(pos.iter().map(|p| p.distance(centre)).fold(0.0, f32::max) / radius)
}

/// A snapshot of the fluid's health.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FluidStats {
    /// Particles measured.
    pub particles: usize,
    /// Mean compression max(ρ/ρ₀ − 1, 0) over particles (1). Free-surface particles have
    /// naturally low density, so only compression counts as error.
    pub mean_density_error: f32,
    /// Largest compression over particles (1).
    pub max_density_error: f32,
    /// Fastest particle (m/s).
    pub max_speed: f32,
    /// Total kinetic energy ½ Σ m v² (J per metre of depth).
    pub kinetic_energy: f64,
    /// Energy stored in compression, Σ m e(ρ) scaled as the pressure force is (J per metre of
    /// depth): with kinetic and potential energy, what the fluid can never exceed.
    pub compression_energy: f64,
    /// Particles inside a wall or outside the domain.
    pub escaped: usize,
    /// Particles with a NaN or infinite position, velocity or density.
    pub nonfinite: usize,
}

impl FluidStats {
    /// Measures `store` (densities from the last density pass) against `walls`.
    pub fn measure(store: &ParticleStore, walls: &WallSet, params: &SphParams) -> Self {
        let (rest_density, mass) = (params.rest_density, params.mass);
        let mut s = FluidStats { particles: store.len(), ..Default::default() };
        let mut err_sum = 0.0f64;
        for i in 0..store.len() {
            let (p, v, rho) = (store.pos[i], store.vel[i], store.density[i]);
            if !(p.is_finite() && v.is_finite() && rho.is_finite()) {
                s.nonfinite += 1;
            }
            if walls.is_blocked(p) {
                s.escaped += 1;
            }
            let e = (rho / rest_density - 1.0).max(0.0);
            err_sum += f64::from(e);
            s.max_density_error = s.max_density_error.max(e);
            s.max_speed = s.max_speed.max(v.length());
            s.kinetic_energy += 0.5 * f64::from(mass) * f64::from(v.length_squared());
            s.compression_energy += f64::from(mass * params.pressure_scale) * params.compression_energy(rho);
        }
        if !store.is_empty() {
            s.mean_density_error = (err_sum / store.len() as f64) as f32;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundness_tells_a_square_from_a_disc() {
        let sites = |inside: &dyn Fn(Vec2) -> bool| -> Vec<Vec2> {
            (0..40 * 40)
                .map(|k| Vec2::new((k % 40) as f32 - 19.5, (k / 40) as f32 - 19.5))
                .filter(|&p| inside(p))
                .collect()
        };
        let square = roundness(&sites(&|p| p.x.abs() < 15.0 && p.y.abs() < 15.0), 1.0).unwrap();
        assert!((square - 1.21).abs() < 0.01, "{square}");
        let disc = roundness(&sites(&|p| p.length() < 15.0), 1.0).unwrap();
        assert!((0.97..1.03).contains(&disc), "{disc}");
        assert_eq!(centroid(&[Vec2::ZERO, Vec2::new(2.0, 4.0)]), Some(Vec2::new(1.0, 2.0)));
        assert_eq!(centroid(&[]), None);
        assert_eq!(roundness(&[], 1.0), None);
        assert_eq!(roundness(&[Vec2::ZERO], 0.0), None);
        assert_eq!(roundness(&[Vec2::ZERO], f32::NAN), None);
    }

    #[test]
    fn the_robust_front_ignores_a_lone_splash() {
        let mut pos: Vec<Vec2> = (0..1000).map(|k| Vec2::new(k as f32 / 1000.0, 0.0)).collect();
        pos.push(Vec2::new(9.0, 0.0));
        pos.push(Vec2::NAN);
        assert_eq!(front(&pos, 1.0), Some(9.0));
        let robust = front(&pos, ROBUST_FRONT).unwrap();
        assert!((robust - 0.995).abs() < 0.002, "{robust}");
        assert_eq!(front(&[], ROBUST_FRONT), None);
        assert_eq!(front(&[Vec2::splat(0.5)], f32::NAN), Some(0.5));
    }
}
