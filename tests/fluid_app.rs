//! The fluid plugin in a headless Bevy App: stage order, the published dam break, a tank at rest.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::fluid_plugin::{FluidCounters, FluidSolver, Particles, SimThreads, Wall};
use mazeflow::plugins::{FluidSubstep, FluidSystems};
use mazeflow::sim::fluid::threads::Threads;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::physics::{Preset, SolverKind};
use mazeflow::sim::reference::martin_moyce;

/// What each stage was seen to do: the stage, and whether the positions and the velocities
/// changed in it.
#[derive(Resource, Default)]
struct StageLog(Vec<(FluidSystems, bool, bool)>);

/// The particles as the last stage left them.
#[derive(Resource, Default)]
struct Before(Vec<Vec2>, Vec<Vec2>);

fn recorder(stage: FluidSystems) -> impl FnMut(Res<Particles>, ResMut<Before>, ResMut<StageLog>) {
    move |particles, mut before, mut log| {
        // Sorting reorders the store: compare as sorted sets of values, not slot by slot.
        let key = |v: &[Vec2]| {
            let mut k: Vec<(u32, u32)> = v.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect();
            k.sort_unstable();
            k
        };
        let moved = key(&particles.pos) != key(&before.0);
        let accelerated = key(&particles.vel) != key(&before.1);
        log.0.push((stage, moved, accelerated));
        *before = Before(particles.pos.clone(), particles.vel.clone());
    }
}

/// Records every stage of the first frames of a dam break under `solver`: by recorders inside
/// the stage sets (registered in reverse, so only the sets' chaining can put them in order) or,
/// with `between`, by probes placed after each stage's set and before the next.
fn stage_log(solver: SolverKind, between: bool) -> (Vec<(FluidSystems, bool, bool)>, usize) {
    let mut app = app_with("dam-break", Some(300), |s| s.physics.solver = solver);
    let start = &app.world().resource::<Particles>().0;
    let before = Before(start.pos.clone(), start.vel.clone());
    app.init_resource::<StageLog>().insert_resource(before);
    for (k, stage) in SEED_ORDER.into_iter().enumerate().rev() {
        if between {
            let probe = recorder(stage).after(stage);
            match SEED_ORDER.get(k + 1) {
                Some(&next) => app.add_systems(FluidSubstep, probe.before(next)),
                None => app.add_systems(FluidSubstep, probe),
            };
        } else {
            app.add_systems(FluidSubstep, recorder(stage).in_set(stage));
        }
    }
    for _ in 0..3 {
        app.update();
    }
    let substeps = app.world().resource::<FluidCounters>().substeps as usize;
    (app.world_mut().remove_resource::<StageLog>().unwrap().0, substeps)
}

/// The seed's stages, in the seed's order.
const SEED_ORDER: [FluidSystems; 5] = [
    FluidSystems::BuildHash,
    FluidSystems::Density,
    FluidSystems::Forces,
    FluidSystems::Integrate,
    FluidSystems::Collide,
];

#[test]
fn stages_run_in_the_seeds_order_once_per_substep_for_both_solvers() {
    for solver in [SolverKind::Wcsph, SolverKind::Pbf] {
        let (log, substeps) = stage_log(solver, false);
        assert!(substeps >= 3, "{solver}: at least one substep per fixed step");
        assert_eq!(log.len(), 5 * substeps, "{solver}");
        for chunk in log.chunks(5) {
            let order: Vec<FluidSystems> = chunk.iter().map(|e| e.0).collect();
            assert_eq!(order, SEED_ORDER, "{solver}");
        }
    }
}

