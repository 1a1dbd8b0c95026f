//! 2D SPH smoothing kernels with support radius `h` (zero for r ≥ h).
//!
//! The constants are the 2D normalisations (Müller 2003's are 3D; using those in 2D makes the
//! density scale with 1/h). Each kernel integrates to 1 over the plane; the tests pin that and
//! the lattice sums of `docs/sph-reference.md`. What a wall's share of a kernel is lives with
//! the walls ([`crate::sim::walls::share`]).

use glam::Vec2;
use std::f32::consts::PI;

/// Pairs closer than this fraction of `h` are treated as coincident by anything that divides by r.
pub const COINCIDENT_FRACTION: f32 = 1e-9;

/// The radius of WCSPH's density core as a fraction of the particle spacing (1): under a
/// lattice's nearest neighbour, so a fresh block carries no core term at all.
pub const CORE_RADIUS: f32 = 0.9;

/// The short-range core WCSPH adds to the density, β Σ_(j≠i) (r_c² − r²)³ for r < r_c.
///
/// Poly6's gradient vanishes as two particles close in, so under pressure they would pair up,
/// and pairs carry less pressure than a lattice. As part of the density the core enters the
/// pressure force through its gradient, so the force stays the exact gradient of the
/// compression energy (`docs/design.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensityCore {
    /// r_c² (m²).
    pub radius2: f32,
    /// β (1/m⁸): m β (r_c² − r²)³ is a density (kg/m³).
    pub strength: f32,
}

impl DensityCore {
    /// The core of radius [`CORE_RADIUS`] × `dx` (at most 0.9 h) for `kernels`: its gradient
    /// 6β (r_c² − r²)² r peaks, at r = r_c/√5, at the spiky gradient's r → 0 limit 30/(πh³),
    /// the short-range push poly6 lacks. None (zero) for a spacing that is not positive.
    pub fn new(kernels: &Kernels, dx: f32) -> Self {
        if !(dx > 0.0 && dx.is_finite()) {
            return Self::default();
        }
        let rc = CORE_RADIUS * dx.min(kernels.h);
        // max over r of 6 (r_c² − r²)² r = (96 / (25 √5)) r_c⁵.
        let peak = 96.0 / (25.0 * 5.0f32.sqrt()) * rc.powi(5);
        Self { radius2: rc * rc, strength: kernels.spiky_grad_limit(Vec2::X).length() / peak }
    }

    /// (r_c² − r²)³ for squared distance `r2`, zero beyond r_c; the density term is β times it.
    #[inline]
    pub fn cube(&self, r2: f32) -> f32 {
        let e = (self.radius2 - r2).max(0.0);
        e * e * e
    }

    /// The gradient's factor −6β (r_c² − r²)²: ∇_i of β (r_c² − r²)³ is r times it.
    #[inline]
    pub fn grad_factor(&self, r2: f32) -> f32 {
        let e = (self.radius2 - r2).max(0.0);
        -6.0 * self.strength * e * e
    }
}

/// Precomputed kernel constants for one support radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernels {
    /// Support radius h (m).
    pub h: f32,
    /// h² (m²), the squared cut-off every pair loop compares against.
    pub h2: f32,
    poly6: f32,
    poly6_grad: f32,
    spiky_grad: f32,
    visc_lap: f32,
}

impl Kernels {
    /// Constants for support radius `h` (m). `h` must be positive and finite.
    pub fn new(h: f32) -> Self {
        debug_assert!(h > 0.0 && h.is_finite(), "support radius must be positive");
        let h2 = h * h;
        let h5 = h2 * h2 * h;
        let h8 = h5 * h2 * h;
        Self {
            h,
            h2,
            poly6: 4.0 / (PI * h8),
            poly6_grad: -24.0 / (PI * h8),
            spiky_grad: -30.0 / (PI * h5),
            visc_lap: 40.0 / (PI * h5),
        }
    }

    /// Poly6 kernel W(r) for squared distance `r2`.
    #[inline]
    pub fn poly6(&self, r2: f32) -> f32 {
        if r2 >= self.h2 {
            return 0.0;
        }
        let d = self.h2 - r2;
        self.poly6 * d * d * d
    }

