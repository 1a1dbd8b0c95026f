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
#[derive(Clone, Copy, Debug, Default)]
pub struct Status {
    /// Frames drawn.
    pub frame: u32,
    /// Particles alive.
    pub live: usize,
    /// Their mean speed (m/s): how the page sees the water move.
    pub mean_speed: f32,
    /// Their mean horizontal velocity (m/s): how the page sees a drag push the water along.
    pub mean_vx: f32,
    /// The maze's seed.
    pub seed: u64,
    /// [`CheckFingerprint`].
    pub check: Option<u64>,
    /// The particle view shown.
    pub view: ViewMode,
}

/// The app's state as one line of JSON: [`Status`], the emitted, drained and erased particle
/// counts, the wall rebuilds, the simulated time (s) and the simulation's wall-clock total (s).
pub fn status_json(status: Status, sources: &SceneSources, counters: &FluidCounters) -> String {
    let Status { frame, live, mean_speed, mean_vx, seed, check, view } = status;
    // In hex, as the headless JSON has it: a u64 does not survive JavaScript's numbers.
    let check = check.map_or("null".to_string(), |c| format!(r#""{c:016x}""#));
    // JSON has no NaN: a non-finite mean reads as an impossible −1 speed (and 0 velocity).
    let speed = if mean_speed.is_finite() { mean_speed } else { -1.0 };
    let vx = if mean_vx.is_finite() { mean_vx } else { 0.0 };
    format!(
        concat!(
            r#"{{"frame":{},"live":{},"mean_speed":{:.4},"mean_vx":{:.4},"seed":{},"emitted":{},"drained":{},"erased":{},"#,
            r#""rebuilds":{},"sim_time":{:.4},"sim_seconds":{:.6},"check_step":{},"check":{},"view":"{}"}}"#
        ),
        frame,
        live,
        speed,
        vx,
        seed,
        sources.emitted,
        sources.drained,
        sources.erased,
        counters.wall_rebuilds,
        counters.sim_time,
        counters.wall_seconds,
        CHECK_STEP,
        check,
        view.name()
    )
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
