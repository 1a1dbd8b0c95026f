//! 2D SPH smoothing kernels with support radius `h` (zero for r ≥ h).
//!
//! The constants are the 2D normalisations (Müller 2003's are 3D; using those in 2D makes the
//! density scale with 1/h). Each kernel integrates to 1 over the plane; the tests pin that and
//! the lattice sums from `docs/sph-reference.md`.

use glam::Vec2;
use std::f32::consts::PI;
use std::sync::LazyLock;

/// Pairs closer than this fraction of `h` are treated as coincident by anything that divides by r.
pub const COINCIDENT_FRACTION: f32 = 1e-9;

/// Precomputed kernel constants for one support radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernels {
    /// Support radius h (m).
    pub h: f32,
    /// h² (m²), the squared cut-off every pair loop compares against.
    pub h2: f32,
    poly6: f32,
    poly6_grad: f32,
    poly6_lap: f32,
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
            poly6_lap: -48.0 / (PI * h8),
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

    /// Poly6 Laplacian ∇²W for squared distance `r2`.
    #[inline]
    pub fn poly6_lap(&self, r2: f32) -> f32 {
        if r2 >= self.h2 {
            return 0.0;
        }
        self.poly6_lap * (self.h2 - r2) * (self.h2 - 3.0 * r2)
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

    /// [`Kernels::lattice_sum`] of the density kernel (poly6): calibrates the particle mass so a
    /// freshly filled block starts at the rest density.
    pub fn lattice_density_sum(&self, dx: f32) -> f32 {
        self.lattice_sum(dx, Kernels::poly6)
    }
}

/// Samples of the wall tables over u = d/h ∈ [0, 1].
const WALL_TABLE: usize = 256;

/// ∫_u^1 f(t) dt at u = k/N, by Simpson's rule on each interval, times `scale`.
fn tail_integral_table<const N: usize>(f: impl Fn(f64) -> f64, scale: f64) -> [f32; N] {
    let steps = N - 1;
    let mut table = [0.0f32; N];
    let mut acc = 0.0f64;
    let du = 1.0 / steps as f64;
    for k in (0..steps).rev() {
        let (a, b) = (k as f64 * du, (k + 1) as f64 * du);
        acc += (b - a) / 6.0 * (f(a) + 4.0 * f(0.5 * (a + b)) + f(b));
        table[k] = (acc * scale) as f32;
    }
    table
}

/// The poly6 kernel's mass on the line at depth y (h = 1): ∫ (4/π)(1 − x² − y²)³ dx over the
/// chord, which is (128/35π)(1 − y²)^3.5.
fn poly6_line(y: f64) -> f64 {
    128.0 / (35.0 * std::f64::consts::PI) * (1.0 - y * y).max(0.0).powf(3.5)
}

/// (4/π) ∫_b^√(1−a²) (1 − a² − y²)³ dy (h = 1): the poly6 kernel's mass on the half-line x = a,
/// y > b, by the polynomial's antiderivative.
fn poly6_half_line(a: f64, b: f64) -> f64 {
    let c = 1.0 - a * a;
    if c <= 0.0 {
        return 0.0;
    }
    let top = c.sqrt();
    let b = b.max(-top);
    if b >= top {
        return 0.0;
    }
    let f = |y: f64| c * c * c * y - c * c * y.powi(3) + 0.6 * c * y.powi(5) - y.powi(7) / 7.0;
    4.0 / std::f64::consts::PI * (f(top) - f(b))
}

/// Samples per axis of the corner table over (a, b) ∈ [0, 1]².
const CORNER_TABLE: usize = 64;

/// Q(a, b) = ∫_a^1 poly6_half_line(x, b) dx: the poly6 kernel's share in the quadrant x > a,
/// y > b. Two perpendicular walls both count this quadrant; their union subtracts it once.
static CORNER_FRACTION: LazyLock<Vec<f32>> = LazyLock::new(|| {
    let n = CORNER_TABLE;
    let mut table = vec![0.0f32; (n + 1) * (n + 1)];
    for j in 0..=n {
        let b = j as f64 / n as f64;
        let column: [f32; CORNER_TABLE + 1] = tail_integral_table(|x| poly6_half_line(x, b), 1.0);
        for (i, v) in column.iter().enumerate() {
            table[j * (n + 1) + i] = *v;
        }
    }
    table
});

