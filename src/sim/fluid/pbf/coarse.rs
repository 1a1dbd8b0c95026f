//! The coarse-grid correction. A Jacobi round moves a correction one neighbourhood further, so a
//! compression spread over the whole water (the weight of a deep column, a surge piling up)
//! outlives a few rounds: it was most of the density error `balanced` left. Once a substep,
//! after the first round, the particles' compression C is binned on cells of [`CELL`] h, the
//! Poisson equation ∇²φ = C is solved there by SOR (φ = 0 at the free surface, which lies
//! between a water cell and an air cell as their fill says, by the ghost-fluid rule; no flux
//! through the domain's sides and walls), and every particle moves by u = w ∇φ, which expands
//! the compressed water as a whole: δρ/ρ = −∇·u = −C. The rounds after it clean up what is
//! finer than a cell. Its pressure, −ρ₀ w φ / Δt², joins the corrections' virial.
//!
//! Inside, a cell's C is the signed mean of ρ/ρ₀ − 1, so water the correction left too thin is
//! drawn back together; at the surface only compression counts, as in the constraint. Cells a
//! wall crosses take no part, nor does water no path of water cells joins to air (sealed in, it
//! has no surface to hold φ to zero), so in a maze of narrow channels the correction does little.

use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::threads::{Exec, map_chunks2};
use crate::sim::geom::{Aabb, clamped_cell};
use crate::sim::walls::WallSet;
use glam::Vec2;

/// The cell size in h: four kernel supports, so a cell holds about sixty particles.
pub const CELL: f32 = 4.0;

/// SOR sweeps per solve, from zero. At the over-relaxation [`CoarseGrid::omega`] chooses, the
/// slowest error of water as deep as the dam break's column shrinks by over an order of
/// magnitude, and more sweeps move the results by less than the tests' bounds resolve
/// (`docs/measurements.md`).
const SWEEPS: usize = 20;

/// A cell holding at least this share of a full lattice's particles is water.
const FILL: f32 = 0.5;

/// The closest the surface is taken to a water cell's centre, as a share of the cell: keeps the
/// ghost-fluid weight 1/θ bounded.
const MIN_THETA: f32 = 0.1;

/// The most cells the grid may have; the cells grow beyond that.
const MAX_CELLS: usize = 1 << 16;

/// What a cell of the coarse grid is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Kind {
    /// Too few particles: φ = 0 lies between it and its water neighbours.
    #[default]
    Air,
    /// An unknown of the solve.
    Water,
    /// A wall crosses it, or its water has no path to air: no flux, no correction.
    Solid,
}

/// What the correction needs to know of the fluid.
#[derive(Clone, Copy, Debug)]
pub struct CoarseFluid {
    /// Support radius h (m): cells are [`CELL`] h.
    pub h: f32,
    /// A particle's share of area, m/ρ₀ (m²).
    pub volume: f32,
    /// ρ₀ (kg/m³).
    pub rest_density: f32,
    /// The correction's weight w (1).
    pub weight: f32,
    /// The longest move (m).
    pub cap: f32,
}

/// The coarse grid and the solve's buffers, kept between substeps.
#[derive(Clone, Debug, Default)]
pub struct CoarseGrid {
    origin: Vec2,
    /// Cell size (m).
    cell: f32,
    nx: usize,
    ny: usize,
    /// Particles per cell.
    count: Vec<f32>,
    /// Σ max(ρ/ρ₀ − 1, 0) per cell.
    compression: Vec<f32>,
    /// Σ (ρ/ρ₀ − 1) per cell.
    signed: Vec<f32>,
    kind: Vec<Kind>,
    /// Each cell's fill: particles over a full lattice's.
    fill: Vec<f32>,
    /// ∇²φ per cell (1: a compression).
    rhs: Vec<f32>,
    /// φ per cell (m²); air cells hold their ghost value.
    phi: Vec<f32>,
    /// The breadth-first search from the surface.
    queue: Vec<usize>,
    /// Each cell's distance from the surface in cells, for water the search reached.
    depth: Vec<u32>,
    /// SOR's over-relaxation for this solve.
    omega: f32,
    /// Per particle, in slot order: w φ where it stood (m²), for the pressure.
    pub(super) at: Vec<f32>,
}

