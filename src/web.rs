//! The browser build's line to its page: each frame the app writes what it is doing into the
//! page's root element as `<html data-mazeflow='{"frame":…}'>`, JSON the page and its browser
//! test (`web/test.mjs`) read to know it runs, how many particles it holds and whether the count
//! is exact.

use crate::plugins::fluid_plugin::{FluidCounters, Particles};
#[cfg(target_arch = "wasm32")]
use crate::plugins::maze_plugin::MazeConfig;
use crate::plugins::scene_plugin::SceneSources;
use crate::view::ViewMode;
#[cfg(target_arch = "wasm32")]
use bevy::diagnostic::FrameCount;
use bevy::prelude::*;
use serde::Serialize;

/// The attribute of `<html>` the status goes in.
pub const STATUS_ATTRIBUTE: &str = "data-mazeflow";

/// The fixed step after which the page is told the particles' fingerprint: 5 simulated seconds,
/// before the browser test touches anything, so `mazeflow headless --seconds 5` must match it.
pub const CHECK_STEP: u64 = 300;

/// The particles' fingerprint after [`CHECK_STEP`] fixed steps, once they have been run.
#[derive(Resource, Clone, Debug, Default)]
pub struct CheckFingerprint(pub Option<u64>);

/// Records [`CheckFingerprint`] at the end of fixed step [`CHECK_STEP`].
pub fn record_fingerprint(
    counters: Res<FluidCounters>,
    particles: Res<Particles>,
    mut check: ResMut<CheckFingerprint>,
) {
    if counters.steps == CHECK_STEP && check.0.is_none() {
        check.0 = Some(particles.fingerprint());
    }
}

/// What the page is told about the app.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Status {
    /// Frames drawn.
    pub frame: u32,
    /// Particles alive.
    pub live: usize,
    /// Their mean speed (m/s): how the page sees the water move.
    #[serde(serialize_with = "finite_or_minus_one")]
    pub mean_speed: f32,
    /// Their mean horizontal velocity (m/s): how the page sees a drag push the water along.
    #[serde(serialize_with = "finite_or_zero")]
    pub mean_vx: f32,
    /// The maze's seed.
    pub seed: u64,
    /// [`CheckFingerprint`].
    #[serde(serialize_with = "hex")]
    pub check: Option<u64>,
    /// The particle view shown.
    #[serde(serialize_with = "view_name")]
    pub view: ViewMode,
}

/// The JSON line: a [`Status`] with the counts and clocks around it.
#[derive(Serialize)]
struct Line {
    #[serde(flatten)]
    status: Status,
    emitted: u64,
    drained: u64,
    erased: u64,
    rebuilds: u64,
    sim_time: f64,
    sim_seconds: f64,
    check_step: u64,
}

// JSON has no NaN: a non-finite mean reads as an impossible −1 speed (and 0 velocity).
fn finite_or_minus_one<S: serde::Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f32(if v.is_finite() { *v } else { -1.0 })
}

fn finite_or_zero<S: serde::Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f32(if v.is_finite() { *v } else { 0.0 })
}

// In hex, as the headless JSON has it: a u64 does not survive JavaScript's numbers.
fn hex<S: serde::Serializer>(v: &Option<u64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(c) => s.serialize_str(&format!("{c:016x}")),
        None => s.serialize_none(),
    }
}

fn view_name<S: serde::Serializer>(v: &ViewMode, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.name())
}

/// The app's state as one line of JSON: [`Status`], the emitted, drained and erased particle
/// counts, the wall rebuilds, the simulated time (s), the simulation's wall-clock total (s) and
/// [`CHECK_STEP`].
pub fn status_json(status: Status, sources: &SceneSources, counters: &FluidCounters) -> String {
    let line = Line {
        status,
        emitted: sources.emitted,
        drained: sources.drained,
        erased: sources.erased,
        rebuilds: counters.wall_rebuilds,
        sim_time: counters.sim_time,
        sim_seconds: counters.wall_seconds,
        check_step: CHECK_STEP,
    };
    // Plain numbers and strings: serialising cannot fail.
    serde_json::to_string(&line).unwrap_or_default()
}

/// Writes [`status_json`] into the page.
#[cfg(target_arch = "wasm32")]
pub fn report(
    frame: Res<FrameCount>,
    particles: Res<Particles>,
    sources: Res<SceneSources>,
    counters: Res<FluidCounters>,
    maze: Res<MazeConfig>,
    check: Res<CheckFingerprint>,
    view: Res<ViewMode>,
) {
    let live = particles.len();
    let n = live.max(1) as f32;
    let mean_speed = particles.vel.iter().map(|v| v.length()).sum::<f32>() / n;
    let mean_vx = particles.vel.iter().map(|v| v.x).sum::<f32>() / n;
    let status = Status { frame: frame.0, live, mean_speed, mean_vx, seed: maze.seed, check: check.0, view: *view };
    let text = status_json(status, &sources, &counters);
    if let Some(root) = web_sys::window().and_then(|w| w.document()).and_then(|d| d.document_element()) {
        // A page without the attribute only loses the status; the app runs on.
        let _ = root.set_attribute(STATUS_ATTRIBUTE, &text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_status_is_json_with_the_counts() {
        let mut sources = SceneSources::default();
        (sources.emitted, sources.drained, sources.erased) = (120, 7, 3);
        let counters = FluidCounters::default();
        let status = Status {
            frame: 42,
            live: 110,
            mean_speed: f32::NAN,
            mean_vx: 0.5,
            seed: 9,
            check: Some(0xab),
            view: ViewMode::Speed,
        };
        let v: serde_json::Value = serde_json::from_str(&status_json(status, &sources, &counters)).unwrap();
        assert_eq!(v["frame"], 42);
        assert_eq!(v["live"], 110);
        assert_eq!(
            v["emitted"].as_u64().unwrap() - v["drained"].as_u64().unwrap() - v["erased"].as_u64().unwrap(),
            110
        );
        assert_eq!(v["seed"], 9);
        assert_eq!(v["mean_speed"], -1.0, "a non-finite speed still makes JSON");
        assert_eq!(v["mean_vx"], 0.5);
        assert_eq!(v["check"], "00000000000000ab");
        assert_eq!(v["view"], "speed");
    }
}
