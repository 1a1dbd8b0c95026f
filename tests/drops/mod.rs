//! The capillarity drops `tests/surface_tension.rs` and `examples/capillarity.rs` (which includes this file) measure
//! on.

use glam::Vec2;
use mazeflow::sim::fluid::Fluid;
use mazeflow::sim::fluid::particles::ParticleStore;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Physics, SolverKind};

/// A drop for capillarity measurements: the sites of a square lattice of spacing
/// `physics.spacing` filling a 1 m box for which `inside` (the offset from the box's centre)
/// holds, at rest, under WCSPH with no gravity. `examples/capillarity.rs` and
/// `tests/surface_tension.rs` measure on it.
pub fn free_drop(inside: impl Fn(Vec2) -> bool, physics: Physics) -> Fluid {
    let dx = physics.spacing;
    let sites = if dx > 0.0 { (1.0 / dx).floor() as usize } else { 0 };
    let mut store = ParticleStore::default();
    for j in 0..sites {
        for i in 0..sites {
            let p = Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * dx;
            if inside(p - Vec2::splat(0.5)) {
                store.push(p, Vec2::ZERO);
            }
        }
    }
    let physics = Physics { solver: SolverKind::Wcsph, gravity: Vec2::ZERO, ..physics };
    let domain = Aabb { min: Vec2::ZERO, max: Vec2::ONE };
    Fluid::new(&physics, domain, vec![], store)
}
