//! The fluid plugin in a headless Bevy App: stage order, the published dam break, a tank at rest.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::fluid::{FluidConfig, FluidCounters, FluidSubstep, FluidSystems, Particles, Wall};
use mazeflow::sim::reference::martin_moyce;
use mazeflow::sim::scene::{Preset, SolverKind};

#[derive(Resource, Default)]
struct StageLog(Vec<FluidSystems>);

fn recorder(stage: FluidSystems) -> impl FnMut(ResMut<StageLog>) {
    move |mut log: ResMut<StageLog>| log.0.push(stage)
}

#[test]
fn stages_run_in_the_seeds_order_once_per_substep() {
    let mut app = app_with("dam-break", Some(300), |_| {});
    app.init_resource::<StageLog>();
    // Registered in reverse so only the set chaining can put them in order.
    for stage in [
        FluidSystems::Collide,
        FluidSystems::Integrate,
        FluidSystems::Forces,
        FluidSystems::Density,
        FluidSystems::BuildHash,
    ] {
        app.add_systems(FluidSubstep, recorder(stage).in_set(stage));
    }
    for _ in 0..3 {
        app.update();
    }
    let log = &app.world().resource::<StageLog>().0;
    let substeps = app.world().resource::<FluidCounters>().substeps as usize;
    assert!(substeps >= 3, "at least one substep per fixed step");
    assert_eq!(log.len(), 5 * substeps);
    let seed_order = [
        FluidSystems::BuildHash,
        FluidSystems::Density,
        FluidSystems::Forces,
        FluidSystems::Integrate,
        FluidSystems::Collide,
    ];
    for chunk in log.chunks(5) {
        assert_eq!(chunk, seed_order);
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

/// The surge front at T = 1.2, 2 and 2.5 within 10 % of Martin & Moyce, nothing lost.
fn dam_break_front(kind: SolverKind) {
    let mut app = app_with("dam-break", Some(2000), |s| s.solver.kind = kind);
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
            let front = f64::from(summary(&app).front_x.expect("particles"));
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
                assert!(err.abs() <= 0.10, "T = {target_t}: Z = {z:.3} vs {reference:.3}");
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
    let rt = world.resource::<mazeflow::fluid::FluidRuntime>();
    let band: Vec<f32> = (0..p.len())
        .filter(|&i| (p.pos[i].y - y).abs() < 0.05 && (0.2..0.8).contains(&p.pos[i].x))
        .map(|i| p.pressure[i])
        .collect();
    assert!(band.len() > 20, "{} particles in the band", band.len());
    let above = p.pos.iter().filter(|q| q.y > y).count() as f32;
    (band.iter().sum::<f32>() / band.len() as f32, above * rt.params.mass * 9.81)
}

#[test]
fn hydrostatic_tank_settles_to_rho_g_d() {
    let tank = settle_tank(SolverKind::Wcsph, None);
    tank.assert_pressure(0.10);
    // The depth is the fill's: what settling and packing took off the top is under 12 %.
    assert!(tank.expected[1] > 0.88 * 1000.0 * 9.81 * 0.5, "{}", tank.expected[1]);
    assert!(tank.density_error < 0.03, "mean density error {}", tank.density_error);
    // At rest: the RMS speed, from the kinetic energy, is a few mm/s.
    assert!(tank.v_rms < 0.03, "settled: RMS speed {} m/s", tank.v_rms);
}

/// PBF has no equation of state: its pressure is Λ, the λs of a substep's iterations, which at
/// rest must balance gravity whether or not the iterations converged.
#[test]
fn pbf_hydrostatic_tank_reads_rho_g_d() {
    let tank = settle_tank(SolverKind::Pbf, None);
    // Four Jacobi iterations at 1/120 s do not hold a 1 m column: it settles 7 % compressed,
    // keeps sloshing at about 0.33 m/s RMS, and reads 20 % low a quarter of the way up, 12 % at
    // half and 5 % at three quarters (measured). Bounds that catch a solve that runs away or
    // a gross error in the Λ-to-pressure factor, not a claim of rest.
    tank.assert_pressure(0.25);
    assert!(tank.density_error < 0.10, "mean density error {}", tank.density_error);
    assert!(tank.v_rms < 0.5, "RMS speed {} m/s", tank.v_rms);
}

#[test]
fn pbf_balanced_preset_holds_the_tank_within_3_percent() {
    let tank = settle_tank(SolverKind::Pbf, Some(Preset::Balanced));
    tank.assert_pressure(0.10);
    assert!(tank.density_error < 0.03, "mean density error {}", tank.density_error);
    assert!(tank.v_rms < 0.5, "RMS speed {} m/s", tank.v_rms);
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
}

impl Tank {
    /// The pressure profile within `tolerance` (1) of ρ₀ g d at every height.
    fn assert_pressure(&self, tolerance: f32) {
        for ((m, e), h) in self.measured.iter().zip(self.expected).zip(PROFILE) {
            assert!((m - e).abs() <= tolerance * e, "at {h} of the height: {m} Pa vs ρ₀ g d = {e} Pa");
        }
    }
}

/// The 1 m tank of 1500 particles settled for two seconds, then measured over half a second so
/// what is left of the settling waves cancels out; nothing may escape or turn non-finite. The
/// profile is read a quarter, half and three quarters of the way up to the surface.
fn settle_tank(kind: SolverKind, preset: Option<Preset>) -> Tank {
    let mut app = app_with("hydrostatic", Some(1500), |s| {
        s.solver.kind = kind;
        if let Some(p) = preset {
            p.apply(&mut s.solver);
        }
    });
    run_for(&mut app, 2.0);
    let top = |app: &App| app.world().resource::<Particles>().pos.iter().map(|p| p.y).fold(0.0, f32::max);
    let surface = top(&app);
    let (mut measured, mut expected) = ([0.0; 3], [0.0; 3]);
    for _ in 0..30 {
        app.update();
        for (k, h) in PROFILE.iter().enumerate() {
            let (m, e) = pressure_at(&app, h * surface);
            measured[k] += m / 30.0;
            expected[k] += e / 30.0;
        }
    }
    let s = summary(&app);
    assert_healthy(&s, "hydrostatic");
    let mass = app.world().resource::<mazeflow::fluid::FluidRuntime>().params.mass;
    let v_rms = (2.0 * s.stats.kinetic_energy / (f64::from(mass) * s.stats.particles as f64)).sqrt();
    println!(
        "{kind:?} {preset:?}: surface {surface:.3} m; at {PROFILE:?} of it {measured:.0?} Pa vs ρ₀ g d = {expected:.0?} Pa, RMS speed {v_rms:.3} m/s, {:?}",
        s.stats
    );
    Tank { measured, expected, density_error: s.stats.mean_density_error, v_rms }
}

#[test]
fn walls_are_rebuilt_only_when_they_change() {
    let mut app = app_with("dam-break", Some(200), |_| {});
    for _ in 0..5 {
        app.update();
    }
    let rebuilds = |app: &App| app.world().resource::<FluidCounters>().wall_rebuilds;
    assert_eq!(rebuilds(&app), 1);
    let wall = app.world_mut().spawn(Wall(Rect::new(2.0, 0.0, 2.1, 0.5))).id();
    app.update();
    assert_eq!(rebuilds(&app), 2);
    for _ in 0..3 {
        app.update();
    }
    assert_eq!(rebuilds(&app), 2);
    app.world_mut().get_mut::<Wall>(wall).unwrap().0 = Rect::new(2.0, 0.0, 2.2, 0.6);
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
    app.world_mut().spawn(Wall(Rect::new(0.3, 0.5, 0.7, 1.0)));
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
        app.world_mut().resource_mut::<FluidConfig>().parallel = parallel;
        for _ in 0..6 {
            app.update();
        }
        app.world().resource::<Particles>().0.clone()
    };
    assert_eq!(run(true), run(false));
}
