//! The browser build's line to its page: each frame the app writes what it is doing into the
//! page's root element as `<html data-mazeflow='{"frame":…}'>`, JSON the page and its browser
//! test (`web/test.mjs`) read to know it runs, how many particles it holds, whether the count
//! is exact and which walls stand. The page's URL carries the maze's share code (`#mf1-…`): it
//! is read when the page opens and follows every change without adding to the history.

#[cfg(target_arch = "wasm32")]
use crate::plugins::fluid_plugin::FluidConfig;
use crate::plugins::fluid_plugin::{FluidCounters, Particles};
#[cfg(target_arch = "wasm32")]
use crate::plugins::sandbox_plugin::{MazeConfig, SandboxState};
use crate::plugins::scene_plugin::SceneSources;
use crate::sim::play::daily;
use crate::sim::play::level::Level;
use crate::sim::play::replay::LevelRef;
#[cfg(target_arch = "wasm32")]
use crate::ui::tools::ActiveTool;
#[cfg(target_arch = "wasm32")]
use crate::view::MainCamera;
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

/// What the page is told about a level being played.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LevelStatus {
    /// Its name.
    pub name: String,
    /// `playing`, `won` or `lost`.
    pub outcome: &'static str,
    /// Whether it waits for its start, or is paused.
    pub paused: bool,
    /// Particles delivered or held, and what the goal asks.
    pub count: u32,
    /// What the goal asks.
    pub goal: u32,
    /// The run's result once it ended, as `mazeflow replay` prints it.
    pub result: Option<crate::sim::play::session::RunResult>,
    /// The run's replay code once it ended.
    pub replay: Option<String>,
    /// Where on the page (CSS px) the wall the level's reference solution toggles first is: what
    /// the browser test taps to win it.
    pub solution_probe: Option<(f32, f32)>,
}

/// What the page is told about the app.
#[derive(Clone, Debug, Default, Serialize)]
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
    /// A hash of the walls, as `mazeflow maze --code CODE --format json` prints it.
    #[serde(serialize_with = "hex")]
    pub walls_fingerprint: Option<u64>,
    /// Steps undo can take back.
    pub undo: usize,
    /// Changes to the world laid out so far.
    pub changes: u64,
    /// The active tool's name.
    pub tool: &'static str,
    /// Where on the page (CSS px from its top-left) the middle of a standing inner maze wall is,
    /// and whether a wall stands on that edge now: what the browser test taps to toggle.
    pub probe: Option<(f32, f32, bool)>,
    /// The level being played, if one is.
    pub level: Option<LevelStatus>,
}

