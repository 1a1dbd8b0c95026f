//! Replays: a level, the inputs of a run with the fixed step each came at, and what the run came
//! to. Playing the inputs again on the same level gives the same particles to the bit, so a
//! replay proves its score without a server: `mazeflow replay` plays it and prints the result,
//! which must be the one it claims. As a file it is RON; as a code, `mfr1-` and base64url of a
//! bit-packed form with a CRC-16, like the share codes.

use super::code::{seal, unseal};
use super::daily;
use super::level::{Level, MAX_INPUTS, PlayInput, Timed};
use super::pack;
use super::sandbox::{Change, Input};
use super::session::{RunResult, Session};
use crate::sim::geom::Aabb;
use crate::sim::maze::edits::{Edge, Edit};
use crate::sim::maze::{MazePatch, MazeSettings};
use crate::sim::physics::PhysicsPatch;
use crate::sim::settings::{BitReader, Bits, Packed};
use crate::sim::tools::Tool;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// The replay format this build writes, and the newest it reads.
pub const REPLAY_VERSION: u32 = 1;

/// What every version-1 replay code starts with.
pub const PREFIX: &str = "mfr1-";

/// Most bytes of replay text (or characters of a code) read.
pub const MAX_REPLAY_BYTES: usize = 16 << 20;

/// Which level a replay was played on.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LevelRef {
    /// The pack's level of this number (from 1).
    Pack(u32),
    /// The daily maze of this day (UTC, YYYY-MM-DD).
    Daily(String),
}

impl LevelRef {
    /// The level it names.
    pub fn level(&self) -> Result<Level, String> {
        match self {
            LevelRef::Pack(n) => {
                let levels = pack::pack();
                let k = (*n as usize).checked_sub(1).filter(|&k| k < levels.len());
                k.map(|k| levels[k].clone())
                    .ok_or_else(|| format!("the pack has no level {n} (it has 1..={})", levels.len()))
            }
            LevelRef::Daily(date) => daily::level(daily::parse_date(date)?),
        }
    }
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Replay {
    /// The format's version.
    pub version: u32,
    /// The level it was played on.
    pub level: LevelRef,
    /// The level's [`Level::fingerprint`] then, in hex: a level changed since does not replay.
    pub level_fingerprint: String,
    /// The inputs, each with its step.
    pub inputs: Vec<Timed>,
    /// What the run came to.
    pub result: RunResult,
}

impl Replay {
    /// The replay of a run of `level` (named by `level_ref`) with `inputs`, which came to `result`.
    pub fn new(level_ref: LevelRef, level: &Level, inputs: Vec<Timed>, result: RunResult) -> Self {
        Self {
            version: REPLAY_VERSION,
            level: level_ref,
            level_fingerprint: format!("{:016x}", level.fingerprint()),
            inputs,
            result,
        }
    }

    /// Reads a replay file's RON, or a replay code.
    pub fn read(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if text.len() > MAX_REPLAY_BYTES {
            return Err(format!(
                "the replay is {} bytes, more than the {MAX_REPLAY_BYTES} a replay may be",
                text.len()
            ));
        }
        let replay = if text.starts_with("mfr") {
            Self::from_code(text)?
        } else {
            ron::from_str(text).map_err(|e| format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code))?
        };
        if replay.version == 0 || replay.version > REPLAY_VERSION {
            return Err(format!("version {} is not a replay version this mazeflow reads", replay.version));
        }
        if replay.inputs.len() > MAX_INPUTS {
            return Err(format!("the replay holds {} inputs, more than the {MAX_INPUTS} allowed", replay.inputs.len()));
        }
        if replay.inputs.windows(2).any(|w| w[1].step < w[0].step) {
            return Err("the replay's inputs are out of order".into());
        }
        Ok(replay)
    }

