//! Share codes: a maze, its edits, its source and drain, the preset and the changed physics in
//! a short text, `mf1-` and base64url of a bit-packed encoding with a CRC-16 to catch a typo.
//! Version 1 is forever: a code made today loads the same walls in every later version (tests
//! pin a few with their walls' fingerprints), so the encoding below may be extended only by a
//! new version prefix, never changed.
//!
//! Version 1, bit by bit (gamma: an Elias gamma code; count: the gamma code of n + 1):
//! - the maze settings as a patch over the defaults (count of fields, then each field's index
//!   and value; integers as counts, f32 as its 32 bits, a choice as its index);
//! - the particles kept live (count);
//! - the source and the drain: a bit for moved, then x and y in [`GRID`] steps from the domain's
//!   corner (counts);
//! - the edits (count), each a 2-bit kind (0 toggle, 1 draw, 2 erase) and a toggle's edge index
//!   in as many bits as the maze's edges need, or a rectangle's corner in grid steps (fixed
//!   widths for the domain's cells) and its size in steps (counts);
//! - the preset (count: 0 none, else 1 + its index) and the physics as a patch over the pour
//!   scene's with the preset applied;
//! - zero bits to the byte, then the CRC-16/CCITT of the bytes before it.

use super::sandbox::GRID;
use crate::sim::geom::Aabb;
use crate::sim::maze::MazeSettings;
use crate::sim::maze::edits::Edit;
use crate::sim::physics::{Physics, PhysicsPatch, Preset};
use crate::sim::scene::pour::{self, PourMaze, pour_physics};
use crate::sim::scene::{MAX_EDITS, Scene};
use crate::sim::settings::{BitReader, Bits, Choice, Packed};
use glam::Vec2;

/// What every version-1 code starts with.
pub const PREFIX: &str = "mf1-";

/// The longest code accepted (characters): far more than any maze within the bounds needs.
pub const MAX_CODE: usize = 64 * 1024;

/// What a code carries: a maze with the player's edits, and the physics it runs with.
#[derive(Clone, Debug, PartialEq)]
pub struct Shared {
    /// The maze, its edits, source, drain and particle cap.
    pub maze: PourMaze,
    /// The preset, if one was chosen.
    pub preset: Option<Preset>,
    /// Every setting that differs from the pour scene's own with the preset applied.
    pub physics: PhysicsPatch,
}

impl Shared {
    /// What a code of `maze` run with `physics` carries: the preset, and the settings that differ
    /// from the pour scene's with it applied.
    pub fn new(maze: PourMaze, preset: Option<Preset>, physics: &Physics) -> Self {
        Self { physics: PhysicsPatch::diff(&Self::base_physics(preset), physics), maze: maze.canonical(), preset }
    }

    /// The physics the patch is taken over.
    fn base_physics(preset: Option<Preset>) -> Physics {
        let mut base = pour_physics();
        if let Some(p) = preset {
            p.apply(&mut base);
        }
        base
    }

    /// The physics it runs with.
    pub fn physics(&self) -> Physics {
        let mut p = Self::base_physics(self.preset);
        self.physics.apply(&mut p);
        p
    }

    /// The scene it describes, checked.
    pub fn scene(&self) -> Result<Scene, String> {
        self.maze.validate()?;
        let mut scene = pour::build(&self.maze);
        scene.physics = self.physics();
        scene.preset = self.preset;
        scene.validate().map_err(|e| e.0)?;
        Ok(scene)
    }
}

/// Bits a value below `n` takes written in a fixed width (at least 1).
fn width(n: usize) -> u32 {
    (usize::BITS - n.saturating_sub(1).leading_zeros()).max(1)
}

/// Grid steps from `origin` to `x` (rounded; negative and non-finite become 0).
fn steps(x: f32, origin: f32) -> u64 {
    let k = ((x - origin) / GRID).round();
    if k.is_finite() && k > 0.0 { k.min(1e9) as u64 } else { 0 }
}

