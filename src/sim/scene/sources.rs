//! Emitters and sinks: where particles enter and leave a scene, always counted.

use super::pockets::Pockets;
use super::pour::{PASSAGE, PourMaze, pour_layout};
use super::{Emitter, Scene};
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::geom::Aabb;
use crate::sim::walls::WallSet;
use glam::Vec2;

/// Fraction of the spacing an emitted particle keeps from every other.
pub const CLEARANCE: f32 = 0.8;

/// An emitter with its running state.
#[derive(Clone, Debug, PartialEq)]
pub struct EmitterState {
    /// What the scene asked for.
    pub emitter: Emitter,
    /// Fractional particles owed from earlier steps.
    owed: f32,
    /// Next lattice site to fill (cycles).
    next: usize,
}

impl EmitterState {
    /// A fresh emitter.
    pub fn new(emitter: Emitter) -> Self {
        Self { emitter, owed: 0.0, next: 0 }
    }

    /// How many particles a step of `dt` seconds would have this emitter place, cap aside.
    pub fn wanted(&self, dt: f32) -> usize {
        let owed = self.owed + self.emitter.rate * dt.max(0.0);
        if owed.is_finite() { owed.floor().min(1e9) as usize } else { 0 }
    }

    /// Emits the particles due after `dt` seconds onto the area's lattice at `spacing`, cycling
    /// through its sites and skipping those inside a wall or with a particle closer than
    /// [`CLEARANCE`] spacings (placing one on another would detonate); returns how many were
    /// added. What cannot be placed now stays owed.
    pub fn emit(&mut self, dt: f32, spacing: f32, store: &mut ParticleStore, walls: &WallSet) -> usize {
        self.emit_within(dt, spacing, store, walls, 0, u64::MAX)
    }

    /// [`Self::emit`] with the cap raised by `beyond` particles (the water resting in pockets,
    /// which the cap does not count), adding at most `left` (what a water budget leaves).
    pub fn emit_within(
        &mut self,
        dt: f32,
        spacing: f32,
        store: &mut ParticleStore,
        walls: &WallSet,
        beyond: usize,
        left: u64,
    ) -> usize {
        self.owed += self.emitter.rate * dt.max(0.0);
        let mut due = self.owed.floor();
        self.owed -= due;
        if let Some(cap) = self.emitter.max_live {
            due = due.min(cap.saturating_add(beyond).saturating_sub(store.len()) as f32);
        }
        due = due.min(left.min(1 << 30) as f32);
        let area = self.emitter.area;
        let nx = ((area.size().x / spacing).floor() as usize).max(1);
        let ny = ((area.size().y / spacing).floor() as usize).max(1);
        let sites = nx * ny;
        let clear = CLEARANCE * spacing;
        let near_area = area.inflate(clear);
        let mut nearby: Vec<Vec2> = store.pos.iter().copied().filter(|&p| near_area.contains(p)).collect();
        let mut added = 0;
        let mut tried = 0;
        while added < due as usize && tried < sites {
            let k = self.next % sites;
            self.next = self.next.wrapping_add(1);
            tried += 1;
            // Offset alternate rows by half a spacing so streams do not stack in columns.
            let shift = if (k / nx) % 2 == 1 { 0.25 } else { -0.25 };
            let p = area.min + Vec2::new(((k % nx) as f32 + 0.5 + shift) * spacing, ((k / nx) as f32 + 0.5) * spacing);
            let p = p.clamp(area.min, area.max);
            if walls.is_free(p) && nearby.iter().all(|q| q.distance_squared(p) >= clear * clear) {
                store.push(p, self.emitter.velocity);
                nearby.push(p);
                added += 1;
            }
        }
        // Whatever found no room is owed to the next step, up to one filling of the area, so a
        // blocked emitter does not save up a flood.
        self.owed = (self.owed + (due as usize - added) as f32).min(sites as f32);
        added
    }
}

/// Removes the particles inside any of `sinks` and returns how many went.
pub fn drain(store: &mut ParticleStore, sinks: &[Aabb]) -> usize {
    if sinks.is_empty() {
        return 0;
    }
    store.remove_where(|p| sinks.iter().any(|s| s.contains(p)))
}

/// How far back the flow rate looks (s).
const FLOW_MEMORY: f32 = 1.0;

/// The water resting in pockets that a capped source does not count, at most, as a share of its
/// cap: past it, the stillest of that water is recycled, so the live count stays bounded.
pub const POCKET_ALLOWANCE: usize = 1;