impl CoarseGrid {
    /// Moves every particle by w ∇φ (at most `fluid.cap` metres) for the compression in
    /// `store.density`, over the domain of `walls` with cells of [`CELL`] h, the cells `walls`
    /// cross taking no part. Leaves w φ per particle in `at`, and returns the share of the
    /// particles it could move (those outside solid cells; 1 for none).
    pub fn correct(&mut self, exec: Exec, store: &mut ParticleStore, walls: &WallSet, fluid: &CoarseFluid) -> f32 {
        self.lay_out(walls.domain(), fluid.h);
        self.bin(store, fluid.rest_density);
        self.classify(walls, fluid.volume);
        self.solve();
        self.ghosts();
        self.apply(exec, store, fluid.weight, fluid.cap)
    }

    /// Cells of [`CELL`] h over `domain`, grown until there are at most [`MAX_CELLS`].
    fn lay_out(&mut self, domain: Aabb, h: f32) {
        let size = domain.size().max(Vec2::splat(1e-6));
        let mut cell = (CELL * h).max(1e-6);
        let cells = |c: f32| ((size.x / c).ceil().max(1.0), (size.y / c).ceil().max(1.0));
        while cells(cell).0 * cells(cell).1 > MAX_CELLS as f32 {
            cell *= 1.5;
        }
        let (nx, ny) = cells(cell);
        (self.origin, self.cell, self.nx, self.ny) = (domain.min, cell, nx as usize, ny as usize);
        let n = self.nx * self.ny;
        for v in
            [&mut self.count, &mut self.compression, &mut self.signed, &mut self.fill, &mut self.rhs, &mut self.phi]
        {
            v.clear();
            v.resize(n, 0.0);
        }
        self.kind.clear();
        self.kind.resize(n, Kind::Air);
    }

    /// The cell holding `p` (the nearest edge cell for points outside, and NaN).
    fn cell_of(&self, p: Vec2) -> usize {
        let (x, y) = clamped_cell(p, self.origin, 1.0 / self.cell, (self.nx, self.ny));
        y * self.nx + x
    }

    /// Each cell's particles and their compression.
    fn bin(&mut self, store: &ParticleStore, rest_density: f32) {
        for (&p, &rho) in store.pos.iter().zip(&store.density) {
            let e = rho / rest_density - 1.0;
            if !e.is_finite() {
                continue;
            }
            let k = self.cell_of(p);
            self.count[k] += 1.0;
            self.compression[k] += e.max(0.0);
            self.signed[k] += e;
        }
    }

    /// The in-domain neighbours of cell `k`, west, east, south, north.
    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> + use<> {
        let (nx, ny) = (self.nx, self.ny);
        let (x, y) = (k % nx, k / nx);
        [(x > 0, k.wrapping_sub(1)), (x + 1 < nx, k + 1), (y > 0, k.wrapping_sub(nx)), (y + 1 < ny, k + nx)]
            .into_iter()
            .filter_map(|(inside, j)| inside.then_some(j))
    }