/// The code of `shared`.
pub fn encode(shared: &Shared) -> String {
    let mut out = Bits::default();
    let settings = crate::sim::maze::MazePatch::diff(&MazeSettings::default(), &shared.maze.settings);
    settings.pack(&mut out);
    out.count(shared.maze.particles as u64);
    let scene = pour::build(&PourMaze { edits: Vec::new(), ..shared.maze.clone() });
    let (origin, cells) = (scene.domain.min, scene.domain.size() / GRID);
    let (wx, wy) = (width(cells.x.ceil() as usize + 1), width(cells.y.ceil() as usize + 1));
    for at in [shared.maze.source, shared.maze.drain] {
        match at {
            Some(p) => {
                out.put(1, 1);
                out.count(steps(p.x, origin.x));
                out.count(steps(p.y, origin.y));
            }
            None => out.put(0, 1),
        }
    }
    let maze = crate::sim::maze::Maze::generate(&shared.maze.settings);
    let edge_bits = width(maze.edge_count());
    out.count(shared.maze.edits.len() as u64);
    for edit in &shared.maze.edits {
        match *edit {
            Edit::Toggle(e) => {
                out.put(0, 2);
                out.put(maze.edge_index(e).unwrap_or(0) as u64, edge_bits);
            }
            Edit::Draw(r) | Edit::Erase(r) => {
                out.put(if matches!(edit, Edit::Draw(_)) { 1 } else { 2 }, 2);
                let (x0, y0) = (steps(r.min.x, origin.x), steps(r.min.y, origin.y));
                out.put(x0, wx);
                out.put(y0, wy);
                out.count(steps(r.max.x, origin.x).saturating_sub(x0));
                out.count(steps(r.max.y, origin.y).saturating_sub(y0));
            }
        }
    }
    let preset = shared.preset.map_or(0, |p| 1 + Preset::ALL.iter().position(|q| *q == p).unwrap_or(0) as u64);
    out.count(preset);
    shared.physics.pack(&mut out);
    format!("{PREFIX}{}", seal(out.bytes()))
}

/// The shortest code of `maze` run with `physics`: taken over no preset and over each one, the
/// fewest settings written wins.
pub fn shortest(maze: &PourMaze, physics: &Physics) -> String {
    std::iter::once(None)
        .chain(Preset::ALL.iter().copied().map(Some))
        .map(|preset| encode(&Shared::new(maze.clone(), preset, physics)))
        .min_by_key(String::len)
        .unwrap_or_default()
}

