//! Walls hold at every geometry: random wall layouts snapped to a grid, so corners, T-junctions,
//! closed boxes, duplicates and walls along the domain's edge meet exactly, with water thrown at
//! up to 1000 m/s. The regions a layout closes off are found independently, by a flood fill over
//! the grid's cells; no particle may ever leave the region it started in, and the independent
//! crossing check must never see a path touch a wall.
//!
//! `cargo test --test walls -- --ignored` runs the same generator twenty times longer (the soak).

use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, Preset, SolverKind};
use mazeflow::sim::settings::Choice;
use mazeflow::sim::walls::{WallResponse, WallSet};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Grid step (m): walls run along grid lines or fill whole grid cells.
const G: f32 = 0.1;

/// A random layout: `n` × `n` grid cells, the walls, and the region of every cell (`None`
/// inside a solid block).
struct Layout {
    n: usize,
    domain: Aabb,
    walls: Vec<Aabb>,
    /// Vertical wall on the left edge of cell (i, j), i in 0..=n.
    v_edge: Vec<bool>,
    /// Horizontal wall on the bottom edge of cell (i, j), j in 0..=n.
    h_edge: Vec<bool>,
    region: Vec<Option<usize>>,
}

impl Layout {
    fn random(rng: &mut ChaCha8Rng) -> Self {
        let n = rng.random_range(4..=12usize);
        let domain = Aabb { min: Vec2::ZERO, max: Vec2::splat(n as f32 * G) };
        let at = |i: usize, j: usize| Vec2::new(i as f32 * G, j as f32 * G);
        let mut walls = Vec::new();
        let mut solid = vec![false; n * n];
        let mut v_edge = vec![false; (n + 1) * n];
        let mut h_edge = vec![false; n * (n + 1)];
        let mut vertical = |walls: &mut Vec<Aabb>, i: usize, j0: usize, j1: usize| {
            walls.push(Aabb { min: at(i, j0), max: at(i, j1) });
            for j in j0..j1 {
                v_edge[j * (n + 1) + i] = true;
            }
        };
        let mut horizontal = |walls: &mut Vec<Aabb>, j: usize, i0: usize, i1: usize| {
            walls.push(Aabb { min: at(i0, j), max: at(i1, j) });
            for i in i0..i1 {
                h_edge[j * n + i] = true;
            }
        };
        for _ in 0..rng.random_range(1..=10) {
            match rng.random_range(0..10) {
                // A line of zero thickness from grid point to grid point (edges included).
                0..=4 => {
                    let (a, b) = (rng.random_range(0..=n), rng.random_range(0..n));
                    let len = rng.random_range(1..=n - b);
                    if rng.random_bool(0.5) {
                        vertical(&mut walls, a, b, b + len);
                    } else {
                        horizontal(&mut walls, a, b, b + len);
                    }
                }
                // A solid block of whole cells.
                5..=6 => {
                    let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
                    let (w, h) = (rng.random_range(1..=(n - i).min(3)), rng.random_range(1..=(n - j).min(3)));
                    walls.push(Aabb { min: at(i, j), max: at(i + w, j + h) });
                    for y in j..j + h {
                        for x in i..i + w {
                            solid[y * n + x] = true;
                        }
                    }
                }
                // A closed box of four lines meeting at their corners.
                7..=8 => {
                    let (i, j) = (rng.random_range(0..n - 1), rng.random_range(0..n - 1));
                    let (w, h) = (rng.random_range(1..=n - i), rng.random_range(1..=n - j));
                    vertical(&mut walls, i, j, j + h);
                    vertical(&mut walls, i + w, j, j + h);
                    horizontal(&mut walls, j, i, i + w);
                    horizontal(&mut walls, j + h, i, i + w);
                }
                // A duplicate of a wall already there.
                _ => {
                    if let Some(&w) = walls.get(rng.random_range(0..walls.len().max(1))) {
                        walls.push(w);
                    }
                }
            }
        }
        let mut layout = Layout { n, domain, walls, v_edge, h_edge, region: vec![None; n * n] };
        layout.flood(&solid);
        layout
    }

