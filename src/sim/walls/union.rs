//! Overlapping walls as disjoint pieces. The density a wall lends is the kernel share of its
//! area, so two walls that overlap would lend their overlap twice; each cluster of walls that
//! overlap with positive area is replaced by disjoint rectangles covering exactly their union
//! (built from the walls' own coordinates, so every outer face stays where it was to the bit).
//! Walls that overlap nothing, and walls of zero thickness (no area to count twice), pass through.

use crate::sim::geom::Aabb;

/// Whether two closed rectangles share an area (touching edges do not).
fn overlap(a: &Aabb, b: &Aabb) -> bool {
    a.min.x < b.max.x && b.min.x < a.max.x && a.min.y < b.max.y && b.min.y < a.max.y
}

/// Whether a rectangle has area.
fn has_area(r: &Aabb) -> bool {
    r.min.x < r.max.x && r.min.y < r.max.y
}

/// The walls with each overlapping cluster replaced by disjoint pieces of its union, and
/// whether any cluster was.
pub fn disjoint(walls: &[Aabb]) -> (Vec<Aabb>, bool) {
    let n = walls.len();
    // Clusters by positive-area overlap: a sweep along x over the walls with area.
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut order: Vec<usize> = (0..n).filter(|&i| has_area(&walls[i])).collect();
    order.sort_by(|&a, &b| walls[a].min.x.total_cmp(&walls[b].min.x));
    let mut active: Vec<usize> = Vec::new();
    let mut any = false;
    for &i in &order {
        active.retain(|&j| walls[j].max.x > walls[i].min.x);
        for &j in &active {
            if overlap(&walls[i], &walls[j]) {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                parent[a] = b;
                any = true;
            }
        }
        active.push(i);
    }
    if !any {
        return (walls.to_vec(), false);
    }
    let mut clusters: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let root = find(&mut parent, i);
        clusters[root].push(i);
    }
    let mut out = Vec::with_capacity(n);
    for cluster in clusters.iter().filter(|c| !c.is_empty()) {
        if cluster.len() == 1 {
            out.push(walls[cluster[0]]);
        } else {
            let rects: Vec<Aabb> = cluster.iter().map(|&i| walls[i]).collect();
            out.extend(union_pieces(&rects));
        }
    }
    (out, true)
}

/// Disjoint rectangles covering exactly the union of `rects` (all with area): vertical slabs
/// between consecutive x coordinates, each holding the merged y intervals of the rectangles
/// spanning it, and consecutive slabs with the same intervals joined.
fn union_pieces(rects: &[Aabb]) -> Vec<Aabb> {
    let mut xs: Vec<f32> = rects.iter().flat_map(|r| [r.min.x, r.max.x]).collect();
    xs.sort_by(f32::total_cmp);
    xs.dedup();
    let mut out = Vec::new();
    // The intervals of the slab being grown, and where it started.
    let mut open: Option<(f32, Vec<(f32, f32)>)> = None;
    for w in xs.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        let mut spans: Vec<(f32, f32)> =
            rects.iter().filter(|r| r.min.x <= x0 && r.max.x >= x1).map(|r| (r.min.y, r.max.y)).collect();
        spans.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f32, f32)> = Vec::with_capacity(spans.len());
        for (lo, hi) in spans {
            match merged.last_mut() {
                Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        match &open {
            Some((_, intervals)) if *intervals == merged => {}
            _ => {
                if let Some((start, intervals)) = open.take() {
                    emit(&mut out, start, x0, &intervals);
                }
                open = Some((x0, merged));
            }
        }
    }
    if let (Some((start, intervals)), Some(&end)) = (open, xs.last()) {
        emit(&mut out, start, end, &intervals);
    }
    out
}

fn emit(out: &mut Vec<Aabb>, x0: f32, x1: f32, intervals: &[(f32, f32)]) {
    for &(lo, hi) in intervals {
        out.push(Aabb { min: glam::Vec2::new(x0, lo), max: glam::Vec2::new(x1, hi) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Aabb {
        Aabb::from_corners(Vec2::new(x0, y0), Vec2::new(x1, y1))
    }

    /// Whether `p` is in any of `rects`.
    fn covered(rects: &[Aabb], p: Vec2) -> bool {
        rects.iter().any(|r| r.contains(p))
    }

    #[test]
    fn pieces_are_disjoint_and_cover_exactly_the_union() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for case in 0..200 {
            // Snapped to a coarse grid so edges coincide, as real overlaps do.
            let walls: Vec<Aabb> = (0..rng.random_range(2..12))
                .map(|_| {
                    let (x, y) = (rng.random_range(0..8) as f32 * 0.25, rng.random_range(0..8) as f32 * 0.25);
                    let (w, h) = (rng.random_range(0..5) as f32 * 0.25, rng.random_range(0..5) as f32 * 0.25);
                    rect(x, y, x + w, y + h)
                })
                .collect();
            let (pieces, _) = disjoint(&walls);
            let solid: Vec<Aabb> = pieces.iter().copied().filter(has_area).collect();
            for (i, a) in solid.iter().enumerate() {
                for b in &solid[i + 1..] {
                    assert!(!overlap(a, b), "case {case}: {a} overlaps {b}");
                }
            }
            let area = |rs: &[Aabb]| rs.iter().filter(|r| has_area(r)).map(Aabb::area).sum::<f32>();
            // The union's area by sampling cell centres of the snapping grid.
            let mut union_area = 0.0;
            for i in 0..12 * 8 {
                for j in 0..12 * 8 {
                    let p = Vec2::new((i as f32 + 0.5) / 32.0, (j as f32 + 0.5) / 32.0);
                    let inside = covered(&walls.iter().copied().filter(has_area).collect::<Vec<_>>(), p);
                    assert_eq!(inside, covered(&pieces.iter().copied().filter(has_area).collect::<Vec<_>>(), p));
                    union_area += if inside { 1.0 / 1024.0 } else { 0.0 };
                }
            }
            assert!((area(&pieces) - union_area).abs() < 1e-4, "case {case}: {} vs {union_area}", area(&pieces));
            // Zero-thickness walls survive unchanged.
            for w in walls.iter().filter(|w| !has_area(w)) {
                assert!(pieces.contains(w), "case {case}: {w} kept");
            }
        }
    }

    #[test]
    fn walls_that_overlap_nothing_pass_through_and_duplicates_count_once() {
        let walls = [rect(0.0, 0.0, 1.0, 0.1), rect(1.0, 0.0, 2.0, 0.1), rect(0.5, 0.5, 0.5, 1.0)];
        assert_eq!(disjoint(&walls), (walls.to_vec(), false), "touching is not overlapping");
        let twice = [rect(0.0, 0.0, 1.0, 0.1), rect(0.0, 0.0, 1.0, 0.1)];
        assert_eq!(disjoint(&twice), (vec![rect(0.0, 0.0, 1.0, 0.1)], true));
        // An L made of two overlapping bars: a bar and the part of the other beyond it.
        let (pieces, any) = disjoint(&[rect(0.0, 0.0, 1.0, 0.2), rect(0.0, 0.0, 0.2, 1.0)]);
        assert!(any);
        let total: f32 = pieces.iter().map(Aabb::area).sum();
        assert!((total - (0.2 + 0.2 * 0.8)).abs() < 1e-6, "{pieces:?}");
    }
}
