//! The water field: every particle splatted with the poly6 profile onto a grid of texels over the
//! view, on the CPU. Plain Rust over glam, so it is tested without a renderer.
//!
//! Under software Vulkan a second camera rendering the splats into an image cost more than the
//! splats themselves (its passes, whatever the image's size); summing them here and uploading
//! the grid as a texture costs one copy.

use bevy::math::{Rect, UVec2, Vec2};

/// Field value an `Rg8Unorm` texel's 1 stands for: the inside of the water reads about 1, and
/// overlapping splats (a compressed or splashing jet) reach somewhat above.
pub const FIELD_RANGE: f32 = 2.0;

/// How each particle is splatted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Splat {
    /// Radius of one splat (m).
    pub radius: f32,
    /// Field value at a splat's centre.
    pub weight: f32,
    /// Speed at which a splat is all foam (m/s).
    pub foam_speed: f32,
}

impl Splat {
    /// Splats of `radius` (m) weighted so that particles on a lattice of `spacing` (m) read 1
    /// inside: the poly6 profile integrates to πR²/4.
    pub fn normalised(spacing: f32, radius: f32, foam_speed: f32) -> Self {
        Self { radius, weight: 4.0 * spacing * spacing / (std::f32::consts::PI * radius * radius), foam_speed }
    }
}

/// Summed splats on a grid of texels, row-major from the top left as texture coordinates run.
#[derive(Clone, Debug, Default)]
pub struct WaterField {
    size: UVec2,
    /// The summed splat profiles per texel.
    density: Vec<f32>,
    /// The same sums with each splat weighted by its foam fraction (speed over foam speed,
    /// clamped to 0..1).
    foam: Vec<f32>,
}

impl WaterField {
    /// An empty field of `size` texels (at least one along each axis).
    pub fn new(size: UVec2) -> Self {
        let size = size.max(UVec2::ONE);
        let n = size.x as usize * size.y as usize;
        Self { size, density: vec![0.0; n], foam: vec![0.0; n] }
    }

    /// Texels along each axis.
    pub fn size(&self) -> UVec2 {
        self.size
    }

    /// Replaces the field with the splats of particles at `pos` moving at `vel`, the grid
    /// spanning `view` (m). Particles whose splat misses the view, or whose position is not
    /// finite, add nothing.
    pub fn splat(&mut self, view: Rect, pos: &[Vec2], vel: &[Vec2], splat: Splat) {
        self.density.fill(0.0);
        self.foam.fill(0.0);
        let texel = view.size() / self.size.as_vec2();
        if !(texel.min_element() > 0.0 && splat.radius > 0.0 && splat.radius.is_finite()) {
            return;
        }
        let (nx, ny) = (self.size.x as usize, self.size.y as usize);
        let reach = Vec2::splat(splat.radius) / texel;
        let inv_reach2 = 1.0 / (reach * reach);
        let foam_speed = splat.foam_speed.max(1e-6);
        for (p, v) in pos.iter().zip(vel) {
            // In texels: x from the left edge, y down from the top; texel centres sit at +0.5.
            let c = Vec2::new((p.x - view.min.x) / texel.x, (view.max.y - p.y) / texel.y);
            let (lo, hi) = (c - reach, c + reach);
            // NaN fails every comparison, so a non-finite particle is skipped here.
            if !(hi.x > 0.0 && hi.y > 0.0 && lo.x < nx as f32 && lo.y < ny as f32) {
                continue;
            }
            let fraction = (v.length() / foam_speed).clamp(0.0, 1.0);
            let fraction = if fraction.is_finite() { fraction } else { 0.0 };
            // `as usize` floors the non-negative bounds; texels beyond the rim get no weight.
            let (x0, x1) = (lo.x.max(0.0) as usize, (hi.x as usize).min(nx - 1));
            let (y0, y1) = (lo.y.max(0.0) as usize, (hi.y as usize).min(ny - 1));
            for y in y0..=y1 {
                let dy = y as f32 + 0.5 - c.y;
                let rest = 1.0 - dy * dy * inv_reach2.y;
                if rest <= 0.0 {
                    continue;
                }
                let row = y * nx;
                let density = &mut self.density[row + x0..=row + x1];
                let foam = &mut self.foam[row + x0..=row + x1];
                for (k, (d, f)) in density.iter_mut().zip(foam.iter_mut()).enumerate() {
                    let dx = (x0 + k) as f32 + 0.5 - c.x;
                    let q = (rest - dx * dx * inv_reach2.x).max(0.0);
                    let w = q * q * q * splat.weight;
                    *d += w;
                    *f += w * fraction;
                }
            }
        }
    }

