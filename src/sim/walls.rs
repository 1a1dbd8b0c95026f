//! Static axis-aligned walls, the domain box, and swept particle collision against them.
//!
//! Maze walls are thin, so projecting particles out is not enough: each particle's path segment
//! from its old to its new position is swept against the walls near it (found through a
//! wall-lookup grid, so the cost does not grow with the number of walls), and the particle is
//! stopped on the first surface it meets, a small offset outside, then slides along it with the
//! rest of its motion. No speed carries a particle through a wall, even one of zero thickness.

use super::geom::Aabb;
use super::grid::clamped_cell;
use super::kernels::Kernels;
use glam::Vec2;

/// How a particle's velocity responds to a wall hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallResponse {
    /// Fraction of the normal speed kept, reversed (0 = no bounce, 1 = elastic).
    pub restitution: f32,
    /// Fraction of the tangential speed removed per hit (0 = free slip, 1 = no slip).
    pub friction: f32,
}

/// What the walls near a particle add to its kernel sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoundaryTerms {
    /// The share of the kernel the walls and the outside hide, lent as density ρ₀ × share (1).
    pub share: f32,
    /// −∇share: pointing away from the walls (1/m).
    pub push: Vec2,
    /// Σ Λ(d): the viscosity Laplacian over the walls, for the no-slip drag (1/m²).
    pub drag: f32,
}

/// Sweeps a segment can take before the rest of its motion is dropped (corners need two).
const MAX_BOUNCES: usize = 4;

/// The walls and domain of a scene, with a grid that finds the walls near a point.
#[derive(Clone, Debug)]
pub struct WallSet {
    walls: Vec<Aabb>,
    domain: Aabb,
    /// The domain shrunk by the offset: where a free particle may be.
    inner: Aabb,
    offset: f32,
    origin: Vec2,
    inv_cell: f32,
    nx: usize,
    ny: usize,
    /// `cell_start[c]..cell_start[c + 1]` index `cell_walls` for cell `c`.
    cell_start: Vec<u32>,
    cell_walls: Vec<u32>,
}

/// The most cells the wall grid may have; the cell grows beyond that.
const MAX_WALL_CELLS: usize = 1 << 20;

impl WallSet {
    /// Walls inside `domain`, looked up through cells of about `cell` metres (pass the kernel
    /// support h: each cell then lists every wall within h of it); particles are kept `offset`
    /// metres off every surface.
    pub fn new(domain: Aabb, walls: Vec<Aabb>, cell: f32, offset: f32) -> Self {
        let size = domain.size().max(Vec2::splat(cell));
        let mut cell = cell.max(1e-6);
        while ((size.x / cell).ceil() + 1.0) * ((size.y / cell).ceil() + 1.0) > MAX_WALL_CELLS as f32 {
            cell *= 1.5;
        }
        let nx = (size.x / cell).ceil() as usize + 1;
        let ny = (size.y / cell).ceil() as usize + 1;
        let mut set = Self {
            walls,
            domain,
            inner: Aabb { min: domain.min + Vec2::splat(offset), max: domain.max - Vec2::splat(offset) },
            offset,
            origin: domain.min,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            cell_start: vec![0; nx * ny + 1],
            cell_walls: Vec::new(),
        };
        set.build_grid();
        set
    }

    /// The particle offset used by `new` for particle spacing `dx` in a domain: small against the
    /// spacing, yet many float ulps at the domain's largest coordinate.
    pub fn default_offset(domain: Aabb, dx: f32) -> f32 {
        let extent = domain.min.abs().max(domain.max.abs()).max_element();
        (1e-3 * dx).max(64.0 * f32::EPSILON * extent)
    }

