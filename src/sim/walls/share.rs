//! How much of a particle's kernel a wall hides: the share of the density kernel (poly6) that
//! falls inside a rectangle, exact and smooth in the particle's position, and the viscosity
//! Laplacian over a flat wall. Walls lend density ρ₀ × share, so the share's gradient is their
//! pressure push; a sum over disjoint rectangles is again a share whose gradient is its force.
//!
//! The 2D cumulative distribution of poly6 comes from tabulated one- and two-wall integrals
//! (dimensionless, so one table serves every h).

use crate::sim::kernels::Kernels;
use glam::Vec2;
use std::sync::LazyLock;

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

/// Share of the density kernel beyond a flat wall at distance `d` (m): the density a wall
/// filled with fluid at rest would lend, as a fraction of ρ₀.
#[inline]
pub fn wall_fraction(k: &Kernels, d: f32) -> f32 {
    wall_lookup(&WALL_FRACTION, d, k.h)
}

/// Share of the density kernel in the quadrant beyond two perpendicular walls at distances
/// `a` and `b` (m): counted by both walls' [`wall_fraction`], so their union
/// subtracts it once.
pub fn corner_fraction(k: &Kernels, a: f32, b: f32) -> f32 {
    let n = CORNER_TABLE as f32;
    let (u, v) = ((a.max(0.0) / k.h) * n, (b.max(0.0) / k.h) * n);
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
fn cdf(k: &Kernels, x: f32, y: f32) -> f32 {
    let h = k.h;
    let (ax, ay) = (x.abs() * h, y.abs() * h);
    match (x >= 0.0, y >= 0.0) {
        (true, true) => 1.0 - wall_fraction(k, ax) - wall_fraction(k, ay) + corner_fraction(k, ax, ay),
        (false, true) => wall_fraction(k, ax) - corner_fraction(k, ax, ay),
        (true, false) => wall_fraction(k, ay) - corner_fraction(k, ax, ay),
        (false, false) => corner_fraction(k, ax, ay),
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
pub fn rect_share(k: &Kernels, p: Vec2, min: Vec2, max: Vec2) -> (f32, Vec2) {
    let inv = 1.0 / k.h;
    let (lo, hi) = ((min - p) * inv, (max - p) * inv);
    if lo.x >= 1.0 || lo.y >= 1.0 || hi.x <= -1.0 || hi.y <= -1.0 {
        return (0.0, Vec2::ZERO);
    }
    let (lo, hi) = (lo.max(Vec2::splat(-1.0)), hi.min(Vec2::splat(1.0)));
    let share = cdf(k, hi.x, hi.y) - cdf(k, lo.x, hi.y) - cdf(k, hi.x, lo.y) + cdf(k, lo.x, lo.y);
    // Moving p by +dx moves the rectangle by −dx in offset coordinates.
    let dx = cdf_slope(hi.x, hi.y) - cdf_slope(lo.x, hi.y) - cdf_slope(hi.x, lo.y) + cdf_slope(lo.x, lo.y);
    let dy = cdf_slope(hi.y, hi.x) - cdf_slope(hi.y, lo.x) - cdf_slope(lo.y, hi.x) + cdf_slope(lo.y, lo.x);
    (share.max(0.0), -Vec2::new(dx, dy) * inv)
}

/// ∫ ∇²W_visc over the half-plane beyond a flat wall at distance `d` (1/m²): how strongly
/// a no-slip wall, taken as fluid at rest, drags a particle through the viscosity term.
#[inline]
pub fn wall_viscosity(k: &Kernels, d: f32) -> f32 {
    wall_lookup(&WALL_VISCOSITY, d, k.h) / k.h2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_fraction_is_a_quarter_at_the_corner_and_matches_quadrature() {
        let h = 0.5f32;
        let k = Kernels::new(h);
        assert!((corner_fraction(&k, 0.0, 0.0) - 0.25).abs() < 1e-4, "{}", corner_fraction(&k, 0.0, 0.0));
        assert_eq!(corner_fraction(&k, h, 0.0), 0.0);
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
                (corner_fraction(&k, a, b) - sum as f32).abs() < 2e-3,
                "({a}, {b}): {} vs {sum}",
                corner_fraction(&k, a, b)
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
            let (s, g) = rect_share(&k, p, min, max);
            let fd = share_fd(p, min, max);
            assert!((s - fd).abs() < 3e-3, "{p} {min} {max}: {s} vs {fd}");
            let e = 1e-3;
            let gx =
                (rect_share(&k, p + Vec2::X * e, min, max).0 - rect_share(&k, p - Vec2::X * e, min, max).0) / (2.0 * e);
            let gy =
                (rect_share(&k, p + Vec2::Y * e, min, max).0 - rect_share(&k, p - Vec2::Y * e, min, max).0) / (2.0 * e);
            assert!((g - Vec2::new(gx, gy)).length() < 0.05 / h, "{p}: grad {g} vs fd ({gx}, {gy})");
        }
        // The whole plane holds the whole kernel.
        assert!((rect_share(&k, Vec2::ZERO, Vec2::splat(-1.0), Vec2::splat(1.0)).0 - 1.0).abs() < 1e-4);
    }

    #[test]
    fn wall_fraction_is_half_at_the_wall_and_matches_direct_quadrature() {
        let h = 0.3f32;
        let k = Kernels::new(h);
        assert!((wall_fraction(&k, 0.0) - 0.5).abs() < 1e-5, "{}", wall_fraction(&k, 0.0));
        assert_eq!(wall_fraction(&k, h), 0.0);
        assert_eq!(wall_fraction(&k, 2.0 * h), 0.0);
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
            assert!((wall_fraction(&k, d) - sum as f32).abs() < 2e-3, "d = {d}: {} vs {sum}", wall_fraction(&k, d));
        }
    }
}
