//! Levels: a world, a goal and limits, in a RON file. The goal is to deliver water through the
//! drain, or to fill a region (a cup) and hold it there; a spill region may be forbidden. The
//! limits are a water budget, an edit budget, the tools allowed and the preset. Stars: one for
//! the goal, two within the par time, three within the par edits (or water) too. A level carries
//! its reference solution: the inputs that win it, each with the fixed step it comes at.

use super::sandbox::{Change, Input as WorldInput, Sandbox};
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::geom::Aabb;
use crate::sim::maze::MazeSettings;
use crate::sim::maze::edits::Edit;
use crate::sim::physics::{PhysicsPatch, Preset};
use crate::sim::scene::Scene;
use crate::sim::scene::sources::Sources;
use crate::sim::settings::Choice;
use crate::sim::tools::Tool;
use serde::{Deserialize, Serialize};

/// The level format this build writes, and the newest it reads.
pub const LEVEL_VERSION: u32 = 1;

/// The longest a level may run (s).
pub const MAX_SECONDS: f32 = 3600.0;

/// Most inputs a solution or a replay may hold.
pub const MAX_INPUTS: usize = 100_000;

/// Longest name and hint (characters).
pub const MAX_TEXT: usize = 500;

/// Most bytes of level text read.
pub const MAX_LEVEL_BYTES: usize = 4 << 20;

/// What winning a level takes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Goal {
    /// Deliver `count` particles through the drain within `within` seconds.
    Deliver {
        /// Particles (1).
        count: u32,
        /// Seconds of simulated time (s).
        within: f32,
    },
    /// Hold `count` particles inside `region` for `hold` seconds on end, within `within`.
    Fill {
        /// The cup (m).
        region: Aabb,
        /// Particles (1).
        count: u32,
        /// How long they must stay (s).
        hold: f32,
        /// Seconds of simulated time (s).
        within: f32,
    },
}

impl Goal {
    /// The time the goal must be met in (s).
    pub fn within(&self) -> f32 {
        match *self {
            Goal::Deliver { within, .. } | Goal::Fill { within, .. } => within,
        }
    }
}

/// A region the water must keep out of: more than `most` particles in it at once loses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spill {
    /// The region (m).
    pub region: Aabb,
    /// Particles allowed in it at once (1).
    pub most: u32,
}

/// What a player may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LevelTool {
    /// Push or pull the water.
    Stir,
    /// Pour water.
    Pour,
    /// Erase water.
    EraseWater,
    /// Toggle a maze wall.
    Toggle,
    /// Draw a wall.
    Draw,
    /// Erase walls.
    EraseWalls,
    /// Move the source.
    MoveSource,
    /// Move the drain.
    MoveDrain,
    /// Build the maze again with another down bias (the rest of its settings stay).
    Bias,
}

/// A level's limits.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// The source stops after this many particles (`None`: it does not).
    pub water: Option<u32>,
    /// Changes to the world at most (toggles, drawn and erased walls, moves); undo gives one
    /// back (`None`: any number).
    pub edits: Option<u32>,
    /// The tools allowed (`None`: every one).
    pub tools: Option<Vec<LevelTool>>,
    /// The preset the level runs under, over the scene's physics.
    pub preset: Option<Preset>,
}

/// What earns the second and third stars.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stars {
    /// The second star: won within this many seconds (s).
    pub par_seconds: f32,
    /// The third: won with at most this many edits.
    #[serde(default)]
    pub par_edits: Option<u32>,
    /// Or the third: won with at most this much water used.
    #[serde(default)]
    pub par_water: Option<u32>,
}

/// One thing a player does that changes the simulation: what the fixed step consumes, and what a
/// replay holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum PlayInput {
    /// A pointer tool on the water.
    Tool(Tool),
    /// A change to the world, or undo and redo.
    World(WorldInput),
    /// New values for some settings (the panel's sliders and buttons).
    Settings(PhysicsPatch),
}

impl PlayInput {
    /// The tool it takes, if a level could forbid it.
    pub fn tool(&self) -> Option<LevelTool> {
        match self {
            Self::Tool(Tool::Push { .. } | Tool::Pull { .. }) => Some(LevelTool::Stir),
            Self::Tool(Tool::Pour { .. }) => Some(LevelTool::Pour),
            Self::Tool(Tool::Erase { .. }) => Some(LevelTool::EraseWater),
            Self::World(WorldInput::Change(c) | WorldInput::Stroke(c)) => match c {
                Change::Edit(Edit::Toggle(_)) => Some(LevelTool::Toggle),
                Change::Edit(Edit::Draw(_)) => Some(LevelTool::Draw),
                Change::Edit(Edit::Erase(_)) => Some(LevelTool::EraseWalls),
                Change::MoveSource(_) => Some(LevelTool::MoveSource),
                Change::MoveDrain(_) => Some(LevelTool::MoveDrain),
                Change::Regenerate(_) => Some(LevelTool::Bias),
                Change::Revert => None,
            },
            Self::World(_) | Self::Settings(_) => None,
        }
    }
}