    /// Counting sort of walls into the cells their rectangles, grown by a cell, touch: so the
    /// cell of any point lists every wall within a cell size of it.
    fn build_grid(&mut self) {
        let reach = self.offset.max(1.0 / self.inv_cell);
        let ranges: Vec<_> = self.walls.iter().map(|w| self.cell_range(w.inflate(reach))).collect();
        self.cell_start.fill(0);
        for &(x0, x1, y0, y1) in &ranges {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    self.cell_start[y * self.nx + x + 1] += 1;
                }
            }
        }
        for c in 1..self.cell_start.len() {
            self.cell_start[c] += self.cell_start[c - 1];
        }
        let mut cursor = self.cell_start.clone();
        self.cell_walls = vec![0; *self.cell_start.last().unwrap_or(&0) as usize];
        for (w, &(x0, x1, y0, y1)) in ranges.iter().enumerate() {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let c = y * self.nx + x;
                    self.cell_walls[cursor[c] as usize] = w as u32;
                    cursor[c] += 1;
                }
            }
        }
    }

    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        clamped_cell(p, self.origin, self.inv_cell, (self.nx, self.ny))
    }

    /// Inclusive cell range (x0, x1, y0, y1) a rectangle touches, clamped to the grid.
    fn cell_range(&self, r: Aabb) -> (usize, usize, usize, usize) {
        let (x0, y0) = self.cell_of(r.min);
        let (x1, y1) = self.cell_of(r.max);
        (x0, x1, y0, y1)
    }

    /// Calls `f` with the index of every wall registered in a cell `r` touches (a wall may come
    /// more than once).
    fn for_walls_near(&self, r: Aabb, mut f: impl FnMut(usize)) {
        let (x0, x1, y0, y1) = self.cell_range(r);
        for y in y0..=y1 {
            let row = y * self.nx;
            let cells = self.cell_start[row + x0] as usize..self.cell_start[row + x1 + 1] as usize;
            for &w in &self.cell_walls[cells] {
                f(w as usize);
            }
        }
    }

    /// Whether any wall is registered in the cells `r` touches.
    fn any_walls_near(&self, r: Aabb) -> bool {
        let (x0, x1, y0, y1) = self.cell_range(r);
        (y0..=y1).any(|y| self.cell_start[y * self.nx + x0] != self.cell_start[y * self.nx + x1 + 1])
    }

    /// The domain box.
    pub fn domain(&self) -> Aabb {
        self.domain
    }

    /// Whether `p` is where no particle may be: inside a wall (its closed rectangle), outside the
    /// domain, or not finite.
    pub fn is_blocked(&self, p: Vec2) -> bool {
        if !p.is_finite() || !self.domain.contains(p) {
            return true;
        }
        let mut blocked = false;
        self.for_walls_near(Aabb { min: p, max: p }, |w| blocked |= self.walls[w].contains(p));
        blocked
    }

    /// The boundary's part of particle `p`'s kernel sums: the kernel share lying outside the
    /// domain or inside a wall, each taken as fluid at rest. Shares are exact per rectangle
    /// ([`Kernels::rect_share`]), so the total is continuous and its gradient is exactly the
    /// push; walls are assumed not to overlap (overlaps would count twice; the maze lays its
    /// walls out disjoint). The no-slip drag takes each wall as a flat one at its distance.
    /// Needs the wall grid's cell to be at least h (see [`WallSet::new`]).
    pub fn boundary_terms(&self, p: Vec2, kernels: &Kernels) -> BoundaryTerms {
        let h = kernels.h;
        let mut t = BoundaryTerms::default();
        let near_side = (p - self.domain.min).min_element() < h || (self.domain.max - p).min_element() < h;
        if near_side {
            let (inside, grad) = kernels.rect_share(p, self.domain.min, self.domain.max);
            t.share = 1.0 - inside;
            t.push = grad;
            for d in
                [p.x - self.domain.min.x, self.domain.max.x - p.x, p.y - self.domain.min.y, self.domain.max.y - p.y]
            {
                t.drag += kernels.wall_viscosity(d);
            }
        }
        self.for_walls_near(Aabb { min: p, max: p }, |w| {
            let r = &self.walls[w];
            let (share, grad) = kernels.rect_share(p, r.min, r.max);
            t.share += share;
            t.push -= grad;
            let d = (p - p.clamp(r.min, r.max)).length();
            t.drag += kernels.wall_viscosity(d);
        });
        t
    }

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
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const RESPONSE: WallResponse = WallResponse { restitution: 0.3, friction: 0.1 };

    fn domain() -> Aabb {
        Aabb::from_corners(Vec2::ZERO, Vec2::new(4.0, 3.0))
    }

    fn thin_walls() -> Vec<Aabb> {
        vec![
            // A zero-thickness vertical wall at x = 2.
            Aabb::from_corners(Vec2::new(2.0, 0.0), Vec2::new(2.0, 3.0)),
            // A zero-thickness horizontal shelf.
            Aabb::from_corners(Vec2::new(0.0, 1.5), Vec2::new(1.0, 1.5)),
            // A thick block and one overlapping it at a corner, as maze walls meet.
            Aabb::from_corners(Vec2::new(2.5, 0.5), Vec2::new(3.0, 1.0)),
            Aabb::from_corners(Vec2::new(2.9, 0.9), Vec2::new(3.5, 1.1)),
        ]
    }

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

    #[test]
    fn a_wall_in_pieces_lends_what_the_whole_wall_does() {
        // A maze joint laid out disjoint: a border, and a post that stops where the border begins.
        let k = Kernels::new(0.05);
        let border = Aabb::from_corners(Vec2::new(0.0, 1.0), Vec2::new(2.0, 1.05));
        let post = Aabb::from_corners(Vec2::new(0.95, 0.5), Vec2::new(1.0, 1.0));
        let left = Aabb::from_corners(Vec2::new(0.0, 1.0), Vec2::new(0.97, 1.05));
        let right = Aabb::from_corners(Vec2::new(0.97, 1.0), Vec2::new(2.0, 1.05));
        let whole = WallSet::new(domain(), vec![border, post], 0.05, 1e-5);
        let split = WallSet::new(domain(), vec![left, right, post], 0.05, 1e-5);
        for p in [Vec2::new(0.949, 1.062), Vec2::new(0.96, 1.08), Vec2::new(0.9, 0.98), Vec2::new(1.02, 0.9)] {
            let (a, b) = (whole.boundary_terms(p, &k), split.boundary_terms(p, &k));
            assert!((a.share - b.share).abs() < 1e-4, "{p}: whole {} vs split {}", a.share, b.share);
            assert!((a.push - b.push).length() < 1e-2 / k.h, "{p}: push {} vs {}", a.push, b.push);
        }
        // In the inner corner under the border beside the post, three quarters would be a flat
        // 270°: the share is between one flat wall and three quarters.
        let corner = whole.boundary_terms(Vec2::new(0.949 - 1e-4, 1.0 - 1e-4), &k).share;
        assert!(corner > 0.7 && corner < 0.76, "{corner}");
    }

    #[test]
    fn the_share_is_continuous_along_a_path_past_corners() {
        // Walk past a free wall end: no jump between the face and corner regions.
        let k = Kernels::new(0.05);
        let stub = Aabb::from_corners(Vec2::new(1.0, 0.5), Vec2::new(1.05, 1.0));
        let set = WallSet::new(domain(), vec![stub], 0.05, 1e-5);
        let mut last = set.boundary_terms(Vec2::new(0.98, 0.9), &k).share;
        for i in 1..=400 {
            let p = Vec2::new(0.98, 0.9 + i as f32 * 0.0005);
            let s = set.boundary_terms(p, &k).share;
            assert!((s - last).abs() < 0.01, "jump at {p}: {last} → {s}");
            last = s;
        }
    }

    #[test]
    fn lookup_cost_does_not_depend_on_distant_walls() {
        // A wall far away must not be visited from here: count candidate walls near a point.
        let mut walls = thin_walls();
        walls.extend((0..1000).map(|k| {
            let x = 0.1 + (k % 40) as f32 * 0.05;
            let y = 2.5 + (k / 40) as f32 * 0.01;
            Aabb::from_corners(Vec2::new(x, y), Vec2::new(x + 0.01, y + 0.001))
        }));
        let set = WallSet::new(domain(), walls, 0.1, 1e-4);
        let mut visited = 0;
        set.for_walls_near(Aabb { min: Vec2::splat(0.5), max: Vec2::splat(0.5) }, |_| visited += 1);
        assert!(visited <= 2, "visited {visited} walls");
    }
}
