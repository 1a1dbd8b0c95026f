//! Surface tension as a line tension along the water's outline.
//!
//! The outline is the α-shape's: a pair closer than 2α is a surface edge on each side where a
//! circle of radius α through both particles holds no other particle. Each such
//! side pulls the two together with the force σ, whatever the edge's length, so the energy is
//! σ times the outline's length. A string under a tension that does not depend on its stretch
//! has a surface stress equal to its surface energy: a drop's pressure is then σ/R for any
//! packing of its particles, where a cohesive pair force depends on the packing a drop settles
//! into (`docs/design.md`). The pull is equal and opposite on the
//! two particles, so momentum is kept; between changes of the outline it is −∇ of that energy.
//!
//! α is the particle spacing at any smoothing ratio: the square lattice's largest hole has
//! radius dx/√2, so a filled lattice has no inner outline, where a smaller α would make every
//! hole of the bulk outline. Pairs and circles need every particle within 2α; below h/dx = 2
//! that is farther than the kernel's neighbours, and the force pass gathers them apart.
//!
//! Walls take no part: the outline runs along a wall as it does along air, so water does not
//! wet walls (a contact angle of 180°). A wall counted as filling the circles would switch edges
//! on and off as particles slid along it, and each switch changes the energy with no force to
//! pay for it: a strong tension would pump energy into the water (`docs/design.md`).

use glam::{Vec2, Vec4};

/// The outline's geometry at one resolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outline {
    /// α² (m²): the radius of the empty circles that mark a surface edge, squared.
    pub alpha2: f32,
}

impl Outline {
    /// The outline for particles `spacing` apart (α = dx).
    pub fn new(spacing: f32) -> Self {
        let alpha = spacing.max(0.0);
        Self { alpha2: alpha * alpha }
    }

    /// How far a particle's pairs and circles reach, 2α (m).
    pub fn reach(&self) -> f32 {
        2.0 * self.alpha2.sqrt()
    }

    /// How many sides (0, 1 or 2) of the pair at `a` and `b` are outline: empty circles of
    /// radius α through both, with none of `others` (which hold every particle within 2α of
    /// either end, the two themselves allowed) strictly inside. The arithmetic runs from `a`,
    /// so callers pass the lower slot first and both ends of a pair get the same answer to the
    /// last bit.
    #[inline]
    pub fn sides(&self, a: Vec2, b: Vec2, others: impl Iterator<Item = Vec2> + Clone) -> u32 {
        let r = b - a;
        let d2 = r.length_squared();
        // Coincident ends have no edge direction; ends 2α or more apart no circle of radius α.
        if !(d2 < 4.0 * self.alpha2 && d2 > 1e-12 * self.alpha2) {
            return 0;
        }
        let offset = r.perp() * ((self.alpha2 / d2 - 0.25).max(0.0)).sqrt();
        let mid = a + 0.5 * r;
        // The ends sit on the circle; round-off must not count them as inside.
        let inside = 0.999 * self.alpha2;
        let mut count = 0;
        for centre in [mid + offset, mid - offset] {
            let filled = others.clone().any(|x| (x - centre).length_squared() < inside);
            count += u32::from(!filled);
        }
        count
    }

    /// Whether every circle of radius α through `pos[i]` holds one of `near` with a margin, so
    /// that no pair of the particle is outline ([`Outline::sides`] is 0 for each, from either
    /// end). Eight circles, centred α away at every 45°, stand for all: a neighbour inside two
    /// adjacent ones with the margin is inside every circle between them (the directions whose
    /// circle holds it form one arc under 180°), so one such neighbour for each of the eight
    /// sectors covers them all. Most particles are inside the water, and this skips their
    /// pair-by-pair search.
    #[inline]
    pub fn surrounded(&self, pos: &[Vec2], i: usize, near: &[u32]) -> bool {
        let (xi, alpha) = (pos[i], self.alpha2.sqrt());
        // |x − c|² < 0.99 α² for c = x_i + α u  ⟺  u·d > (|d|² + 0.01 α²) / 2α, d = x − x_i.
        let (margin, inv_2alpha) = (0.01 * self.alpha2, if alpha > 0.0 { 0.5 / alpha } else { 0.0 });
        let mut covered = 0u32;
        for &k in near {
            let d = pos[k as usize] - xi;
            let r2 = d.length_squared();
            if r2 >= 4.0 * self.alpha2 || r2 == 0.0 {
                continue;
            }
            let t = (r2 + margin) * inv_2alpha;
            // u·d for u at 0°, 45°, …, 315°: the diagonals are (±x ± y)/√2.
            let (p, q) = ((d.x + d.y) * std::f32::consts::FRAC_1_SQRT_2, (d.y - d.x) * std::f32::consts::FRAC_1_SQRT_2);
            // Four lanes at once, and their opposites: bit s is direction s.
            let dots = Vec4::new(d.x, p, d.y, q);
            let inside = dots.cmpgt(Vec4::splat(t)).bitmask() | ((-dots).cmpgt(Vec4::splat(t)).bitmask() << 4);
            // Sector s runs from direction s to s + 1: both ends inside.
            covered |= inside & ((inside >> 1) | (inside << 7)) & 0xFF;
            if covered == 0xFF {
                return true;
            }
        }
        false
    }

