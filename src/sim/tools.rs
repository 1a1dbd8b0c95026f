//! Pointer tools: what a mouse does to the water. Stirring steers the velocities in a disc,
//! erasing removes the particles in one, pouring runs an emitter under the pointer; every
//! particle a tool adds or removes is counted in the scene's [`Sources`].

use super::fluid::particles::ParticleStore;
use super::geom::Aabb;
use super::scene::Emitter;
use super::scene::sources::{EmitterState, Sources};
use super::walls::WallSet;
use glam::Vec2;

/// Most particles live while the pointer pours: it stops adding beyond this.
pub const POUR_CAP: usize = 20_000;

/// How strongly a push drags the water along, at the disc's centre (1).
const PUSH_BLEND: f32 = 0.5;

/// How fast a pull draws water to the pointer (m/s), and how strongly (1).
const PULL: (f32, f32) = (2.0, 0.3);

/// One use of a pointer tool, as the demo's input produces it (and a script, a test or a replay
/// can).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Tool {
    /// Drag the water within `radius` (m) of `at` along at `velocity` (m/s).
    Push {
        /// Centre (m).
        at: Vec2,
        /// Radius (m).
        radius: f32,
        /// The pointer's velocity (m/s).
        velocity: Vec2,
    },
    /// Pull the water within `radius` (m) of `at` toward it.
    Pull {
        /// Centre (m).
        at: Vec2,
        /// Radius (m).
        radius: f32,
    },
    /// Remove the water within `radius` (m) of `at`.
    Erase {
        /// Centre (m).
        at: Vec2,
        /// Radius (m).
        radius: f32,
    },
    /// Pour `rate` particles per second for `seconds` into a square of side `radius` (m) at `at`.
    Pour {
        /// Centre (m).
        at: Vec2,
        /// Side of the square (m).
        radius: f32,
        /// Particles per second (1/s).
        rate: f32,
        /// How long the button was held this frame (s).
        seconds: f32,
    },
}

/// The tools and what they keep between uses (the pour's fractional particles and next site).
#[derive(Clone, Debug, PartialEq)]
pub struct Toolbox {
    pour: EmitterState,
}

impl Default for Toolbox {
    fn default() -> Self {
        Self { pour: EmitterState::new(pour_emitter(Vec2::ZERO, 0.1, 0.0)) }
    }
}

fn pour_emitter(at: Vec2, radius: f32, rate: f32) -> Emitter {
    let half = Vec2::splat(0.5 * radius);
    Emitter { area: Aabb { min: at - half, max: at + half }, rate, velocity: Vec2::ZERO, max_live: Some(POUR_CAP) }
}

impl Toolbox {
    /// Uses `tool` on `store`, placing poured particles at `spacing` among `walls`, and counts
    /// what it added or removed in `sources`; returns how many particles it touched, added or
    /// removed.
    pub fn apply(
        &mut self,
        tool: Tool,
        store: &mut ParticleStore,
        sources: &mut Sources,
        walls: &WallSet,
        spacing: f32,
    ) -> usize {
        match tool {
            Tool::Push { at, radius, velocity } => stir(store, at, radius, Stir::Drag(velocity), PUSH_BLEND),
            Tool::Pull { at, radius } => stir(store, at, radius, Stir::Pull(PULL.0), PULL.1),
            Tool::Erase { at, radius } => {
                let n = erase(store, at, radius);
                sources.erased += n as u64;
                n
            }
            Tool::Pour { at, radius, rate, seconds } => {
                if !(at.is_finite() && radius.is_finite() && radius > 0.0) {
                    return 0;
                }
                self.pour.emitter = pour_emitter(at, radius, rate.max(0.0));
                let n = self.pour.emit_within(seconds, spacing, store, walls, 0, sources.water_left());
                sources.emitted += n as u64;
                n
            }
        }
    }
}

/// Largest speed a tool may give a particle (m/s), so a flick of the mouse cannot launch water
/// past what the time-step bound handles gracefully.
pub const MAX_TOOL_SPEED: f32 = 20.0;

/// How a stir steers the particles it touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stir {
    /// Drag them along at this velocity (m/s): pushes water the way the pointer moves.
    Drag(Vec2),
    /// Pull them toward the centre at this speed (m/s); a negative speed pushes them away.
    Pull(f32),
}

/// Blends the velocity of every particle within `radius` (m) of `center` toward what `stir`
/// asks, by `blend` (0..=1) at the centre fading to 0 at the rim; returns how many it touched.
/// Non-finite or out-of-range arguments are clamped (a NaN does nothing).
pub fn stir(store: &mut ParticleStore, center: Vec2, radius: f32, stir: Stir, blend: f32) -> usize {
    let blend = if blend.is_finite() { blend.clamp(0.0, 1.0) } else { 0.0 };
    if !(center.is_finite() && radius.is_finite() && radius > 0.0) || blend == 0.0 {
        return 0;
    }
    let target = |p: Vec2| -> Vec2 {
        let v = match stir {
            Stir::Drag(v) => v,
            Stir::Pull(speed) => (center - p).normalize_or_zero() * speed,
        };
        if v.is_finite() { v.clamp_length_max(MAX_TOOL_SPEED) } else { Vec2::ZERO }
    };
    let mut touched = 0;
    for (p, v) in store.pos.iter().zip(store.vel.iter_mut()) {
        let d = p.distance(center);
        if d < radius {
            let w = blend * (1.0 - d / radius);
            *v += (target(*p) - *v) * w;
            touched += 1;
        }
    }
    touched
}