/// Reads a code back, checked: its version, its checksum, every value's bounds. The message
/// says in one line what is wrong, and a code that is not whole is refused, never half read.
pub fn decode(code: &str) -> Result<Shared, String> {
    let code = code.trim();
    if code.len() > MAX_CODE {
        return Err(format!("the code is {} characters, more than the {MAX_CODE} a code may be", code.len()));
    }
    let Some(body) = code.strip_prefix(PREFIX) else {
        return match code.split_once('-') {
            Some((v, _)) if v.starts_with("mf") && v.len() < 12 => {
                Err(format!("{v:?} codes are not ones this mazeflow reads (it reads mf1)"))
            }
            _ => Err("a maze code starts with 'mf1-'".into()),
        };
    };
    let payload = unseal(body, "code")?;
    let mut r = BitReader::new(&payload);
    let short = || "the code ends too soon".to_string();
    let mut settings = MazeSettings::default();
    crate::sim::maze::MazePatch::unpack(&mut r)?.apply(&mut settings);
    settings.validate()?;
    let particles = usize::unpack(&mut r).ok_or_else(short)?;
    let scene = pour::build(&PourMaze::new(settings, 1));
    let (origin, cells) = (scene.domain.min, scene.domain.size() / GRID);
    let (wx, wy) = (width(cells.x.ceil() as usize + 1), width(cells.y.ceil() as usize + 1));
    let step = |k: u64| k as f32 * GRID;
    let mut at = [None, None];
    for slot in &mut at {
        if r.take(1).ok_or_else(short)? == 1 {
            let (x, y) = (r.count().ok_or_else(short)?, r.count().ok_or_else(short)?);
            if x > 1 << 20 || y > 1 << 20 {
                return Err("a source or drain lies far outside the maze".into());
            }
            *slot = Some(origin + Vec2::new(step(x), step(y)));
        }
    }
    let maze = crate::sim::maze::Maze::generate(&settings);
    let edge_bits = width(maze.edge_count());
    let n = r.count().ok_or_else(short)?;
    if n > MAX_EDITS as u64 {
        return Err(format!("the code holds {n} edits, more than the {MAX_EDITS} a maze may carry"));
    }
    let mut edits = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let kind = r.take(2).ok_or_else(short)?;
        let edit = match kind {
            0 => {
                let k = r.take(edge_bits).ok_or_else(short)? as usize;
                Edit::Toggle(maze.edge_at(k).ok_or_else(|| format!("edge {k} is not one of this maze's"))?)
            }
            1 | 2 => {
                let (x0, y0) = (r.take(wx).ok_or_else(short)?, r.take(wy).ok_or_else(short)?);
                let (w, h) = (r.count().ok_or_else(short)?, r.count().ok_or_else(short)?);
                if w > 1 << 20 || h > 1 << 20 {
                    return Err("a wall in the code is larger than the maze".into());
                }
                let min = origin + Vec2::new(step(x0), step(y0));
                let rect = Aabb { min, max: origin + Vec2::new(step(x0 + w), step(y0 + h)) };
                if kind == 1 { Edit::Draw(rect) } else { Edit::Erase(rect) }
            }
            _ => return Err("the code holds an edit of a kind this mazeflow does not know".into()),
        };
        edits.push(edit);
    }
    let preset = match r.count().ok_or_else(short)? {
        0 => None,
        k => Some(*Preset::ALL.get((k - 1) as usize).ok_or("the code names a preset this mazeflow does not know")?),
    };
    let physics = PhysicsPatch::unpack(&mut r)?;
    // What is left is the padding to the byte: a code with more bits is not one this build made.
    if payload.len() * 8 - r.position() >= 8 || r.take((payload.len() * 8 - r.position()) as u32) != Some(0) {
        return Err("the code holds more than a version-1 code does".into());
    }
    let shared = Shared { maze: PourMaze { settings, edits, source: at[0], drain: at[1], particles }, preset, physics };
    shared.scene()?;
    Ok(shared)
}

/// `payload` with its CRC after it, as base64url: the body of a code after its prefix.
pub(crate) fn seal(payload: &[u8]) -> String {
    let mut bytes = payload.to_vec();
    bytes.extend(crc16(payload).to_be_bytes());
    base64url(&bytes)
}

/// The payload `seal` made `body` from; one line, naming the `what` (a code, a replay code),
/// when a character is not base64url, the body is cut short or the checksum does not match.
pub(crate) fn unseal(body: &str, what: &str) -> Result<Vec<u8>, String> {
    let mut bytes =
        unbase64url(body).ok_or(format!("the {what} has a character that is not base64url (A-Z a-z 0-9 - _)"))?;
    if bytes.len() < 3 {
        return Err(format!("the {what} is too short: it was cut off"));
    }
    let crc = bytes.split_off(bytes.len() - 2);
    if crc16(&bytes).to_be_bytes()[..] != crc[..] {
        return Err(format!("the {what}'s checksum does not match: it was cut off or mistyped"));
    }
    Ok(bytes)
}

/// CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xffff).
fn crc16(bytes: &[u8]) -> u16 {
    let mut crc = 0xffffu16;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 { (crc << 1) ^ 0x1021 } else { crc << 1 };
        }
    }
    crc
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

/// Base64url without padding.
pub(crate) fn base64url(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let v = chunk.iter().enumerate().fold(0u32, |v, (k, &b)| v | u32::from(b) << (16 - 8 * k));
        for k in 0..=chunk.len() {
            out.push(ALPHABET[(v >> (18 - 6 * k) & 63) as usize] as char);
        }
    }
    out
}