/// The JSON line: a [`Status`] with the counts and clocks around it.
#[derive(Serialize)]
struct Line {
    #[serde(flatten)]
    status: Status,
    emitted: u64,
    drained: u64,
    erased: u64,
    recycled: u64,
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

/// The app's state as one line of JSON: [`Status`], the emitted, drained, erased and recycled particle
/// counts, the wall rebuilds, the simulated time (s), the simulation's wall-clock total (s) and
/// [`CHECK_STEP`].
pub fn status_json(status: Status, sources: &SceneSources, counters: &FluidCounters) -> String {
    let line = Line {
        status,
        emitted: sources.emitted,
        drained: sources.drained,
        erased: sources.erased,
        recycled: sources.recycled,
        rebuilds: counters.wall_rebuilds,
        sim_time: counters.sim_time,
        sim_seconds: counters.wall_seconds,
        check_step: CHECK_STEP,
    };
    // Plain numbers and strings: serialising cannot fail.
    serde_json::to_string(&line).unwrap_or_default()
}

/// What the report reads besides the fluid.
#[cfg(target_arch = "wasm32")]
#[derive(bevy::ecs::system::SystemParam)]
pub struct PageParams<'w, 's> {
    frame: Res<'w, FrameCount>,
    particles: Res<'w, Particles>,
    sources: Res<'w, SceneSources>,
    counters: Res<'w, FluidCounters>,
    maze: Res<'w, MazeConfig>,
    check: Res<'w, CheckFingerprint>,
    view: Res<'w, ViewMode>,
    sandbox: Option<Res<'w, SandboxState>>,
    config: Res<'w, FluidConfig>,
    tool: Res<'w, ActiveTool>,
    level: Option<Res<'w, crate::plugins::level_plugin::LevelState>>,
    time: Res<'w, Time<Virtual>>,
    camera: Single<'w, 's, (&'static Camera, &'static GlobalTransform), With<MainCamera>>,
}

/// Writes [`status_json`] into the page, and the share code into its URL when it changed.
#[cfg(target_arch = "wasm32")]
pub fn report(p: PageParams, mut code: Local<Option<((u64, u64), Option<String>)>>, mut shown: Local<Option<String>>) {
    let live = p.particles.len();
    let n = live.max(1) as f32;
    let mean_speed = p.particles.vel.iter().map(|v| v.length()).sum::<f32>() / n;
    let mean_vx = p.particles.vel.iter().map(|v| v.x).sum::<f32>() / n;
    let state = p.sandbox.as_deref();
    let (camera, transform) = *p.camera;
    let probe = state.and_then(|s| probe(s, camera, transform));
    let status = Status {
        frame: p.frame.0,
        live,
        mean_speed,
        mean_vx,
        seed: p.maze.seed,
        check: p.check.0,
        view: *p.view,
        walls_fingerprint: state.map(|s| s.sandbox.walls_fingerprint()),
        undo: state.map_or(0, |s| s.sandbox.history().0),
        changes: state.map_or(0, |s| s.changes),
        tool: p.tool.0.name(),
        probe,
        level: p.level.as_deref().map(|l| level_status(l, state, p.time.is_paused(), camera, transform)),
    };
    let text = status_json(status, &p.sources, &p.counters);
    let Some(window) = web_sys::window() else { return };
    if let Some(root) = window.document().and_then(|d| d.document_element()) {
        // A page without the attribute only loses the status; the app runs on.
        let _ = root.set_attribute(STATUS_ATTRIBUTE, &text);
    }
    // A level keeps its own link, so a reload plays it again.
    let now = match p.level.as_deref().and_then(|l| l.level_ref.as_ref()) {
        Some(r) => Some(level_link(r)),
        None => state.and_then(|s| crate::ui::world_panel::current_code(s, &p.config, &mut code)),
    };
    if now != *shown {
        if let (Some(c), Ok(history)) = (&now, window.history()) {
            // Replaced, not pushed: an edit is not a page to go back to.
            let _ = history.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(&format!("#{c}")));
        }
        *shown = now;
    }
}

/// The level's side of the status.
#[cfg(target_arch = "wasm32")]
fn level_status(
    l: &crate::plugins::level_plugin::LevelState,
    state: Option<&SandboxState>,
    paused: bool,
    camera: &Camera,
    transform: &GlobalTransform,
) -> LevelStatus {
    use crate::sim::maze::edits::Edit;
    use crate::sim::play::level::{Outcome, PlayInput};
    use crate::sim::play::sandbox::{Change, Input};
    let first = l.run.level.solution.iter().find_map(|t| match t.input {
        PlayInput::World(Input::Change(Change::Edit(Edit::Toggle(e)))) => Some(e),
        _ => None,
    });
    let solution_probe = first.zip(state.and_then(|s| s.sandbox.maze())).and_then(|(e, view)| {
        let at = camera.world_to_viewport(transform, view.layout.edge_rect(e).center().extend(0.0)).ok()?;
        Some((at.x, at.y))
    });
    LevelStatus {
        name: l.run.level.name.clone(),
        outcome: match l.run.outcome {
            None => "playing",
            Some(Outcome::Won { .. }) => "won",
            Some(Outcome::Lost { .. }) => "lost",
        },
        paused,
        count: l.run.progress.count,
        goal: l.run.progress.goal,
        result: l.result.clone(),
        replay: l.replay.as_ref().map(|r| r.code()),
        solution_probe,
    }
}

