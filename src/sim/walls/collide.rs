//! Swept collision: each particle's path over a substep is swept against the walls near it and
//! the domain, so no speed carries it through a wall, even one of zero thickness.

use super::{WallResponse, WallSet};
use crate::sim::geom::Aabb;
use glam::Vec2;

/// Sweeps a segment can take before the rest of its motion is dropped (corners need two).
const MAX_BOUNCES: usize = 4;

impl WallSet {
    /// The earliest entry of segment `p + t d`, t ∈ [0, 1], into a wall or out of the domain,
    /// with the surface normal there.
    fn first_hit(&self, p: Vec2, d: Vec2) -> Option<(f32, Vec2)> {
        let mut best: Option<(f32, Vec2)> = None;
        let mut consider = |t: f32, n: Vec2| {
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, n));
            }
        };
        let end = p + d;
        self.for_walls_near(Aabb::from_corners(p, end).inflate(self.offset), |w| {
            if let Some((t, n)) = segment_enters(&self.walls[w], p, d) {
                consider(t, n);
            }
        });
        // The domain is convex: leaving it is a crossing of one of its four planes.
        for axis in 0..2 {
            let (lo, hi) = (self.inner.min[axis], self.inner.max[axis]);
            let mut n = Vec2::ZERO;
            if end[axis] < lo && d[axis] < 0.0 {
                n[axis] = 1.0;
                consider(((lo - p[axis]) / d[axis]).clamp(0.0, 1.0), n);
            } else if end[axis] > hi && d[axis] > 0.0 {
                n[axis] = -1.0;
                consider(((hi - p[axis]) / d[axis]).clamp(0.0, 1.0), n);
            }
        }
        best
    }

    /// Moves a particle from `from` to `to` (its free flight this substep) as the walls allow and
    /// returns its final position and velocity. The result is never blocked.
    pub fn collide(&self, from: Vec2, to: Vec2, vel: Vec2, response: WallResponse) -> (Vec2, Vec2) {
        // Most particles are nowhere near a wall: no wall registered along the path and both ends
        // inside the domain leaves nothing to test.
        let path = Aabb::from_corners(from, to);
        if path.min.cmpge(self.inner.min).all() && path.max.cmple(self.inner.max).all() && !self.any_walls_near(path) {
            return (to, vel);
        }
        let mut pos = from;
        let mut vel = vel;
        if self.is_blocked(pos) {
            // Only reached when something placed a particle badly (a wall moved onto it).
            pos = self.nearest_free(pos);
        }
        let mut rest = to - pos;
        if !rest.is_finite() {
            return (pos, Vec2::ZERO);
        }
        for _ in 0..MAX_BOUNCES {
            let Some((t, n)) = self.first_hit(pos, rest) else {
                pos += rest;
                break;
            };
            pos = pos + rest * t + n * self.offset;
            let vn = vel.dot(n);
            if vn < 0.0 {
                let vt = vel - n * vn;
                vel = vt * (1.0 - response.friction) - n * (vn * response.restitution);
            }
            // The remaining motion slides along the surface.
            let left = rest * (1.0 - t);
            rest = left - n * left.dot(n).min(0.0);
        }
        // Motion left after MAX_BOUNCES is dropped: the particle rests where it last hit.
        if self.is_blocked(pos) {
            // A corner between walls offset us into a neighbour: settle on the nearest free spot.
            pos = self.nearest_free(pos);
        }
        (pos, vel)
    }

    /// The free position nearest to `p` (p itself when free): on the offset surface of the
    /// walls around it, or inside the domain. Exact: the nearest free point lies on an edge of an
    /// offset wall, or at a crossing of two such edges, or on the shrunken domain's boundary.
    pub fn nearest_free(&self, p: Vec2) -> Vec2 {
        let p = if p.is_finite() { p } else { self.domain.center() };
        let p = p.clamp(self.inner.min, self.inner.max);
        if !self.is_blocked(p) {
            return p;
        }
        let mut radius = self.offset.max(1e-6) + 1.0 / self.inv_cell;
        let diag = self.domain.size().length();
        loop {
            let window = Aabb { min: p - Vec2::splat(radius), max: p + Vec2::splat(radius) };
            let mut near: Vec<Aabb> = Vec::new();
            self.for_walls_near(window, |w| {
                let r = self.walls[w].inflate(self.offset * 1.5);
                if r.overlaps(&window) && !near.contains(&r) {
                    near.push(r);
                }
            });
            let mut best: Option<(f32, Vec2)> = None;
            let mut consider = |q: Vec2| {
                let d = (q - p).length_squared();
                if d <= radius * radius && best.is_none_or(|(bd, _)| d < bd) && !self.is_blocked(q) {
                    best = Some((d, q));
                }
            };
            let mut lines: Vec<(usize, f32, f32, f32)> = Vec::new();
            for r in &near {
                // Projections onto the four edges.
                for (axis, v) in [(0, r.min.x), (0, r.max.x), (1, r.min.y), (1, r.max.y)] {
                    let other = 1 - axis;
                    let mut q = p;
                    q[axis] = v;
                    q[other] = q[other].clamp(r.min[other], r.max[other]);
                    consider(q.clamp(self.inner.min, self.inner.max));
                    lines.push((axis, v, r.min[other], r.max[other]));
                }
            }
            // The shrunken domain's edges count as lines too.
            for (axis, v) in
                [(0, self.inner.min.x), (0, self.inner.max.x), (1, self.inner.min.y), (1, self.inner.max.y)]
            {
                let other = 1 - axis;
                lines.push((axis, v, self.inner.min[other], self.inner.max[other]));
            }
            // Crossings of a vertical and a horizontal edge: corners of the free region.
            for a in lines.iter().filter(|l| l.0 == 0) {
                for b in lines.iter().filter(|l| l.0 == 1) {
                    let q = Vec2::new(a.1, b.1);
                    if q.y >= a.2 && q.y <= a.3 && q.x >= b.2 && q.x <= b.3 {
                        consider(q);
                    }
                }
            }
            if let Some((_, q)) = best {
                return q;
            }
            if radius > 2.0 * diag {
                // The domain is walled up entirely; the nearest in-domain point is all that is left.
                return p;
            }
            radius *= 2.0;
        }
    }
}

