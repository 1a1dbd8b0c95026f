//! Static axis-aligned walls and the domain box: a lookup grid that finds the walls near a point
//! (so no cost grows with the number of walls), the kernel share they hide ([`share`]), the
//! swept collision that keeps particles out of them ([`collide`]) and the independent check that
//! none got through ([`crossing`]). Overlapping walls count as their union ([`union`]).
//!
//! Walls sit on the geometry and the kernels alone: they take plain numbers (the spacing, the
//! support radius) and positions, and know nothing of the fluid or its settings.

pub mod collide;
pub mod crossing;
pub mod share;
pub mod union;

use super::geom::{Aabb, clamped_cell, fingerprint, sorted};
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

/// The walls and domain of a scene, with a grid that finds the walls near a point.
#[derive(Clone, Debug)]
pub struct WallSet {
    /// The walls as given, sorted.
    given: Vec<Aabb>,
    /// The same walls with overlapping clusters replaced by disjoint pieces of their union.
    walls: Vec<Aabb>,
    /// Each of `walls` grown by the offset: particles rest outside their open interiors.
    bands: Vec<Aabb>,
    /// The independent check that no path touched a wall.
    crossing: crossing::CrossingCheck,
    /// [`fingerprint`] of the domain and the walls as given.
    fingerprint: u64,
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
    /// metres off every surface. The walls are sorted, so the same set given in any order (a
    /// query over wall entities, say) gives the same sums to the last bit, and walls that overlap
    /// count as their union.
    pub fn new(domain: Aabb, walls: Vec<Aabb>, cell: f32, offset: f32) -> Self {
        let walls = sorted(walls);
        let size = domain.size().max(Vec2::splat(cell));
        let mut cell = cell.max(1e-6);
        while ((size.x / cell).ceil() + 1.0) * ((size.y / cell).ceil() + 1.0) > MAX_WALL_CELLS as f32 {
            cell *= 1.5;
        }
        let nx = (size.x / cell).ceil() as usize + 1;
        let ny = (size.y / cell).ceil() as usize + 1;
        let (pieces, _) = union::disjoint(&walls);
        let bands = pieces.iter().map(|w| w.inflate(offset)).collect();
        let mut set = Self {
            crossing: crossing::CrossingCheck::new(domain, &walls, cell),
            fingerprint: fingerprint(std::iter::once(&domain).chain(&walls)),
            given: walls,
            walls: pieces,
            bands,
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

    /// The walls and domain as a fluid of particle spacing `spacing` and support radius `h` (m)
    /// needs them: cells of h, particles kept half a spacing off every surface.
    pub fn for_fluid(domain: Aabb, walls: Vec<Aabb>, spacing: f32, h: f32) -> Self {
        Self::new(domain, walls, h, Self::default_offset(domain, spacing))
    }

    /// The particle offset used by `new` for particle spacing `dx` in a domain: half a spacing
    /// (and no less than many float ulps at the domain's largest coordinate). A particle stands
    /// for a dx × dx square of water, so its centre rests where a freshly filled block's first
    /// row does, dx/2 off the wall; a row pressed onto the wall line itself does not settle under
    /// PBF (`docs/measurements.md`).
    pub fn default_offset(domain: Aabb, dx: f32) -> f32 {
        let extent = domain.min.abs().max(domain.max.abs()).max_element();
        (0.5 * dx).max(64.0 * f32::EPSILON * extent)
    }

    /// The same walls laid out for a fluid of another spacing and support radius (m).
    pub fn relaid(&self, spacing: f32, h: f32) -> Self {
        Self::for_fluid(self.domain, self.given.clone(), spacing, h)
    }

    /// A hash of the domain and the walls as given: equal for the same walls in any order.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The walls as given (sorted), before overlapping ones were cut into disjoint pieces.
    pub fn given(&self) -> &[Aabb] {
        &self.given
    }

    /// The independent check that no path touched a wall.
    pub fn crossing(&self) -> &crossing::CrossingCheck {
        &self.crossing
    }

    /// Moves every position that lies where no particle may be (a wall just appeared on it) to
    /// the nearest free spot; returns how many moved. None is removed.
    pub fn relocate(&self, positions: &mut [Vec2]) -> usize {
        let mut moved = 0;
        for p in positions.iter_mut() {
            if self.is_blocked(*p) {
                *p = self.nearest_free(*p);
                moved += 1;
            }
        }
        moved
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

    /// Whether any wall, grown by the band particles keep off it, overlaps the closed `r`.
    pub fn overlaps(&self, r: Aabb) -> bool {
        let mut hit = false;
        self.for_walls_near(r, |w| hit |= self.bands[w].overlaps(&r));
        hit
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
    /// ([`share::rect_share`]) and summed over disjoint pieces, so the total is the share of the
    /// walls' union, continuous, and its gradient is exactly the push. The no-slip drag takes
    /// each wall as a flat one at its distance. Needs the wall grid's cell to be at least h (see
    /// [`WallSet::new`]).
    pub fn boundary_terms(&self, p: Vec2, kernels: &Kernels) -> BoundaryTerms {
        let h = kernels.h;
        let mut t = BoundaryTerms::default();
        let near_side = (p - self.domain.min).min_element() < h || (self.domain.max - p).min_element() < h;
        if near_side {
            let (inside, grad) = share::rect_share(kernels, p, self.domain.min, self.domain.max);
            t.share = 1.0 - inside;
            t.push = grad;
            for d in
                [p.x - self.domain.min.x, self.domain.max.x - p.x, p.y - self.domain.min.y, self.domain.max.y - p.y]
            {
                t.drag += share::wall_viscosity(kernels, d);
            }
        }
        self.for_walls_near(Aabb { min: p, max: p }, |w| {
            let r = &self.walls[w];
            let (share, grad) = share::rect_share(kernels, p, r.min, r.max);
            t.share += share;
            t.push -= grad;
            let d = (p - p.clamp(r.min, r.max)).length();
            t.drag += share::wall_viscosity(kernels, d);
        });
        t
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) const RESPONSE: WallResponse = WallResponse { restitution: 0.3, friction: 0.1 };

    pub(crate) fn domain() -> Aabb {
        Aabb::from_corners(Vec2::ZERO, Vec2::new(4.0, 3.0))
    }

    pub(crate) fn thin_walls() -> Vec<Aabb> {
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
