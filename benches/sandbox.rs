//! From an edit to walls ready, in a 30 × 30 maze: the sandbox lays the scene out anew (the
//! generated maze, its toggles, the walls painted over, the maze as built and its statistics)
//! and the fluid's collider is built from the walls, as the App does before the next substep.
//! The bound is 2 ms on two cores.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec2;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::maze::MazeSettings;
use mazeflow::sim::maze::edits::{Edge, Edit};
use mazeflow::sim::play::sandbox::{Change, Sandbox};
use mazeflow::sim::scene::pour::{self, PourMaze, pour_physics};
use mazeflow::sim::walls::WallSet;
use std::hint::black_box;

fn edit_to_walls(c: &mut Criterion) {
    let spec = PourMaze::new(MazeSettings { width: 30, height: 30, ..MazeSettings::default() }, 20_000);
    let physics = pour_physics();
    let mut group = c.benchmark_group("edit_to_walls_30x30");
    let edits = [
        ("toggle", Change::Edit(Edit::Toggle(Edge::Vertical { col: 15, row: 15 }))),
        ("draw", Change::Edit(Edit::Draw(Aabb::from_corners(Vec2::new(3.0, 4.0), Vec2::new(4.0, 4.05))))),
        ("erase", Change::Edit(Edit::Erase(Aabb::from_corners(Vec2::new(3.0, 4.0), Vec2::new(3.3, 4.3))))),
    ];
    for (name, change) in edits {
        group.bench_function(name, |b| {
            // A fresh sandbox per batch, so the edits do not pile up past what a player makes.
            b.iter_batched_ref(
                || Sandbox::new(&pour::build(&spec)),
                |sandbox| {
                    sandbox.apply(change).unwrap();
                    let scene = sandbox.scene();
                    black_box(WallSet::for_fluid(scene.domain, scene.walls.clone(), physics.spacing, physics.h()));
                },
                criterion::BatchSize::LargeInput,
            );
        });
    }
    group.finish();
}

criterion_group!(benches, edit_to_walls);
criterion_main!(benches);
