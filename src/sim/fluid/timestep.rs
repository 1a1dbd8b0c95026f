//! The stable time step and the clock that splits a requested step into substeps.
//!
//! dt = min(0.25 h/(c_s + v_max), 0.125 h²/ν, 0.25 √(h/|a|_max)) (the PySPH / DualSPHysics form,
//! `docs/sph-reference.md`), evaluated every substep after the forces are known, so no setting
//! of step size, stiffness or viscosity can outrun it; with surface tension also the capillary
//! bound of [`capillary_dt`].

/// The largest stable substep (s) for support `h` (m), sound speed `c_s` (m/s), the fastest
/// particle `v_max` (m/s), kinematic viscosity `nu` (m²/s) and the largest acceleration `a_max`
/// (m/s²). Infinite when nothing bounds it (no particles, no forces).
pub fn stable_dt(h: f32, c_s: f32, v_max: f32, nu: f32, a_max: f32) -> f32 {
    // NaN inputs (a diverged state) must not yield a NaN or unbounded step.
    if [h, c_s, v_max, nu, a_max].iter().any(|x| x.is_nan()) {
        return 0.0;
    }
    let mut dt = f32::INFINITY;
    if c_s + v_max > 0.0 {
        dt = dt.min(0.25 * h / (c_s + v_max));
    }
    if nu > 0.0 {
        dt = dt.min(0.125 * h * h / nu);
    }
    if a_max > 0.0 {
        dt = dt.min(0.25 * (h / a_max).sqrt());
    }
    dt
}

/// Brackbill, Kothe & Zemach (1992)'s capillary bound √(ρ̄ Δx³ / (2π σ)) (s) for rest density
/// `rho` (kg/m³), particle spacing `dx` (m) and surface tension `sigma` (N/m): the longest step
/// in which a capillary wave as short as the spacing stays resolved. ρ̄ is the mean density of
/// the two sides, here water and void, so ρ/2. Infinite without tension; 0 for NaN input.
pub fn capillary_dt(rho: f32, dx: f32, sigma: f32) -> f32 {
    if [rho, dx, sigma].iter().any(|x| x.is_nan()) {
        return 0.0;
    }
    if sigma <= 0.0 {
        return f32::INFINITY;
    }
    (0.5 * rho.max(0.0) * dx.max(0.0).powi(3) / (std::f32::consts::TAU * sigma)).sqrt()
}

/// Splits one requested step into substeps no longer than the stable bound.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SubstepClock {
    /// Simulated time still to cover in the current step (s).
    pub remaining: f32,
    /// Substeps taken in the current step.
    pub taken: u32,
    /// At least this many substeps per step (the user's setting).
    pub min_substeps: u32,
    /// At most this many substeps per step; time left over when it binds is dropped.
    pub max_substeps: u32,
    /// Length of the substep in progress (s).
    pub dt: f32,
    /// Length of the requested step (s).
    pub step: f32,
}

impl SubstepClock {
    /// Starts a step of `step` seconds.
    pub fn begin(&mut self, step: f32, min_substeps: u32, max_substeps: u32) {
        let step = if step.is_finite() { step.max(0.0) } else { 0.0 };
        *self = Self {
            remaining: step,
            step,
            taken: 0,
            min_substeps: min_substeps.max(1),
            max_substeps: max_substeps.max(min_substeps.max(1)),
            dt: 0.0,
        };
    }

    /// Whether another substep is due.
    pub fn wants_more(&self) -> bool {
        self.remaining > 0.0 && self.taken < self.max_substeps
    }

    /// Picks the next substep's length from the stable bound (s) and books it.
    pub fn advance(&mut self, bound: f32) -> f32 {
        let floor = self.step / self.min_substeps as f32;
        // Spread the time left evenly over the substeps it needs; the slack keeps float round-off
        // from asking for a needless extra one.
        let left = (self.remaining / bound.min(floor) * (1.0 - 1e-5)).ceil().max(1.0);
        let dt = (self.remaining / left).min(self.remaining);
        self.remaining -= dt;
        if self.remaining < self.step * 1e-6 {
            self.remaining = 0.0;
        }
        self.taken += 1;
        self.dt = dt;
        dt
    }

    /// Books only `taken` (s) of the substep [`Self::advance`] just handed out: the rest goes back
    /// to the time still to cover (the PBF governor took a shorter step).
    pub fn shorten(&mut self, taken: f32) {
        let taken = taken.clamp(0.0, self.dt);
        self.remaining += self.dt - taken;
        self.dt = taken;
    }

    /// Whether the cap cut this step short (time was dropped, the run slowed down).
    pub fn capped(&self) -> bool {
        self.remaining > 0.0 && self.taken >= self.max_substeps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bound_takes_the_tightest_limit() {
        let h = 0.02;
        assert_eq!(stable_dt(h, 50.0, 0.0, 0.0, 0.0), 0.25 * h / 50.0);
        assert_eq!(stable_dt(h, 50.0, 0.0, 10.0, 0.0), 0.125 * h * h / 10.0);
        assert_eq!(stable_dt(h, 0.0, 0.0, 0.0, 1e6), 0.25 * (h / 1e6f32).sqrt());
        assert_eq!(stable_dt(h, 0.0, 0.0, 0.0, 0.0), f32::INFINITY);
        assert_eq!(stable_dt(h, f32::NAN, 0.0, 0.0, 0.0), 0.0);
        // Water at 0.02 m spacing with σ = 0.0728 N/m: √(500 · 8e-6 / (2π · 0.0728)) = 0.0935 s.
        assert!((capillary_dt(1000.0, 0.02, 0.0728) - 0.0935).abs() < 1e-3);
        assert_eq!(capillary_dt(1000.0, 0.02, 0.0), f32::INFINITY);
        assert_eq!(capillary_dt(1000.0, f32::NAN, 1.0), 0.0);
        // Four times the tension halves the bound.
        let ratio = capillary_dt(1000.0, 0.02, 4.0) / capillary_dt(1000.0, 0.02, 1.0);
        assert!((ratio - 0.5).abs() < 1e-6);
    }

    #[test]
    fn clock_splits_a_step_into_bounded_even_substeps() {
        let mut c = SubstepClock::default();
        c.begin(1.0 / 60.0, 1, 1000);
        let mut total = 0.0;
        while c.wants_more() {
            let dt = c.advance(1e-3);
            assert!(dt <= 1e-3 + 1e-9);
            total += dt;
        }
        assert_eq!(c.taken, 17);
        assert!((total - 1.0 / 60.0).abs() < 1e-6 && !c.capped());
    }

    #[test]
    fn clock_honours_min_substeps_and_reports_the_cap() {
        let mut c = SubstepClock::default();
        c.begin(0.1, 4, 8);
        while c.wants_more() {
            c.advance(f32::INFINITY);
        }
        assert_eq!(c.taken, 4);
        c.begin(0.1, 1, 8);
        while c.wants_more() {
            c.advance(1e-4);
        }
        assert_eq!(c.taken, 8);
        assert!(c.capped());
        c.begin(f32::NAN, 0, 0);
        assert!(!c.wants_more());
    }
}
