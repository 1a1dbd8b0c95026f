//! Axis-aligned rectangles: walls, fluid blocks, emitters, sinks and the domain.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned rectangle in metres; `min == max` on one axis is a zero-thickness wall. The
/// default is the empty box at the origin.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "app", derive(bevy::reflect::Reflect))]
pub struct Aabb {
    /// Lower-left corner (m).
    pub min: Vec2,
    /// Upper-right corner (m).
    pub max: Vec2,
}

impl std::fmt::Display for Aabb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({}, {})..({}, {})", self.min.x, self.min.y, self.max.x, self.max.y)
    }
}

impl Aabb {
    /// The rectangle spanned by two corners, in any order.
    pub fn from_corners(a: Vec2, b: Vec2) -> Self {
        Self { min: a.min(b), max: a.max(b) }
    }

    /// Width and height (m).
    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    /// Area (m²).
    pub fn area(&self) -> f32 {
        let s = self.size();
        s.x * s.y
    }

    /// Centre point (m).
    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }

    /// Whether `p` lies in the closed rectangle (on the boundary counts).
    #[inline]
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// Whether the closed rectangles share any point.
    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.x <= other.max.x && other.min.x <= self.max.x && self.min.y <= other.max.y && other.min.y <= self.max.y
    }

    /// The rectangle grown by `d` on every side.
    pub fn inflate(&self, d: f32) -> Self {
        Self { min: self.min - Vec2::splat(d), max: self.max + Vec2::splat(d) }
    }

    /// Whether both corners are finite and ordered.
    pub fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min.x <= self.max.x && self.min.y <= self.max.y
    }
}

/// A 64-bit FNV-1a hash of rectangles' corner bits in the order given: with the rectangles
/// sorted first (as [`sorted`] does), the same set hashes the same in every build and order.
pub fn fingerprint<'a>(rects: impl IntoIterator<Item = &'a Aabb>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for r in rects {
        for v in [r.min.x, r.min.y, r.max.x, r.max.y] {
            for b in v.to_bits().to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    h
}

/// `rects` sorted by their corners' coordinates (total order, so NaNs too have a place).
pub fn sorted(mut rects: Vec<Aabb>) -> Vec<Aabb> {
    rects.sort_by(|a, b| {
        let key = |r: &Aabb| [r.min.x, r.min.y, r.max.x, r.max.y];
        key(a)
            .iter()
            .zip(key(b).iter())
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    rects
}

/// The cell `(x, y)` of a uniform grid of `cells` (each at least 1) with its lower-left corner
/// at `origin` and `inv_cell` cells per metre that holds `p`. Points outside the grid, and NaN,
/// land in the nearest edge cell.
#[inline]
pub fn clamped_cell(p: Vec2, origin: Vec2, inv_cell: f32, cells: (usize, usize)) -> (usize, usize) {
    let q = (p - origin) * inv_cell;
    // Truncation is floor at q ≥ 0, and `max` sends negatives and NaN to 0 first, with no libm
    // floor call. Clamped to the last cell as a float first, the conversions are 32-bit ones,
    // cheaper than `as usize`'s 64-bit saturation; every grid here caps its cells far below 2²⁴
    // a side, so every cell index is a float exactly.
    let last = |n: usize| (n.max(1) - 1) as u32 as f32;
    (q.x.max(0.0).min(last(cells.0)) as u32 as usize, q.y.max(0.0).min(last(cells.1)) as u32 as usize)
}