#[test]
fn each_stage_does_what_its_documentation_says_under_each_solver() {
    // (stage, moves the particles, changes their velocities); `None`: either (collisions).
    let wcsph = [
        (FluidSystems::BuildHash, Some(false), Some(false)),
        (FluidSystems::Density, Some(false), Some(false)),
        (FluidSystems::Forces, Some(false), Some(false)),
        (FluidSystems::Integrate, Some(true), Some(true)),
        (FluidSystems::Collide, None, None),
    ];
    let pbf = [
        (FluidSystems::BuildHash, Some(false), Some(false)),
        (FluidSystems::Density, Some(true), Some(true)),
        (FluidSystems::Forces, Some(false), Some(true)),
        (FluidSystems::Integrate, Some(false), Some(false)),
        (FluidSystems::Collide, None, None),
    ];
    for (solver, expected) in [(SolverKind::Wcsph, wcsph), (SolverKind::Pbf, pbf)] {
        let (log, substeps) = stage_log(solver, true);
        assert_eq!(log.len(), 5 * substeps, "{solver}");
        for (n, chunk) in log.chunks(5).enumerate() {
            for (&(stage, moved, accelerated), (want, want_moved, want_accelerated)) in chunk.iter().zip(expected) {
                assert_eq!(stage, want, "{solver}: substep {n}");
                if let Some(m) = want_moved {
                    assert_eq!(moved, m, "{solver}: substep {n}, {stage:?} moved particles");
                }
                if let Some(a) = want_accelerated {
                    assert_eq!(accelerated, a, "{solver}: substep {n}, {stage:?} changed velocities");
                }
            }
        }
    }
}

#[test]
fn dam_break_front_follows_martin_and_moyce() {
    dam_break_front(SolverKind::Wcsph);
}

#[test]
fn pbf_dam_break_front_follows_martin_and_moyce() {
    dam_break_front(SolverKind::Pbf);
}

/// The surge front at T = 1.2, 2 and 2.5 within 5 % of Martin & Moyce, nothing lost.
fn dam_break_front(kind: SolverKind) {
    let mut app = app_with("dam-break", Some(2000), |s| s.physics.solver = kind);
    let n0 = app.world().resource::<Particles>().len();
    let a = 1.0f64;
    let t_scale = (a / (2.0 * 9.81f64)).sqrt();
    let mut prev: Option<(f64, f64)> = None;
    let mut checked = 0;
    for target_t in [1.2f64, 2.0, 2.5] {
        let t_goal = target_t * t_scale;
        // Step frame by frame and interpolate the front between the frames around T.
        loop {
            let t = app.world().resource::<FluidCounters>().sim_time;
            let front = f64::from(summary(&app).front_x_p995.expect("particles"));
            if t >= t_goal {
                let z = match prev {
                    Some((t0, f0)) if t > t0 => f0 + (front - f0) * (t_goal - t0) / (t - t0),
                    _ => front,
                } / a;
                let reference = martin_moyce(target_t);
                let err = (z - reference) / reference;
                println!(
                    "{kind:?} T = {target_t}: Z = {z:.3}, Martin & Moyce {reference:.3}, error {:+.1} %",
                    err * 100.0
                );
                assert!(err.abs() <= 0.05, "T = {target_t}: Z = {z:.3} vs {reference:.3}");
                checked += 1;
                break;
            }
            prev = Some((t, front));
            app.update();
        }
        let s = summary(&app);
        assert_healthy(&s, "dam break");
        assert_eq!(s.stats.particles, n0, "no particle lost");
    }
    assert_eq!(checked, 3);
}

/// Mean pressure of the particles in a band around height `y` away from the side walls, and the
/// hydrostatic pressure there: the weight of all fluid above `y` per metre of width, ρ₀ g d.
fn pressure_at(app: &App, y: f32) -> (f32, f32) {
    let world = app.world();
    let p = &world.resource::<Particles>().0;
    let params = *world.resource::<FluidSolver>().params();
    let band: Vec<f32> = (0..p.len())
        .filter(|&i| (p.pos[i].y - y).abs() < 0.05 && (0.2..0.8).contains(&p.pos[i].x))
        .map(|i| p.pressure[i])
        .collect();
    assert!(band.len() > 20, "{} particles in the band", band.len());
    let above = p.pos.iter().filter(|q| q.y > y).count() as f32;
    (band.iter().sum::<f32>() / band.len() as f32, above * params.mass * 9.81)
}

