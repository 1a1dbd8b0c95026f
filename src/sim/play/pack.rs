//! The level pack: the hand-made levels under `assets/levels/`, compiled in, in order of rising
//! difficulty. `cargo test` proves every one won by its reference solution and, where it needs
//! edits, not won without them.

use super::level::Level;
use std::sync::LazyLock;

/// A level file of the pack, by name, compiled in.
macro_rules! level {
    ($name:literal) => {
        ($name, include_str!(concat!("../../../assets/levels/", $name)))
    };
}

/// The pack's files, in order.
pub const LEVELS: &[(&str, &str)] = &[
    level!("01-first-drop.ron"),
    level!("02-dead-end.ron"),
    level!("03-downhill.ron"),
    level!("04-fill-the-cup.ron"),
    level!("05-keep-it-dry.ron"),
    level!("06-the-long-way.ron"),
    level!("07-fast-water.ron"),
    level!("08-every-drop.ron"),
    level!("09-draw-a-wall.ron"),
    level!("10-cut-through.ron"),
    level!("11-move-the-drain.ron"),
    level!("12-move-the-source.ron"),
    level!("13-two-walls.ron"),
    level!("14-cup-and-basin.ron"),
    level!("15-one-edit.ron"),
];

static PACK: LazyLock<Vec<Level>> = LazyLock::new(|| {
    LEVELS
        .iter()
        .map(|(name, text)| Level::from_ron(text, name).unwrap_or_else(|e| panic!("the pack's level {e}")))
        .collect()
});

/// The pack's levels, checked, in order (a level that fails its checks is a bug the tests catch).
pub fn pack() -> &'static [Level] {
    &PACK
}

/// The stars a player has earned, by level name: kept between runs (natively in a small file in
/// the data directory, in the browser in local storage).
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Progress {
    /// The format's version.
    pub version: u32,
    /// The best stars of each level won, by name.
    pub stars: std::collections::BTreeMap<String, u8>,
}

impl Progress {
    /// What a progress file says; an unreadable one is no progress (it is the player's own
    /// file, rewritten at the next win).
    pub fn read(text: &str) -> Self {
        if text.len() > 1 << 20 {
            return Self::default();
        }
        ron::from_str::<Progress>(text)
            .map(|mut p| {
                p.stars.retain(|name, s| name.len() <= 200 && *s <= 3);
                p
            })
            .unwrap_or_default()
    }

    /// As a file says it.
    pub fn to_ron(&self) -> String {
        ron::to_string(&Progress { version: 1, ..self.clone() }).unwrap_or_default()
    }

    /// The stars earned on `level` (0: not won).
    pub fn stars(&self, level: &str) -> u8 {
        self.stars.get(level).copied().unwrap_or(0)
    }

    /// Keeps a win of `stars` on `level`, if it is its best; whether anything changed.
    pub fn won(&mut self, level: &str, stars: u8) -> bool {
        let best = self.stars(level);
        if stars > best {
            self.stars.insert(level.to_string(), stars.min(3));
            return true;
        }
        false
    }

    /// Whether the pack's `k`-th level (from 0) may be played: the first always, any other once
    /// the one before it is won.
    pub fn unlocked(&self, k: usize) -> bool {
        k == 0 || pack().get(k - 1).is_some_and(|l| self.stars(&l.name) > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::play::session::Session;
    use rayon::prelude::*;

    /// Steps enough to see a level out: its time, and a second more.
    fn steps(level: &Level) -> u64 {
        (f64::from(level.goal.within()) * 60.0).ceil() as u64 + 60
    }

    #[test]
    fn every_level_is_won_by_its_solution_with_every_star_and_not_without_its_edits() {
        // At the levels' own resolution (they are small enough): what a player sees is what is
        // proven. The levels run two at a time, one per core.
        let failures: Vec<String> = pack()
            .par_iter()
            .flat_map(|level| {
                let mut bad = Vec::new();
                let won = Session::level(level).play(&level.solution, steps(level));
                match &won {
                    Some(r) if r.won && r.stars == 3 => {}
                    other => bad.push(format!("{}: its solution came to {other:?}", level.name)),
                }
                if !level.solution.is_empty() {
                    let idle = Session::level(level).play(&[], steps(level));
                    if idle.as_ref().is_some_and(|r| r.won) {
                        bad.push(format!("{}: won with no edits ({idle:?})", level.name));
                    }
                }
                bad
            })
            .collect();
        assert!(failures.is_empty(), "{failures:#?}");
    }

    #[test]
    fn the_pack_holds_every_level_file_once_in_order_of_its_names() {
        assert!(pack().len() >= 15);
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/levels");
        let mut files: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        files.sort();
        let listed: Vec<&str> = LEVELS.iter().map(|(name, _)| *name).collect();
        assert_eq!(files, listed);
        let mut names: Vec<&str> = pack().iter().map(|l| l.name.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), pack().len(), "level names are what progress is kept by: they must differ");
    }

    #[test]
    fn progress_unlocks_in_order_and_survives_a_bad_file() {
        let mut p = Progress::default();
        assert!(p.unlocked(0) && !p.unlocked(1));
        assert!(p.won(&pack()[0].name, 2));
        assert!(!p.won(&pack()[0].name, 1), "a worse run keeps the best");
        assert!(p.unlocked(1) && !p.unlocked(2));
        assert_eq!(Progress::read(&p.to_ron()), Progress { version: 1, ..p.clone() });
        assert_eq!(Progress::read("(stars: {\"x\": 9})").stars("x"), 0, "no level has more than 3 stars");
        assert_eq!(Progress::read("garbage"), Progress::default());
    }
}