    /// The replay as a file: RON.
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::new().depth_limit(2);
        ron::ser::to_string_pretty(self, config).unwrap_or_default()
    }

    /// The level it names, if that level is still the one it was played on.
    pub fn level(&self) -> Result<Level, String> {
        let level = self.level.level()?;
        let now = format!("{:016x}", level.fingerprint());
        if now != self.level_fingerprint {
            return Err(format!(
                "the replay was made on another version of {:?} ({}, this one is {now}): it does not match its level",
                level.name, self.level_fingerprint
            ));
        }
        Ok(level)
    }

    /// Plays the inputs on the level again: what the run comes to.
    pub fn play(&self) -> Result<RunResult, String> {
        let level = self.level()?;
        let max = (f64::from(level.goal.within()) * 60.0).ceil() as u64 + 120;
        let last = self.inputs.last().map_or(0, |t| t.step);
        if last > max {
            return Err(format!("the replay's inputs run to step {last}, past the level's end at {max}"));
        }
        Session::level(&level).play(&self.inputs, max).ok_or_else(|| "the run did not end".into())
    }

    /// The replay as a code.
    pub fn code(&self) -> String {
        let mut out = Bits::default();
        match &self.level {
            LevelRef::Pack(n) => {
                out.put(0, 1);
                out.count(u64::from(*n));
            }
            LevelRef::Daily(date) => {
                out.put(1, 1);
                out.count(daily::parse_date(date).map_or(0, |d| d.max(0) as u64));
            }
        }
        out.put(u64::from_str_radix(&self.level_fingerprint, 16).unwrap_or(0), 64);
        let r = &self.result;
        out.put(u64::from(r.won), 1);
        out.put(r.seconds.to_bits(), 64);
        out.count(u64::from(r.stars));
        out.count(r.edits as u64);
        out.count(r.water_used);
        out.put(u64::from_str_radix(&r.fingerprint, 16).unwrap_or(0), 64);
        out.count(self.inputs.len() as u64);
        let mut last = 0;
        for t in &self.inputs {
            out.count(t.step - last);
            last = t.step;
            pack_input(&t.input, &mut out);
        }
        format!("{PREFIX}{}", seal(out.bytes()))
    }

    /// Reads a replay code back; one line says what is wrong with a bad one.
    pub fn from_code(code: &str) -> Result<Self, String> {
        let body = code.trim().strip_prefix(PREFIX).ok_or("a replay code starts with 'mfr1-'")?;
        let payload = unseal(body, "replay code")?;
        let mut r = BitReader::new(&payload);
        let short = || "the replay code ends too soon".to_string();
        let level = match r.take(1).ok_or_else(short)? {
            0 => LevelRef::Pack(u32::try_from(r.count().ok_or_else(short)?).map_err(|_| "no such level")?),
            _ => LevelRef::Daily(daily::format_date(
                i64::try_from(r.count().ok_or_else(short)?).map_err(|_| "no such day")?,
            )),
        };
        let level_fingerprint = format!("{:016x}", r.take(64).ok_or_else(short)?);
        let won = r.take(1).ok_or_else(short)? == 1;
        let seconds = f64::from_bits(r.take(64).ok_or_else(short)?);
        let stars = u8::try_from(r.count().ok_or_else(short)?).map_err(|_| "the stars are out of range")?;
        let edits = usize::unpack(&mut r).ok_or_else(short)?;
        let water_used = r.count().ok_or_else(short)?;
        let fingerprint = format!("{:016x}", r.take(64).ok_or_else(short)?);
        let n = r.count().ok_or_else(short)?;
        if n > MAX_INPUTS as u64 {
            return Err(format!("the replay code holds {n} inputs, more than the {MAX_INPUTS} allowed"));
        }
        let mut inputs = Vec::with_capacity(n as usize);
        let mut step = 0u64;
        for _ in 0..n {
            step = step.checked_add(r.count().ok_or_else(short)?).ok_or("a step is out of range")?;
            inputs.push(Timed { step, input: unpack_input(&mut r)? });
        }
        if payload.len() * 8 - r.position() >= 8 {
            return Err("the replay code holds more than a version-1 replay does".into());
        }
        let result = RunResult { won, seconds, stars, edits, water_used, fingerprint };
        Ok(Self { version: REPLAY_VERSION, level, level_fingerprint, inputs, result })
    }
}

fn pack_rect(r: &Aabb, out: &mut Bits) {
    r.min.pack(out);
    r.max.pack(out);
}