/// A scene's emitters and sinks with their running state, and the count of every particle that
/// entered or left, so the live count is always `emitted − drained − erased − recycled` plus the
/// fill.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sources {
    /// Emitters with their running state.
    pub emitters: Vec<EmitterState>,
    /// Drain rectangles.
    pub sinks: Vec<Aabb>,
    /// Particles added by emitters and the pointer so far.
    pub emitted: u64,
    /// Particles removed by sinks so far.
    pub drained: u64,
    /// Particles removed by the pointer's eraser so far.
    pub erased: u64,
    /// Particles taken out of pockets no water leaves, to feed a capped source (see [`Pockets`]).
    pub recycled: u64,
    /// The drainage map of the walls and sinks the last recycling saw.
    pockets: Option<Pockets>,
    /// The maze the scene lays out, if it is one.
    maze: Option<PourMaze>,
    /// The most particles the emitters and the pour tool may add in all (a level's water
    /// budget; `None`: no budget).
    pub budget: Option<u64>,
    /// Simulated time of the first drain (s).
    pub first_drain: Option<f64>,
    /// Particles drained per second, averaged over about the last second (1/s).
    pub flow_rate: f32,
}

impl Sources {
    /// The sources `scene` describes, with nothing counted yet.
    pub fn new(scene: &Scene) -> Self {
        Self {
            emitters: scene.emitters.iter().cloned().map(EmitterState::new).collect(),
            sinks: scene.sinks.iter().map(|s| s.area).collect(),
            maze: scene.maze.clone(),
            ..Self::default()
        }
    }

    /// Runs the sinks, then the emitters, for a step of `dt` seconds ending a run at `now`
    /// simulated seconds, placing particles at `spacing` among `walls`.
    pub fn run(&mut self, dt: f32, now: f64, spacing: f32, store: &mut ParticleStore, walls: &WallSet) {
        let drained = drain(store, &self.sinks) as u64;
        self.drained += drained;
        if drained > 0 && self.first_drain.is_none() {
            self.first_drain = Some(now);
        }
        if dt > 0.0 {
            // An exponential average with a one-second memory.
            let blend = (dt / FLOW_MEMORY).min(1.0);
            self.flow_rate += (drained as f32 / dt - self.flow_rate) * blend;
        }
        for k in 0..self.emitters.len() {
            let e = &self.emitters[k];
            let mut beyond = 0;
            if let Some(cap) = e.emitter.max_live {
                let wanted = e.wanted(dt);
                if wanted > cap.saturating_sub(store.len()) {
                    // Water resting in pockets no water leaves does not count toward the cap, up
                    // to the cap again; past that the stillest of it is recycled.
                    let pocketed = self.pocketed(spacing, store, walls);
                    let allowance = cap.saturating_mul(POCKET_ALLOWANCE);
                    beyond = pocketed.min(allowance);
                    let room = cap.saturating_add(beyond).saturating_sub(store.len());
                    if wanted > room && pocketed > allowance {
                        self.recycle((wanted - room).min(pocketed - allowance), spacing, store, walls);
                    }
                }
            }
            let left = self.water_left();
            self.emitted += self.emitters[k].emit_within(dt, spacing, store, walls, beyond, left) as u64;
        }
    }

    /// The drainage map of `walls` and the sinks (built again when either changed).
    fn pockets(&mut self, spacing: f32, walls: &WallSet) -> &Pockets {
        if !self.pockets.as_ref().is_some_and(|p| p.is_for(walls, &self.sinks)) {
            let maze = self.maze.as_ref().map(|spec| {
                let maze = spec.maze();
                let layout = pour_layout(&maze);
                (maze.as_built(&layout, walls.given(), PASSAGE), layout)
            });
            self.pockets = Some(Pockets::build(walls, &self.sinks, spacing, maze.as_ref().map(|(m, l)| (m, l))));
        }
        self.pockets.get_or_insert_with(Pockets::default)
    }

    /// Particles in pockets no water leaves.
    fn pocketed(&mut self, spacing: f32, store: &ParticleStore, walls: &WallSet) -> usize {
        let pockets = self.pockets(spacing, walls);
        store.pos.iter().filter(|&&p| pockets.trapped(p)).count()
    }