#[test]
fn hydrostatic_tank_settles_to_rho_g_d() {
    let tank = settle_tank(SolverKind::Wcsph, None);
    tank.assert_pressure(0.03);
    // The density's core keeps particles from pairing up, which would leave the tank short of
    // ρ₀ g d.
    assert!(tank.closest > 0.5, "two particles {} spacings apart", tank.closest);
    // The depth is the fill's: what settling and packing took off the top is under 12 %.
    assert!(tank.expected[1] > 0.88 * 1000.0 * 9.81 * 0.5, "{}", tank.expected[1]);
    assert!(tank.density_error < 0.03, "mean density error {}", tank.density_error);
    // At rest: the RMS speed, from the kinetic energy, is a few mm/s.
    assert!(tank.v_rms < 0.03, "settled: RMS speed {} m/s", tank.v_rms);
}

/// PBF has no equation of state: its pressure is the virial of the forces its corrections
/// were, which at rest carry the fluid's weight whether or not the iterations converged.
#[test]
fn pbf_hydrostatic_tank_reads_rho_g_d() {
    let tank = settle_tank(SolverKind::Pbf, None);
    // Four Jacobi iterations at 1/120 s do not hold a 1 m column: it settles 5 % compressed,
    // yet its pressure reads ρ₀ g d to 3 % (measured).
    tank.assert_pressure(0.05);
    assert!(tank.density_error < 0.10, "mean density error {}", tank.density_error);
    // Calm: 0.06 m/s RMS (measured).
    assert!(tank.v_rms < 0.15, "RMS speed {} m/s", tank.v_rms);
}

#[test]
fn pbf_balanced_and_open_presets_hold_the_tank_within_3_percent() {
    // `open`'s pressure is the coarse correction's as well as the virial's: the correction
    // carries most of the weight.
    for preset in [Preset::Balanced, Preset::Open] {
        let tank = settle_tank(SolverKind::Pbf, Some(preset));
        tank.assert_pressure(0.03);
        assert!(tank.density_error < 0.03, "{preset}: mean density error {}", tank.density_error);
        // Calm: 0.09 m/s RMS under `balanced`, 0.003 m/s under `open` (measured).
        assert!(tank.v_rms < 0.1, "{preset}: RMS speed {} m/s", tank.v_rms);
    }
}

/// The heights, as fractions of the surface's, the pressure profile is read at.
const PROFILE: [f32; 3] = [0.25, 0.5, 0.75];

/// What a settled tank measured.
struct Tank {
    /// Mean pressure of a band at each [`PROFILE`] height (Pa).
    measured: [f32; 3],
    /// ρ₀ g d there, from the weight of the fluid above (Pa).
    expected: [f32; 3],
    /// Mean compression (1).
    density_error: f32,
    /// RMS speed from the kinetic energy (m/s).
    v_rms: f64,
    /// The closest two particles' distance, in particle spacings (1).
    closest: f32,
}

impl Tank {
    /// The pressure profile within `tolerance` (1) of ρ₀ g d at every height.
    fn assert_pressure(&self, tolerance: f32) {
        for ((m, e), h) in self.measured.iter().zip(self.expected).zip(PROFILE) {
            assert!((m - e).abs() <= tolerance * e, "at {h} of the height: {m} Pa vs ρ₀ g d = {e} Pa");
        }
    }
}

