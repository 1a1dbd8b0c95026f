//! The physics of a scene: every setting the solver reads, with one set of bounds. A scene file's
//! `physics:` section, the command line, the panel, the sweep and the solver all use this one
//! type; the solver derives what it computes with from it (`fluid::params`). Presets and
//! materials are data: the settings they set ([`PhysicsPatch`]), and nothing else.
//!
//! The bottom of the core: it imports only [`super::settings`].

use super::settings::{ANY, Choice, choice_setting, settings};
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Which solver steps the fluid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "app", derive(bevy::reflect::Reflect, clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// Weakly compressible SPH, the seed's solver: stiff, small steps.
    #[default]
    Wcsph,
    /// Position Based Fluids: a density constraint solved by iteration, long steps.
    Pbf,
}

impl Choice for SolverKind {
    const ALL: &'static [Self] = &[Self::Wcsph, Self::Pbf];

    fn name(self) -> &'static str {
        match self {
            Self::Wcsph => "wcsph",
            Self::Pbf => "pbf",
        }
    }
}

choice_setting!(SolverKind);

/// Most substeps per fixed step a scene may ask for.
pub const MAX_SUBSTEPS: u32 = 1_000_000;

/// The largest Chebyshev ρ (1): past it a tank at rest boils (`docs/measurements.md`).
pub const MAX_CHEBYSHEV: f32 = 0.95;

settings! {
    /// Every setting the solver reads, in SI units. Unset fields in a scene file take their
    /// default; a value outside its bounds is refused when a scene loads and clamped when set at
    /// run time (a NaN falls back to the default).
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "app", derive(bevy::reflect::Reflect))]
    #[serde(default, deny_unknown_fields)]
    pub struct Physics / PhysicsBounds / PhysicsPatch, section "physics" {
        /// The solver: `wcsph` or `pbf`.
        pub solver: SolverKind = SolverKind::Wcsph, bounds ANY;
        /// Particle spacing dx (m): the resolution; sets h and the particle mass.
        pub spacing: f32 = 0.025, bounds 1e-3..=1.0;
        /// Gravity (m/s²); its length is bounded (1000 m/s² is about 100 g).
        pub gravity: Vec2 = Vec2::new(0.0, -9.81), bounds 0.0..=1000.0;
        /// Support radius over spacing, h/dx (1).
        pub smoothing_ratio: f32 = 2.0, bounds 1.0..=5.0;
        /// Rest density ρ₀ (kg/m³).
        pub rest_density: f32 = 1000.0, bounds 1.0..=1e5;
        /// WCSPH: Tait stiffness k_gas = B (Pa); the default gives a sound speed of about 63 m/s.
        pub k_gas: f32 = 5.7e5, bounds 0.0..=1e9;
        /// WCSPH: Tait exponent γ (1).
        pub gamma: f32 = 7.0, bounds 1.0..=10.0;
        /// WCSPH: dynamic viscosity μ (Pa·s), also the no-slip drag of the walls.
        pub viscosity: f32 = 10.0, bounds 0.0..=1e5;
        /// WCSPH: surface tension σ (N/m), a line tension along the water's outline; 0 switches it off at no cost.
        pub surface_tension: f32 = 0.0, bounds 0.0..=1e3;
        /// Wall restitution: the share of the normal speed kept, reversed (1).
        pub restitution: f32 = 0.0, bounds 0.0..=1.0;
        /// Wall friction: the share of the tangential speed removed per hit (1).
        pub friction: f32 = 0.0, bounds 0.0..=1.0;
        /// PBF: constraint iterations per substep (0 = free fall with collisions).
        pub iterations: u32 = 4, bounds 0..=100;
        /// PBF: relaxation ε as a fraction of a full lattice's Σ|∇C|² (1): larger is softer.
        pub relaxation: f32 = 0.01, bounds 1e-6..=10.0;
        /// PBF: strength k of the tensile-instability correction s_corr (1), against a full
        /// lattice's Σ|∇C|², so k = 0.1 pushes a pair at 0.2 h apart as a 10 % compression would;
        /// 0 lets the free surface clump.
        pub scorr: f32 = 0.1, bounds 0.0..=1.0;
        /// PBF: XSPH viscosity c (1), PBF's only dissipation.
        pub xsph: f32 = 0.1, bounds 0.0..=1.0;
        /// PBF: the share of XSPH the walls take, as fluid at rest behind them (1; 0 = free
        /// slip, 1 = the walls drag as water would).
        pub wall_xsph: f32 = 1.0, bounds 0.0..=1.0;
        /// PBF: vorticity confinement ε_ω (1, scaled by the kernel gradient; 0 = off). Beyond 1
        /// it pumps a vortex's energy up tenfold and more.
        pub vorticity: f32 = 0.0, bounds 0.0..=1.0;
        /// PBF: Chebyshev acceleration of the iterations (Wang 2015), the spectral radius ρ
        /// assumed of a Jacobi round (1; 0 = plain Jacobi). Past 0.95 resting water boils.
        pub chebyshev: f32 = 0.0, bounds 0.0..=MAX_CHEBYSHEV;
        /// PBF: weight of the coarse-grid correction (1; 0 = off). After the first iteration
        /// a Poisson solve on cells of 4h moves the water to undo its large-scale compression,
        /// which Jacobi rounds shrink slowly; where walls cross the cells it does nothing.
        pub coarse: f32 = 0.0, bounds 0.0..=1.0;
        /// PBF with the coarse correction on: the iterations a substep takes when the
        /// correction reaches none of the water (walls cross all its cells, or the water is
        /// sealed in); with a share s reached, `iterations` + (1 − s) of the difference,
        /// rounded (0 = just `iterations`).
        pub unreached_iterations: u32 = 0, bounds 0..=100;
        /// PBF: longest substep (s).
        pub max_dt: f32 = 1.0 / 120.0, bounds 1e-5..=0.1;
        /// PBF: the fastest particle moves at most this many h per substep (1).
        pub cfl: f32 = 1.0, bounds 0.1..=4.0;
        /// Fewest substeps per fixed step (at most `max_substeps`).
        pub min_substeps: u32 = 1, bounds 1..=MAX_SUBSTEPS;
        /// Most substeps per fixed step; beyond it simulated time is dropped (the run slows).
        pub max_substeps: u32 = 4000, bounds 1..=MAX_SUBSTEPS;
    }
}

