//! The packed particle store: one array per attribute (structure of arrays).

use glam::Vec2;

/// Every particle's state, one `Vec` per attribute, all of equal length.
///
/// `prev` and `acc` are dead between collision and the next force pass, so the per-substep
/// reorder by cell uses them as scratch: the store holds 48 bytes per particle and nothing else.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleStore {
    /// Position (m).
    pub pos: Vec<Vec2>,
    /// Velocity (m/s).
    pub vel: Vec<Vec2>,
    /// Position before the last integration (m): the start of the swept-collision segment.
    pub prev: Vec<Vec2>,
    /// Acceleration from the last force pass (m/s²).
    pub acc: Vec<Vec2>,
    /// Density from the last density pass (kg/m³).
    pub density: Vec<f32>,
    /// Pressure from the last density pass (Pa).
    pub pressure: Vec<f32>,
    /// 1/ρ from the last density pass (m³/kg), so the force pass divides per particle, not pair.
    pub inv_density: Vec<f32>,
    /// p/ρ² from the last density pass (m⁵/(kg·s²)): each particle's share of a pair's pressure force.
    pub pressure_term: Vec<f32>,
}

impl ParticleStore {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// A 64-bit FNV-1a hash of every position and velocity bit, in slot order: two runs agree
    /// on it only if they agree exactly (the browser build is checked against the native one so).
    pub fn fingerprint(&self) -> u64 {
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        for v in self.pos.iter().chain(&self.vel) {
            for x in [v.x, v.y] {
                for b in x.to_bits().to_le_bytes() {
                    hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
        hash
    }

    /// Adds a particle at `pos` moving at `vel`, with density and pressure unset (zero).
    pub fn push(&mut self, pos: Vec2, vel: Vec2) {
        self.pos.push(pos);
        self.vel.push(vel);
        self.prev.push(pos);
        self.acc.push(Vec2::ZERO);
        self.density.push(0.0);
        self.pressure.push(0.0);
        self.inv_density.push(0.0);
        self.pressure_term.push(0.0);
    }

    /// Removes every particle for which `remove(pos)` is true and returns how many went.
    pub fn remove_where(&mut self, mut remove: impl FnMut(Vec2) -> bool) -> usize {
        let mut i = 0;
        let mut removed = 0;
        while i < self.len() {
            if remove(self.pos[i]) {
                self.swap_remove(i);
                removed += 1;
            } else {
                i += 1;
            }
        }
        removed
    }

    /// Removes the particles in `slots` (sorted and deduplicated here) and returns how many went.
    pub fn remove_slots(&mut self, slots: &mut Vec<usize>) -> usize {
        slots.sort_unstable();
        slots.dedup();
        slots.retain(|&i| i < self.len());
        // From the last, so a swap never moves a particle still to be removed.
        for &i in slots.iter().rev() {
            self.swap_remove(i);
        }
        slots.len()
    }

    fn swap_remove(&mut self, i: usize) {
        self.pos.swap_remove(i);
        self.vel.swap_remove(i);
        self.prev.swap_remove(i);
        self.acc.swap_remove(i);
        self.density.swap_remove(i);
        self.pressure.swap_remove(i);
        self.inv_density.swap_remove(i);
        self.pressure_term.swap_remove(i);
    }

    /// Reorders position and velocity so slot `k` holds old particle `order[k]`; the other
    /// attributes are recomputed every substep and are left as scratch.
    pub fn reorder(&mut self, order: &[u32]) {
        debug_assert_eq!(order.len(), self.len());
        permute(&mut self.pos, &mut self.prev, order);
        permute(&mut self.vel, &mut self.acc, order);
    }

    /// Bytes the store holds per particle (by element size, not spare capacity).
    pub const BYTES_PER_PARTICLE: usize = 4 * std::mem::size_of::<Vec2>() + 4 * std::mem::size_of::<f32>();
}

/// Puts `v` in slot order, slot k taking `v[order[k]]`, through `tmp` (left holding the old
/// order's values).
pub(crate) fn permute(v: &mut Vec<Vec2>, tmp: &mut Vec<Vec2>, order: &[u32]) {
    tmp.clear();
    tmp.extend(order.iter().map(|&o| v[o as usize]));
    std::mem::swap(v, tmp);
}

// The memory budget: no more than 64 bytes per particle, store and neighbour grid together
// (the grid holds a key and a slot per particle), checked at compile time.
const _: () = assert!(ParticleStore::BYTES_PER_PARTICLE + 2 * std::mem::size_of::<u32>() <= 64);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fingerprint_sees_one_bit() {
        let mut a = ParticleStore::default();
        a.push(Vec2::new(0.5, 0.25), Vec2::ZERO);
        a.push(Vec2::new(1.0, 2.0), Vec2::new(0.0, -1.0));
        let mut b = a.clone();
        assert_eq!(a.fingerprint(), b.fingerprint());
        b.vel[1].y = f32::from_bits(b.vel[1].y.to_bits() ^ 1);
        assert_ne!(a.fingerprint(), b.fingerprint());
        assert_ne!(ParticleStore::default().fingerprint(), a.fingerprint());
    }

    #[test]
    fn reorder_permutes_state_and_keeps_it_whole() {
        let mut s = ParticleStore::default();
        for i in 0..5 {
            s.push(Vec2::splat(i as f32), Vec2::new(0.0, i as f32));
        }
        s.reorder(&[4, 2, 0, 1, 3]);
        let xs: Vec<f32> = s.pos.iter().map(|p| p.x).collect();
        let vs: Vec<f32> = s.vel.iter().map(|v| v.y).collect();
        assert_eq!(xs, [4.0, 2.0, 0.0, 1.0, 3.0]);
        assert_eq!(vs, xs);
        assert_eq!(s.prev.len(), 5);
        assert_eq!(s.acc.len(), 5);
    }

    #[test]
    fn remove_where_counts_what_it_removes() {
        let mut s = ParticleStore::default();
        for i in 0..10 {
            s.push(Vec2::new(i as f32, 0.0), Vec2::ZERO);
        }
        assert_eq!(s.remove_where(|p| p.x >= 7.0), 3);
        assert_eq!(s.len(), 7);
        assert!(s.pos.iter().all(|p| p.x < 7.0));
        assert_eq!(s.density.len(), 7);
    }
}
