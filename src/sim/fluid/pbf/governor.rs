//! PBF's substep governor: the step the CFL bound allows, and the halving of a step whose
//! solve broke a bound.

use super::consts::{GOVERNOR_BOUND, MAX_HALVINGS, MIN_DT_FRACTION, positive_or};
use super::iterate::solve_once;
use super::{Ctx, PbfReport, PbfScratch};
use crate::sim::fluid::params::SphParams;
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::physics::Physics;

/// Stage 2 for PBF: predicts positions over `dt` (the last substep was `last_dt`, 0 on a run's
/// first) and runs the constraint iterations. The governor halves the step (up to
/// [`MAX_HALVINGS`] times) while it breaks a bound: a particle moving more than `cfl` h in it (a
/// speed jumped since the step was chosen), or one left compressed past [`GOVERNOR_BOUND`]. A
/// halving that does not cut the compression by a tenth is undone. Returns the density errors of
/// the last iteration and the step taken, which the caller's clock must book instead of `dt`.
pub fn solve(ctx: &Ctx, store: &mut ParticleStore, scratch: &mut PbfScratch, dt: f32, last_dt: f32) -> PbfReport {
    let (params, physics) = (ctx.params, ctx.physics);
    // The CFL floor (the bound at any speed), halved as often as the governor may: the clock
    // hands halved-off time back as the next substep, so without a floor, halving every
    // substep would cover the frame like Zeno, never ending.
    let min_dt = stable_substep(params, physics, f32::MAX) / (1u32 << MAX_HALVINGS) as f32;
    let cfl = positive_or(physics.cfl, Physics::default().cfl);
    scratch.vel0.clone_from(&store.vel);
    let mut dt = dt;
    let mut halvings = 0;
    let mut last_error: Option<f32> = None;
    loop {
        let gain = kick(params, dt, last_dt);
        let fastest = scratch.vel0.iter().map(|v| (*v + gain).length_squared()).fold(0.0, f32::max);
        let too_fast = fastest.sqrt() * dt > cfl * ctx.c.kernels.h;
        let can_halve = halvings < MAX_HALVINGS && 0.5 * dt >= min_dt;
        if too_fast && can_halve {
            // Cheap: the speed is known before any solve.
            dt *= 0.5;
            halvings += 1;
            continue;
        }
        let mut report = solve_once(ctx, store, scratch, dt, gain);
        let futile = last_error.is_some_and(|e| report.max_error > 0.9 * e);
        if futile {
            // Halving did not help (too few iterations to hold the density at any step, say):
            // go back to the longer step.
            dt *= 2.0;
            halvings -= 1;
            roll_back(store, scratch);
            report = solve_once(ctx, store, scratch, dt, kick(params, dt, last_dt));
        }
        if futile || !can_halve || report.max_error <= GOVERNOR_BOUND {
            report.halvings = halvings;
            report.dt = dt;
            return report;
        }
        // Roll back to the start of the substep and try half of it.
        roll_back(store, scratch);
        last_error = Some(report.max_error);
        dt *= 0.5;
        halvings += 1;
    }
}

/// The velocity gravity adds over a substep of `dt` after one of `last_dt`: g ½(Δt_prev + Δt).
/// The velocities are the substeps' mean ones, (x* − x)/Δt, which belong to their middles, so
/// this is what carries one middle to the next, and free fall comes out exact at any sequence
/// of substeps (half a step's worth on a run's first).
fn kick(params: &SphParams, dt: f32, last_dt: f32) -> glam::Vec2 {
    params.gravity * (0.5 * (last_dt + dt))
}

/// Restores the positions and velocities the substep started from.
fn roll_back(store: &mut ParticleStore, scratch: &PbfScratch) {
    store.pos.copy_from_slice(&store.prev);
    store.vel.copy_from_slice(&scratch.vel0);
}

/// The substep PBF may take: at most `max_dt`, and a particle moving at `max_speed` crosses at
/// most `cfl` h, but never below `max_dt` / [`MIN_DT_FRACTION`]. Never zero, NaN or infinite.
///
/// The floor matters: speeds are measured from position changes, so at tiny steps the
/// rounding of resting positions reads as speed, which shortened the step further, and a tank
/// of water spiralled down to steps of 1e-14 s (then 0/0) without it.
pub fn stable_substep(params: &SphParams, physics: &Physics, max_speed: f32) -> f32 {
    let d = Physics::default();
    let (max_dt, cfl) = (positive_or(physics.max_dt, d.max_dt), positive_or(physics.cfl, d.cfl));
    let dt = if max_speed.is_finite() && max_speed > 0.0 { max_dt.min(cfl * params.h / max_speed) } else { max_dt };
    dt.max(max_dt / MIN_DT_FRACTION)
}
