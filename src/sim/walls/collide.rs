//! Swept collision. Free space is the domain shrunk by a small offset, less each wall grown by the
//! same offset (its band); a particle always rests in free space. Its motion over a substep is
//! swept against the open interior of every band near it and the domain's edge: it stops exactly
//! on the first face it meets, the rest of the motion keeps only its part along that face, and
//! that part is swept again, up to [`MAX_CONTACTS`] times, after which the particle stays where
//! it is. A zero-thickness wall lies strictly inside its band, so a path that never enters a band
//! never touches the wall, from either side and at any speed; corners and junctions, where bands
//! overlap, are faces of one band or another like any other.

use super::{WallResponse, WallSet};
use crate::sim::geom::Aabb;
use glam::Vec2;

/// Contacts one substep's motion may make before the rest of it is dropped (a corner takes two).
pub const MAX_CONTACTS: usize = 8;

/// A particle's path through one substep: where it started, every contact, where it stopped.
#[derive(Clone, Copy, Debug)]
pub struct Path {
    points: [Vec2; MAX_CONTACTS + 2],
    len: usize,
}

impl Path {
    fn new(start: Vec2) -> Self {
        let mut points = [start; MAX_CONTACTS + 2];
        points[0] = start;
        Self { points, len: 1 }
    }

    fn push(&mut self, p: Vec2) {
        if self.len < self.points.len() {
            self.points[self.len] = p;
            self.len += 1;
        }
    }

    /// The points in order, start first.
    pub fn points(&self) -> &[Vec2] {
        &self.points[..self.len]
    }
}

/// Where a sweep first meets a face: the fraction of the motion, the axis of the face and the
/// face's coordinate on it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Contact {
    t: f32,
    axis: usize,
    face: f32,
}

impl Contact {
    /// The earlier of two contacts.
    fn earliest(a: Option<Self>, b: Option<Self>) -> Option<Self> {
        match (a, b) {
            (Some(a), Some(b)) => Some(if b.t < a.t { b } else { a }),
            (a, None) => a,
            (None, b) => b,
        }
    }
}

impl WallSet {
    /// Whether a particle may rest at `p`: finite, inside the shrunken domain, and outside the
    /// open interior of every wall's band.
    pub fn is_free(&self, p: Vec2) -> bool {
        if !(p.is_finite() && self.inner.contains(p)) {
            return false;
        }
        let mut free = true;
        self.for_walls_near(Aabb { min: p, max: p }, |w| free &= !in_open(&self.bands[w], p));
        free
    }

    /// Moves a particle from `from` to `to` (its free flight this substep) as the walls allow and
    /// returns its final position and velocity. The result is free (see [`Self::is_free`]).
    pub fn collide(&self, from: Vec2, to: Vec2, vel: Vec2, response: WallResponse) -> (Vec2, Vec2) {
        self.collide_path(from, to, vel, response).0
    }

    /// [`Self::collide`], and the path the particle took.
    pub fn collide_path(&self, from: Vec2, to: Vec2, vel: Vec2, response: WallResponse) -> ((Vec2, Vec2), Path) {
        let mut path = Path::new(from);
        // Most particles are nowhere near a wall: no band registered along the path and both ends
        // inside the shrunken domain leave nothing to test.
        let span = Aabb::from_corners(from, to);
        if span.min.cmpge(self.inner.min).all() && span.max.cmple(self.inner.max).all() && !self.any_walls_near(span) {
            path.push(to);
            return ((to, vel), path);
        }
        let mut pos = from;
        let mut vel = vel;
        if !self.is_free(pos) {
            // Only where something placed a particle within the offset of a wall (or on one).
            pos = self.free_start(pos, vel);
            path.push(pos);
        }
        let mut rest = to - pos;
        if !rest.is_finite() {
            return ((pos, Vec2::ZERO), path);
        }
        for _ in 0..MAX_CONTACTS {
            let Some(c) = self.first_contact(pos, rest) else {
                let end = pos + rest;
                // Rounding can leave the end a hair inside a band; then it stays where it was.
                if self.is_free(end) {
                    pos = end;
                    path.push(pos);
                }
                return ((pos, vel), path);
            };
            let mut at = pos + rest * c.t;
            at[c.axis] = c.face;
            if !self.is_free(at) {
                // A contact rounding put inside another band: stop at the last free point.
                return ((pos, vel), path);
            }
            pos = at;
            path.push(pos);
            let inward = rest[c.axis].signum();
            if vel[c.axis] * inward > 0.0 {
                let other = 1 - c.axis;
                let vt = vel[other] * (1.0 - response.friction);
                vel[c.axis] = -vel[c.axis] * response.restitution;
                vel[other] = vt;
            }
            // The rest of the motion keeps only its part along the face.
            rest *= 1.0 - c.t;
            rest[c.axis] = 0.0;
        }
        ((pos, vel), path)
    }