/// The 1 m tank of 1500 particles settled for three seconds, then measured over one and a half
/// (settling waves swing a half-second average of a PBF tank by 2-3 %); nothing may escape or
/// turn non-finite. The profile is read a quarter, half and three quarters of the way up to the
/// surface.
fn settle_tank(kind: SolverKind, preset: Option<Preset>) -> Tank {
    let mut app = app_with("hydrostatic", Some(1500), |s| {
        s.physics.solver = kind;
        if let Some(p) = preset {
            p.apply(&mut s.physics);
        }
    });
    run_for(&mut app, 3.0);
    let top = |app: &App| app.world().resource::<Particles>().pos.iter().map(|p| p.y).fold(0.0, f32::max);
    let surface = top(&app);
    let (mut measured, mut expected) = ([0.0; 3], [0.0; 3]);
    const FRAMES: u32 = 90;
    for _ in 0..FRAMES {
        app.update();
        for (k, h) in PROFILE.iter().enumerate() {
            let (m, e) = pressure_at(&app, h * surface);
            measured[k] += m / FRAMES as f32;
            expected[k] += e / FRAMES as f32;
        }
    }
    let s = summary(&app);
    assert_healthy(&s, "hydrostatic");
    let mass = app.world().resource::<FluidSolver>().params().mass;
    let v_rms = (2.0 * s.stats.kinetic_energy / (f64::from(mass) * s.stats.particles as f64)).sqrt();
    let pos = &app.world().resource::<Particles>().pos;
    let spacing = app.world().resource::<FluidSolver>().physics().spacing;
    let closest = (0..pos.len())
        .flat_map(|i| (i + 1..pos.len()).map(move |j| (i, j)))
        .map(|(i, j)| (pos[i] - pos[j]).length())
        .fold(f32::MAX, f32::min)
        / spacing;
    println!(
        "{kind:?} {preset:?}: surface {surface:.3} m; at {PROFILE:?} of it {measured:.0?} Pa vs ρ₀ g d = {expected:.0?} Pa, RMS speed {v_rms:.3} m/s, closest pair {closest:.2} spacings, {:?}",
        s.stats
    );
    Tank { measured, expected, density_error: s.stats.mean_density_error, v_rms, closest }
}

#[test]
fn walls_are_rebuilt_only_when_they_change() {
    let mut app = app_with("dam-break", Some(200), |_| {});
    for _ in 0..5 {
        app.update();
    }
    let rebuilds = |app: &App| app.world().resource::<FluidCounters>().wall_rebuilds;
    assert_eq!(rebuilds(&app), 1);
    let rect = |x0: f32, y0: f32, x1: f32, y1: f32| Aabb::from_corners(Vec2::new(x0, y0), Vec2::new(x1, y1));
    let wall = app.world_mut().spawn(Wall(rect(2.0, 0.0, 2.1, 0.5))).id();
    app.update();
    assert_eq!(rebuilds(&app), 2);
    for _ in 0..3 {
        app.update();
    }
    assert_eq!(rebuilds(&app), 2);
    app.world_mut().get_mut::<Wall>(wall).unwrap().0 = rect(2.0, 0.0, 2.2, 0.6);
    app.update();
    assert_eq!(rebuilds(&app), 3);
    app.world_mut().despawn(wall);
    app.update();
    assert_eq!(rebuilds(&app), 4);
}

#[test]
fn a_wall_spawned_over_water_moves_particles_out_not_away() {
    let mut app = app_with("dam-break", Some(1000), |_| {});
    app.update();
    let n = app.world().resource::<Particles>().len();
    // A block through the middle of the column.
    app.world_mut().spawn(Wall(Aabb::from_corners(Vec2::new(0.3, 0.5), Vec2::new(0.7, 1.0))));
    app.update();
    let s = summary(&app);
    assert_healthy(&s, "after the new wall");
    assert_eq!(s.stats.particles, n);
    assert!(app.world().resource::<FluidCounters>().relocated > 0);
}

#[test]
fn parallel_and_single_threaded_apps_agree_exactly() {
    let run = |parallel: bool| {
        let mut app = app_with("dam-break", Some(1500), |_| {});
        app.insert_resource(SimThreads(Threads::parallel(parallel)));
        for _ in 0..6 {
            app.update();
        }
        app.world().resource::<Particles>().0.clone()
    };
    assert_eq!(run(true), run(false));
}