/// The bytes of base64url text without padding; `None` for a character outside the alphabet or a
/// length no encoding makes.
pub(crate) fn unbase64url(text: &str) -> Option<Vec<u8>> {
    if text.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    for chunk in text.as_bytes().chunks(4) {
        let mut v = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            let d = ALPHABET.iter().position(|&a| a == c)? as u32;
            v |= d << (18 - 6 * k);
        }
        for k in 0..chunk.len() - 1 {
            out.push((v >> (16 - 8 * k)) as u8);
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::maze::edits::Edge;
    use crate::sim::play::sandbox::walls_fingerprint;
    use rand::{Rng, RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn shared(edits: Vec<Edit>) -> Shared {
        let maze = PourMaze { edits, ..PourMaze::new(MazeSettings::default(), 3000) };
        Shared::new(maze, None, &pour_physics())
    }

    /// Version-1 codes and the fingerprints of the walls they load: forever the same.
    const PINNED: [(&str, u64); 5] = [
        ("mf1-gAu5OLrH", 0x2fe9_16f3_b1dc_8fbb),
        ("mf1-RgVgAu5OZ7M", 0xbd3b_4f71_95c9_ab49),
        ("mf1-Ig-w-YQAC7k4w-g", 0xb880_28d2_0bf9_ec73),
        ("mf1-NaEsWQ-TMzNMBkABdycSQA", 0x83b0_d962_4ed5_2523),
        (EDITED, 0xf6e5_0acd_abd3_9ef1),
    ];

    /// A code with toggles, a drawn and an erased wall, a moved source and drain, a preset and a
    /// changed setting.
    const EDITED: &str = "mf1-RjAAnFgpAS8KiSgzFQiigKuZHgsW0LPkzMzQ3gM";

    fn edited() -> Shared {
        let at = |x: u32, y: u32| Vec2::new(x as f32, y as f32) * GRID;
        let maze = PourMaze {
            edits: vec![
                Edit::Toggle(Edge::Horizontal { col: 3, row: 4 }),
                Edit::Toggle(Edge::Vertical { col: 12, row: 0 }),
                Edit::Draw(Aabb { min: at(10, 40), max: at(30, 42) }),
                Edit::Erase(Aabb { min: at(50, 60), max: at(60, 70) }),
            ],
            source: Some(at(40, 150)),
            drain: Some(at(20, 8)),
            ..PourMaze::new(MazeSettings { seed: 5, ..MazeSettings::default() }, 2500)
        };
        let mut physics = pour_physics();
        Preset::Balanced.apply(&mut physics);
        physics.friction = 0.2;
        Shared::new(maze, Some(Preset::Balanced), &physics)
    }

    #[test]
    fn version_one_codes_load_the_walls_they_always_did() {
        println!("the edited code: {}", encode(&edited()));
        for (code, pinned) in PINNED {
            let shared = decode(code).unwrap_or_else(|e| panic!("{code}: {e}"));
            let got = walls_fingerprint(&shared.scene().unwrap().walls);
            assert_eq!(got, pinned, "{code} loads other walls now: {got:016x}");
            assert_eq!(encode(&shared), code, "{code} is no longer the code of its maze");
        }
        assert_eq!(decode(EDITED).unwrap(), edited());
    }

    #[test]
    fn base64url_round_trips_every_length() {
        for n in 0..40 {
            let bytes: Vec<u8> = (0..n).map(|k| (k * 37 + 11) as u8).collect();
            assert_eq!(unbase64url(&base64url(&bytes)).unwrap(), bytes, "{n} bytes");
        }
        assert_eq!(unbase64url("a"), None);
        assert_eq!(unbase64url("ab=c"), None);
    }

    #[test]
    fn a_code_round_trips_the_maze_and_its_physics() {
        let toggles: Vec<Edit> =
            (0..12).map(|k| Edit::Toggle(Edge::Vertical { col: 1 + k % 10, row: k % 11 })).collect();
        let mut s = shared(toggles);
        s.maze.edits.push(Edit::Draw(Aabb::from_corners(Vec2::new(1.0, 1.5), Vec2::new(1.5, 1.55))));
        s.maze.edits.push(Edit::Erase(Aabb::from_corners(Vec2::new(0.5, 2.0), Vec2::new(0.75, 2.25))));
        s.maze.source = Some(Vec2::new(1.25, 3.5));
        // On the grid, as the sandbox and a loaded file make them.
        s.maze = s.maze.canonical();
        s.maze.settings.seed = 4321;
        s.maze.settings.threshold = 0.4;
        let mut physics = pour_physics();
        Preset::Open.apply(&mut physics);
        physics.gravity = Vec2::new(1.0, -9.0);
        let s = Shared::new(s.maze, Some(Preset::Open), &physics);
        let code = encode(&s);
        let back = decode(&code).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.physics(), physics);
        assert_eq!(walls_fingerprint(&back.scene().unwrap().walls), walls_fingerprint(&s.scene().unwrap().walls));
    }

    #[test]
    fn a_12_by_12_maze_with_20_edits_fits_in_120_characters() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let maze = crate::sim::maze::Maze::generate(&MazeSettings::default());
        for trial in 0..50 {
            let mut edits = Vec::new();
            for k in 0..20 {
                // Mostly toggles, with drawn and erased walls among them.
                edits.push(match (trial + k) % 5 {
                    0 => Edit::Draw(Aabb::from_corners(
                        Vec2::new(rng.random_range(1..100) as f32 * GRID, rng.random_range(30..150) as f32 * GRID),
                        Vec2::new(rng.random_range(100..120) as f32 * GRID, rng.random_range(150..160) as f32 * GRID),
                    )),
                    _ => Edit::Toggle(maze.edge_at(rng.random_range(0..maze.edge_count())).unwrap()),
                });
            }
            let mut s = shared(edits);
            s.maze.settings.seed = rng.random_range(0..1_000_000);
            s.maze.source = Some(Vec2::new(1.0, 3.6));
            s.maze = s.maze.canonical();
            let code = encode(&s);
            assert!(code.len() <= 120, "{} characters: {code}", code.len());
            assert_eq!(decode(&code).unwrap(), s);
        }
    }

    #[test]
    fn bad_codes_are_named_in_one_line() {
        let code = encode(&shared(vec![Edit::Toggle(Edge::Horizontal { col: 3, row: 4 })]));
        for (bad, needle) in [
            ("", "mf1-"),
            ("hello", "mf1-"),
            ("mf2-AAAA", "mf2"),
            ("mf1-!!!!", "base64url"),
            ("mf1-AA", "too short"),
            (&code[..code.len() - 3], "checksum"),
        ] {
            let e = decode(bad).unwrap_err();
            assert!(e.contains(needle) && !e.contains('\n'), "{bad:?}: {e}");
        }
        assert!(decode(&"A".repeat(MAX_CODE + 5)).is_err());
    }

    #[test]
    fn ten_thousand_mutated_codes_never_panic_nor_half_load() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut s = shared((0..8).map(|k| Edit::Toggle(Edge::Vertical { col: 2 + k, row: k })).collect());
        s.maze.edits.push(Edit::Draw(Aabb::from_corners(Vec2::new(1.0, 1.5), Vec2::new(1.5, 1.55))));
        let code = encode(&s);
        let alphabet: Vec<char> = String::from_utf8(ALPHABET.to_vec()).unwrap().chars().collect();
        let (mut refused, mut loaded) = (0, 0);
        for _ in 0..10_000 {
            let mut c: Vec<char> = code.chars().collect();
            match rng.random_range(0..4) {
                0 => c.truncate(rng.random_range(0..c.len())),
                1 => {
                    let k = rng.random_range(4..c.len());
                    c[k] = alphabet[rng.random_range(0..64)];
                }
                2 => {
                    let k = rng.random_range(4..c.len());
                    c.insert(k, alphabet[rng.random_range(0..64)]);
                }
                _ => {
                    for _ in 0..rng.random_range(1..6) {
                        let k = rng.random_range(0..c.len());
                        c[k] = char::from_u32(rng.next_u32() % 0x250).unwrap_or('?');
                    }
                }
            }
            let text: String = c.into_iter().collect();
            match decode(&text) {
                // A mutation the checksum missed must still be a whole, valid maze.
                Ok(back) => {
                    back.scene().unwrap();
                    loaded += 1;
                }
                Err(e) => {
                    assert!(!e.contains('\n'));
                    refused += 1;
                }
            }
        }
        assert!(refused > 9_000, "{refused} refused, {loaded} loaded");
    }
}