    /// Labels every open cell with its region: cells joined across every edge no wall covers.
    fn flood(&mut self, solid: &[bool]) {
        let n = self.n;
        let mut next = 0;
        for start in 0..n * n {
            if solid[start] || self.region[start].is_some() {
                continue;
            }
            let mut stack = vec![start];
            self.region[start] = Some(next);
            while let Some(c) = stack.pop() {
                let (i, j) = (c % n, c / n);
                let mut go = |d: usize, open: bool, stack: &mut Vec<usize>| {
                    if open && !solid[d] && self.region[d].is_none() {
                        self.region[d] = Some(next);
                        stack.push(d);
                    }
                };
                if i > 0 {
                    go(c - 1, !self.v_edge[j * (n + 1) + i], &mut stack);
                }
                if i + 1 < n {
                    go(c + 1, !self.v_edge[j * (n + 1) + i + 1], &mut stack);
                }
                if j > 0 {
                    go(c - n, !self.h_edge[j * n + i], &mut stack);
                }
                if j + 1 < n {
                    go(c + n, !self.h_edge[(j + 1) * n + i], &mut stack);
                }
            }
            next += 1;
        }
    }

    /// The region of the cell holding `p` (`None` in a solid block or outside the grid).
    fn region_at(&self, p: Vec2) -> Option<usize> {
        let q = p / G;
        if !(q.x >= 0.0 && q.y >= 0.0) {
            return None;
        }
        let (i, j) = ((q.x as usize).min(self.n - 1), (q.y as usize).min(self.n - 1));
        self.region[j * self.n + i]
    }

    /// A random point well inside a random open cell, with its region.
    fn open_point(&self, rng: &mut ChaCha8Rng) -> Option<(Vec2, usize)> {
        let open: Vec<usize> = (0..self.n * self.n).filter(|&c| self.region[c].is_some()).collect();
        let c = *open.get(rng.random_range(0..open.len().max(1)))?;
        let corner = Vec2::new((c % self.n) as f32, (c / self.n) as f32) * G;
        let p = corner + Vec2::new(rng.random_range(0.1..0.9), rng.random_range(0.1..0.9)) * G;
        Some((p, self.region[c]?))
    }

    /// A point exactly on a line wall, away from its ends, moving across it at `speed`, with the
    /// region it came from (behind its velocity); `None` if the chosen wall is not a lone line.
    fn on_a_line(&self, rng: &mut ChaCha8Rng, speed: f32) -> Option<(Vec2, Vec2, usize)> {
        if self.walls.is_empty() {
            return None;
        }
        let w = &self.walls[rng.random_range(0..self.walls.len())];
        let size = w.size();
        let vertical = size.x == 0.0 && size.y > 0.0;
        if !(vertical || (size.y == 0.0 && size.x > 0.0)) {
            return None;
        }
        let along = rng.random_range(0.1..0.9f32);
        let axis = usize::from(!vertical);
        let mut p = w.min;
        p[1 - axis] += along * size[1 - axis];
        let mut v = Vec2::ZERO;
        v[axis] = if rng.random_bool(0.5) { speed } else { -speed };
        // The cell behind the velocity.
        let mut behind = p;
        behind[axis] -= v[axis].signum() * 0.5 * G;
        // Another wall on the same spot (a crossing line, a block) leaves no side to keep.
        let others = self.walls.iter().filter(|o| o.contains(p)).count();
        (others == 1).then_some(())?;
        Some((p, v, self.region_at(behind)?))
    }
}

/// A random velocity: a random direction at a log-uniform speed up to 1000 m/s.
fn velocity(rng: &mut ChaCha8Rng) -> Vec2 {
    let speed = 10f32.powf(rng.random_range(-1.0..3.0));
    Vec2::from_angle(rng.random_range(0.0..std::f32::consts::TAU)) * speed
}