/// Φ(u) = ∫_u^1 poly6_line(y) dy: the share of the density kernel beyond a flat wall at distance
/// d = u·h (½ at the wall, 0 at h). Dimensionless, so one table serves every h.
static WALL_FRACTION: LazyLock<[f32; WALL_TABLE + 1]> = LazyLock::new(|| tail_integral_table(poly6_line, 1.0));

/// Λ̂(u) = (40/π) ∫_u^1 [s − y² ln((1 + s)/y)] dy with s = √(1 − y²): the viscosity Laplacian
/// integrated over the half-plane beyond a wall at distance u·h, in units of 1/h² (20/3 at the
/// wall). The bracket is the closed-form integral of (1 − r) along a line at depth y.
static WALL_VISCOSITY: LazyLock<[f32; WALL_TABLE + 1]> = LazyLock::new(|| {
    let line = |y: f64| {
        let s = (1.0 - y * y).max(0.0).sqrt();
        if y <= 0.0 { s } else { s - y * y * ((1.0 + s) / y).ln() }
    };
    tail_integral_table(line, 40.0 / std::f64::consts::PI)
});

/// Linear interpolation in a wall table at distance `d` for support `h` (0 beyond h).
#[inline]
fn wall_lookup(table: &[f32; WALL_TABLE + 1], d: f32, h: f32) -> f32 {
    let u = (d.max(0.0) / h) * WALL_TABLE as f32;
    if u >= WALL_TABLE as f32 {
        return 0.0;
    }
    let k = u as usize;
    let t = u - k as f32;
    table[k] * (1.0 - t) + table[k + 1] * t
}

impl Kernels {
    /// Share of the density kernel beyond a flat wall at distance `d` (m): the density a wall
    /// filled with fluid at rest would lend, as a fraction of ρ₀.
    #[inline]
    pub fn wall_fraction(&self, d: f32) -> f32 {
        wall_lookup(&WALL_FRACTION, d, self.h)
    }

    /// Share of the density kernel in the quadrant beyond two perpendicular walls at distances
    /// `a` and `b` (m): counted by both walls' [`Kernels::wall_fraction`], so their union
    /// subtracts it once.
    pub fn corner_fraction(&self, a: f32, b: f32) -> f32 {
        let n = CORNER_TABLE as f32;
        let (u, v) = ((a.max(0.0) / self.h) * n, (b.max(0.0) / self.h) * n);
        if u >= n || v >= n {
            return 0.0;
        }
        let (i, j) = (u as usize, v as usize);
        let (s, t) = (u - i as f32, v - j as f32);
        let at = |i: usize, j: usize| CORNER_FRACTION[j * (CORNER_TABLE + 1) + i];
        (at(i, j) * (1.0 - s) + at(i + 1, j) * s) * (1.0 - t) + (at(i, j + 1) * (1.0 - s) + at(i + 1, j + 1) * s) * t
    }

    /// ∫ W over the quadrant u < x, v < y of the offset from the particle, in units of h
    /// (the kernel's 2D cumulative distribution), by symmetry from the corner and wall tables.
    fn cdf(&self, x: f32, y: f32) -> f32 {
        let h = self.h;
        let (ax, ay) = (x.abs() * h, y.abs() * h);
        match (x >= 0.0, y >= 0.0) {
            (true, true) => 1.0 - self.wall_fraction(ax) - self.wall_fraction(ay) + self.corner_fraction(ax, ay),
            (false, true) => self.wall_fraction(ax) - self.corner_fraction(ax, ay),
            (true, false) => self.wall_fraction(ay) - self.corner_fraction(ax, ay),
            (false, false) => self.corner_fraction(ax, ay),
        }
    }

    /// ∂cdf/∂x at (x, y) in units of h: the kernel's mass on the half-line u = x, v < y.
    fn cdf_slope(x: f32, y: f32) -> f32 {
        let full = poly6_line(f64::from(x.abs()));
        (full - poly6_half_line(f64::from(x.abs()), f64::from(y))) as f32
    }