/// Removes every particle within `radius` (m) of `center`; returns how many went.
pub fn erase(store: &mut ParticleStore, center: Vec2, radius: f32) -> usize {
    if !(center.is_finite() && radius.is_finite() && radius > 0.0) {
        return 0;
    }
    store.remove_where(|p| p.distance_squared(center) < radius * radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_toolbox_counts_what_it_adds_and_removes() {
        let walls = WallSet::new(Aabb::from_corners(Vec2::ZERO, Vec2::splat(1.0)), vec![], 0.05, 1e-5);
        let (mut store, mut sources, mut tools) = (ParticleStore::default(), Sources::default(), Toolbox::default());
        let at = Vec2::splat(0.5);
        let poured = tools.apply(
            Tool::Pour { at, radius: 0.2, rate: 600.0, seconds: 0.1 },
            &mut store,
            &mut sources,
            &walls,
            0.02,
        );
        assert_eq!((poured, store.len() as u64, sources.emitted), (60, 60, 60));
        let erased = tools.apply(Tool::Erase { at, radius: 0.05 }, &mut store, &mut sources, &walls, 0.02);
        assert!(erased > 0);
        assert_eq!(store.len() as u64, sources.emitted - sources.erased);
        let bad = Tool::Pour { at: Vec2::NAN, radius: 0.2, rate: 600.0, seconds: 0.1 };
        assert_eq!(tools.apply(bad, &mut store, &mut sources, &walls, 0.02), 0);
    }

    fn row(n: usize) -> ParticleStore {
        let mut s = ParticleStore::default();
        for i in 0..n {
            s.push(Vec2::new(i as f32 * 0.1, 0.0), Vec2::ZERO);
        }
        s
    }

    #[test]
    fn drag_moves_only_what_is_inside_and_fades_to_the_rim() {
        let mut s = row(10);
        let n = stir(&mut s, Vec2::ZERO, 0.35, Stir::Drag(Vec2::new(2.0, 0.0)), 1.0);
        assert_eq!(n, 4);
        assert_eq!(s.vel[0], Vec2::new(2.0, 0.0));
        assert!(s.vel[1].x > s.vel[2].x && s.vel[2].x > s.vel[3].x && s.vel[3].x > 0.0);
        assert!(s.vel[4..].iter().all(|v| *v == Vec2::ZERO));
    }

    #[test]
    fn pull_points_at_the_centre_and_the_centre_itself_stays_finite() {
        let mut s = row(5);
        stir(&mut s, Vec2::new(0.2, 0.0), 1.0, Stir::Pull(1.0), 1.0);
        assert!(s.vel[0].x > 0.0 && s.vel[4].x < 0.0);
        assert_eq!(s.vel[2], Vec2::ZERO, "a particle at the centre has no direction to go");
        assert!(s.vel.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn bad_arguments_do_nothing_or_are_clamped() {
        let mut s = row(5);
        assert_eq!(stir(&mut s, Vec2::NAN, 1.0, Stir::Drag(Vec2::X), 1.0), 0);
        assert_eq!(stir(&mut s, Vec2::ZERO, f32::NAN, Stir::Drag(Vec2::X), 1.0), 0);
        assert_eq!(stir(&mut s, Vec2::ZERO, 1.0, Stir::Drag(Vec2::X), f32::NAN), 0);
        stir(&mut s, Vec2::ZERO, 1.0, Stir::Drag(Vec2::splat(f32::INFINITY)), 5.0);
        assert!(s.vel.iter().all(|v| *v == Vec2::ZERO), "an infinite drag is dropped");
        stir(&mut s, Vec2::ZERO, 1.0, Stir::Drag(Vec2::new(1e9, 0.0)), 5.0);
        assert!(s.vel.iter().all(|v| v.length() <= MAX_TOOL_SPEED + 1e-3));
        assert_eq!(erase(&mut s, Vec2::ZERO, -1.0), 0);
        assert_eq!(erase(&mut s, Vec2::ZERO, f32::INFINITY), 0);
    }

    #[test]
    fn erase_removes_exactly_the_disc() {
        let mut s = row(10);
        assert_eq!(erase(&mut s, Vec2::new(0.45, 0.0), 0.2), 4);
        assert_eq!(s.len(), 6);
        assert!(s.pos.iter().all(|p| (p.x - 0.45).abs() >= 0.2));
    }
}