    /// The first face the segment `p + t d`, t ∈ [0, 1], meets: entering the open interior of a
    /// band, or leaving the shrunken domain.
    fn first_contact(&self, p: Vec2, d: Vec2) -> Option<Contact> {
        let mut best = None;
        let end = p + d;
        self.for_walls_near(Aabb::from_corners(p, end), |w| {
            best = Contact::earliest(best, entry(&self.bands[w], p, d));
        });
        for axis in 0..2 {
            let (lo, hi) = (self.inner.min[axis], self.inner.max[axis]);
            let face = if d[axis] < 0.0 && end[axis] < lo {
                lo
            } else if d[axis] > 0.0 && end[axis] > hi {
                hi
            } else {
                continue;
            };
            let t = ((face - p[axis]) / d[axis]).clamp(0.0, 1.0);
            best = Contact::earliest(best, Some(Contact { t, axis, face }));
        }
        best
    }

    /// A free place for a particle found at `p`, which is not free. Within the offset of a wall it
    /// is moved out to the band's face on its own side; exactly on a zero-thickness wall, on the
    /// side its velocity `vel` says it came from; anywhere else (inside a thick wall, outside the
    /// domain) to the nearest free spot.
    fn free_start(&self, p: Vec2, vel: Vec2) -> Vec2 {
        let mut q = p.clamp(self.inner.min, self.inner.max);
        for _ in 0..4 {
            if self.is_free(q) {
                return q;
            }
            let mut moved = false;
            self.for_walls_near(Aabb { min: q, max: q }, |w| {
                let (wall, band) = (&self.walls[w], &self.bands[w]);
                if moved || !in_open(band, q) {
                    return;
                }
                // On each axis, the band face on q's side of the wall (None where q is within the
                // wall's extent on that axis, unless the wall is a line through q).
                let face = |axis: usize| {
                    if q[axis] < wall.min[axis] {
                        Some(band.min[axis])
                    } else if q[axis] > wall.max[axis] {
                        Some(band.max[axis])
                    } else if wall.min[axis] == wall.max[axis] {
                        Some(if vel[axis] > 0.0 { band.min[axis] } else { band.max[axis] })
                    } else {
                        None
                    }
                };
                let best = (0..2)
                    .filter_map(|axis| face(axis).map(|f| (axis, f, (f - q[axis]).abs())))
                    .min_by(|a, b| a.2.total_cmp(&b.2));
                if let Some((axis, f, _)) = best {
                    q[axis] = f;
                    moved = true;
                }
            });
            if !moved {
                break;
            }
        }
        if self.is_free(q) { q } else { self.nearest_free(p) }
    }

