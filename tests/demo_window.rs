//! The real-window check: runs the demo binary under Xvfb with Mesa's software Vulkan driver,
//! takes its own screenshot and checks the picture: water, walls and the panel are there, and
//! the water is inside the maze. Where no X server or Vulkan driver can be had it says why: in
//! CI (`CI` set, as `.ci/run` sets it) that fails the test, elsewhere it skips.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The demo's wall colour in sRGB bytes (`view::WALL_COLOR`).
const WALL: [u8; 3] = [204, 191, 168];

/// The panel's width in the default 1280 x 800 window (`ui::PANEL_WIDTH`).
const PANEL: u32 = 300;

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts Xvfb on a free display and returns it with the display's name.
fn start_xvfb() -> Result<(Xvfb, String), String> {
    let mut child = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", "1280x800x24", "-nolisten", "tcp"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start Xvfb ({e}); install xvfb"))?;
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("piped")).read_line(&mut line).map_err(|e| e.to_string())?;
    let n: u32 = line.trim().parse().map_err(|_| format!("Xvfb printed no display number: {line:?}"))?;
    Ok((Xvfb(child), format!(":{n}")))
}

/// Fails in CI, where this test must run, and skips (saying why) elsewhere.
fn skip(why: &str) {
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false");
    assert!(!ci, "the demo window test cannot run in CI: {why}");
    eprintln!("SKIPPED demo window test: {why}");
}

/// Waits for `child` for at most `limit`, killing it past that.
fn wait_with_limit(child: &mut Child, limit: Duration) -> Result<std::process::ExitStatus, String> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            return Ok(status);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            return Err(format!("the demo did not finish within {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn demo_window_shows_water_inside_the_maze_and_the_panel() {
    let icd = Path::new("/usr/share/vulkan/icd.d");
    let has_vulkan =
        std::fs::read_dir(icd).is_ok_and(|d| d.flatten().any(|e| e.file_name().to_string_lossy().starts_with("lvp")));
    if !has_vulkan {
        return skip("no Mesa software Vulkan driver (lvp) under /usr/share/vulkan/icd.d; install mesa-vulkan-drivers");
    }
    let (_xvfb, display) = match start_xvfb() {
        Ok(x) => x,
        Err(e) => return skip(&e),
    };
    let dir = std::env::temp_dir().join(format!("mazeflow-window-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("shot.png");
    let mut demo = Command::new(env!("CARGO_BIN_EXE_mazeflow"))
        .args(["--frames", "90", "--screenshot"])
        .arg(&shot)
        .env("DISPLAY", &display)
        .env("VK_ICD_FILENAMES", icd.join("lvp_icd.x86_64.json"))
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the demo binary starts");
    let status = wait_with_limit(&mut demo, Duration::from_secs(600)).unwrap();
    let out = demo.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(status.success(), "the demo failed ({status}):\n{stdout}\n{stderr}");
    assert!(stdout.contains("frames/s"), "the demo reports its frame rate:\n{stdout}");

    let img = image::open(&shot).expect("the screenshot is a PNG").to_rgb8();
    let (w, h) = img.dimensions();
    assert_eq!((w, h), (1280, 800), "the window's size");
    let is_wall = |p: &[u8; 3]| p.iter().zip(WALL).all(|(a, b)| a.abs_diff(b) <= 12);
    let is_water = |p: &[u8; 3]| p[2] > 100 && i32::from(p[2]) > i32::from(p[0]) + 50;
    // The panel has no fill of its own: its widgets and text are grey on the window's background.
    let is_panel = |p: &[u8; 3]| p[0] == p[1] && p[1] == p[2] && (40..=220).contains(&p[0]);
    let (mut walls, mut panel) = (Vec::new(), 0u32);
    let mut water = Vec::new();
    for (x, y, px) in img.enumerate_pixels() {
        let p = &px.0;
        if x < PANEL - 3 {
            panel += u32::from(is_panel(p));
        } else if is_wall(p) {
            walls.push((x, y));
        } else if is_water(p) {
            water.push((x, y));
        }
    }
    let panel_share = f64::from(panel) / f64::from(PANEL * h);
    assert!(panel_share > 0.05, "the panel's widgets cover the left strip ({:.1} %)", 100.0 * panel_share);
    let edge = (PANEL - 3..PANEL + 3)
        .any(|x| (0..h).filter(|&y| is_panel(&img.get_pixel(x, y).0)).count() as u32 > h * 9 / 10);
    assert!(edge, "the panel's edge is a grey line down the window");
    assert!(walls.len() > 20_000, "wall pixels: {}", walls.len());
    assert!(water.len() > 2_000, "water pixels: {}", water.len());
    let (x0, x1) = (walls.iter().map(|p| p.0).min().unwrap(), walls.iter().map(|p| p.0).max().unwrap());
    let (y0, y1) = (walls.iter().map(|p| p.1).min().unwrap(), walls.iter().map(|p| p.1).max().unwrap());
    // The maze's frame is square and centred right of the panel.
    assert!(x0 > PANEL && x1 < w, "maze spans x {x0}..{x1}");
    let inside = water.iter().filter(|(x, y)| (x0..=x1).contains(x) && (y0..=y1).contains(y)).count();
    let share = inside as f64 / water.len() as f64;
    eprintln!(
        "demo window: {} wall, {} water pixels ({:.0} % inside the maze {x0}..{x1} x {y0}..{y1}), panel {:.1} %",
        walls.len(),
        water.len(),
        100.0 * share,
        100.0 * panel_share
    );
    // Only the pour above the entry and the drain below the exit lie outside the frame.
    assert!(share > 0.7, "water inside the maze: {:.0} %", 100.0 * share);
    let outside_columns = water.iter().filter(|(x, _)| !(x0..=x1).contains(x)).count();
    assert_eq!(outside_columns, 0, "no water left or right of the maze");
    let _ = std::fs::remove_dir_all(&dir);
}