    /// The share of the kernel around `p` that falls inside rectangle `r`, and its gradient with
    /// respect to `p` (1/m). Exact, continuous and smooth in `p`: a sum of these over disjoint
    /// walls is a share whose gradient is its force.
    pub fn rect_share(&self, p: Vec2, min: Vec2, max: Vec2) -> (f32, Vec2) {
        let inv = 1.0 / self.h;
        let (lo, hi) = ((min - p) * inv, (max - p) * inv);
        if lo.x >= 1.0 || lo.y >= 1.0 || hi.x <= -1.0 || hi.y <= -1.0 {
            return (0.0, Vec2::ZERO);
        }
        let (lo, hi) = (lo.max(Vec2::splat(-1.0)), hi.min(Vec2::splat(1.0)));
        let share = self.cdf(hi.x, hi.y) - self.cdf(lo.x, hi.y) - self.cdf(hi.x, lo.y) + self.cdf(lo.x, lo.y);
        // Moving p by +dx moves the rectangle by −dx in offset coordinates.
        let dx = Self::cdf_slope(hi.x, hi.y) - Self::cdf_slope(lo.x, hi.y) - Self::cdf_slope(hi.x, lo.y)
            + Self::cdf_slope(lo.x, lo.y);
        let dy = Self::cdf_slope(hi.y, hi.x) - Self::cdf_slope(hi.y, lo.x) - Self::cdf_slope(lo.y, hi.x)
            + Self::cdf_slope(lo.y, lo.x);
        (share.max(0.0), -Vec2::new(dx, dy) * inv)
    }

