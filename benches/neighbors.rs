//! "Spatial hashing vs. quadtrees?": one full neighbour pass (build, then count every
//! particle's neighbours within h) by the spatial hash, a quadtree and brute force, at 1k to
//! 64k particles, spread uniformly over the dam-break tank or settled in a pool along its floor.
//!
//! `cargo bench --bench neighbors`; `docs/measurements.md` has the figures.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec2;
use mazeflow::sim::fluid::grid::SpatialHash;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::quadtree::Quadtree;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// The tank (m).
const TANK: Aabb = Aabb { min: Vec2::ZERO, max: Vec2::new(4.0, 3.0) };

/// `n` points and their support radius h = 2 dx, for the given layout.
fn cloud(n: usize, clumped: bool) -> (Vec<Vec2>, f32) {
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    if clumped {
        // A settled pool: a jittered lattice filling the bottom tenth of the tank.
        let depth = 0.3;
        let dx = (4.0 * depth / n as f32).sqrt();
        let per_row = (4.0 / dx) as usize;
        let pts = (0..n)
            .map(|k| {
                let jitter = Vec2::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)) * dx;
                Vec2::new(((k % per_row) as f32 + 0.5) * dx, ((k / per_row) as f32 + 0.5) * dx) + jitter
            })
            .collect();
        (pts, 2.0 * dx)
    } else {
        let dx = (TANK.area() / n as f32).sqrt();
        ((0..n).map(|_| Vec2::new(rng.random_range(0.0..4.0), rng.random_range(0.0..3.0))).collect(), 2.0 * dx)
    }
}

fn hash_pass(points: &[Vec2], h: f32) -> usize {
    let mut grid = SpatialHash::new(TANK, h);
    grid.build(points);
    let (order, h2) = (grid.order(), h * h);
    let mut count = 0;
    for &p in points {
        for range in grid.neighbor_ranges(p) {
            count += order[range].iter().filter(|&&j| (points[j as usize] - p).length_squared() < h2).count();
        }
    }
    count
}

fn tree_pass(points: &[Vec2], h: f32) -> usize {
    let tree = Quadtree::build(points);
    let mut count = 0;
    for &p in points {
        tree.for_each_within(p, h, |_| count += 1);
    }
    count
}

fn brute_pass(points: &[Vec2], h: f32) -> usize {
    let h2 = h * h;
    points.iter().map(|&p| points.iter().filter(|&&q| (q - p).length_squared() < h2).count()).sum()
}

fn neighbors(c: &mut Criterion) {
    for clumped in [false, true] {
        let mut group = c.benchmark_group(if clumped { "neighbors_pool" } else { "neighbors_uniform" });
        group.sample_size(10);
        for n in [1_000usize, 4_000, 16_000, 64_000] {
            let (points, h) = cloud(n, clumped);
            // The three must agree before their times mean anything.
            let expected = hash_pass(&points, h);
            assert_eq!(tree_pass(&points, h), expected);
            if n <= 4_000 {
                assert_eq!(brute_pass(&points, h), expected);
            }
            group.throughput(Throughput::Elements(n as u64));
            group.bench_with_input(BenchmarkId::new("hash", n), &points, |b, p| b.iter(|| black_box(hash_pass(p, h))));
            group.bench_with_input(BenchmarkId::new("quadtree", n), &points, |b, p| {
                b.iter(|| black_box(tree_pass(p, h)))
            });
            // Brute force is O(n²): 64k would take seconds a pass.
            if n <= 16_000 {
                group.bench_with_input(BenchmarkId::new("brute", n), &points, |b, p| {
                    b.iter(|| black_box(brute_pass(p, h)))
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, neighbors);
criterion_main!(benches);
