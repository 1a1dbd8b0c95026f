//! `mazeflow trade`: the speed/accuracy sweep. Each configuration runs the Martin & Moyce dam
//! break to T = 3 on the core driver, whose stages are the ones the demo's systems run
//! (`tests/pipeline.rs`), and is scored by cost (wall seconds) against error (surge-front error
//! and mean density error); the non-dominated runs form the Pareto front. Results go to a CSV
//! and a PNG plot ([`plot`]).

// The plot's font rasteriser is not built for the browser, where there is no sweep to plot.
#[cfg(not(target_arch = "wasm32"))]
pub mod plot;

use crate::sim::catalog::builtin;
use crate::sim::fluid::Fluid;
use crate::sim::fluid::stats::{self, FluidStats};
use crate::sim::physics::{Physics, PhysicsPatch, Preset};
use crate::sim::reference::martin_moyce;
use crate::sim::scene::Scene;
use crate::sim::simulation::Simulation;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// The dimensionless times the front is scored at.
pub const FRONT_TIMES: [f64; 4] = [1.2, 2.0, 2.5, 3.0];

/// One configuration of the sweep: the settings the dam break runs with, at a particle count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TradeConfig {
    /// Every setting the solver reads; the particle count sets the spacing, so `spacing` here
    /// is not used.
    pub physics: Physics,
    /// Particles in the column.
    pub particles: usize,
}

/// The physics of the dam-break scene file, which the sweep varies.
pub fn dam_break_physics() -> Result<Physics, String> {
    Ok(builtin("dam-break").map_err(|e| e.to_string())?.physics)
}

impl TradeConfig {
    /// The dam break's own settings with `preset` applied, exactly as `--preset` applies it, at
    /// `particles`.
    pub fn preset(preset: Preset, particles: usize) -> Result<Self, String> {
        let mut physics = dam_break_physics()?;
        preset.apply(&mut physics);
        Ok(Self { physics, particles })
    }

    /// A short label: the particle count, the solver and every other setting that differs from
    /// the dam-break scene's, e.g. `n=8000 solver=pbf iterations=2`.
    pub fn label(&self) -> String {
        let base = dam_break_physics().unwrap_or_default();
        let diff = PhysicsPatch::diff(&base, &Physics { spacing: base.spacing, ..self.physics });
        let set = diff.fields();
        let mut parts = vec![format!("n={}", self.particles), format!("solver={}", self.physics.solver)];
        for (name, value) in Physics::FIELDS.iter().zip(self.physics.values()) {
            if *name != "solver" && set.contains(name) {
                parts.push(format!("{name}={value}"));
            }
        }
        parts.join(" ")
    }

    /// The dam-break scene this configuration runs: its settings, at the spacing that fills
    /// the column with about `particles` particles.
    pub fn scene(&self) -> Result<Scene, String> {
        let mut scene = builtin("dam-break").map_err(|e| e.to_string())?;
        scene.set_particle_count(self.particles).map_err(|e| e.to_string())?;
        scene.physics = Physics { spacing: scene.physics.spacing, ..self.physics };
        scene.validate().map_err(|e| e.to_string())?;
        Ok(scene)
    }
}

/// What one configuration measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TradeRow {
    /// The configuration.
    pub config: TradeConfig,
    /// Wall seconds to reach T = 3.
    pub wall_seconds: f64,
    /// Error of the robust front (the 99.5th percentile of x) at each of [`FRONT_TIMES`]
    /// against Martin & Moyce (1, signed).
    pub front_errors: [f64; 4],
    /// The same for the rightmost particle, which a single splash decides (1, signed).
    pub rightmost_errors: [f64; 4],
    /// Mean over frames of the mean compression (1).
    pub mean_density_error: f64,
    /// Largest compression seen in any frame (1).
    pub max_density_error: f64,
    /// Particles inside a wall or outside the domain at the end.
    pub escaped: usize,
    /// Substeps taken.
    pub substeps: u64,
    /// Whether no other run is cheaper and at least as accurate on both errors.
    pub pareto: bool,
}

impl TradeRow {
    /// The largest robust front error over [`FRONT_TIMES`] (1, unsigned).
    pub fn front_error(&self) -> f64 {
        self.front_errors.iter().fold(0.0, |m, e| m.max(e.abs()))
    }
}