impl Physics {
    /// Checks every value against its bounds; the message names the first that is not.
    pub fn validate(&self) -> Result<(), String> {
        self.check_bounds()?;
        if self.min_substeps > self.max_substeps {
            return Err(format!(
                "physics.min_substeps must be at most physics.max_substeps, got {} > {}",
                self.min_substeps, self.max_substeps
            ));
        }
        Ok(())
    }

    /// These settings brought into their bounds: what [`Self::validate`] accepts comes back
    /// unchanged, anything else the nearest allowed value (NaN: the default; `min_substeps`
    /// at most `max_substeps`).
    pub fn clamped(&self) -> Self {
        let mut p = self.clamp_bounds();
        p.min_substeps = p.min_substeps.min(p.max_substeps);
        p
    }

    /// Support radius h (m).
    pub fn h(&self) -> f32 {
        self.smoothing_ratio * self.spacing
    }
}

/// Named points on the measured speed/accuracy front (`mazeflow trade`, `docs/results.md`).
/// Each is data: [`Preset::patch`] lists every setting it sets, which are all its figures depend
/// on, and applying it changes nothing else.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "app", derive(bevy::reflect::Reflect, clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// PBF, 2 plain iterations, substeps up to 1/120 s: the cheapest run on the front.
    Fast,
    /// PBF, 7 iterations with Chebyshev's ρ 0.95, substeps up to 1/120 s at CFL 1.2, XSPH 0.3:
    /// the dam break close to Martin & Moyce under 2 % mean density error.
    Balanced,
    /// WCSPH at full stiffness: the least compression, at many times `balanced`'s cost.
    Accurate,
    /// PBF, 2 iterations after the coarse-grid correction, substeps up to 1/120 s at CFL 2,
    /// XSPH 0.9, wall friction 0.3: open water held as well as `balanced` in less time. Water
    /// the correction cannot reach (a maze's channels are narrower than its cells) gets up to
    /// `balanced`'s 7 iterations with Chebyshev's ρ 0.95.
    Open,
}

impl Choice for Preset {
    const ALL: &'static [Self] = &[Self::Fast, Self::Balanced, Self::Accurate, Self::Open];

    fn name(self) -> &'static str {
        match self {
            Self::Fast => "fast",
            Self::Balanced => "balanced",
            Self::Accurate => "accurate",
            Self::Open => "open",
        }
    }
}

choice_setting!(Preset);

/// The PBF settings every PBF preset sets, at the defaults' values: a preset's figures depend on
/// all of them, so none may be left over from what was set before.
const PBF_BASE: PhysicsPatch = PhysicsPatch {
    solver: Some(SolverKind::Pbf),
    iterations: Some(4),
    max_dt: Some(1.0 / 120.0),
    cfl: Some(1.0),
    xsph: Some(0.1),
    chebyshev: Some(0.0),
    coarse: Some(0.0),
    unreached_iterations: Some(0),
    friction: Some(0.0),
    ..PhysicsPatch::NONE
};