/// An input and the fixed step it comes before (counted from the run's start).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timed {
    /// The fixed step (0: before the first).
    pub step: u64,
    /// The input.
    pub input: PlayInput,
}

/// A level as its file describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Level {
    /// The format's version.
    #[serde(default = "first_version")]
    pub version: u32,
    /// Its name.
    pub name: String,
    /// What it teaches, shown while it is played.
    #[serde(default)]
    pub hint: String,
    /// The world (a scene, usually a maze).
    pub scene: Scene,
    /// What winning takes.
    pub goal: Goal,
    /// A region the water must keep out of.
    #[serde(default)]
    pub spill: Option<Spill>,
    /// What may be used.
    #[serde(default)]
    pub limits: Limits,
    /// What earns the stars.
    pub stars: Stars,
    /// The inputs that win it.
    #[serde(default)]
    pub solution: Vec<Timed>,
}

fn first_version() -> u32 {
    1
}

impl Level {
    /// Parses and checks RON text; `origin` names it in messages.
    pub fn from_ron(text: &str, origin: &str) -> Result<Self, String> {
        if text.len() > MAX_LEVEL_BYTES {
            return Err(format!(
                "{origin}: the level is {} bytes, more than the {MAX_LEVEL_BYTES} a level may be",
                text.len()
            ));
        }
        let level: Level = ron::from_str(text)
            .map_err(|e| format!("{origin}:{}:{}: {}", e.span.start.line, e.span.start.col, e.code))?;
        level.finish().map_err(|e| format!("{origin}: {e}"))
    }

    /// The level made whole: its scene laid out (the preset applied), every value checked.
    pub fn finish(mut self) -> Result<Self, String> {
        if self.version == 0 || self.version > LEVEL_VERSION {
            return Err(format!(
                "version {} is not a level version this mazeflow reads (1..={LEVEL_VERSION})",
                self.version
            ));
        }
        if let Some(p) = self.limits.preset {
            self.scene.preset = Some(p);
        }
        self.scene = self.scene.finish().map_err(|e| format!("scene: {e}"))?;
        self.validate()?;
        Ok(self)
    }

