//! A session: a scene stepped with a player's inputs, and a level's rules if it is one. The
//! inputs are applied before the fixed step they come at and logged with it, which is all a
//! replay is: the same inputs at the same steps give the same particles, to the bit. The App
//! carries inputs out through the same core calls (`plugins::level_plugin`), so a run recorded in
//! the demo or the browser replays here exactly.

use super::level::{Level, LevelRun, Outcome, PlayInput, Timed};
use super::sandbox::{Sandbox, Touched};
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::scene::Scene;
use crate::sim::scene::sources::Sources;
use crate::sim::simulation::Simulation;
use serde::{Deserialize, Serialize};

/// The length of a fixed step (s): the demo's 60 Hz.
pub const STEP: f32 = 1.0 / 60.0;

/// What a finished level run comes to, as `mazeflow replay` and `mazeflow level verify` print it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Whether the goal was met.
    pub won: bool,
    /// Simulated time when the run ended (s).
    pub seconds: f64,
    /// Stars earned (0 when lost).
    pub stars: u8,
    /// Edits standing when it ended.
    pub edits: usize,
    /// Particles the source and the pour tool added.
    pub water_used: u64,
    /// The particles' fingerprint when it ended, in hex.
    pub fingerprint: String,
}

/// A scene stepped with a player's inputs.
#[derive(Clone, Debug)]
pub struct Session {
    /// The fluid, sources and tools.
    pub sim: Simulation,
    /// The world the player edits.
    pub sandbox: Sandbox,
    /// The level's rules, if it is one.
    pub run: Option<LevelRun>,
    /// Every input applied, with its step.
    pub log: Vec<Timed>,
    /// What the run came to, once its level ended.
    pub result: Option<RunResult>,
}

impl Session {
    /// A session on `scene`, with no level.
    pub fn new(scene: &Scene) -> Self {
        Self {
            sim: Simulation::from_scene(scene),
            sandbox: Sandbox::new(scene),
            run: None,
            log: Vec::new(),
            result: None,
        }
    }

    /// A session playing `level` from its start.
    pub fn level(level: &Level) -> Self {
        let mut session = Self::new(&level.scene);
        session.sim.sources.budget = level.limits.water.map(u64::from);
        session.run = Some(LevelRun::new(level.clone()));
        session
    }

    /// Fixed steps taken so far.
    pub fn steps(&self) -> u64 {
        self.sim.fluid.counters.steps
    }

    /// Applies `input` before the next fixed step (a level may refuse it: then nothing changed)
    /// and logs it.
    pub fn input(&mut self, input: PlayInput) -> Result<(), String> {
        apply(&mut self.sim, &mut self.sandbox, self.run.as_ref().map(|r| &r.level), input)?;
        self.log.push(Timed { step: self.steps(), input });
        Ok(())
    }

    /// One fixed step, then the level's judgement.
    pub fn step(&mut self) {
        self.sim.step(STEP);
        if let Some(run) = &mut self.run {
            let (store, sources) = (&self.sim.fluid.store, &self.sim.sources);
            let was = run.outcome.is_some();
            run.judge(store, sources, self.sim.fluid.counters.sim_time, STEP, self.sandbox.history().0);
            if !was && run.outcome.is_some() {
                self.result = Some(result_of(run, &self.sim, &self.sandbox));
            }
        }
    }

    /// Plays `inputs` (each before its step) until the level ends, or for `max_steps`; what it
    /// came to. Inputs a level refuses are skipped, as the demo refused them.
    pub fn play(&mut self, inputs: &[Timed], max_steps: u64) -> Option<RunResult> {
        let mut next = 0;
        while self.result.is_none() && self.steps() < max_steps {
            while let Some(t) = inputs.get(next).filter(|t| t.step <= self.steps()) {
                let _ = self.input(t.input);
                next += 1;
            }
            self.step();
        }
        self.result.clone()
    }
}

/// What a level run that just ended comes to.
pub fn result_of(run: &LevelRun, sim: &Simulation, sandbox: &Sandbox) -> RunResult {
    RunResult::of(run, sim.fluid.counters.sim_time, &sim.fluid.store, &sim.sources, sandbox.history().0)
}

impl RunResult {
    /// What `run` came to at `seconds`, with the particles of `store`, the counts of `sources`
    /// and `edits` standing.
    pub fn of(run: &LevelRun, seconds: f64, store: &ParticleStore, sources: &Sources, edits: usize) -> Self {
        let (won, stars) = match run.outcome {
            Some(Outcome::Won { stars, .. }) => (true, stars),
            _ => (false, 0),
        };
        Self {
            won,
            seconds,
            stars,
            edits,
            water_used: sources.emitted,
            fingerprint: format!("{:016x}", store.fingerprint()),
        }
    }
}

/// Carries `input` out on `sim` and `sandbox`, if `level` (when there is one) allows it: the
/// one implementation of an input, which the core session and the App both call.
pub fn apply(
    sim: &mut Simulation,
    sandbox: &mut Sandbox,
    level: Option<&Level>,
    input: PlayInput,
) -> Result<Touched, String> {
    if let Some(level) = level {
        level.allows(&input, sandbox)?;
    }
    match input {
        PlayInput::Tool(tool) => {
            sim.apply_tool(tool);
            Ok(Touched::default())
        }
        PlayInput::World(w) => {
            let touched = sandbox.input(w)?;
            if touched != Touched::default() {
                sim.relayout(sandbox.scene());
            }
            Ok(touched)
        }
        PlayInput::Settings(patch) => {
            // Brought into bounds as the App's sync brings a slider's value.
            let mut physics = *sim.fluid.solver.physics();
            patch.apply(&mut physics);
            sim.fluid.configure(&physics);
            Ok(Touched::default())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::play::pack;

    #[test]
    fn the_same_inputs_at_the_same_steps_give_the_same_bits() {
        let level = &pack::pack()[0];
        let a = Session::level(level).play(&level.solution, 60 * 120).unwrap();
        let b = Session::level(level).play(&level.solution, 60 * 120).unwrap();
        assert_eq!(a, b);
        assert!(a.won, "{a:?}");
    }
}