    /// Water, air and solid cells, and the right-hand side of the solve.
    fn classify(&mut self, walls: &WallSet, volume: f32) {
        let full = (self.cell * self.cell / volume.max(1e-12)).max(1.0);
        for k in 0..self.kind.len() {
            self.fill[k] = self.count[k] / full;
            let (x, y) = ((k % self.nx) as f32, (k / self.nx) as f32);
            let min = self.origin + Vec2::new(x, y) * self.cell;
            let rect = Aabb { min, max: min + Vec2::splat(self.cell) };
            self.kind[k] = if walls.overlaps(rect) {
                Kind::Solid
            } else if self.fill[k] >= FILL {
                Kind::Water
            } else {
                Kind::Air
            };
        }
        // Water joined to air by a path of water cells keeps its place; the rest is sealed in.
        self.depth.clear();
        self.depth.resize(self.kind.len(), u32::MAX);
        self.queue.clear();
        for k in 0..self.kind.len() {
            if self.kind[k] == Kind::Water && self.neighbours(k).any(|j| self.kind[j] == Kind::Air) {
                self.depth[k] = 1;
                self.queue.push(k);
            }
        }
        let (mut next, mut deepest) = (0, 0);
        while let Some(&k) = self.queue.get(next) {
            next += 1;
            deepest = deepest.max(self.depth[k]);
            for j in self.neighbours(k) {
                if self.kind[j] == Kind::Water && self.depth[j] == u32::MAX {
                    self.depth[j] = self.depth[k] + 1;
                    self.queue.push(j);
                }
            }
        }
        self.omega = Self::omega(deepest);
        for k in 0..self.kind.len() {
            if self.kind[k] == Kind::Water && self.depth[k] == u32::MAX {
                self.kind[k] = Kind::Solid;
            }
        }
        for k in 0..self.kind.len() {
            if self.kind[k] != Kind::Water {
                continue;
            }
            let interior = self.neighbours(k).all(|j| self.kind[j] == Kind::Water);
            self.rhs[k] = if interior {
                self.signed[k] / self.count[k]
            } else {
                // Near the surface a cell's water is part air: only its compression counts,
                // spread over the whole cell.
                self.compression[k] / full
            };
        }
    }

    /// SOR's best over-relaxation for water `depth` cells deep under its surface: its slowest
    /// error is a quarter wave over the depth (zero at the surface, flat at the floor), which
    /// a Jacobi sweep shrinks by ρ = cos(π / 2(n + 1)), so ω = 2 / (1 + √(1 − ρ²)).
    fn omega(depth: u32) -> f32 {
        let rho = (std::f32::consts::PI / (2.0 * (depth as f32 + 1.0))).cos();
        2.0 / (1.0 + (1.0 - rho * rho).max(0.0).sqrt())
    }

    /// Where the surface lies between water cell `k` and air cell `j`, as a share of the way
    /// from `k`'s centre to `j`'s: the water's reach past `k`'s middle plus what `j` holds.
    fn theta(&self, k: usize, j: usize) -> f32 {
        (self.fill[k] - 0.5 + self.fill[j]).clamp(MIN_THETA, 1.0)
    }

    /// SOR sweeps for φ on the water cells, from zero.
    fn solve(&mut self) {
        let h2 = self.cell * self.cell;
        for _ in 0..SWEEPS {
            for k in 0..self.kind.len() {
                if self.kind[k] != Kind::Water {
                    continue;
                }
                let (mut sum, mut diag) = (0.0, 0.0);
                for j in self.neighbours(k) {
                    match self.kind[j] {
                        Kind::Water => {
                            sum += self.phi[j];
                            diag += 1.0;
                        }
                        // φ = 0 at the surface, θ of the way to the air cell's centre.
                        Kind::Air => diag += 1.0 / self.theta(k, j),
                        Kind::Solid => {}
                    }
                }
                // Every water cell left has an air or water neighbour, so diag > 0.
                if diag > 0.0 {
                    let new = (sum - self.rhs[k] * h2) / diag;
                    self.phi[k] += self.omega * (new - self.phi[k]);
                }
            }
        }
    }

    /// φ outside the water, so that its bilinear interpolant, which moves the particles, meets
    /// the boundary conditions: an air cell takes the mean of its water neighbours' ghost values
    /// (zero at the surface between them), then a solid cell the mean of its other neighbours'
    /// (no flux into it).
    fn ghosts(&mut self) {
        for pass in [Kind::Air, Kind::Solid] {
            for k in 0..self.kind.len() {
                if self.kind[k] != pass {
                    continue;
                }
                let (mut sum, mut n) = (0.0, 0.0);
                for j in self.neighbours(k) {
                    match (pass, self.kind[j]) {
                        (Kind::Air, Kind::Water) => {
                            let t = self.theta(j, k);
                            sum += self.phi[j] * (t - 1.0) / t;
                            n += 1.0;
                        }
                        (Kind::Solid, Kind::Water | Kind::Air) => {
                            sum += self.phi[j];
                            n += 1.0;
                        }
                        _ => {}
                    }
                }
                self.phi[k] = if n > 0.0 { sum / n } else { 0.0 };
            }
        }
    }