    /// Checks every value; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        for (what, text) in [("name", &self.name), ("hint", &self.hint)] {
            if text.chars().count() > MAX_TEXT || text.contains(['\n', '\r']) && what == "name" {
                return Err(format!("{what} must be one line of at most {MAX_TEXT} characters"));
            }
        }
        let time = |what: &str, t: f32| -> Result<(), String> {
            if t.is_finite() && t > 0.0 && t <= MAX_SECONDS {
                Ok(())
            } else {
                Err(format!("{what} must be within 0 < t <= {MAX_SECONDS} s, got {t}"))
            }
        };
        let domain = self.scene.domain;
        let region = |what: &str, r: &Aabb| -> Result<(), String> {
            if r.is_valid() && r.size().min_element() > 0.0 && domain.overlaps(r) {
                Ok(())
            } else {
                Err(format!("{what} must be a box of positive size in the domain {domain}, got {r}"))
            }
        };
        let count = |what: &str, n: u32| -> Result<(), String> {
            if (1..=crate::sim::scene::MAX_PARTICLES as u32).contains(&n) {
                Ok(())
            } else {
                Err(format!("{what} must be within 1..={}, got {n}", crate::sim::scene::MAX_PARTICLES))
            }
        };
        match self.goal {
            Goal::Deliver { count: n, within } => {
                count("goal.count", n)?;
                time("goal.within", within)?;
                if self.scene.sinks.is_empty() {
                    return Err("goal: a level that asks for water delivered needs a drain (a sink)".into());
                }
            }
            Goal::Fill { region: r, count: n, hold, within } => {
                region("goal.region", &r)?;
                count("goal.count", n)?;
                time("goal.hold", hold)?;
                time("goal.within", within)?;
            }
        }
        if let Some(s) = &self.spill {
            region("spill.region", &s.region)?;
        }
        if let Some(w) = self.limits.water {
            count("limits.water", w)?;
        }
        time("stars.par_seconds", self.stars.par_seconds)?;
        if self.solution.len() > MAX_INPUTS {
            return Err(format!(
                "the solution holds {} inputs, more than the {MAX_INPUTS} allowed",
                self.solution.len()
            ));
        }
        let last = (f64::from(self.goal.within()) * 60.0).ceil() as u64 + 60;
        for (k, t) in self.solution.iter().enumerate() {
            if t.step > last {
                return Err(format!("solution[{k}] comes at step {}, after the level's time is up", t.step));
            }
            if k > 0 && t.step < self.solution[k - 1].step {
                return Err(format!("solution[{k}] comes before the input ahead of it"));
            }
        }
        Ok(())
    }

    /// A hash of everything the level is (its RON), so a replay names the level it was made on.
    pub fn fingerprint(&self) -> u64 {
        let text = ron::to_string(&Level { solution: Vec::new(), ..self.clone() }).unwrap_or_default();
        text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
    }

    /// Whether the level lets `input` be made now, with `sandbox` as it stands; why not if not.
    pub fn allows(&self, input: &PlayInput, sandbox: &Sandbox) -> Result<(), String> {
        if let (Some(tool), Some(allowed)) = (input.tool(), &self.limits.tools)
            && !allowed.contains(&tool)
        {
            return Err(format!("this level does not allow the {tool:?} tool"));
        }
        if let (PlayInput::Settings(_), Some(preset)) = (input, self.limits.preset) {
            return Err(format!("this level fixes the physics: the {} preset", preset.name()));
        }
        let PlayInput::World(WorldInput::Change(change)) = input else { return Ok(()) };
        let fixed = || Err("in a level the maze stays as it is: restart the level (R) to begin again".to_string());
        match change {
            Change::Revert => return fixed(),
            // Only the bias may change, so the level stays the one its file describes.
            Change::Regenerate(asked) => match sandbox.spec() {
                Some(now) if MazeSettings { bias: asked.bias, ..now.settings } == *asked => {}
                _ => return fixed(),
            },
            _ => {}
        }
        match self.limits.edits {
            Some(most) if sandbox.history().0 >= most as usize => {
                Err(format!("this level allows {most} edits; undo one (Ctrl+Z) to make another"))
            }
            _ => Ok(()),
        }
    }
}

/// How a level ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// The goal was met.
    Won {
        /// When (s of simulated time).
        seconds: f64,
        /// 1 to 3.
        stars: u8,
    },
    /// It cannot be met now.
    Lost {
        /// Why, for the lose screen.
        why: String,
    },
}

/// Where a level run stands, for the goal bar.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Progress {
    /// Particles delivered, or held in the cup.
    pub count: u32,
    /// What the goal asks.
    pub goal: u32,
    /// How long the cup has been held (s; 0 for a delivery).
    pub held: f32,
    /// Simulated time so far (s).
    pub seconds: f64,
    /// The time the goal must be met in (s).
    pub within: f32,
    /// Water the source may still pour (`None`: no budget).
    pub water_left: Option<u32>,
    /// Edits left (`None`: no budget).
    pub edits_left: Option<u32>,
    /// Particles in the spill region now.
    pub spilled: u32,
}

/// A level being played: its rules applied after every fixed step.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelRun {
    /// The level.
    pub level: Level,
    /// How it ended, once it has.
    pub outcome: Option<Outcome>,
    /// Where it stands.
    pub progress: Progress,
}

impl LevelRun {
    /// A fresh run of `level`.
    pub fn new(level: Level) -> Self {
        let progress = Progress { within: level.goal.within(), ..Progress::default() };
        Self { level, outcome: None, progress }
    }

    /// The water budget's cap on the sources: how many particles they may still emit.
    pub fn water_left(&self, sources: &Sources) -> Option<u64> {
        self.level.limits.water.map(|w| u64::from(w).saturating_sub(sources.emitted))
    }