/// The default sweep: both solvers at 2k and 8k particles, WCSPH over stiffness, PBF over
/// iterations × longest substep × XSPH viscosity, plain and with Chebyshev's acceleration, and
/// every PBF preset as `--preset` applies it.
///
/// XSPH is an axis because it is PBF's only dissipation: held incompressible by many
/// iterations, PBF's surge runs ahead of Martin & Moyce at the default c = 0.1, where WCSPH's
/// viscosity slows it as the experiment's floor did; 0.3 is the `balanced` preset's. Chebyshev's
/// rows start at 4 iterations: its first three are plain, so fewer would repeat plain rows.
/// They take `balanced`'s ρ and CFL number, so one of them is `balanced` itself; the plain rows
/// keep the default CFL number. The `open` preset, the only one with the coarse-grid
/// correction, has a row of its own.
pub fn default_configs(particles: &[usize]) -> Result<Vec<TradeConfig>, String> {
    let mut out = Vec::new();
    let d = Physics::default();
    let balanced = TradeConfig::preset(Preset::Balanced, 0)?.physics;
    for &n in particles {
        // `fast`'s settings but for the axes: plain Jacobi, no coarse correction, the default CFL
        // number and XSPH.
        let fast = TradeConfig::preset(Preset::Fast, n)?;
        let wcsph = TradeConfig::preset(Preset::Accurate, n)?;
        for k_gas in [5.7e4, 1.9e5, 5.7e5] {
            out.push(TradeConfig { physics: Physics { k_gas, ..wcsph.physics }, ..wcsph });
        }
        let (rho, cfl) = (balanced.chebyshev, balanced.cfl);
        let families =
            [(2, 0.0, d.cfl), (4, 0.0, d.cfl), (10, 0.0, d.cfl), (4, rho, cfl), (balanced.iterations, rho, cfl)];
        for (iterations, chebyshev, cfl) in families {
            for max_dt in [1.0 / 60.0, 1.0 / 120.0, 1.0 / 240.0] {
                for xsph in [d.xsph, balanced.xsph] {
                    let physics = Physics { iterations, max_dt, xsph, chebyshev, cfl, ..fast.physics };
                    out.push(TradeConfig { physics, ..fast });
                }
            }
        }
        out.push(TradeConfig::preset(Preset::Open, n)?);
    }
    Ok(out)
}

/// Runs one configuration to T = 3 in 1/60 s frames, interpolating the front between frames.
pub fn run(config: &TradeConfig) -> Result<TradeRow, String> {
    let scene = config.scene()?;
    let a = scene.fluid.first().map_or(1.0, |b| f64::from(b.max.x - b.min.x));
    let g = f64::from(scene.physics.gravity.length());
    let t_of = |tt: f64| tt * (a / (2.0 * g)).sqrt();
    let end = t_of(3.0);
    let mut sim = Simulation::from_scene(&scene).fluid;
    // The robust front and the rightmost particle.
    let front = |sim: &Fluid| {
        let f = |q| f64::from(stats::front(&sim.store.pos, q).unwrap_or(0.0));
        [f(stats::ROBUST_FRONT), f(1.0)]
    };
    let mut fronts = [None; 4];
    let (mut t, mut prev) = (0.0f64, (0.0f64, front(&sim)));
    let (mut err_sum, mut frames, mut max_err) = (0.0f64, 0u32, 0.0f64);
    let mut substeps = 0u64;
    // Only the stepping is timed: the scoring below is the sweep's, not the solver's, cost.
    let mut wall_seconds = 0.0;
    let mut stats = FluidStats::default();
    while t < end - 1e-9 {
        let step = (1.0 / 60.0f64).min(end - t);
        let started = Instant::now();
        substeps += u64::from(sim.step(step as f32));
        wall_seconds += started.elapsed().as_secs_f64();
        t += step;
        let now = (t, front(&sim));
        for (k, tt) in FRONT_TIMES.iter().enumerate() {
            let goal = t_of(*tt);
            if fronts[k].is_none() && now.0 >= goal - 1e-9 {
                let w = if now.0 > prev.0 { (goal - prev.0) / (now.0 - prev.0) } else { 1.0 };
                fronts[k] = Some([0, 1].map(|i| (prev.1[i] + w * (now.1[i] - prev.1[i])) / a));
            }
        }
        prev = now;
        stats = sim.stats();
        err_sum += f64::from(stats.mean_density_error);
        max_err = max_err.max(f64::from(stats.max_density_error));
        frames += 1;
    }
    let (mut front_errors, mut rightmost_errors) = ([0.0; 4], [0.0; 4]);
    for (k, tt) in FRONT_TIMES.iter().enumerate() {
        let [z, zmax] = fronts[k].ok_or("the run ended before T = 3")?;
        front_errors[k] = z / martin_moyce(*tt) - 1.0;
        rightmost_errors[k] = zmax / martin_moyce(*tt) - 1.0;
    }
    Ok(TradeRow {
        config: *config,
        wall_seconds,
        front_errors,
        rightmost_errors,
        mean_density_error: err_sum / f64::from(frames.max(1)),
        max_density_error: max_err,
        escaped: stats.escaped + stats.nonfinite,
        substeps,
        pareto: false,
    })
}