    /// The line-tension pull on the particle in slot `i` at `pos[i]`, per unit σ (1/m · m = 1:
    /// a sum of unit vectors), from its neighbours `near` (every slot within 2α, itself allowed).
    #[inline]
    pub fn pull(&self, pos: &[Vec2], i: usize, near: &[u32]) -> Vec2 {
        if self.surrounded(pos, i, near) {
            return Vec2::ZERO;
        }
        let xi = pos[i];
        let others = near.iter().map(|&k| pos[k as usize]);
        let mut f = Vec2::ZERO;
        for &j in near {
            let j = j as usize;
            let xj = pos[j];
            let sides = if i < j { self.sides(xi, xj, others.clone()) } else { self.sides(xj, xi, others.clone()) };
            if sides > 0 {
                let r = xj - xi;
                f += r * (sides as f32 / r.length());
            }
        }
        f
    }

    /// The outline's length (m), each side counted: the line-tension energy over σ. Brute
    /// force over all pairs, for tests and measurements.
    pub fn length(&self, pos: &[Vec2]) -> f64 {
        let reach = 4.0 * self.alpha2;
        let mut total = 0.0;
        for (i, &a) in pos.iter().enumerate() {
            for &b in &pos[i + 1..] {
                if a.distance_squared(b) < reach {
                    let near = pos.iter().copied().filter(|x| x.distance_squared(a) < reach);
                    total += f64::from(self.sides(a, b, near)) * f64::from(a.distance(b));
                }
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::Outline;
    use glam::Vec2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `n` × `n` sites of a square lattice of spacing `dx`.
    fn square(n: usize, dx: f32) -> Vec<Vec2> {
        (0..n * n).map(|k| Vec2::new((k % n) as f32, (k / n) as f32) * dx).collect()
    }

    #[test]
    fn a_lattice_block_has_its_perimeter_as_outline_and_no_inner_one() {
        let dx = 0.01;
        let outline = Outline::new(dx);
        for n in [2usize, 5, 12] {
            let length = outline.length(&square(n, dx));
            let perimeter = 4.0 * (n - 1) as f64 * f64::from(dx);
            assert!((length - perimeter).abs() < 1e-6, "{n}×{n}: outline {length} m, perimeter {perimeter} m");
        }
        // A pair alone is a filament: both sides are outline.
        let pair = [Vec2::ZERO, Vec2::new(dx, 0.0)];
        assert!((outline.length(&pair) - 2.0 * f64::from(dx)).abs() < 1e-7);
        // Too far apart, or one particle alone: no outline.
        assert_eq!(outline.length(&[Vec2::ZERO, Vec2::new(2.5 * dx, 0.0)]), 0.0);
        assert_eq!(outline.length(&[Vec2::ZERO]), 0.0);
    }

    #[test]
    fn a_surrounded_particle_has_no_outline_pair() {
        // Jittered blocks, loose and tight, and a ragged cloud: wherever the eight circles say
        // surrounded, no pair of the particle is outline from either end; and a block's inner
        // particles are found surrounded.
        let dx = 0.01;
        let outline = Outline::new(dx);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for jitter in [0.0f32, 0.2, 0.5, 1.5] {
            let pos: Vec<Vec2> = square(12, dx)
                .iter()
                .map(|&p| p + Vec2::new(rng.random::<f32>() - 0.5, rng.random::<f32>() - 0.5) * jitter * dx)
                .collect();
            let near: Vec<u32> = (0..pos.len() as u32).collect();
            let mut inner = 0;
            for i in 0..pos.len() {
                if !outline.surrounded(&pos, i, &near) {
                    continue;
                }
                inner += 1;
                for j in 0..pos.len() {
                    let (a, b) = if i < j { (pos[i], pos[j]) } else { (pos[j], pos[i]) };
                    assert_eq!(outline.sides(a, b, pos.iter().copied()), 0, "jitter {jitter}: {i} is surrounded, {j}");
                }
            }
            if jitter <= 0.2 {
                assert!(inner >= 100, "jitter {jitter}: {inner} of the 100 inner particles surrounded");
            }
        }
    }

    #[test]
    fn the_pull_is_the_gradient_of_the_outline_and_cancels_in_pairs() {
        // A jittered block: away from a change of the outline, the pull on each particle is
        // −∂(length)/∂x by central differences, and the pulls sum to zero.
        let dx = 0.01;
        let outline = Outline::new(dx);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let pos: Vec<Vec2> = square(6, dx)
            .iter()
            .map(|&p| p + Vec2::new(rng.random::<f32>() - 0.5, rng.random::<f32>() - 0.5) * 0.2 * dx)
            .collect();
        let near: Vec<u32> = (0..pos.len() as u32).collect();
        let mut total = Vec2::ZERO;
        let step = 1e-6;
        for i in 0..pos.len() {
            let pull = outline.pull(&pos, i, &near);
            total += pull;
            let mut moved = pos.clone();
            let mut grad = [0.0f64; 2];
            for (axis, g) in grad.iter_mut().enumerate() {
                moved[i][axis] = pos[i][axis] + step;
                let up = outline.length(&moved);
                moved[i][axis] = pos[i][axis] - step;
                let down = outline.length(&moved);
                moved[i][axis] = pos[i][axis];
                *g = (up - down) / (2.0 * f64::from(step));
            }
            let expected = Vec2::new(-grad[0] as f32, -grad[1] as f32);
            assert!((pull - expected).length() < 2e-2, "particle {i}: pull {pull}, −∇ length {expected}");
        }
        assert!(total.length() < 1e-4, "pulls sum to {total}");
    }
}