    /// Judges the run after a fixed step: the water in the regions, the drained count, the time,
    /// the edits made (`edits`, the sandbox's undo depth). The outcome, once reached, stays.
    pub fn judge(&mut self, store: &ParticleStore, sources: &Sources, seconds: f64, dt: f32, edits: usize) {
        let inside = |r: &Aabb| store.pos.iter().filter(|p| r.contains(**p)).count() as u32;
        let p = &mut self.progress;
        p.seconds = seconds;
        p.water_left =
            self.level.limits.water.map(|w| w.saturating_sub(sources.emitted.min(u64::from(u32::MAX)) as u32));
        p.edits_left = self.level.limits.edits.map(|e| e.saturating_sub(edits as u32));
        p.spilled = self.level.spill.as_ref().map_or(0, |s| inside(&s.region));
        let (met, goal) = match self.level.goal {
            Goal::Deliver { count, .. } => {
                p.count = sources.drained.min(u64::from(u32::MAX)) as u32;
                (p.count >= count, count)
            }
            Goal::Fill { region, count, hold, .. } => {
                p.count = inside(&region);
                p.held = if p.count >= count { p.held + dt } else { 0.0 };
                (p.held >= hold, count)
            }
        };
        p.goal = goal;
        if self.outcome.is_some() {
            return;
        }
        let within = f64::from(self.level.goal.within());
        self.outcome = if let Some(s) = self.level.spill.as_ref().filter(|s| p.spilled > s.most) {
            Some(Outcome::Lost {
                why: format!("{} particles spilled into the forbidden region (at most {})", p.spilled, s.most),
            })
        } else if met {
            Some(Outcome::Won { seconds, stars: self.stars(seconds, edits, sources.emitted) })
        } else if seconds > within + 1e-6 {
            Some(Outcome::Lost { why: format!("the time is up: {:.0} s", within) })
        } else {
            None
        };
    }

