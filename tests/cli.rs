//! The `mazeflow` binary as a script would drive it: summaries, dumps and bad input.

use std::process::{Command, Output};

fn mazeflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mazeflow")).args(args).output().expect("run mazeflow")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn headless_json_summary_has_every_field() {
    let dir = std::env::temp_dir().join(format!("mazeflow-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("dump.csv");
    let o = mazeflow(&[
        "headless",
        "--scene",
        "dam-break",
        "--seconds",
        "0.1",
        "--particles",
        "500",
        "--json",
        "--dump",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let last = stdout.lines().last().expect("a JSON line");
    let v: serde_json::Value = serde_json::from_str(last).unwrap();
    for key in [
        "scene",
        "particles",
        "sim_seconds",
        "steps",
        "substeps",
        "wall_seconds",
        "particle_steps_per_second",
        "mean_density_error",
        "max_density_error",
        "max_speed",
        "kinetic_energy",
        "escaped",
        "nonfinite",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {last}");
    }
    assert_eq!(v["scene"], "dam-break");
    assert_eq!(v["escaped"], 0);
    assert_eq!(v["nonfinite"], 0);
    // The run covers exactly the simulated time asked for, not a frame more.
    assert!((v["sim_seconds"].as_f64().unwrap() - 0.1).abs() < 1e-6, "{}", v["sim_seconds"]);
    let n = v["particles"].as_u64().unwrap() as usize;
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,vx,vy,density"));
    assert_eq!(lines.count(), n);
    std::fs::remove_dir_all(&dir).ok();
}

/// Bad input gets exactly one line on stderr and exit code 2.
fn assert_one_line_error(args: &[&str], needle: &str) {
    let o = mazeflow(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err:?}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in {err:?}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

#[test]
fn bad_input_gets_one_clear_line_and_exit_code_2() {
    let dir = std::env::temp_dir().join(format!("mazeflow-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let box_with = |name: &str, rest: &str| {
        write(name, &format!("(name: \"t\", domain: (min: (0.0, 0.0), max: (1.0, 1.0)), {rest})"))
    };
    let parse = write(
        "parse.ron",
        "(\n  name: \"x\",\n  domain: (min: (0.0, 0.0), max: (1.0, 1.0)),\n  physics: (spacing: ),\n)\n",
    );
    let zero = box_with("zero.ron", "physics: (spacing: 0.0)");
    let neg_density = box_with("rho.ron", "physics: (spacing: 0.05, rest_density: -1.0)");
    let outside = box_with("wall.ron", "physics: (spacing: 0.05), walls: [(min: (0.5, 0.5), max: (3.0, 0.6))]");
    let nan_h = box_with("h.ron", "physics: (smoothing_ratio: NaN)");
    let heavy = box_with("g.ron", "physics: (gravity: (0.0, -2000.0))");
    let unknown = box_with("u.ron", "physics: (stifness: 3.0)");
    assert_one_line_error(&["headless", "--scene", "no-such-scene"], "unknown scene");
    assert_one_line_error(&["headless", "--scene", dir.to_str().unwrap()], "cannot read");
    assert_one_line_error(&["headless", "--scene", &parse], "parse.ron:4:");
    assert_one_line_error(&["headless", "--scene", &zero], "spacing");
    assert_one_line_error(&["headless", "--scene", &neg_density], "rest_density");
    assert_one_line_error(&["headless", "--scene", &outside], "outside the domain");
    assert_one_line_error(&["headless", "--scene", &nan_h], "smoothing_ratio");
    assert_one_line_error(&["headless", "--scene", &heavy], "physics.gravity must be");
    assert_one_line_error(&["headless", "--scene", &unknown], "stifness");
    assert_one_line_error(&["headless", "--seconds", "NaN"], "--seconds");
    assert_one_line_error(&["headless", "--seconds", "-1"], "--seconds");
    assert_one_line_error(&["headless", "--seconds", "abc"], "--seconds");
    assert_one_line_error(&["headless", "--particles", "0"], "--particles");
    assert_one_line_error(&["headless", "--particles", "-5"], "--particles");
    assert_one_line_error(&["headless", "--bogus"], "--bogus");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn maze_json_describes_the_grid_and_bad_settings_are_refused() {
    let o = mazeflow(&["maze", "--width", "7", "--height", "5", "--seed", "9", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((v["width"].as_u64(), v["height"].as_u64(), v["seed"].as_u64()), (Some(7), Some(5), Some(9)));
    assert_eq!(v["algorithm"], "threshold");
    let horizontal = v["horizontal"].as_array().unwrap();
    let vertical = v["vertical"].as_array().unwrap();
    assert_eq!(horizontal.len(), 6);
    assert!(horizontal.iter().all(|r| r.as_array().unwrap().len() == 7));
    assert_eq!(vertical.len(), 5);
    assert!(vertical.iter().all(|r| r.as_array().unwrap().len() == 8));
    let entry = v["entry"].as_u64().unwrap() as usize;
    assert_eq!(horizontal[0][entry], false, "the entry is open");
    assert_eq!(v["stats"]["solvable"], true);
    // The same settings print the same maze.
    let again = mazeflow(&["maze", "--width", "7", "--height", "5", "--seed", "9", "--format", "json"]);
    assert_eq!(o.stdout, again.stdout);
    assert_one_line_error(&["maze", "--width", "1"], "width");
    assert_one_line_error(&["maze", "--height", "500"], "height");
    assert_one_line_error(&["maze", "--threshold", "-0.5"], "threshold");
    assert_one_line_error(&["maze", "--bias", "NaN"], "bias");
    assert_one_line_error(&["maze", "--algorithm", "prim"], "threshold, backtracker, kruskal");
    assert_one_line_error(&["maze", "--format", "xml"], "--format");
}

#[test]
fn bad_demo_and_solver_flags_are_refused_before_any_window_opens() {
    assert_one_line_error(&["--view", "foo"], "water, speed, density, pressure");
    assert_one_line_error(&["--screenshot", "shot.jpg"], "must name a .png file");
    assert_one_line_error(&["--frames", "0"], "--frames");
    for size in ["1280", "1280x", "axb", "100x720", "1280x99999"] {
        assert_one_line_error(&["--window", size], "must be WIDTHxHEIGHT");
    }
    assert_one_line_error(&["--solver", "foo"], "wcsph, pbf");
    assert_one_line_error(&["headless", "--solver", "sph", "--seconds", "0.1"], "wcsph, pbf");
    // Demo flags belong to the demo: after a subcommand they are refused, not ignored.
    assert_one_line_error(&["--hide-panel", "headless"], "headless");
}

#[test]
fn presets_are_named_and_a_bad_one_is_refused() {
    let out = mazeflow(&[
        "headless",
        "--scene",
        "dam-break",
        "--particles",
        "300",
        "--seconds",
        "0.05",
        "--preset",
        "fast",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().last().unwrap()).unwrap();
    assert!(json["governor_halvings"].is_u64() && json["escaped"] == 0);
    assert_one_line_error(&["headless", "--preset", "turbo", "--seconds", "0.1"], "fast, balanced, accurate");
    assert_one_line_error(&["--preset", "turbo"], "fast, balanced, accurate");
}

#[test]
fn trade_refuses_bad_counts_and_missing_directories() {
    assert_one_line_error(&["trade", "--particles", "2000,x"], "--particles");
    assert_one_line_error(&["trade", "--particles", "10"], "100..=200000");
    assert_one_line_error(&["trade", "--out", "/nonexistent/dir"], "existing directory");
}

#[test]
fn a_short_soak_checks_every_frame_and_reports() {
    let o = mazeflow(&["soak", "--seconds", "3", "--every", "0.5", "--particles", "800", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().last().unwrap()).unwrap();
    assert_eq!((v["frames"].as_u64(), v["regenerations"].as_u64()), (Some(180), Some(6)), "{v}");
    let removed = v["drained"].as_u64().unwrap() + v["recycled"].as_u64().unwrap();
    assert_eq!(v["live"].as_u64().unwrap(), v["emitted"].as_u64().unwrap() - removed);
    // The cap, and at most as much again resting in pockets, which the cap does not count.
    assert!(v["max_live"].as_u64().unwrap() <= 2 * 800);
    assert_one_line_error(&["soak", "--every", "0"], "--every");
}