    /// Moves each particle by `weight` ∇φ interpolated between cell centres, at most `cap`
    /// metres, and records `weight` φ there; a particle in a solid cell stays. Returns the
    /// share of the particles outside solid cells (1 for none).
    fn apply(&mut self, exec: Exec, store: &mut ParticleStore, weight: f32, cap: f32) -> f32 {
        let mut at = std::mem::take(&mut self.at);
        at.clear();
        at.resize(store.len(), 0.0);
        let grid = &*self;
        let reached = map_chunks2(exec, &mut store.pos[..], &mut at[..], |_, pos, at| {
            let mut reached = 0usize;
            for (p, a) in pos.iter_mut().zip(at.iter_mut()) {
                if grid.kind[grid.cell_of(*p)] == Kind::Solid {
                    continue;
                }
                reached += 1;
                let (g, phi) = grid.interpolate(*p);
                let u = g * weight;
                if u.is_finite() && phi.is_finite() {
                    *p += u.clamp_length_max(cap);
                    *a = phi * weight;
                }
            }
            reached
        });
        self.at = at;
        let reached: usize = reached.into_iter().sum();
        if store.is_empty() { 1.0 } else { reached as f32 / store.len() as f32 }
    }

    /// φ at `p` and its gradient, of the bilinear interpolant between the four nearest cell
    /// centres: the move is the one the pressure read from the same φ makes. Between the
    /// domain's edge and the edge cells' centres the interpolant is extrapolated, so the water
    /// pressed against the floor lifts with the water above it.
    fn interpolate(&self, p: Vec2) -> (Vec2, f32) {
        let q = (p - self.origin) / self.cell - Vec2::splat(0.5);
        // The lower corner of the pair of centres along one axis, and the share past it.
        let pair = |q: f32, n: usize| {
            let x0 = q.floor().clamp(0.0, n.saturating_sub(2) as f32);
            (x0 as usize, if n > 1 { q - x0 } else { 0.0 })
        };
        let ((x0, fx), (y0, fy)) = (pair(q.x, self.nx), pair(q.y, self.ny));
        let (x1, y1) = ((x0 + 1).min(self.nx - 1), (y0 + 1).min(self.ny - 1));
        let f = |x: usize, y: usize| self.phi[y * self.nx + x];
        let (p00, p10, p01, p11) = (f(x0, y0), f(x1, y0), f(x0, y1), f(x1, y1));
        let gx = ((p10 - p00) * (1.0 - fy) + (p11 - p01) * fy) / self.cell;
        let gy = ((p01 - p00) * (1.0 - fx) + (p11 - p10) * fx) / self.cell;
        let phi = (p00 * (1.0 - fx) + p10 * fx) * (1.0 - fy) + (p01 * (1.0 - fx) + p11 * fx) * fy;
        (Vec2::new(gx, gy), phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO0: f32 = 1000.0;
    /// Spacing (m); h = 2 dx, so a cell of 4h is 8 × 8 particles.
    const DX: f32 = 0.0125;
    const H: f32 = 2.0 * DX;

    /// A 1 m square domain holding water on a lattice over `water`, each particle compressed
    /// by `c` (ρ = ρ₀ (1 + c)).
    fn lattice(water: Aabb, c: f32) -> ParticleStore {
        let mut store = ParticleStore::default();
        let (nx, ny) = ((water.size().x / DX).round() as usize, (water.size().y / DX).round() as usize);
        for j in 0..ny {
            for i in 0..nx {
                store.push(water.min + Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * DX, Vec2::ZERO);
            }
        }
        store.density.iter_mut().for_each(|r| *r = RHO0 * (1.0 + c));
        store
    }

    fn domain() -> Aabb {
        Aabb { min: Vec2::ZERO, max: Vec2::ONE }
    }

    /// The domain with `walls` in it, for this spacing.
    fn wall_set(walls: Vec<Aabb>) -> WallSet {
        WallSet::for_fluid(domain(), walls, DX, H)
    }

    /// The fluid of these tests, moves capped at `cap` (m).
    fn fluid(cap: f32) -> CoarseFluid {
        CoarseFluid { h: H, volume: DX * DX, rest_density: RHO0, weight: 1.0, cap }
    }

    /// One thread, portable lanes.
    fn single() -> Exec {
        Exec { threads: crate::sim::fluid::threads::Threads::Single, lanes: crate::sim::fluid::simd::Lanes::Portable }
    }

    /// Corrects `store` once (weight 1, no cap to speak of) among `walls` and returns each
    /// particle's move.
    fn moves(store: &mut ParticleStore, walls: Vec<Aabb>) -> Vec<Vec2> {
        let before = store.pos.clone();
        let mut grid = CoarseGrid::default();
        grid.correct(single(), store, &wall_set(walls), &fluid(10.0 * H));
        store.pos.iter().zip(&before).map(|(a, b)| *a - *b).collect()
    }

    #[test]
    fn uniform_compression_under_a_free_surface_lifts_the_water_by_c_times_height() {
        // ∇²φ = c with φ = 0 at the surface y = d and no flux at the floor: φ = c (y² − d²) / 2,
        // whose gradient (0, c y) undoes the compression. The move is the gradient of φ's
        // interpolant between cell centres, so between centres y₀ and y₁ it is c (y₀ + y₁) / 2.
        let (c, depth) = (0.01, 0.5);
        let mut store = lattice(Aabb { min: Vec2::ZERO, max: Vec2::new(1.0, depth) }, c);
        let moved = moves(&mut store, vec![]);
        let cell = CELL * H;
        let mut checked = 0;
        for (p, u) in store.pos.iter().zip(&moved) {
            let y = p.y - u.y;
            assert!(u.x.abs() < 0.02 * c * depth, "{u} at {p}");
            let below = ((y / cell - 0.5).floor() + 0.5) * cell;
            if (cell..depth - cell).contains(&y) {
                let exact = c * (below + 0.5 * cell);
                assert!((u.y / exact - 1.0).abs() < 0.05, "lift {} against {exact} at y = {y}", u.y);
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked}");
    }

    #[test]
    fn water_at_rest_density_does_not_move() {
        let mut store = lattice(Aabb { min: Vec2::ZERO, max: Vec2::new(1.0, 0.5) }, 0.0);
        assert!(moves(&mut store, vec![]).iter().all(|u| *u == Vec2::ZERO));
    }

    #[test]
    fn water_with_no_surface_and_water_walls_cross_do_not_move() {
        // Filling the whole domain, the water has no surface to hold φ to zero: it is sealed.
        let mut full = lattice(domain(), 0.01);
        assert!(moves(&mut full, vec![]).iter().all(|u| *u == Vec2::ZERO));
        // A wall across a tank: the cells it crosses take no part, so their particles stay.
        let wall = Aabb { min: Vec2::new(0.49, 0.0), max: Vec2::new(0.51, 0.3) };
        let mut tank = lattice(Aabb { min: Vec2::ZERO, max: Vec2::new(1.0, 0.5) }, 0.01);
        let moved = moves(&mut tank, vec![wall]);
        let near = wall.inflate(0.5 * DX);
        for (p, u) in tank.pos.iter().zip(&moved) {
            if (p.x - 0.5).abs() < 0.02 && p.y < 0.25 {
                assert_eq!(*u, Vec2::ZERO, "{p} in the wall's cells moved");
            }
            assert!(!near.contains(*p) || *u == Vec2::ZERO, "{p} moved into the wall");
        }
        assert!(moved.iter().any(|u| u.y > 0.0), "the rest of the tank lifts");
    }

    #[test]
    fn a_non_finite_density_is_left_out_and_every_move_stays_finite_and_capped() {
        let mut store = lattice(Aabb { min: Vec2::ZERO, max: Vec2::new(1.0, 0.5) }, 0.5);
        store.density[7] = f32::NAN;
        store.density[8] = f32::INFINITY;
        let before = store.pos.clone();
        let mut grid = CoarseGrid::default();
        let cap = 0.25 * H;
        grid.correct(single(), &mut store, &wall_set(vec![]), &fluid(cap));
        for (a, b) in store.pos.iter().zip(&before) {
            assert!(a.is_finite() && (*a - *b).length() <= cap * 1.0001, "{b} -> {a}");
        }
        assert!(grid.at.iter().all(|phi| phi.is_finite()));
    }
}