    /// The stars a win at `seconds` with `edits` and `water` used earns.
    fn stars(&self, seconds: f64, edits: usize, water: u64) -> u8 {
        let s = &self.level.stars;
        let quick = seconds <= f64::from(s.par_seconds) + 1e-6;
        let thrifty = match (s.par_edits, s.par_water) {
            (Some(e), _) => edits <= e as usize,
            (None, Some(w)) => water <= u64::from(w),
            (None, None) => true,
        };
        1 + u8::from(quick) + u8::from(quick && thrifty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::maze::MazeSettings;
    use crate::sim::scene::pour::{self, PourMaze};
    use glam::Vec2;

    fn level(goal: Goal) -> Level {
        Level {
            version: 1,
            name: "t".into(),
            hint: String::new(),
            scene: pour::build(&PourMaze::new(MazeSettings { width: 4, height: 4, ..MazeSettings::default() }, 300)),
            goal,
            spill: None,
            limits: Limits::default(),
            stars: Stars { par_seconds: 10.0, par_edits: Some(1), par_water: None },
            solution: vec![],
        }
    }

    #[test]
    fn a_delivery_is_won_when_the_drain_has_counted_it_with_the_stars_it_earned() {
        let mut run = LevelRun::new(level(Goal::Deliver { count: 5, within: 20.0 }));
        let (store, mut sources) = (ParticleStore::default(), Sources::default());
        run.judge(&store, &sources, 1.0, 1.0 / 60.0, 0);
        assert_eq!(run.outcome, None);
        sources.drained = 5;
        run.judge(&store, &sources, 8.0, 1.0 / 60.0, 1);
        assert_eq!(run.outcome, Some(Outcome::Won { seconds: 8.0, stars: 3 }));
        // Late, or with more edits: fewer stars.
        let mut late = LevelRun::new(level(Goal::Deliver { count: 5, within: 20.0 }));
        late.judge(&store, &sources, 12.0, 1.0 / 60.0, 0);
        assert_eq!(late.outcome, Some(Outcome::Won { seconds: 12.0, stars: 1 }));
        let mut busy = LevelRun::new(level(Goal::Deliver { count: 5, within: 20.0 }));
        busy.judge(&store, &sources, 9.0, 1.0 / 60.0, 3);
        assert_eq!(busy.outcome, Some(Outcome::Won { seconds: 9.0, stars: 2 }));
    }

    #[test]
    fn a_cup_must_be_held_and_time_and_spills_lose() {
        let region = Aabb::from_corners(Vec2::new(0.1, 0.1), Vec2::new(0.5, 0.5));
        let mut run = LevelRun::new(level(Goal::Fill { region, count: 2, hold: 0.5, within: 5.0 }));
        let mut store = ParticleStore::default();
        store.push(Vec2::splat(0.2), Vec2::ZERO);
        store.push(Vec2::splat(0.3), Vec2::ZERO);
        let sources = Sources::default();
        for k in 0..29 {
            run.judge(&store, &sources, f64::from(k) / 60.0, 1.0 / 60.0, 0);
        }
        assert_eq!(run.outcome, None, "held for under half a second");
        run.judge(&store, &sources, 0.5, 1.0 / 60.0, 0);
        run.judge(&store, &sources, 0.52, 1.0 / 60.0, 0);
        assert!(matches!(run.outcome, Some(Outcome::Won { .. })));
        let mut slow = LevelRun::new(level(Goal::Fill { region, count: 3, hold: 0.5, within: 5.0 }));
        slow.judge(&store, &sources, 5.1, 1.0 / 60.0, 0);
        assert!(matches!(slow.outcome, Some(Outcome::Lost { .. })));
        let mut spilt = level(Goal::Fill { region, count: 3, hold: 0.5, within: 5.0 });
        spilt.spill = Some(Spill { region, most: 1 });
        let mut spilt = LevelRun::new(spilt);
        spilt.judge(&store, &sources, 0.1, 1.0 / 60.0, 0);
        assert!(matches!(spilt.outcome, Some(Outcome::Lost { ref why }) if why.contains("spilled")));
    }

    #[test]
    fn limits_refuse_what_they_forbid() {
        let mut l = level(Goal::Deliver { count: 5, within: 20.0 });
        l.limits = Limits { edits: Some(1), tools: Some(vec![LevelTool::Toggle]), ..Limits::default() };
        let mut sandbox = Sandbox::new(&l.scene);
        let toggle =
            PlayInput::World(WorldInput::Change(Change::Edit(Edit::Toggle(crate::sim::maze::edits::Edge::Vertical {
                col: 1,
                row: 1,
            }))));
        assert_eq!(l.allows(&toggle, &sandbox), Ok(()));
        let pour = PlayInput::Tool(Tool::Pour { at: Vec2::ONE, radius: 0.1, rate: 100.0, seconds: 0.1 });
        assert!(l.allows(&pour, &sandbox).unwrap_err().contains("Pour"));
        let PlayInput::World(w) = toggle else { unreachable!() };
        sandbox.input(w).unwrap();
        assert!(l.allows(&toggle, &sandbox).unwrap_err().contains("allows 1 edits"));
        assert_eq!(l.allows(&PlayInput::World(WorldInput::Undo), &sandbox), Ok(()));
        let regen = PlayInput::World(WorldInput::Change(Change::Regenerate(MazeSettings::default())));
        assert!(l.allows(&regen, &sandbox).is_err());
    }

    #[test]
    fn only_the_bias_may_change_where_a_level_allows_it() {
        let mut l = level(Goal::Deliver { count: 5, within: 20.0 });
        l.limits.tools = Some(vec![LevelTool::Bias]);
        let sandbox = Sandbox::new(&l.scene);
        let now = sandbox.spec().unwrap().settings;
        let regen = |s: MazeSettings| PlayInput::World(WorldInput::Change(Change::Regenerate(s)));
        assert_eq!(l.allows(&regen(MazeSettings { bias: 0.9, ..now }), &sandbox), Ok(()));
        assert!(l.allows(&regen(MazeSettings { seed: now.seed + 1, ..now }), &sandbox).is_err());
        l.limits.tools = Some(vec![LevelTool::Toggle]);
        assert!(l.allows(&regen(MazeSettings { bias: 0.9, ..now }), &sandbox).is_err());
    }

    #[test]
    fn mutated_levels_are_refused_in_one_line_or_read_whole() {
        use rand::{Rng, RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
        let texts: Vec<&str> = crate::sim::play::pack::LEVELS.iter().map(|(_, t)| *t).collect();
        let (mut read, mut refused) = (0, 0);
        for k in 0..1500 {
            let mut text: Vec<u8> = texts[k % texts.len()].bytes().collect();
            for _ in 0..rng.random_range(1..4) {
                let at = rng.random_range(0..text.len());
                match rng.next_u32() % 4 {
                    0 => text.truncate(at),
                    1 => text[at] = b"0123456789.-e,()[]:xyz"[rng.random_range(0..22)],
                    2 => text.insert(at, b'9'),
                    _ => {
                        text.remove(at);
                    }
                }
                if text.is_empty() {
                    text.push(b'(');
                }
            }
            match Level::from_ron(&String::from_utf8_lossy(&text), "fuzz") {
                Ok(l) => {
                    read += 1;
                    assert!(l.validate().is_ok() && l.goal.within().is_finite());
                }
                Err(e) => {
                    refused += 1;
                    assert!(!e.contains('\n') && e.starts_with("fuzz"), "{e}");
                }
            }
        }
        assert!(read > 0 && refused > 0, "{read} read, {refused} refused");
    }
}