    /// ∫ ∇²W_visc over the half-plane beyond a flat wall at distance `d` (1/m²): how strongly
    /// a no-slip wall, taken as fluid at rest, drags a particle through the viscosity term.
    #[inline]
    pub fn wall_viscosity(&self, d: f32) -> f32 {
        wall_lookup(&WALL_VISCOSITY, d, self.h) / self.h2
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
    fn poly6_derivatives_match_finite_differences() {
        let k = Kernels::new(1.3);
        // A wide step: f32 round-off, not truncation, limits the second difference.
        let (x, y, e) = (0.4f32, -0.25f32, 1e-2f32);
        let w = |x: f32, y: f32| k.poly6(x * x + y * y);
        let g = k.poly6_grad(Vec2::new(x, y), x * x + y * y);
        let fdx = (w(x + e, y) - w(x - e, y)) / (2.0 * e);
        let fdy = (w(x, y + e) - w(x, y - e)) / (2.0 * e);
        assert!((g.x - fdx).abs() < 1e-3 * fdx.abs() && (g.y - fdy).abs() < 1e-3 * fdy.abs());
        let lap = (w(x + e, y) + w(x - e, y) + w(x, y + e) + w(x, y - e) - 4.0 * w(x, y)) / (e * e);
        let ours = k.poly6_lap(x * x + y * y);
        assert!((lap - ours).abs() < 1e-2 * ours.abs(), "lap {ours} vs fd {lap}");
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
    fn corner_fraction_is_a_quarter_at_the_corner_and_matches_quadrature() {
        let h = 0.5f32;
        let k = Kernels::new(h);
        assert!((k.corner_fraction(0.0, 0.0) - 0.25).abs() < 1e-4, "{}", k.corner_fraction(0.0, 0.0));
        assert_eq!(k.corner_fraction(h, 0.0), 0.0);
        for (a, b) in [(0.05f32, 0.1f32), (0.2, 0.02), (0.15, 0.3)] {
            let n = 500;
            let step = h / n as f32;
            let mut sum = 0.0f64;
            for iy in 0..n {
                for ix in 0..n {
                    let (x, y) = ((ix as f32 + 0.5) * step, (iy as f32 + 0.5) * step);
                    if x > a && y > b {
                        sum += f64::from(k.poly6(x * x + y * y) * step * step);
                    }
                }
            }
            assert!(
                (k.corner_fraction(a, b) - sum as f32).abs() < 2e-3,
                "({a}, {b}): {} vs {sum}",
                k.corner_fraction(a, b)
            );
        }
    }

    #[test]
    fn rect_share_matches_quadrature_and_its_gradient() {
        let h = 0.2f32;
        let k = Kernels::new(h);
        let share_fd = |p: Vec2, min: Vec2, max: Vec2| {
            let n = 400;
            let step = 2.0 * h / n as f32;
            let mut sum = 0.0f64;
            for iy in 0..n {
                for ix in 0..n {
                    let q = p + Vec2::new(-h + (ix as f32 + 0.5) * step, -h + (iy as f32 + 0.5) * step);
                    if q.cmpge(min).all() && q.cmple(max).all() {
                        sum += f64::from(k.poly6((q - p).length_squared()) * step * step);
                    }
                }
            }
            sum as f32
        };
        let cases = [
            (Vec2::new(0.0, 0.0), Vec2::new(0.05, -1.0), Vec2::new(0.1, 1.0)),
            (Vec2::new(0.0, 0.0), Vec2::new(-0.03, 0.02), Vec2::new(0.04, 0.07)),
            (Vec2::new(0.1, 0.1), Vec2::new(-1.0, -1.0), Vec2::new(0.05, 0.08)),
            (Vec2::new(0.0, 0.0), Vec2::new(-1.0, -1.0), Vec2::new(1.0, 1.0)),
        ];
        for (p, min, max) in cases {
            let (s, g) = k.rect_share(p, min, max);
            let fd = share_fd(p, min, max);
            assert!((s - fd).abs() < 3e-3, "{p} {min} {max}: {s} vs {fd}");
            let e = 1e-3;
            let gx =
                (k.rect_share(p + Vec2::X * e, min, max).0 - k.rect_share(p - Vec2::X * e, min, max).0) / (2.0 * e);
            let gy =
                (k.rect_share(p + Vec2::Y * e, min, max).0 - k.rect_share(p - Vec2::Y * e, min, max).0) / (2.0 * e);
            assert!((g - Vec2::new(gx, gy)).length() < 0.05 / h, "{p}: grad {g} vs fd ({gx}, {gy})");
        }
        // The whole plane holds the whole kernel.
        assert!((k.rect_share(Vec2::ZERO, Vec2::splat(-1.0), Vec2::splat(1.0)).0 - 1.0).abs() < 1e-4);
    }

    #[test]
    fn wall_fraction_is_half_at_the_wall_and_matches_direct_quadrature() {
        let h = 0.3f32;
        let k = Kernels::new(h);
        assert!((k.wall_fraction(0.0) - 0.5).abs() < 1e-5, "{}", k.wall_fraction(0.0));
        assert_eq!(k.wall_fraction(h), 0.0);
        assert_eq!(k.wall_fraction(2.0 * h), 0.0);
        // Direct 2D quadrature of the kernel beyond the line y = −d.
        for d in [0.05f32, 0.12, 0.25] {
            let n = 600;
            let step = 2.0 * h / n as f32;
            let mut sum = 0.0f64;
            for iy in 0..n {
                let y = -h + (iy as f32 + 0.5) * step;
                if y >= -d {
                    continue;
                }
                for ix in 0..n {
                    let x = -h + (ix as f32 + 0.5) * step;
                    sum += f64::from(k.poly6(x * x + y * y) * step * step);
                }
            }
            assert!((k.wall_fraction(d) - sum as f32).abs() < 2e-3, "d = {d}: {} vs {sum}", k.wall_fraction(d));
        }
    }

    #[test]
    fn gradients_are_finite_and_zero_at_the_origin() {
        let k = Kernels::new(0.05);
        assert_eq!(k.spiky_grad(Vec2::ZERO, 0.0), Vec2::ZERO);
        assert_eq!(k.poly6_grad(Vec2::ZERO, 0.0), Vec2::ZERO);
        assert!(k.poly6_lap(0.0).is_finite() && k.visc_lap(0.0).is_finite());
        let tiny = Vec2::splat(1e-30);
        assert!(k.spiky_grad(tiny, tiny.length()).is_finite());
    }

    #[test]
    fn kernels_vanish_outside_support() {
        let k = Kernels::new(0.1);
        assert_eq!(k.poly6(k.h2), 0.0);
        assert_eq!(k.spiky_grad(Vec2::new(0.1, 0.0), 0.1), Vec2::ZERO);
        assert_eq!(k.visc_lap(0.2), 0.0);
        assert_eq!(k.poly6_lap(2.0 * k.h2), 0.0);
        assert!(k.poly6(0.99 * k.h2) > 0.0);
    }
}
