//! Four pairs at a time: the kernel terms of a lane group, one particle's density sums, and the
//! fixed-order lane sum that keeps every target's bits the same.

use crate::sim::fluid::params::SphParams;
use crate::sim::fluid::pbf::consts::Consts;
use crate::sim::kernels::COINCIDENT_FRACTION;
use crate::sim::walls::BoundaryTerms;
use glam::{Mat4, Vec2, Vec4};

/// Four pairs' kernel terms: glam's Vec4 is one SSE register, and the kernels' sqrt and
/// division chain bounded the density pass one pair at a time.
pub(crate) struct PairTerms {
    /// (m/ρ₀) ∂W/∂x (spiky).
    pub(crate) gx: Vec4,
    /// (m/ρ₀) ∂W/∂y (spiky).
    pub(crate) gy: Vec4,
    /// W (poly6).
    pub(crate) w: Vec4,
}

impl PairTerms {
    /// The terms of particle `i` with the neighbours in slots `js` at offsets (`dx`, `dy`) =
    /// x_i − x_j, `lanes` 1 for real pairs and 0 for padding (`i` itself), whose terms come
    /// out zero.
    #[inline]
    pub(crate) fn new(c: &Consts, i: usize, js: [usize; 4], lanes: Vec4, dx: Vec4, dy: Vec4) -> Self {
        let k = &c.kernels;
        let r2 = dx * dx + dy * dy;
        let len = r2.sqrt();
        let w = Self::poly6(c, r2, lanes);
        // Padding is also within the coincident distance, so its gradient is zero already.
        let near = len.cmple(Vec4::splat(COINCIDENT_FRACTION * k.h));
        let e = (Vec4::splat(k.h) - len).max(Vec4::ZERO);
        let f = Vec4::select(near, Vec4::ZERO, Vec4::splat(c.grad_factor) * e * e / len);
        let (mut gx, mut gy) = (dx * f, dy * f);
        let valid = lanes.cmpgt(Vec4::ZERO);
        if (near & valid).any() {
            for (l, &j) in js.iter().enumerate() {
                if near.test(l) && valid.test(l) {
                    let g = Self::coincident(c, i, j);
                    (gx[l], gy[l]) = (g.x, g.y);
                }
            }
        }
        Self { gx, gy, w }
    }

    /// (m/ρ₀)∇W_ij of slots `i` and `j` at the same place. Coincident particles have no
    /// direction: they are pushed apart along the spiky gradient's finite limit, oppositely
    /// for the two, as WCSPH does.
    pub(crate) fn coincident(c: &Consts, i: usize, j: usize) -> Vec2 {
        c.kernels.spiky_grad_limit(if i < j { -Vec2::X } else { Vec2::X }) * c.volume
    }

    /// W (poly6) at squared distances `r2`, times `lanes`. Padding sits at r = 0, where W is
    /// largest: its lane factor 0 zeroes it (exactly; W is finite, and ×1 leaves the real
    /// lanes as they are).
    #[inline]
    pub(crate) fn poly6(c: &Consts, r2: Vec4, lanes: Vec4) -> Vec4 {
        let d = (Vec4::splat(c.kernels.h2) - r2).max(Vec4::ZERO);
        Vec4::splat(c.kernels.poly6_factor()) * d * d * d * lanes
    }
}

/// One particle's density sums, four lanes wide.
#[derive(Default)]
pub(crate) struct DensitySums {
    /// Σ W.
    pub(crate) w: Vec4,
    /// Σ ∇_i C_i (x, y), without the walls.
    pub(crate) own_x: Vec4,
    pub(crate) own_y: Vec4,
    /// Σ |∇_j C_i|².
    pub(crate) grad2: Vec4,
}

impl DensitySums {
    #[inline]
    pub(crate) fn add(&mut self, t: &PairTerms) {
        self.w += t.w;
        self.own_x += t.gx;
        self.own_y += t.gy;
        self.grad2 += t.gx * t.gx + t.gy * t.gy;
    }

    /// (ρ, λ, compression) with the walls' terms `b`.
    pub(crate) fn constraint(&self, params: &SphParams, c: &Consts, b: &BoundaryTerms) -> (f32, f32, f32) {
        let rho0 = params.rest_density;
        // The share grows toward a wall; `push` is its negative gradient.
        let [w, own_x, own_y, grad2] = lane_sums([self.w, self.own_x, self.own_y, self.grad2]).to_array();
        let rho = params.mass * (w + c.self_w) + rho0 * b.share;
        let own = Vec2::new(own_x, own_y) - b.push;
        let err = (rho / rho0 - 1.0).max(0.0);
        (rho, -err / (grad2 + own.length_squared() + c.epsilon), err)
    }
}

/// Each vector's lane sum, (x + y) + (z + w), lane k holding the k-th's. glam's `element_sum`
/// adds lanes in the order of the target's registers (SSE natively, scalar in the browser), so
/// it rounds differently across targets; this fixed order keeps the browser build
/// bit-identical to the native one. Four at once: a 4×4 transpose (eight shuffles) and three
/// adds, where four single sums took twelve shuffles and twelve adds.
#[inline]
pub(crate) fn lane_sums(v: [Vec4; 4]) -> Vec4 {
    let t = Mat4::from_cols(v[0], v[1], v[2], v[3]).transpose();
    (t.x_axis + t.y_axis) + (t.z_axis + t.w_axis)
}

/// x_i − x_j for the four slots `js`, as x and y lanes.
#[inline]
pub(crate) fn offsets(xi: Vec2, pos: &[Vec2], js: [usize; 4]) -> (Vec4, Vec4) {
    // Four plain loads: built through an array, the lanes went via the stack.
    let (a, b, c, d) = (pos[js[0]], pos[js[1]], pos[js[2]], pos[js[3]]);
    (Vec4::splat(xi.x) - Vec4::new(a.x, b.x, c.x, d.x), Vec4::splat(xi.y) - Vec4::new(a.y, b.y, c.y, d.y))
}