fn unpack_rect(r: &mut BitReader) -> Option<Aabb> {
    Some(Aabb { min: Vec2::unpack(r)?, max: Vec2::unpack(r)? })
}

fn pack_input(input: &PlayInput, out: &mut Bits) {
    match input {
        PlayInput::Tool(tool) => {
            out.put(0, 2);
            match *tool {
                Tool::Push { at, radius, velocity } => {
                    out.put(0, 2);
                    at.pack(out);
                    radius.pack(out);
                    velocity.pack(out);
                }
                Tool::Pull { at, radius } => {
                    out.put(1, 2);
                    at.pack(out);
                    radius.pack(out);
                }
                Tool::Erase { at, radius } => {
                    out.put(2, 2);
                    at.pack(out);
                    radius.pack(out);
                }
                Tool::Pour { at, radius, rate, seconds } => {
                    out.put(3, 2);
                    at.pack(out);
                    radius.pack(out);
                    rate.pack(out);
                    seconds.pack(out);
                }
            }
        }
        PlayInput::World(w) => {
            out.put(1, 2);
            let (kind, change) = match w {
                Input::Change(c) => (0, Some(c)),
                Input::Stroke(c) => (1, Some(c)),
                Input::Undo => (2, None),
                Input::Redo => (3, None),
            };
            out.put(kind, 2);
            if let Some(c) = change {
                pack_change(c, out);
            }
        }
        PlayInput::Settings(patch) => {
            out.put(2, 2);
            patch.pack(out);
        }
    }
}

fn pack_change(c: &Change, out: &mut Bits) {
    match c {
        Change::Edit(Edit::Toggle(e)) => {
            out.put(0, 3);
            let (kind, col, row) = match *e {
                Edge::Horizontal { col, row } => (0, col, row),
                Edge::Vertical { col, row } => (1, col, row),
            };
            out.put(kind, 1);
            out.count(u64::from(col));
            out.count(u64::from(row));
        }
        Change::Edit(Edit::Draw(r)) => {
            out.put(1, 3);
            pack_rect(r, out);
        }
        Change::Edit(Edit::Erase(r)) => {
            out.put(2, 3);
            pack_rect(r, out);
        }
        Change::MoveSource(p) => {
            out.put(3, 3);
            p.pack(out);
        }
        Change::MoveDrain(p) => {
            out.put(4, 3);
            p.pack(out);
        }
        Change::Regenerate(settings) => {
            out.put(5, 3);
            MazePatch::diff(&MazeSettings::default(), settings).pack(out);
        }
        Change::Revert => out.put(6, 3),
    }
}

fn unpack_input(r: &mut BitReader) -> Result<PlayInput, String> {
    let short = || "the replay code ends too soon".to_string();
    let v = |r: &mut BitReader| Vec2::unpack(r).ok_or_else(short);
    let f = |r: &mut BitReader| f32::unpack(r).ok_or_else(short);
    Ok(match r.take(2).ok_or_else(short)? {
        0 => PlayInput::Tool(match r.take(2).ok_or_else(short)? {
            0 => Tool::Push { at: v(r)?, radius: f(r)?, velocity: v(r)? },
            1 => Tool::Pull { at: v(r)?, radius: f(r)? },
            2 => Tool::Erase { at: v(r)?, radius: f(r)? },
            _ => Tool::Pour { at: v(r)?, radius: f(r)?, rate: f(r)?, seconds: f(r)? },
        }),
        1 => {
            let kind = r.take(2).ok_or_else(short)?;
            match kind {
                2 => PlayInput::World(Input::Undo),
                3 => PlayInput::World(Input::Redo),
                _ => {
                    let c = unpack_change(r)?;
                    PlayInput::World(if kind == 0 { Input::Change(c) } else { Input::Stroke(c) })
                }
            }
        }
        2 => PlayInput::Settings(PhysicsPatch::unpack(r)?),
        _ => return Err("the replay code holds an input of a kind this mazeflow does not know".into()),
    })
}