    /// The free position nearest to `p` (p itself when free): on an edge of a band, at a crossing
    /// of two, or on the shrunken domain's boundary. Used when a wall appears on top of a particle.
    pub fn nearest_free(&self, p: Vec2) -> Vec2 {
        let p = if p.is_finite() { p } else { self.domain.center() };
        let p = p.clamp(self.inner.min, self.inner.max);
        if self.is_free(p) {
            return p;
        }
        let mut radius = self.offset.max(1e-6) + 1.0 / self.inv_cell;
        let diag = self.domain.size().length();
        loop {
            let window = Aabb { min: p - Vec2::splat(radius), max: p + Vec2::splat(radius) };
            let mut near: Vec<Aabb> = Vec::new();
            self.for_walls_near(window, |w| {
                // A margin past the band, so the candidates are outside it, not on its face.
                let r = self.walls[w].inflate(self.offset * 1.5);
                if r.overlaps(&window) && !near.contains(&r) {
                    near.push(r);
                }
            });
            let mut best: Option<(f32, Vec2)> = None;
            let mut consider = |q: Vec2| {
                let d = (q - p).length_squared();
                if d <= radius * radius && best.is_none_or(|(bd, _)| d < bd) && self.is_free(q) {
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

/// Whether `p` is in the open interior of `r`.
#[inline]
fn in_open(r: &Aabb, p: Vec2) -> bool {
    p.x > r.min.x && p.x < r.max.x && p.y > r.min.y && p.y < r.max.y
}

/// Where the segment `p + t d`, t ∈ [0, 1], enters the open interior of `r` through a face:
/// slabs on open intervals, so a segment that only touches the boundary (sliding along a face,
/// grazing a corner) enters nothing. A segment already inside (by rounding) enters at t = 0
/// through the face it is nearest to leaving by.
fn entry(r: &Aabb, p: Vec2, d: Vec2) -> Option<Contact> {
    let (mut enter, mut exit) = (f32::NEG_INFINITY, f32::INFINITY);
    let mut contact = None;
    for axis in 0..2 {
        let (lo, hi) = (r.min[axis], r.max[axis]);
        if d[axis] == 0.0 {
            if p[axis] <= lo || p[axis] >= hi {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[axis];
        let (t0, t1) = ((lo - p[axis]) * inv, (hi - p[axis]) * inv);
        let (near, far, face) = if d[axis] > 0.0 { (t0, t1, lo) } else { (t1, t0, hi) };
        if near > enter {
            enter = near;
            contact = Some(Contact { t: near.max(0.0), axis, face });
        }
        exit = exit.min(far);
    }
    if enter < exit && exit > 0.0 && enter <= 1.0 { contact } else { None }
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
        assert!(set.is_free(pos) && pos.x >= 0.0 && pos.y >= 0.0, "{pos}");
    }

    #[test]
    fn random_segments_never_end_inside_a_wall_nor_cross_the_thin_one() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut checked = 0;
        while checked < 20_000 {
            let from = Vec2::new(rng.random_range(0.0..4.0), rng.random_range(0.0..3.0));
            if !set.is_free(from) {
                continue;
            }
            let d = Vec2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0))
                * rng.random_range(0.0f32..1.0).powi(3);
            let ((pos, v), path) = set.collide_path(from, from + d, d * 100.0, RESPONSE);
            assert!(set.is_free(pos) && v.is_finite(), "{from} + {d} ended at {pos}");
            assert!(!set.crossing().path_crosses(path.points()), "{from} + {d}: {:?}", path.points());
            // Nothing crossed the zero-thickness wall at x = 2.
            assert_eq!(from.x < 2.0, pos.x < 2.0, "{from} + {d} crossed to {pos}");
            checked += 1;
        }
    }

    #[test]
    fn a_particle_on_a_thin_wall_keeps_the_side_it_came_from() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        for (vx, left) in [(3.0f32, true), (-3.0, false)] {
            let on = Vec2::new(2.0, 1.2);
            let (pos, _) = set.collide(on, on + Vec2::new(vx * 0.01, 0.0), Vec2::new(vx, 0.0), RESPONSE);
            assert_eq!(pos.x < 2.0, left, "moving at {vx} m/s from the wall ended at {pos}");
            assert!(set.is_free(pos));
        }
    }

    #[test]
    fn nearest_free_leaves_free_points_and_frees_blocked_ones() {
        let set = WallSet::new(domain(), thin_walls(), 0.1, 1e-4);
        let free = Vec2::new(1.0, 1.0);
        assert_eq!(set.nearest_free(free), free);
        // Inside the thick block, nearer its left face.
        let q = set.nearest_free(Vec2::new(2.6, 0.75));
        assert!(set.is_free(q) && (q.x - 2.5).abs() < 1e-3, "{q}");
        // Deep in the corner where two walls overlap.
        let q = set.nearest_free(Vec2::new(2.95, 0.95));
        assert!(set.is_free(q) && (q - Vec2::new(2.95, 0.95)).length() < 0.2, "{q}");
        // On a zero-thickness wall, far outside, or NaN.
        for p in [Vec2::new(2.0, 1.0), Vec2::new(-100.0, 50.0), Vec2::NAN] {
            assert!(set.is_free(set.nearest_free(p)), "{p}");
        }
    }
}