/// Sweeps chains of random motions through `layouts` layouts straight at the collision: every
/// path stays off every wall, ends free, and in the region it started in.
fn sweep_layouts(seed: u64, layouts: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let response = WallResponse { restitution: 0.5, friction: 0.2 };
    for case in 0..layouts {
        let layout = Layout::random(&mut rng);
        let spacing = 0.02;
        let set = WallSet::new(
            layout.domain,
            layout.walls.clone(),
            2.0 * spacing,
            WallSet::default_offset(layout.domain, spacing),
        );
        // Chains of motions, each starting where the last stopped, as substeps do: a particle
        // pressed into a corner starts its next motion there.
        for _ in 0..10 {
            let Some((mut from, region)) = layout.open_point(&mut rng) else { break };
            for _ in 0..20 {
                let v = velocity(&mut rng);
                let dt = [1.0 / 960.0, 1.0 / 120.0, 0.1][rng.random_range(0..3)];
                let ((pos, vel), path) = set.collide_path(from, from + v * dt, v, response);
                let what = format!("case {case}: {from} at {v} for {dt} s ended at {pos}, walls {:?}", layout.walls);
                assert!(set.is_free(pos) && vel.is_finite(), "{what}");
                assert!(!set.crossing().path_crosses(path.points()), "{what}: path {:?}", path.points());
                assert_eq!(layout.region_at(pos), Some(region), "{what}");
                from = pos;
            }
        }
        for _ in 0..10 {
            let speed = 10f32.powf(rng.random_range(-2.0..3.0));
            if let Some((on, v, behind)) = layout.on_a_line(&mut rng, speed) {
                let (pos, _) = set.collide(on, on + v / 120.0, v, response);
                assert!(set.is_free(pos), "case {case}: from {on} on a wall at {v}");
                assert_eq!(layout.region_at(pos), Some(behind), "case {case}: {on} at {v} ended at {pos}");
            }
        }
    }
}

/// Runs water in `layouts` layouts under both solvers and random settings: at every frame each
/// particle is free and in the region it started in, and no path ever touched a wall.
fn water_in_layouts(seed: u64, layouts: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for case in 0..layouts {
        let layout = Layout::random(&mut rng);
        let mut physics = Physics { spacing: 0.02, max_substeps: 60, ..Physics::default() };
        physics.solver = if case % 2 == 0 { SolverKind::Wcsph } else { SolverKind::Pbf };
        if physics.solver == SolverKind::Pbf {
            // Each preset, or none.
            if let Some(&preset) = Preset::ALL.get(rng.random_range(0..=Preset::ALL.len())) {
                preset.apply(&mut physics);
                physics.solver = SolverKind::Pbf;
            }
            physics.max_dt = [1e-4, 1.0 / 240.0, 1.0 / 60.0, 0.1][rng.random_range(0..4)];
            physics.cfl = rng.random_range(0.1..4.0);
        } else {
            physics.k_gas = 10f32.powf(rng.random_range(4.0..7.0));
        }
        physics.restitution = rng.random_range(0.0..1.0);
        let mut store = ParticleStore::default();
        for _ in 0..rng.random_range(10..60) {
            if let Some((p, _)) = layout.open_point(&mut rng) {
                store.push(p, velocity(&mut rng));
            }
        }
        let mut fluid = Fluid::new(&physics, layout.domain, layout.walls.clone(), store);
        // The store is reordered every substep, so particles are followed as the count in each
        // region: one leaving its region changes two counts.
        let counts = |fluid: &Fluid| {
            let mut c = vec![0usize; layout.n * layout.n];
            for &p in &fluid.store.pos {
                c[layout.region_at(p).expect("in an open cell")] += 1;
            }
            c
        };
        let start = counts(&fluid);
        let frame = [1.0 / 60.0, 1.0 / 10.0][rng.random_range(0..2)];
        for step in 0..3 {
            fluid.step(frame);
            let what = format!("case {case} ({}), frame {step}, walls {:?}", physics.solver, layout.walls);
            assert_eq!(fluid.counters.crossed, 0, "{what}: a path touched a wall");
            for &p in &fluid.store.pos {
                assert!(fluid.walls.is_free(p), "{what}: {p} is not free");
            }
            assert_eq!(counts(&fluid), start, "{what}: particles per region");
        }
    }
}

#[test]
fn random_layouts_hold_every_swept_motion() {
    sweep_layouts(1, 3000);
}

#[test]
fn random_layouts_hold_water_under_both_solvers_and_every_preset() {
    water_in_layouts(2, 1000);
}

#[test]
#[ignore = "the soak: twenty times the layouts; run with --ignored"]
fn soak_random_layouts() {
    sweep_layouts(101, 60_000);
    water_in_layouts(102, 20_000);
}
