//! Fluid benchmarks: whole WCSPH and PBF substeps on the dam break at 2k, 8k and 32k particles,
//! single- and multi-threaded, one density pass driven by rayon against Bevy's compute task
//! pool, and the demo's water splat at 5k.
//!
//! A substep here is `Fluid::substep`: the same `StageParts::run` calls the demo's stage
//! systems make (`tests/pipeline.rs` checks they agree to the last bit).
//! `cargo bench --bench fluid`; `docs/measurements.md` has the figures.

use bevy::math::{Rect, UVec2};
use bevy::tasks::{ComputeTaskPool, TaskPool};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mazeflow::sim::catalog::builtin;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::fluid::threads::{CHUNK, Threads};
use mazeflow::sim::fluid::wcsph::{DensityOut, Pass, compute_density, density_chunk};
use mazeflow::sim::fluid::{Fluid, SubstepHost, build_hash};
use mazeflow::sim::physics::SolverKind;
use mazeflow::sim::simulation::Simulation;
use mazeflow::view::splat::{FIELD_RANGE, Splat, WaterField};
use std::hint::black_box;

/// The dam break at about `n` particles with `solver`, run 0.1 s so the column is moving and
/// mixed.
fn dam_break(n: usize, solver: SolverKind) -> Fluid {
    let mut scene = builtin("dam-break").expect("built-in scene");
    scene.set_particle_count(n).expect("particle count");
    scene.physics.solver = solver;
    let mut sim = Simulation::from_scene(&scene).fluid;
    for _ in 0..6 {
        sim.step(1.0 / 60.0);
    }
    sim
}

fn substeps(c: &mut Criterion) {
    for (group_name, solver) in [("wcsph_substep", SolverKind::Wcsph), ("pbf_substep", SolverKind::Pbf)] {
        let mut group = c.benchmark_group(group_name);
        group.sample_size(20);
        for n in [2_000usize, 8_000, 32_000] {
            let base = dam_break(n, solver);
            group.throughput(Throughput::Elements(base.store.len() as u64));
            for (name, threads) in [("single", Threads::Single), ("rayon", Threads::Rayon)] {
                group.bench_with_input(BenchmarkId::new(name, n), &threads, |b, &threads| {
                    let mut sim = base.clone();
                    sim.threads = threads;
                    b.iter(|| {
                        // A fresh step each time so the clock always has a substep to give; on
                        // the pool's threads, as `Simulation::step` runs it.
                        sim.clock.begin(1.0 / 60.0, 1, 1_000_000);
                        threads.run(|| sim.substep());
                        black_box(&sim.store);
                    });
                });
            }
        }
        group.finish();
    }
}

fn density_pools(c: &mut Criterion) {
    let mut group = c.benchmark_group("density_pass_pool");
    let pool = ComputeTaskPool::get_or_init(TaskPool::default);
    for n in [8_000usize, 32_000] {
        let mut sim = dam_break(n, SolverKind::Wcsph);
        build_hash(&mut sim.store, &mut sim.grid);
        let params = *sim.solver.params();
        group.throughput(Throughput::Elements(sim.store.len() as u64));
        let exec = sim.exec();
        group.bench_function(BenchmarkId::new("rayon", n), |b| {
            let pass = Pass::new(exec, &params, &sim.grid, Some(&sim.walls));
            b.iter(|| compute_density(&pass, &mut sim.store));
        });
        group.bench_function(BenchmarkId::new("bevy_task_pool", n), |b| {
            let pass = Pass::new(exec, &params, &sim.grid, Some(&sim.walls));
            let store = &mut sim.store;
            b.iter(|| {
                let ParticleStore { pos, density, pressure, inv_density, pressure_term, .. } = &mut *store;
                let pos = &*pos;
                pool.scope(|s| {
                    let outs = density
                        .chunks_mut(CHUNK)
                        .zip(pressure.chunks_mut(CHUNK))
                        .zip(inv_density.chunks_mut(CHUNK).zip(pressure_term.chunks_mut(CHUNK)));
                    for (k, ((density, pressure), (inv_density, pressure_term))) in outs.enumerate() {
                        let pass = &pass;
                        let out = DensityOut { density, pressure, inv_density, pressure_term };
                        s.spawn(async move { density_chunk(pass, pos, k * CHUNK, out) });
                    }
                });
            });
        });
    }
    group.finish();
}

/// The water view's CPU splat of the 5k dam break into the field of a 1280 x 720 window (half
/// resolution), the domain filling the view's height.
fn water_splat(c: &mut Criterion) {
    let sim = dam_break(5_000, SolverKind::Pbf);
    let spacing = sim.solver.physics().spacing;
    let domain = sim.walls.domain();
    let size = UVec2::new(640, 360);
    let height = domain.size().y * 1.08;
    let view = Rect::from_center_size(domain.center(), bevy::math::Vec2::new(height * 16.0 / 9.0, height));
    let splat = Splat::normalised(spacing, 2.0 * spacing, 4.0);
    let mut field = WaterField::new(size);
    let mut bytes = Vec::new();
    let mut group = c.benchmark_group("water_splat");
    group.throughput(Throughput::Elements(sim.store.len() as u64));
    group.bench_function("5k_to_640x360", |b| {
        b.iter(|| {
            field.splat(view, &sim.store.pos, &sim.store.vel, splat);
            field.write_rg8(FIELD_RANGE, &mut bytes);
            black_box(&bytes);
        })
    });
    group.finish();
}

criterion_group!(benches, substeps, density_pools, water_splat);
criterion_main!(benches);
