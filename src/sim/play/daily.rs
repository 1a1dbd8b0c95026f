//! The daily maze: a level made from the day's date (UTC), the same for everyone on every
//! machine. The date picks the seed; the rest is fixed, so the level is a fair one for the day.

use super::level::{Goal, Level, Limits, Stars};
use crate::sim::geom::Aabb;
use crate::sim::maze::{MazeAlgorithm, MazeSettings};
use crate::sim::scene::pour::{self, PourMaze};
use crate::sim::scene::{SCENE_VERSION, Scene};

/// The first and last years a date may name.
pub const YEARS: std::ops::RangeInclusive<i64> = 1970..=9999;

/// Days since 1970-01-01 of the civil date (proleptic Gregorian).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The civil date of `days` since 1970-01-01.
fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// The day `YYYY-MM-DD` names, as days since 1970-01-01; one line says what is wrong.
pub fn parse_date(text: &str) -> Result<i64, String> {
    let bad =
        || format!("a date is YYYY-MM-DD, a real day of the years {}..={}, got {text:?}", YEARS.start(), YEARS.end());
    let parts: Vec<&str> = text.trim().split('-').collect();
    let [y, m, d] = parts[..] else { return Err(bad()) };
    if y.len() != 4 || m.len() != 2 || d.len() != 2 {
        return Err(bad());
    }
    let (y, m, d): (i64, i64, i64) =
        (y.parse().map_err(|_| bad())?, m.parse().map_err(|_| bad())?, d.parse().map_err(|_| bad())?);
    if !YEARS.contains(&y) || !(1..=12).contains(&m) || !(1..=31).contains(&d) {
        return Err(bad());
    }
    let days = days_from_civil(y, m, d);
    // A day past the month's end comes back as another date.
    if civil_from_days(days) != (y, m, d) {
        return Err(bad());
    }
    Ok(days)
}

/// `days` since 1970-01-01 as `YYYY-MM-DD`.
pub fn format_date(days: i64) -> String {
    let (y, m, d) = civil_from_days(days);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Today (UTC), as days since 1970-01-01.
pub fn today() -> i64 {
    #[cfg(target_arch = "wasm32")]
    let seconds = js_sys::Date::now() / 1000.0;
    #[cfg(not(target_arch = "wasm32"))]
    let seconds = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64());
    (seconds / 86_400.0).floor() as i64
}

/// The day's seed: a 32-bit hash of its date, the same on every machine.
pub fn seed(days: i64) -> u64 {
    let h = format_date(days).bytes().fold(0x811c_9dc5u32, |h, b| (h ^ u32::from(b)).wrapping_mul(0x0100_0193));
    u64::from(h)
}

/// The daily level of the day `days` since 1970-01-01 names.
pub fn level(days: i64) -> Result<Level, String> {
    let start = days_from_civil(*YEARS.start(), 1, 1);
    let end = days_from_civil(*YEARS.end(), 12, 31);
    if !(start..=end).contains(&days) {
        return Err(format!("there is no daily maze for day {days}"));
    }
    let settings = MazeSettings {
        algorithm: MazeAlgorithm::Threshold,
        width: 10,
        height: 10,
        threshold: 0.35,
        bias: 0.3,
        seed: seed(days),
        guarantee_path: true,
    };
    // As a level file would say it: the maze lays out the rest when the level is finished.
    let scene = Scene {
        version: SCENE_VERSION,
        name: format!("daily {}", format_date(days)),
        domain: Aabb::default(),
        fluid: Vec::new(),
        walls: Vec::new(),
        emitters: Vec::new(),
        sinks: Vec::new(),
        physics: pour::pour_physics(),
        preset: None,
        maze: Some(PourMaze::new(settings, 1000)),
    };
    Level {
        version: 1,
        name: format!("Daily maze {}", format_date(days)),
        hint: "Today's maze, the same for everyone: get 300 particles to the drain. Fewer edits, more stars.".into(),
        scene,
        goal: Goal::Deliver { count: 300, within: 90.0 },
        spill: None,
        limits: Limits { edits: Some(5), ..Limits::default() },
        stars: Stars { par_seconds: 30.0, par_edits: Some(2), par_water: None },
        solution: Vec::new(),
    }
    .finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::play::sandbox::walls_fingerprint;

    #[test]
    fn dates_round_trip_and_bad_ones_are_named() {
        for text in ["1970-01-01", "2000-02-29", "2026-12-25", "9999-12-31"] {
            assert_eq!(format_date(parse_date(text).unwrap()), text);
        }
        assert_eq!(parse_date("1970-01-02"), Ok(1));
        for bad in ["2026-02-30", "2026-13-01", "1969-12-31", "26-12-25", "2026/12/25", "", "2026-12-25-1"] {
            assert!(parse_date(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_daily_maze_of_a_date_is_the_same_everywhere() {
        // Pinned: the walls of these days' mazes, forever.
        let pinned = [
            ("2026-12-25", 0x2a7f_516e_381e_cca4_u64),
            ("2027-01-01", 0xe4db_852e_b6d3_499a),
            ("2030-06-15", 0x70a5_ee8e_d55d_74e8),
        ];
        for (date, fingerprint) in pinned {
            let level = level(parse_date(date).unwrap()).unwrap();
            let got = walls_fingerprint(&level.scene.walls);
            println!("{date}: {got:016x}");
            assert_eq!(got, fingerprint, "{date}");
        }
        assert_ne!(seed(0), seed(1));
    }

    #[test]
    fn a_daily_maze_is_won_by_the_water_alone() {
        // A guaranteed path: the day's maze is fair before any edit; edits only buy stars.
        let level = level(parse_date("2026-12-25").unwrap()).unwrap();
        let steps = (f64::from(level.goal.within()) * 60.0) as u64;
        let result = crate::sim::play::session::Session::level(&level).play(&[], steps).unwrap();
        assert!(result.won, "{result:?}");
    }
}
