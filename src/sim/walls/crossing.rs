//! The independent crossing check: whether a particle's path through a substep touched a wall.
//! It shares no code with the collision response: it keeps the walls as the scene gave them (not
//! the response's disjoint pieces and offset bands), finds them through its own bucket grid, and
//! tests each leg of the path with an exact segment-against-rectangle test. A response that keeps
//! particles a small offset off every surface never touches a wall, so any touch is a leak.

use crate::sim::geom::Aabb;
use glam::Vec2;

/// The most buckets along a side of the grid.
const MAX_SIDE: usize = 512;

/// The walls, bucketed by the cells of a uniform grid their rectangles overlap.
#[derive(Clone, Debug, Default)]
pub struct CrossingCheck {
    walls: Vec<Aabb>,
    origin: Vec2,
    cell: f32,
    side: (usize, usize),
    /// `start[c]..start[c + 1]` index `members` for cell `c`.
    start: Vec<u32>,
    members: Vec<u32>,
}

impl CrossingCheck {
    /// The check for `walls` in `domain`, bucketed in cells of about `cell` metres.
    pub fn new(domain: Aabb, walls: &[Aabb], cell: f32) -> Self {
        let size = domain.size().max(Vec2::splat(1e-6));
        let cell = cell.max(size.max_element() / MAX_SIDE as f32).max(1e-6);
        let side = ((size.x / cell) as usize + 1, (size.y / cell) as usize + 1);
        let mut check = Self { walls: walls.to_vec(), origin: domain.min, cell, side, ..Self::default() };
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); side.0 * side.1];
        for (w, r) in walls.iter().enumerate() {
            let ((x0, y0), (x1, y1)) = (check.bucket(r.min), check.bucket(r.max));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    lists[y * side.0 + x].push(w as u32);
                }
            }
        }
        check.start = std::iter::once(0)
            .chain(lists.iter().scan(0u32, |n, l| {
                *n += l.len() as u32;
                Some(*n)
            }))
            .collect();
        check.members = lists.concat();
        check
    }

    /// The bucket holding `p`, clamped to the grid (NaN lands in the first).
    fn bucket(&self, p: Vec2) -> (usize, usize) {
        let q = (p - self.origin) / self.cell;
        let clamp = |v: f32, n: usize| if v >= 0.0 { (v as usize).min(n - 1) } else { 0 };
        (clamp(q.x, self.side.0), clamp(q.y, self.side.1))
    }

    /// Whether any leg of the path through `points` (in order) touches a wall.
    pub fn path_crosses(&self, points: &[Vec2]) -> bool {
        points.windows(2).any(|leg| self.segment_crosses(leg[0], leg[1]))
    }

    /// Whether the segment from `a` to `b` touches a wall.
    pub fn segment_crosses(&self, a: Vec2, b: Vec2) -> bool {
        if self.walls.is_empty() {
            return false;
        }
        if !(a.is_finite() && b.is_finite()) {
            // A non-finite path is counted as non-finite, not here.
            return false;
        }
        let ((x0, y0), (x1, y1)) = (self.bucket(a.min(b)), self.bucket(a.max(b)));
        (y0..=y1).any(|y| {
            let (first, last) = (y * self.side.0 + x0, y * self.side.0 + x1);
            let cells = self.start[first] as usize..self.start[last + 1] as usize;
            self.members[cells].iter().any(|&w| segment_touches_rect(a, b, &self.walls[w as usize]))
        })
    }
}

/// Whether the closed segment `a`–`b` and the closed rectangle `r` share a point. Separating
/// axes: the two boxes' x and y extents, and the segment's own normal, on which the rectangle's
/// corners must all lie strictly to one side; the side test is done in f64, where the products
/// of f32 coordinate differences are exact for coordinates of like magnitude.
pub fn segment_touches_rect(a: Vec2, b: Vec2, r: &Aabb) -> bool {
    if a.x.max(b.x) < r.min.x || a.x.min(b.x) > r.max.x || a.y.max(b.y) < r.min.y || a.y.min(b.y) > r.max.y {
        return false;
    }
    if a == b {
        return r.contains(a);
    }
    let (ax, ay) = (f64::from(a.x), f64::from(a.y));
    let (dx, dy) = (f64::from(b.x) - ax, f64::from(b.y) - ay);
    let side = |x: f32, y: f32| {
        let s = dx * (f64::from(y) - ay) - dy * (f64::from(x) - ax);
        s.partial_cmp(&0.0).unwrap_or(std::cmp::Ordering::Equal)
    };
    let corners = [side(r.min.x, r.min.y), side(r.max.x, r.min.y), side(r.max.x, r.max.y), side(r.min.x, r.max.y)];
    !(corners.iter().all(|s| s.is_gt()) || corners.iter().all(|s| s.is_lt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Aabb {
        Aabb::from_corners(Vec2::new(x0, y0), Vec2::new(x1, y1))
    }

    #[test]
    fn touching_is_crossing_and_missing_by_a_hair_is_not() {
        let wall = rect(1.0, 0.0, 1.0, 1.0);
        let t = |a: (f32, f32), b: (f32, f32)| segment_touches_rect(a.into(), b.into(), &wall);
        assert!(t((0.5, 0.5), (1.5, 0.5)), "straight through");
        assert!(t((0.5, 0.5), (1.0, 0.5)), "ending on it");
        assert!(t((1.0, 0.2), (1.0, 0.2)), "resting on it");
        assert!(t((0.5, 1.5), (1.5, 0.5)), "through its top end");
        assert!(!t((0.5, 0.5), (0.99999, 0.5)), "stopping short");
        assert!(!t((0.5, 1.5), (1.5, 1.0001)), "passing over its end");
        assert!(!t((0.2, 0.2), (0.2, 0.2)));
        assert!(!segment_touches_rect(Vec2::new(0.0, 0.0), Vec2::new(2.0, 2.0), &rect(1.5, 0.0, 2.0, 0.4)));
        assert!(segment_touches_rect(Vec2::new(0.0, 0.0), Vec2::new(2.0, 2.0), &rect(1.5, 0.0, 2.0, 1.5)));
    }

    #[test]
    fn the_check_agrees_with_brute_force_on_random_segments() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let domain = rect(0.0, 0.0, 4.0, 3.0);
        let walls: Vec<Aabb> = (0..60)
            .map(|_| {
                let (x, y) = (rng.random_range(0.0..4.0f32), rng.random_range(0.0..3.0f32));
                let (w, h) = if rng.random_bool(0.5) { (0.0, rng.random_range(0.0..0.8)) } else { (0.3, 0.05) };
                rect(x, y, (x + w).min(4.0), (y + h).min(3.0))
            })
            .collect();
        let check = CrossingCheck::new(domain, &walls, 0.1);
        for _ in 0..20_000 {
            let a = Vec2::new(rng.random_range(-0.5..4.5), rng.random_range(-0.5..3.5));
            let b =
                a + Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * rng.random::<f32>().powi(3);
            let brute = walls.iter().any(|w| segment_touches_rect(a, b, w));
            assert_eq!(check.segment_crosses(a, b), brute, "{a} → {b}");
        }
    }
}