/// Marks the runs no other run at the same particle count dominates: at most as costly, with
/// at most the front error and at most the mean density error, and better in one of them. (A
/// 2k run is always cheaper than an 8k one; it is not a choice an 8k user has.) A run that lost
/// particles is neither on the front nor allowed to push others off it.
pub fn mark_pareto(rows: &mut [TradeRow]) {
    let key = |r: &TradeRow| (r.config.particles, r.wall_seconds, r.front_error(), r.mean_density_error);
    let clean: Vec<_> = rows.iter().filter(|r| r.escaped == 0).map(key).collect();
    for row in rows.iter_mut() {
        let (n, c, f, d) = key(row);
        row.pareto = row.escaped == 0
            && !clean
                .iter()
                .any(|&(n2, c2, f2, d2)| n2 == n && c2 <= c && f2 <= f && d2 <= d && (c2 < c || f2 < f || d2 < d));
    }
}

/// Writes the rows as CSV: the particle count, every setting (the columns of
/// [`Physics::FIELDS`], the spacing being the one the count chose), then what was measured.
pub fn write_csv(rows: &[TradeRow], path: &Path) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        out,
        "particles,{},wall_seconds,substeps,front_error_t1.2,front_error_t2.0,front_error_t2.5,front_error_t3.0,\
         max_front_error,rightmost_error_t1.2,rightmost_error_t2.0,rightmost_error_t2.5,rightmost_error_t3.0,\
         mean_density_error,max_density_error,escaped,pareto",
        Physics::FIELDS.join(",")
    )?;
    for r in rows {
        let physics = r.config.scene().map(|s| s.physics).unwrap_or(r.config.physics);
        // Gravity's two components as "(x, y)" would break the columns.
        let values: Vec<String> =
            physics.values().into_iter().map(|v| v.replace(", ", " ").replace(',', " ")).collect();
        let (e, m) = (r.front_errors, r.rightmost_errors);
        writeln!(
            out,
            "{},{},{:.4},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.4},{},{}",
            r.config.particles,
            values.join(","),
            r.wall_seconds,
            r.substeps,
            e[0],
            e[1],
            e[2],
            e[3],
            r.front_error(),
            m[0],
            m[1],
            m[2],
            m[3],
            r.mean_density_error,
            r.max_density_error,
            r.escaped,
            r.pareto
        )?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(cost: f64, front: f64, density: f64, escaped: usize) -> TradeRow {
        TradeRow {
            config: default_configs(&[300]).unwrap()[0],
            wall_seconds: cost,
            front_errors: [front, -front / 2.0, 0.0, 0.0],
            rightmost_errors: [front, 0.0, 0.0, 0.0],
            mean_density_error: density,
            max_density_error: density,
            escaped,
            substeps: 1,
            pareto: false,
        }
    }

    #[test]
    fn pareto_keeps_exactly_the_undominated_clean_runs() {
        let mut rows = vec![
            row(1.0, 0.10, 0.05, 0), // cheapest
            row(2.0, 0.05, 0.01, 0), // better on both errors
            row(3.0, 0.06, 0.02, 0), // dominated by the second
            row(0.5, 0.01, 0.01, 3), // best everywhere but it leaked
            row(2.0, 0.05, 0.01, 0), // a tie with the second: neither dominates
        ];
        mark_pareto(&mut rows);
        let marks: Vec<bool> = rows.iter().map(|r| r.pareto).collect();
        assert_eq!(marks, [true, true, false, false, true]);
        assert_eq!(rows[0].front_error(), 0.10);
    }

    #[test]
    fn a_cheaper_run_at_fewer_particles_does_not_dominate() {
        let mut rows = vec![row(0.1, 0.01, 0.01, 0), row(1.0, 0.05, 0.05, 0), row(2.0, 0.06, 0.06, 0)];
        rows[1].config.particles = 8000;
        rows[2].config.particles = 8000;
        mark_pareto(&mut rows);
        let marks: Vec<bool> = rows.iter().map(|r| r.pareto).collect();
        assert_eq!(marks, [true, true, false]);
    }

    /// `preset`'s 8k dam break: the robust front within 3 % of Martin & Moyce at every scored
    /// T, a mean density error of at most 2 %, nothing lost.
    fn holds_the_8k_dam_break(preset: Preset) {
        let r = run(&TradeConfig::preset(preset, 8000).unwrap()).unwrap();
        println!("{preset}: fronts {:?}, density error {}", r.front_errors, r.mean_density_error);
        assert!(r.front_error() <= 0.03, "{preset}: fronts {:?}", r.front_errors);
        assert!(r.mean_density_error <= 0.02, "{preset}: mean density error {}", r.mean_density_error);
        assert_eq!(r.escaped, 0);
    }

    /// `preset`'s 2k dam break: the robust front at T = 1.2 within 5 %. The rightmost particle,
    /// which one splash decides, can run far ahead at 2k; the robust front, the body of the
    /// surge, is the one held.
    fn holds_the_2k_early_front(preset: Preset) {
        let r = run(&TradeConfig::preset(preset, 2000).unwrap()).unwrap();
        println!("{preset}: fronts {:?}", r.front_errors);
        assert!(r.front_errors[0].abs() <= 0.05, "{preset}: robust front at T = 1.2: {:+.3}", r.front_errors[0]);
        assert_eq!(r.escaped, 0);
    }

    #[test]
    fn the_balanced_preset_holds_the_8k_dam_break_to_the_target() {
        holds_the_8k_dam_break(Preset::Balanced);
    }

    #[test]
    fn the_balanced_preset_holds_the_2k_early_front_within_5_percent() {
        holds_the_2k_early_front(Preset::Balanced);
    }

    #[test]
    fn the_open_preset_holds_the_8k_dam_break_to_the_target() {
        holds_the_8k_dam_break(Preset::Open);
    }

    #[test]
    fn the_open_preset_holds_the_2k_early_front_within_5_percent() {
        holds_the_2k_early_front(Preset::Open);
    }

    #[test]
    fn the_sweeps_open_row_is_the_open_preset_as_the_command_line_applies_it() {
        // `mazeflow headless --scene dam-break --preset open --particles N` builds its scene so.
        for n in [2000, 8000] {
            let mut scene = builtin("dam-break").unwrap();
            scene.set_particle_count(n).unwrap();
            Preset::Open.apply(&mut scene.physics);
            let configs = default_configs(&[n]).unwrap();
            let open: Vec<_> = configs.iter().filter(|c| c.physics.coarse > 0.0).collect();
            assert_eq!(open.len(), 1, "one open row at {n}");
            assert_eq!(open[0].scene().unwrap(), scene, "the sweep's open row at {n}");
            // And the row a preset names in the sweep is that preset's scene too.
            assert_eq!(TradeConfig::preset(Preset::Balanced, n).unwrap().scene().unwrap().physics, {
                let mut s = builtin("dam-break").unwrap();
                s.set_particle_count(n).unwrap();
                Preset::Balanced.apply(&mut s.physics);
                s.physics
            });
        }
    }

    #[test]
    fn labels_and_columns_come_from_the_settings() {
        let c = TradeConfig::preset(Preset::Open, 2000).unwrap();
        let label = c.label();
        assert!(
            label.starts_with("n=2000 solver=pbf") && label.contains("coarse=1") && !label.contains("spacing"),
            "{label}"
        );
        let dir = std::env::temp_dir().join(format!("mazeflow-trade-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let row = TradeRow { config: c, ..row(1.0, 0.01, 0.01, 0) };
        write_csv(&[row], &dir.join("t.csv")).unwrap();
        let text = std::fs::read_to_string(dir.join("t.csv")).unwrap();
        let (head, line) = text.split_once('\n').unwrap();
        assert_eq!(head.split(',').count(), line.trim_end().split(',').count(), "{text}");
        assert!(head.contains("coarse") && head.contains("scorr") && head.contains("wall_xsph"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_small_run_scores_every_time_and_stays_clean() {
        // 2 plain iterations, substeps up to 1/120 s, the default XSPH and CFL number.
        let config = TradeConfig::preset(Preset::Fast, 300).unwrap();
        let r = run(&config).unwrap();
        assert!(r.front_errors.iter().all(|e| e.is_finite() && e.abs() < 1.0), "{:?}", r.front_errors);
        assert!(r.mean_density_error.is_finite() && r.escaped == 0 && r.substeps > 0);
    }
}