impl Preset {
    /// The settings this preset sets: every one its measured figures depend on.
    pub const fn patch(self) -> PhysicsPatch {
        match self {
            Self::Fast => PhysicsPatch { iterations: Some(2), ..PBF_BASE },
            // Chebyshev's extrapolation holds the density as well as twice the plain
            // iterations; at its largest ρ the same seven hold substeps a fifth longer. XSPH is
            // PBF's only dissipation, and 0.3 keeps the surge on the experiment's pace.
            Self::Balanced => PhysicsPatch {
                iterations: Some(7),
                chebyshev: Some(MAX_CHEBYSHEV),
                cfl: Some(1.2),
                xsph: Some(0.3),
                ..PBF_BASE
            },
            // The coarse correction holds the large-scale density, so two rounds clean up the
            // rest; water it cannot reach gets `balanced`'s seven rounds with Chebyshev's ρ,
            // which acts from the fourth round on, so not in the two of open water. Held that
            // well the surge leads early and lags late; the walls' grip centres that.
            Self::Open => PhysicsPatch {
                iterations: Some(2),
                unreached_iterations: Some(7),
                chebyshev: Some(MAX_CHEBYSHEV),
                cfl: Some(2.0),
                xsph: Some(0.9),
                coarse: Some(1.0),
                friction: Some(0.3),
                ..PBF_BASE
            },
            Self::Accurate => PhysicsPatch {
                solver: Some(SolverKind::Wcsph),
                k_gas: Some(5.7e5),
                friction: Some(0.0),
                ..PhysicsPatch::NONE
            },
        }
    }

    /// Sets the settings of [`Self::patch`]; nothing else changes.
    pub fn apply(self, p: &mut Physics) {
        self.patch().apply(p);
    }
}

/// A named fluid for the panel: the settings of both solvers that make it look like itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Shown on the button.
    pub name: &'static str,
    /// What it sets: WCSPH's stiffness and viscosity, PBF's XSPH and relaxation.
    pub patch: PhysicsPatch,
}

/// A material's settings: k_gas (Pa), viscosity (Pa·s), XSPH (1) and relaxation (1).
const fn material(name: &'static str, k_gas: f32, viscosity: f32, xsph: f32, relaxation: f32) -> Material {
    let patch = PhysicsPatch {
        k_gas: Some(k_gas),
        viscosity: Some(viscosity),
        xsph: Some(xsph),
        relaxation: Some(relaxation),
        ..PhysicsPatch::NONE
    };
    Material { name, patch }
}

impl Material {
    /// The panel's materials.
    pub const ALL: [Material; 3] = [
        material("water", 3.0e5, 5.0, 0.1, 0.01),
        material("honey", 3.0e5, 150.0, 0.6, 0.01),
        material("soft", 1.0e5, 5.0, 0.1, 0.2),
    ];