    /// The field as `Rg8Unorm` texels: density and foam, each over `range` and clamped to 0..1.
    pub fn write_rg8(&self, range: f32, out: &mut Vec<u8>) {
        let scale = 255.0 / range.max(1e-6);
        out.clear();
        out.reserve(2 * self.density.len());
        // A float-to-int `as` saturates and maps NaN to 0.
        out.extend(
            self.density.iter().zip(&self.foam).flat_map(|(d, f)| [(d * scale + 0.5) as u8, (f * scale + 0.5) as u8]),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const SPLAT: Splat = Splat { radius: 0.1, weight: 0.7, foam_speed: 2.0 };

    /// The field at a texel centre, summed over every particle.
    fn brute(view: Rect, size: UVec2, x: u32, y: u32, pos: &[Vec2], vel: &[Vec2], s: Splat) -> (f32, f32) {
        let texel = view.size() / size.as_vec2();
        let at = Vec2::new(view.min.x + (x as f32 + 0.5) * texel.x, view.max.y - (y as f32 + 0.5) * texel.y);
        let mut sums = (0.0, 0.0);
        for (p, v) in pos.iter().zip(vel) {
            let q = 1.0 - p.distance_squared(at) / (s.radius * s.radius);
            if q > 0.0 && p.is_finite() {
                let w = q * q * q * s.weight;
                sums.0 += w;
                sums.1 += w * (v.length() / s.foam_speed).clamp(0.0, 1.0);
            }
        }
        sums
    }

    #[test]
    fn every_texel_matches_the_sum_over_all_particles() {
        let view = Rect::new(-1.0, -0.5, 1.0, 0.7);
        let size = UVec2::new(53, 31);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Some particles beyond every edge, so clipped splats are checked too.
        let pos: Vec<Vec2> =
            (0..200).map(|_| Vec2::new(rng.random_range(-1.2..1.2), rng.random_range(-0.7..0.9))).collect();
        let vel: Vec<Vec2> =
            (0..200).map(|_| Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0))).collect();
        let mut field = WaterField::new(size);
        field.splat(view, &pos, &vel, SPLAT);
        for y in 0..size.y {
            for x in 0..size.x {
                let (d, f) = brute(view, size, x, y, &pos, &vel, SPLAT);
                let i = (y * size.x + x) as usize;
                assert!((field.density[i] - d).abs() < 1e-4, "density at ({x}, {y}): {} vs {d}", field.density[i]);
                assert!((field.foam[i] - f).abs() < 1e-4, "foam at ({x}, {y}): {} vs {f}", field.foam[i]);
            }
        }
        assert!(field.density.iter().any(|d| *d > 1.0), "the splats overlap somewhere");
    }

    #[test]
    fn one_splat_integrates_to_its_weight_times_a_quarter_disc() {
        // ∫ (1 − r²/R²)³ over the disc is πR²/4.
        let view = Rect::new(0.0, 0.0, 1.0, 1.0);
        let mut field = WaterField::new(UVec2::splat(400));
        field.splat(view, &[Vec2::new(0.43, 0.61)], &[Vec2::ZERO], SPLAT);
        let texel_area = (1.0 / 400.0f32).powi(2);
        let integral: f32 = field.density.iter().sum::<f32>() * texel_area;
        let expected = SPLAT.weight * std::f32::consts::PI * SPLAT.radius * SPLAT.radius / 4.0;
        assert!((integral / expected - 1.0).abs() < 0.01, "{integral} vs {expected}");
        assert!(field.foam.iter().all(|f| *f == 0.0), "still water has no foam");
    }

    #[test]
    fn a_lattice_reads_one_inside_with_the_normalised_weight() {
        let spacing = 0.02;
        let pos: Vec<Vec2> =
            (0..50).flat_map(|i| (0..50).map(move |j| Vec2::new(i as f32, j as f32) * spacing)).collect();
        let vel = vec![Vec2::new(0.0, 9.0); pos.len()];
        let view = Rect::new(0.0, 0.0, 1.0, 1.0);
        let mut field = WaterField::new(UVec2::splat(100));
        field.splat(view, &pos, &vel, Splat::normalised(spacing, 2.0 * spacing, 4.0));
        // The texel at (0.5, 0.5) is deep inside the block.
        let inside = field.density[50 * 100 + 50];
        assert!((inside - 1.0).abs() < 0.05, "{inside}");
        assert!((field.foam[50 * 100 + 50] - inside).abs() < 1e-6, "fast water is all foam");
    }

    #[test]
    fn bad_particles_views_and_radii_add_nothing_and_never_panic() {
        let view = Rect::new(0.0, 0.0, 1.0, 1.0);
        let mut field = WaterField::new(UVec2::new(16, 8));
        let pos = [Vec2::NAN, Vec2::new(f32::INFINITY, 0.5), Vec2::new(5.0, 0.5), Vec2::new(0.5, -3.0)];
        let vel = [Vec2::NAN; 4];
        field.splat(view, &pos, &vel, SPLAT);
        assert!(field.density.iter().all(|d| *d == 0.0));
        // A NaN speed is no foam, not a NaN texel.
        field.splat(view, &[Vec2::splat(0.5)], &[Vec2::NAN], SPLAT);
        assert!(field.density.iter().any(|d| *d > 0.0) && field.foam.iter().all(|f| *f == 0.0));
        for (v, r) in [(Rect::new(0.0, 0.0, 0.0, 0.0), 0.1), (view, 0.0), (view, f32::NAN), (view, -1.0)] {
            field.splat(v, &[Vec2::splat(0.5)], &[Vec2::ZERO], Splat { radius: r, ..SPLAT });
            assert!(field.density.iter().all(|d| *d == 0.0), "{v:?} {r}");
        }
        assert_eq!(WaterField::new(UVec2::ZERO).size(), UVec2::ONE);
    }

    #[test]
    fn texels_are_quantised_over_the_range_and_clamped() {
        let mut field = WaterField::new(UVec2::new(3, 1));
        field.density.copy_from_slice(&[0.0, 1.0, 9.0]);
        field.foam.copy_from_slice(&[f32::NAN, 0.5, -1.0]);
        let mut bytes = vec![7; 2];
        field.write_rg8(2.0, &mut bytes);
        assert_eq!(bytes, [0, 0, 128, 64, 255, 0]);
    }
}