/// The first inner edge of the maze (in the edges' order) the generated maze has a wall on, and
/// where its middle is on the page, with whether a wall stands there now.
#[cfg(target_arch = "wasm32")]
fn probe(state: &SandboxState, camera: &Camera, transform: &GlobalTransform) -> Option<(f32, f32, bool)> {
    let spec = state.sandbox.spec()?;
    let generated = crate::sim::maze::Maze::generate(&spec.settings);
    let view = state.sandbox.maze()?;
    let edge = (0..generated.edge_count())
        .filter_map(|k| generated.edge_at(k))
        .find(|&e| generated.wall(e) && matches!(generated.edge_cells(e), (Some(_), Some(_))))?;
    let at = camera.world_to_viewport(transform, view.layout.edge_rect(edge).center().extend(0.0)).ok()?;
    Some((at.x, at.y, view.built.wall(edge)))
}

/// What a page's link opens.
#[derive(Clone, Debug)]
pub enum Link {
    /// A maze from its share code (`#mf1-…`).
    Scene(Box<crate::sim::scene::Scene>),
    /// A level of the pack (`#level-3`) or a day's maze (`#daily`, `#daily-2026-12-25`).
    Level(Box<Level>, LevelRef),
}

/// What the link text after the `#` opens; one line says why it cannot.
pub fn link(text: &str) -> Result<Link, String> {
    let level = |r: LevelRef| r.level().map(|l| Link::Level(Box::new(l), r));
    if let Some(n) = text.strip_prefix("level-") {
        let n: u32 = n.parse().map_err(|_| format!("#level-{n}: a level is named by its number, like #level-1"))?;
        return level(LevelRef::Pack(n));
    }
    if text == "daily" {
        return level(LevelRef::Daily(daily::format_date(daily::today())));
    }
    if let Some(date) = text.strip_prefix("daily-") {
        daily::parse_date(date)?;
        return level(LevelRef::Daily(date.to_string()));
    }
    crate::sim::play::code::decode(text).and_then(|s| s.scene()).map(|s| Link::Scene(Box::new(s)))
}

/// The link the page's URL holds after its `#`, if it holds one, or why it cannot be opened.
#[cfg(target_arch = "wasm32")]
pub fn link_from_url() -> Option<Result<Link, String>> {
    let hash = web_sys::window()?.location().hash().ok()?;
    let text = hash.strip_prefix('#').filter(|c| !c.is_empty())?;
    Some(link(text))
}

/// The link that opens `level` again, for the URL while it is played.
pub fn level_link(level: &LevelRef) -> String {
    match level {
        LevelRef::Pack(n) => format!("level-{n}"),
        LevelRef::Daily(date) => format!("daily-{date}"),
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
            walls_fingerprint: Some(0x12),
            undo: 1,
            changes: 2,
            tool: "stir",
            probe: Some((10.0, 20.0, true)),
            level: None,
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
        assert_eq!(v["walls_fingerprint"], "0000000000000012");
        assert_eq!(v["probe"][2], true);
    }

    #[test]
    fn links_open_levels_days_and_codes_and_say_why_not() {
        assert!(matches!(link("level-1"), Ok(Link::Level(l, LevelRef::Pack(1))) if l.name == "First drop"));
        assert!(matches!(link("daily-2026-12-25"), Ok(Link::Level(_, LevelRef::Daily(d))) if d == "2026-12-25"));
        assert!(matches!(link("daily"), Ok(Link::Level(..))));
        assert!(matches!(link("mf1-gAu5OLrH"), Ok(Link::Scene(_))));
        for bad in ["level-0", "level-999", "level-x", "daily-2026-02-30", "mf1-", "nonsense"] {
            let e = link(bad).unwrap_err();
            assert!(!e.is_empty() && !e.contains('\n'), "{bad}: {e}");
        }
        assert!(matches!(link(&level_link(&LevelRef::Pack(3))), Ok(Link::Level(_, LevelRef::Pack(3)))));
    }
}
