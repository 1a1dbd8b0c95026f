//! A point quadtree for radius queries: the alternative the seed asks about ("spatial hashing
//! vs. quadtrees?"). The fluid uses the spatial hash; this exists so the neighbour benchmark
//! (`benches/neighbors.rs`) can answer the question with data, and is tested against brute force.

use super::geom::Aabb;
use glam::Vec2;

/// Points a leaf holds before it splits.
const LEAF: usize = 8;

/// Deepest level; below it a leaf keeps every point (coincident points cannot be split).
const MAX_DEPTH: u32 = 20;

#[derive(Clone, Debug)]
enum Node {
    /// Indices into the point list.
    Leaf(Vec<u32>),
    /// Children in the order (−x −y), (+x −y), (−x +y), (+x +y), as node indices.
    Split([u32; 4]),
}

/// A quadtree over a point set.
#[derive(Clone, Debug)]
pub struct Quadtree {
    nodes: Vec<(Aabb, Node)>,
    points: Vec<Vec2>,
}

impl Quadtree {
    /// Builds the tree over `points`; non-finite points are left out of every query.
    pub fn build(points: &[Vec2]) -> Self {
        let finite = || points.iter().copied().filter(|p| p.is_finite());
        let (min, max) =
            finite().fold((Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)), |(a, b), p| (a.min(p), b.max(p)));
        let bounds = if min.x <= max.x { Aabb { min, max } } else { Aabb { min: Vec2::ZERO, max: Vec2::ONE } };
        let all = (0..points.len() as u32).filter(|&i| points[i as usize].is_finite()).collect();
        let mut tree = Self { nodes: vec![(bounds, Node::Leaf(all))], points: points.to_vec() };
        tree.split(0, 0);
        tree
    }

    fn split(&mut self, node: usize, depth: u32) {
        let (bounds, Node::Leaf(items)) = &self.nodes[node] else { return };
        if items.len() <= LEAF || depth >= MAX_DEPTH {
            return;
        }
        let (bounds, items) = (*bounds, items.clone());
        let c = bounds.center();
        let mut parts: [Vec<u32>; 4] = Default::default();
        for i in items {
            let p = self.points[i as usize];
            parts[usize::from(p.x >= c.x) + 2 * usize::from(p.y >= c.y)].push(i);
        }
        let mut children = [0u32; 4];
        for (q, part) in parts.into_iter().enumerate() {
            let lo =
                Vec2::new(if q & 1 == 0 { bounds.min.x } else { c.x }, if q & 2 == 0 { bounds.min.y } else { c.y });
            let hi =
                Vec2::new(if q & 1 == 0 { c.x } else { bounds.max.x }, if q & 2 == 0 { c.y } else { bounds.max.y });
            children[q] = self.nodes.len() as u32;
            self.nodes.push((Aabb { min: lo, max: hi }, Node::Leaf(part)));
        }
        self.nodes[node].1 = Node::Split(children);
        for child in children {
            self.split(child as usize, depth + 1);
        }
    }

    /// Calls `f(j)` for every point within `radius` of `p` (strictly closer, as the kernels use).
    pub fn for_each_within(&self, p: Vec2, radius: f32, mut f: impl FnMut(u32)) {
        let r2 = radius * radius;
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            let (bounds, node) = &self.nodes[n as usize];
            // Skip boxes farther than the radius.
            if (p - p.clamp(bounds.min, bounds.max)).length_squared() >= r2 {
                continue;
            }
            match node {
                Node::Leaf(items) => {
                    for &i in items {
                        if (self.points[i as usize] - p).length_squared() < r2 {
                            f(i);
                        }
                    }
                }
                Node::Split(children) => stack.extend_from_slice(children),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(points: &[Vec2], p: Vec2, r: f32) -> Vec<u32> {
        (0..points.len() as u32).filter(|&i| (points[i as usize] - p).length_squared() < r * r).collect()
    }

    #[test]
    fn matches_brute_force_on_uniform_clumped_and_degenerate_clouds() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let uniform: Vec<Vec2> =
            (0..2000).map(|_| Vec2::new(rng.random_range(0.0..4.0), rng.random_range(0.0..3.0))).collect();
        let clumped: Vec<Vec2> = (0..2000)
            .map(|k| Vec2::new((k % 50) as f32 * 0.01, (k / 50) as f32 * 0.01))
            .chain([Vec2::splat(3.0)])
            .collect();
        let mut degenerate = vec![Vec2::splat(0.5); 40];
        degenerate.extend([Vec2::NAN, Vec2::new(f32::INFINITY, 0.0), Vec2::new(0.52, 0.5)]);
        for (name, cloud, r) in
            [("uniform", &uniform, 0.1), ("clumped", &clumped, 0.02), ("degenerate", &degenerate, 0.05)]
        {
            let tree = Quadtree::build(cloud);
            for (k, &p) in cloud.iter().enumerate().step_by(7) {
                let mut got = Vec::new();
                tree.for_each_within(p, r, |j| got.push(j));
                got.sort_unstable();
                let want = if p.is_finite() { brute(cloud, p, r) } else { vec![] };
                assert_eq!(got, want, "{name} point {k}");
            }
        }
        assert!(Quadtree::build(&[]).nodes.len() == 1);
    }
}