    /// The poly6 kernel's constant 4/(πh⁸): W = poly6_factor · (h² − r²)³.
    #[inline]
    pub fn poly6_factor(&self) -> f32 {
        self.poly6
    }

    /// The spiky gradient's constant −30/(πh⁵): ∇W = r/r · spiky_grad_factor · (h − r)².
    #[inline]
    pub fn spiky_grad_factor(&self) -> f32 {
        self.spiky_grad
    }

    /// The poly6 gradient's constant −24/(πh⁸): ∇W = r · poly6_grad_factor · (h² − r²)².
    #[inline]
    pub fn poly6_grad_factor(&self) -> f32 {
        self.poly6_grad
    }

    /// The viscosity Laplacian's constant 40/(πh⁵): ∇²W = visc_lap_factor · (h − r).
    #[inline]
    pub fn visc_lap_factor(&self) -> f32 {
        self.visc_lap
    }

    /// Poly6 gradient ∇W for offset `r = x_i − x_j` (finite and zero at r = 0).
    #[inline]
    pub fn poly6_grad(&self, r: Vec2, r2: f32) -> Vec2 {
        if r2 >= self.h2 {
            return Vec2::ZERO;
        }
        let d = self.h2 - r2;
        r * (self.poly6_grad * d * d)
    }

    /// Spiky gradient ∇W for offset `r = x_i − x_j` at distance `len`; zero for coincident pairs,
    /// where the direction is undefined.
    #[inline]
    pub fn spiky_grad(&self, r: Vec2, len: f32) -> Vec2 {
        if len >= self.h || len <= COINCIDENT_FRACTION * self.h {
            return Vec2::ZERO;
        }
        let d = self.h - len;
        r * (self.spiky_grad * d * d / len)
    }

    /// The spiky gradient's limit as r → 0 along unit direction `dir` (standing in for r̂): the
    /// finite push that separates two coincident particles.
    #[inline]
    pub fn spiky_grad_limit(&self, dir: Vec2) -> Vec2 {
        dir * (self.spiky_grad * self.h2)
    }

    /// Viscosity-kernel Laplacian ∇²W at distance `len`.
    #[inline]
    pub fn visc_lap(&self, len: f32) -> f32 {
        if len >= self.h {
            return 0.0;
        }
        self.visc_lap * (self.h - len)
    }

    /// Σ_j W(|x_j − x_i|) · dx² over a square lattice of spacing `dx` around one site (self
    /// included) for kernel `w(r²)`: the density of a lattice of unit-mass-per-area particles.
    pub fn lattice_sum(&self, dx: f32, w: impl Fn(&Self, f32) -> f32) -> f32 {
        let n = (self.h / dx).ceil() as i32;
        let mut sum = 0.0f64;
        for j in -n..=n {
            for i in -n..=n {
                sum += f64::from(w(self, ((i * i + j * j) as f32) * dx * dx));
            }
        }
        (sum * f64::from(dx * dx)) as f32
    }

    /// Σ_j V (x_j − x_i)² ∇²W_visc / 4 over a square lattice of spacing `dx`: how much of a
    /// Laplacian the viscosity term's sum recovers (the continuum gives 1: ∇²|x|² = 4). At
    /// h/dx = 2 it is 0.86, so without a correction the viscosity acts 14 % weaker than set.
    pub fn lattice_viscosity_moment(&self, dx: f32) -> f32 {
        0.25 * self.lattice_sum(dx, |k, r2| r2 * k.visc_lap(r2.sqrt()))
    }

    /// [`Kernels::lattice_sum`] of the density kernel (poly6): calibrates the particle mass so a
    /// freshly filled block starts at the rest density.
    pub fn lattice_density_sum(&self, dx: f32) -> f32 {
        self.lattice_sum(dx, Kernels::poly6)
    }

    /// Σ_j V_j (x_j − x_i)·x̂ (∇_i W)·x̂ over a square lattice of spacing `dx`, for the kernel
    /// gradient `grad(r, |r|)`: how much of a pressure gradient the discrete sum recovers
    /// (→ 1 as h/dx grows).
    pub fn lattice_moment(&self, dx: f32, grad: impl Fn(&Self, Vec2, f32) -> Vec2) -> f32 {
        let n = (self.h / dx).ceil() as i32;
        let mut sum = 0.0f64;
        for j in -n..=n {
            for i in -n..=n {
                let xj = Vec2::new(i as f32, j as f32) * dx;
                let g = grad(self, -xj, xj.length());
                sum += f64::from(xj.x * g.x * dx * dx);
            }
        }
        sum as f32
    }