/// Where segment `p + t d` (t ∈ [0, 1]) enters the closed rectangle `r` from outside, and the
/// entered face's outward normal. Slab method; a segment starting inside reports nothing (the
/// caller never starts inside).
fn segment_enters(r: &Aabb, p: Vec2, d: Vec2) -> Option<(f32, Vec2)> {
    let mut t_enter = f32::NEG_INFINITY;
    let mut t_exit = f32::INFINITY;
    let mut normal = Vec2::ZERO;
    for axis in 0..2 {
        if d[axis] == 0.0 {
            if p[axis] < r.min[axis] || p[axis] > r.max[axis] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[axis];
        let (t0, t1) = ((r.min[axis] - p[axis]) * inv, (r.max[axis] - p[axis]) * inv);
        let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
        if near > t_enter {
            t_enter = near;
            normal = Vec2::ZERO;
            normal[axis] = -d[axis].signum();
        }
        t_exit = t_exit.min(far);
    }
    (t_enter <= t_exit && (0.0..=1.0).contains(&t_enter)).then_some((t_enter, normal))
}

#[cfg(test)]
mod tests {
    use super::super::tests::{RESPONSE, domain, thin_walls};
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn fast_particle_stops_at_a_zero_thickness_wall() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        let from = Vec2::new(1.9, 2.0);
        let vel = Vec2::new(1000.0, 0.0);
        let (pos, v) = set.collide(from, from + vel * 0.01, vel, RESPONSE);
        assert!(pos.x < 2.0 && pos.x > 1.99, "stopped before the wall: {pos}");
        assert!(v.x < 0.0 && (v.x + 300.0).abs() < 1e-2, "bounced with restitution: {v}");
    }

    #[test]
    fn sliding_along_a_floor_keeps_tangential_motion() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        let from = Vec2::new(0.2, 1.5 + 0.01);
        let to = from + Vec2::new(0.1, -0.05);
        let (pos, v) = set.collide(from, to, Vec2::new(10.0, -5.0), WallResponse { restitution: 0.0, friction: 0.0 });
        assert!((pos.x - 0.3).abs() < 1e-4 && pos.y > 1.5, "slid to {pos}");
        assert!((v - Vec2::new(10.0, 0.0)).length() < 1e-4, "normal speed removed: {v}");
    }

    #[test]
    fn leaving_the_domain_is_stopped_at_its_edge() {
        let set = WallSet::new(domain(), vec![], 0.1, 1e-4);
        let (pos, _) = set.collide(Vec2::new(0.5, 0.5), Vec2::new(-3.0, -7.0), Vec2::new(-1.0, -2.0), RESPONSE);
        assert!(!set.is_blocked(pos) && pos.x >= 0.0 && pos.y >= 0.0, "{pos}");
    }

    #[test]
    fn random_segments_never_end_inside_a_wall() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut checked = 0;
        while checked < 20_000 {
            let from = Vec2::new(rng.random_range(0.0..4.0), rng.random_range(0.0..3.0));
            if set.is_blocked(from) {
                continue;
            }
            let d = Vec2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0))
                * rng.random_range(0.0f32..1.0).powi(3);
            let (pos, v) = set.collide(from, from + d, d * 100.0, RESPONSE);
            assert!(!set.is_blocked(pos) && v.is_finite(), "{from} + {d} ended at {pos}");
            // Nothing crossed the zero-thickness wall at x = 2.
            assert_eq!(from.x < 2.0, pos.x < 2.0, "{from} + {d} crossed to {pos}");
            checked += 1;
        }
    }

    #[test]
    fn nearest_free_leaves_free_points_and_frees_blocked_ones() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        let free = Vec2::new(1.0, 1.0);
        assert_eq!(set.nearest_free(free), free);
        // Inside the thick block, nearer its left face.
        let q = set.nearest_free(Vec2::new(2.6, 0.75));
        assert!(!set.is_blocked(q) && (q.x - 2.5).abs() < 1e-3, "{q}");
        // Deep in the corner where two walls overlap.
        let q = set.nearest_free(Vec2::new(2.95, 0.95));
        assert!(!set.is_blocked(q) && (q - Vec2::new(2.95, 0.95)).length() < 0.2, "{q}");
        // On a zero-thickness wall, far outside, or NaN.
        for p in [Vec2::new(2.0, 1.0), Vec2::new(-100.0, 50.0), Vec2::NAN] {
            assert!(!set.is_blocked(set.nearest_free(p)), "{p}");
        }
    }
}