fn unpack_change(r: &mut BitReader) -> Result<Change, String> {
    let short = || "the replay code ends too soon".to_string();
    let index = |r: &mut BitReader| -> Result<u32, String> {
        u32::try_from(r.count().ok_or_else(short)?).map_err(|_| "an edge is out of range".to_string())
    };
    Ok(match r.take(3).ok_or_else(short)? {
        0 => {
            let kind = r.take(1).ok_or_else(short)?;
            let (col, row) = (index(r)?, index(r)?);
            Change::Edit(Edit::Toggle(if kind == 0 {
                Edge::Horizontal { col, row }
            } else {
                Edge::Vertical { col, row }
            }))
        }
        1 => Change::Edit(Edit::Draw(unpack_rect(r).ok_or_else(short)?)),
        2 => Change::Edit(Edit::Erase(unpack_rect(r).ok_or_else(short)?)),
        3 => Change::MoveSource(Vec2::unpack(r).ok_or_else(short)?),
        4 => Change::MoveDrain(Vec2::unpack(r).ok_or_else(short)?),
        5 => {
            let mut settings = MazeSettings::default();
            MazePatch::unpack(r)?.apply(&mut settings);
            Change::Regenerate(settings)
        }
        6 => Change::Revert,
        _ => return Err("the replay code holds a change of a kind this mazeflow does not know".into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn recorded() -> Replay {
        let level = pack::pack()[0].clone();
        let mut inputs = level.solution.clone();
        inputs.push(Timed {
            step: 20,
            input: PlayInput::Tool(Tool::Push { at: Vec2::new(0.5, 1.0), radius: 0.1, velocity: Vec2::X }),
        });
        inputs.push(Timed { step: 21, input: PlayInput::World(Input::Undo) });
        inputs.push(Timed { step: 40, input: PlayInput::World(Input::Redo) });
        let result = Session::level(&level).play(&inputs, 60 * 200).unwrap();
        Replay::new(LevelRef::Pack(1), &level, inputs, result)
    }

    #[test]
    fn a_replay_plays_back_to_the_result_it_claims_as_a_file_and_as_a_code() {
        let replay = recorded();
        assert!(replay.result.won);
        assert_eq!(replay.play().unwrap(), replay.result);
        let file = Replay::read(&replay.to_ron()).unwrap();
        assert_eq!(file, replay);
        let code = Replay::read(&replay.code()).unwrap();
        assert_eq!(code, replay);
    }

    #[test]
    fn a_replay_of_another_level_or_a_mutated_one_is_refused_in_one_line() {
        let mut other = recorded();
        other.level = LevelRef::Pack(2);
        assert!(other.play().unwrap_err().contains("does not match its level"));
        assert!(Replay::read("mfr1-AAAA").is_err());
        assert!(LevelRef::Pack(9999).level().is_err());
        let code = recorded().code();
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let alphabet: Vec<char> = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_".chars().collect();
        for _ in 0..2000 {
            let mut c: Vec<char> = code.chars().collect();
            if rng.random_bool(0.5) {
                c.truncate(rng.random_range(0..c.len()));
            } else {
                let k = rng.random_range(5..c.len());
                c[k] = alphabet[(rng.next_u32() % 64) as usize];
            }
            let text: String = c.into_iter().collect();
            if let Err(e) = Replay::read(&text) {
                assert!(!e.contains('\n'), "{e}");
            }
        }
        // A replay file mutated: refused in one line, or read and played out to a result that
        // matches its claim or a one-line refusal.
        let file = recorded().to_ron();
        let mut played = 0;
        for _ in 0..500 {
            let mut text: Vec<u8> = file.bytes().collect();
            let at = rng.random_range(0..text.len());
            match rng.next_u32() % 3 {
                0 => text.truncate(at),
                1 => text[at] = b"0123456789,()[]:-"[rng.random_range(0..17)],
                _ => text.insert(at, b'7'),
            }
            match Replay::read(&String::from_utf8_lossy(&text)) {
                Ok(r) if played < 20 => {
                    played += 1;
                    if let Err(e) = r.play() {
                        assert!(!e.contains('\n'), "{e}");
                    }
                }
                Ok(_) => {}
                Err(e) => assert!(!e.contains('\n'), "{e}"),
            }
        }
    }
}