    /// Sets the settings this material chooses; nothing else changes.
    pub fn apply(&self, p: &mut Physics) {
        self.patch.apply(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn presets_and_materials_give_valid_settings() {
        for p in Preset::ALL {
            let mut s = Physics::default();
            p.apply(&mut s);
            assert_eq!(s.validate(), Ok(()), "{p}");
        }
        for m in Material::ALL {
            let mut s = Physics::default();
            m.apply(&mut s);
            assert_eq!(s.validate(), Ok(()), "{}", m.name);
        }
    }

    /// A random value for a field bounded by `lo..=hi`: inside, at the edges, outside, or not
    /// finite when `wild`, else inside.
    fn value(rng: &mut ChaCha8Rng, lo: f32, hi: f32, wild: bool) -> f32 {
        let inside = lo + (hi - lo) * rng.random::<f32>();
        if !wild {
            return inside;
        }
        match rng.random_range(0..7) {
            0 => lo,
            1 => hi,
            2 => f32::NAN,
            3 => [f32::INFINITY, f32::NEG_INFINITY][rng.random_range(0..2)],
            4 => lo - (hi - lo).max(1.0) * rng.random::<f32>(),
            5 => hi + (hi - lo).max(1.0) * rng.random::<f32>(),
            _ => f32::from_bits(rng.next_u32()),
        }
    }

    #[test]
    fn whatever_validation_accepts_the_clamp_leaves_unchanged() {
        let b = Physics::BOUNDS;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut accepted, mut refused) = (0, 0);
        for _ in 0..20_000 {
            // Each field is wild with a chance of one in eight, so both outcomes are common.
            let mut f = |r: &std::ops::RangeInclusive<f32>| {
                let wild = rng.random_range(0..8) == 0;
                value(&mut rng, *r.start(), *r.end(), wild)
            };
            let mut p = Physics {
                spacing: f(&b.spacing),
                gravity: Vec2::new(f(&(-700.0..=700.0)), f(&(-700.0..=700.0))),
                smoothing_ratio: f(&b.smoothing_ratio),
                rest_density: f(&b.rest_density),
                k_gas: f(&b.k_gas),
                gamma: f(&b.gamma),
                viscosity: f(&b.viscosity),
                surface_tension: f(&b.surface_tension),
                restitution: f(&b.restitution),
                friction: f(&b.friction),
                relaxation: f(&b.relaxation),
                scorr: f(&b.scorr),
                xsph: f(&b.xsph),
                wall_xsph: f(&b.wall_xsph),
                vorticity: f(&b.vorticity),
                chebyshev: f(&b.chebyshev),
                coarse: f(&b.coarse),
                max_dt: f(&b.max_dt),
                cfl: f(&b.cfl),
                ..Physics::default()
            };
            p.solver = [SolverKind::Wcsph, SolverKind::Pbf][rng.random_range(0..2)];
            p.iterations = rng.random_range(0..110);
            p.unreached_iterations = rng.random_range(0..110);
            p.min_substeps = rng.random_range(0..40);
            p.max_substeps = rng.random_range(1..4000);
            let c = p.clamped();
            assert_eq!(c.validate(), Ok(()), "the clamp of {p:?} is allowed");
            if p.validate().is_ok() {
                accepted += 1;
                assert_eq!(c, p, "an allowed value is kept as the user set it");
            } else {
                refused += 1;
            }
        }
        assert!(accepted > 1000 && refused > 1000, "{accepted} accepted, {refused} refused");
    }

    #[test]
    fn a_bad_value_is_named_with_its_bounds() {
        let p = Physics { gravity: Vec2::new(0.0, -2000.0), ..Physics::default() };
        let e = p.validate().unwrap_err();
        assert!(e.starts_with("physics.gravity must be") && e.contains("0..=1000"), "{e}");
        let p = Physics { gamma: 0.5, ..Physics::default() };
        assert_eq!(p.validate().unwrap_err(), "physics.gamma must be within 1..=10, got 0.5");
        let p = Physics { min_substeps: 9, max_substeps: 3, ..Physics::default() };
        assert!(p.validate().unwrap_err().contains("min_substeps"));
    }

    #[test]
    fn a_preset_sets_what_its_patch_lists_and_nothing_else() {
        // Start from every field away from its default, so a preset that quietly reset an
        // unlisted field would show.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..50 {
            let b = Physics::BOUNDS;
            let mut f = |r: &std::ops::RangeInclusive<f32>| value(&mut rng, *r.start(), *r.end(), false);
            let start = Physics {
                xsph: f(&b.xsph),
                relaxation: f(&b.relaxation),
                vorticity: f(&b.vorticity),
                k_gas: f(&b.k_gas),
                viscosity: f(&b.viscosity),
                scorr: f(&b.scorr),
                wall_xsph: f(&b.wall_xsph),
                friction: f(&b.friction),
                coarse: f(&b.coarse),
                ..Physics::default()
            };
            for preset in Preset::ALL {
                let mut p = start;
                preset.apply(&mut p);
                let changed = PhysicsPatch::diff(&start, &p).fields();
                let listed = preset.patch().fields();
                assert!(changed.iter().all(|f| listed.contains(f)), "{preset} changed {changed:?}, lists {listed:?}");
                // The PBF presets all set the same settings, so one after another lands where
                // it would alone: no measured point depends on what was set before.
                let pbf = |p: &Preset| p.patch().solver == Some(SolverKind::Pbf);
                if pbf(preset) {
                    for before in Preset::ALL.iter().copied().filter(pbf) {
                        let mut q = start;
                        before.apply(&mut q);
                        preset.apply(&mut q);
                        assert_eq!(PhysicsPatch::diff(&p, &q), PhysicsPatch::NONE, "{preset} after {before}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_patch_of_the_differences_rebuilds_the_settings() {
        let base = Physics::default();
        let mut p = base;
        Preset::Open.apply(&mut p);
        p.gravity = Vec2::new(0.5, -3.0);
        let patch = PhysicsPatch::diff(&base, &p);
        let mut q = base;
        patch.apply(&mut q);
        assert_eq!(q, p);
        assert_eq!(PhysicsPatch::diff(&p, &p), PhysicsPatch::NONE);
        assert_eq!(Physics::FIELDS.len(), p.values().len());
        assert!(patch.fields().contains(&"gravity") && !patch.fields().contains(&"spacing"));
    }
}