    /// [`Kernels::lattice_moment`] of the poly6 gradient, the one the pressure force uses.
    pub fn lattice_poly6_moment(&self, dx: f32) -> f32 {
        self.lattice_moment(dx, |k, r, len| k.poly6_grad(r, len * len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint quadrature of a radial function over the disc r < h: ∫ f(r) 2πr dr.
    fn radial_integral(h: f32, f: impl Fn(f32) -> f64) -> f64 {
        let n = 200_000;
        let dr = f64::from(h) / n as f64;
        (0..n)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                f(r as f32) * 2.0 * std::f64::consts::PI * r * dr
            })
            .sum()
    }

    #[test]
    fn poly6_integrates_to_one() {
        for h in [0.01, 0.5, 3.0] {
            let k = Kernels::new(h);
            let i = radial_integral(h, |r| f64::from(k.poly6(r * r)));
            assert!((i - 1.0).abs() < 1e-6, "h = {h}: ∫W = {i}");
        }
    }

    #[test]
    fn spiky_kernel_integrates_to_one_and_matches_its_gradient() {
        let h = 0.7f32;
        let k = Kernels::new(h);
        // The gradient constant −30/(πh⁵) belongs to the 2D spiky kernel 10/(πh⁵)(h−r)³.
        let spiky = |r: f32| 10.0 / (PI * h.powi(5)) * (h - r).powi(3);
        let i = radial_integral(h, |r| f64::from(spiky(r)));
        assert!((i - 1.0).abs() < 1e-6, "∫W_spiky = {i}");
        let r = 0.3f32;
        let eps = 1e-3f32;
        let fd = (spiky(r + eps) - spiky(r - eps)) / (2.0 * eps);
        let g = k.spiky_grad(Vec2::new(r, 0.0), r).x;
        assert!((g - fd).abs() < 1e-3 * fd.abs(), "spiky grad {g} vs {fd}");
    }

    #[test]
    fn viscosity_laplacian_reproduces_the_laplacian_of_a_quadratic() {
        // Müller's viscosity term Σ V_j (f_j − f_i) ∇²W is a Laplacian estimate; the 2D constant
        // 40/(πh⁵) makes it exact for f = |x|², whose Laplacian is 4, in the continuum limit.
        let h = 0.4f32;
        let k = Kernels::new(h);
        let i = radial_integral(h, |r| f64::from(r * r * k.visc_lap(r)));
        assert!((i - 4.0).abs() < 1e-5, "continuum: {i}");
        let dx = h / 8.0;
        let mut sum = 0.0f64;
        for j in -8..=8 {
            for i in -8..=8 {
                let x = Vec2::new(i as f32, j as f32) * dx;
                sum += f64::from(x.length_squared() * k.visc_lap(x.length()) * dx * dx);
            }
        }
        assert!((sum - 4.0).abs() < 0.05, "lattice h/dx = 8: {sum}");
    }

    #[test]
    fn viscosity_lattice_moment_is_short_at_small_ratios_and_tends_to_one() {
        // At h/dx = 2 only the 8 nearest sites count: (1 + 2(2 − √2)) · 40/(32π) = 0.864.
        let m2 = Kernels::new(2.0).lattice_viscosity_moment(1.0);
        assert!((m2 - 0.8640).abs() < 1e-3, "h/dx = 2: {m2}");
        let m8 = Kernels::new(8.0).lattice_viscosity_moment(1.0);
        assert!((m8 - 1.0).abs() < 0.0125, "h/dx = 8: {m8}");
    }

    #[test]
    fn poly6_gradient_matches_finite_differences() {
        let k = Kernels::new(1.3);
        let (x, y, e) = (0.4f32, -0.25f32, 1e-2f32);
        let w = |x: f32, y: f32| k.poly6(x * x + y * y);
        let g = k.poly6_grad(Vec2::new(x, y), x * x + y * y);
        let fdx = (w(x + e, y) - w(x - e, y)) / (2.0 * e);
        let fdy = (w(x, y + e) - w(x, y - e)) / (2.0 * e);
        assert!((g.x - fdx).abs() < 1e-3 * fdx.abs() && (g.y - fdy).abs() < 1e-3 * fdy.abs());
    }

    #[test]
    fn lattice_sums_match_reference() {
        // docs/sph-reference.md: Σ V W_poly6 at h/dx = 2, 3, 4 ≈ 1.0146, 1.0023, 1.0005.
        for (ratio, expected) in [(2.0f32, 1.0146f32), (3.0, 1.0023), (4.0, 1.0005)] {
            let dx = 0.01;
            let sum = Kernels::new(ratio * dx).lattice_sum(dx, Kernels::poly6);
            assert!((sum - expected).abs() < 5e-4, "h/dx = {ratio}: {sum} vs {expected}");
        }
    }

    #[test]
    fn spiky_lattice_moment_matches_reference() {
        // Σ_j V_j (x_j − x_i) ⊗ ∇_i W_spiky → identity: xx ≈ 0.886, 0.963, 0.985 at h/dx = 2, 3, 4.
        for (ratio, expected) in [(2.0f32, 0.886f32), (3.0, 0.963), (4.0, 0.985)] {
            let moment = Kernels::new(ratio).lattice_moment(1.0, Kernels::spiky_grad);
            assert!((moment - expected).abs() < 2e-3, "h/dx = {ratio}: {moment} vs {expected}");
        }
    }

    #[test]
    fn gradients_are_finite_and_zero_at_the_origin() {
        let k = Kernels::new(0.05);
        assert_eq!(k.spiky_grad(Vec2::ZERO, 0.0), Vec2::ZERO);
        assert_eq!(k.poly6_grad(Vec2::ZERO, 0.0), Vec2::ZERO);
        assert!(k.visc_lap(0.0).is_finite());
        let tiny = Vec2::splat(1e-30);
        assert!(k.spiky_grad(tiny, tiny.length()).is_finite());
    }

    #[test]
    fn the_density_core_is_absent_from_a_lattice_and_pushes_like_spiky_up_close() {
        for ratio in [1.0f32, 2.0, 3.0, 5.0] {
            let dx = 0.02;
            let k = Kernels::new(ratio * dx);
            let core = DensityCore::new(&k, dx);
            // No lattice neighbour, not even the diagonal one at h = dx, is inside the core.
            assert_eq!(core.cube(dx * dx), 0.0, "h/dx = {ratio}");
            assert!(core.radius2 < k.h2, "h/dx = {ratio}: the core lies within h");
            // Its gradient is the derivative of β (r_c² − r²)³, and peaks at the spiky limit.
            let rc = core.radius2.sqrt();
            let (r, e) = (0.3 * rc, 1e-3 * rc);
            let term = |r: f32| core.strength * core.cube(r * r);
            let fd = (term(r + e) - term(r - e)) / (2.0 * e);
            let analytic = r * core.grad_factor(r * r);
            assert!((fd - analytic).abs() < 1e-3 * analytic.abs(), "h/dx = {ratio}: {fd} vs {analytic}");
            let peak =
                (1..1000).map(|n| rc * n as f32 / 1000.0).map(|r| -r * core.grad_factor(r * r)).fold(0.0, f32::max);
            let spiky = k.spiky_grad_limit(Vec2::X).length();
            assert!((peak - spiky).abs() < 1e-4 * spiky, "h/dx = {ratio}: peak {peak} vs {spiky}");
        }
        assert_eq!(DensityCore::new(&Kernels::new(0.05), 0.0), DensityCore::default());
        assert_eq!(DensityCore::new(&Kernels::new(0.05), f32::NAN), DensityCore::default());
    }

    #[test]
    fn kernels_vanish_outside_support() {
        let k = Kernels::new(0.1);
        assert_eq!(k.poly6(k.h2), 0.0);
        assert_eq!(k.spiky_grad(Vec2::new(0.1, 0.0), 0.1), Vec2::ZERO);
        assert_eq!(k.visc_lap(0.2), 0.0);
        assert!(k.poly6(0.99 * k.h2) > 0.0);
    }
}