    /// Removes up to `n` particles that sit where no water ever leaves ([`Pockets`]), the
    /// stillest first, and counts them as recycled: what a capped source takes once the pockets
    /// hold more than its allowance.
    fn recycle(&mut self, n: usize, spacing: f32, store: &mut ParticleStore, walls: &WallSet) {
        let pockets = self.pockets(spacing, walls);
        let mut stuck: Vec<(u32, usize)> = (0..store.len())
            .filter(|&i| pockets.trapped(store.pos[i]))
            .map(|i| (store.vel[i].length_squared().to_bits(), i))
            .collect();
        stuck.sort_unstable();
        stuck.truncate(n);
        let mut slots: Vec<usize> = stuck.into_iter().map(|(_, i)| i).collect();
        self.recycled += store.remove_slots(&mut slots) as u64;
    }

    /// Moves the sources to where `scene` puts them (a regenerated maze's entry and exit): each
    /// emitter keeps its rate, velocity, cap and running state, and the counts go on. A scene
    /// with a different number of emitters replaces them.
    pub fn relayout(&mut self, scene: &Scene) {
        if scene.emitters.len() == self.emitters.len() {
            for (state, new) in self.emitters.iter_mut().zip(&scene.emitters) {
                state.emitter.area = new.area;
            }
        } else {
            self.emitters = scene.emitters.iter().cloned().map(EmitterState::new).collect();
        }
        self.sinks = scene.sinks.iter().map(|s| s.area).collect();
        self.maze = scene.maze.clone();
    }

    /// Restarts every count (the water was reset).
    pub fn reset_counts(&mut self) {
        (self.emitted, self.drained, self.erased, self.recycled) = (0, 0, 0, 0);
        (self.first_drain, self.flow_rate) = (None, 0.0);
    }

    /// Particles the budget still allows (`u64::MAX` with none).
    pub fn water_left(&self) -> u64 {
        self.budget.map_or(u64::MAX, |b| b.saturating_sub(self.emitted))
    }

    /// Particles that left: drained, erased or recycled.
    pub fn removed(&self) -> u64 {
        self.drained + self.erased + self.recycled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emitter_honours_its_rate_and_drain_counts() {
        let domain = Aabb::from_corners(Vec2::ZERO, Vec2::splat(1.0));
        let walls = WallSet::new(domain, vec![], 0.05, 1e-5);
        let area = Aabb::from_corners(Vec2::new(0.4, 0.8), Vec2::new(0.6, 0.9));
        let mut e = EmitterState::new(Emitter { area, rate: 1000.0, velocity: Vec2::new(0.0, -1.0), max_live: None });
        let mut store = ParticleStore::default();
        let mut total = 0;
        let mut below = ParticleStore::default();
        for _ in 0..60 {
            total += e.emit(1.0 / 60.0, 0.02, &mut store, &walls);
            // Carry each batch away, as the flow would, so the sites are free again.
            assert!(store.pos.iter().all(|&p| area.contains(p)));
            for (&p, &v) in store.pos.iter().zip(&store.vel) {
                below.push(p - Vec2::new(0.0, 0.5), v);
            }
            store = ParticleStore::default();
        }
        let mut store = below;
        assert!((999..=1000).contains(&total), "{total}");
        assert_eq!(store.len(), total);
        let drained = drain(&mut store, &[Aabb::from_corners(Vec2::ZERO, Vec2::new(0.5, 1.0))]);
        assert_eq!(drained + store.len(), total);
        assert!(drained > 0);
    }

    #[test]
    fn emitter_never_places_a_particle_on_another() {
        let domain = Aabb::from_corners(Vec2::ZERO, Vec2::splat(1.0));
        let walls = WallSet::new(domain, vec![], 0.05, 1e-5);
        let area = Aabb::from_corners(Vec2::new(0.4, 0.8), Vec2::new(0.5, 0.85));
        let mut e = EmitterState::new(Emitter { area, rate: 5000.0, velocity: Vec2::ZERO, max_live: None });
        let mut store = ParticleStore::default();
        // The particles never move: the emitter fills its sites once, then has to wait.
        for _ in 0..30 {
            e.emit(1.0 / 60.0, 0.02, &mut store, &walls);
        }
        let clear = CLEARANCE * 0.02;
        for (i, p) in store.pos.iter().enumerate() {
            assert!(store.pos[i + 1..].iter().all(|q| q.distance(*p) >= clear * 0.999), "{p}");
        }
        assert!(store.len() <= 10, "{} particles from 10 sites", store.len());
        assert!(e.owed > 0.0, "what found no room is still owed");
    }
}
