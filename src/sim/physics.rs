//! The physics of a scene: every setting the solver reads, with one set of bounds. A scene file's
//! `physics:` section, the command line, the panel and the solver all use this one type.

use super::fluid::kernels::{DensityCore, Kernels};
use super::fluid::pbf::{MAX_CHEBYSHEV, PbfParams};
use super::fluid::tension::Outline;
use super::fluid::wcsph::{SphParams, lattice_scale};
use super::settings::{ANY, Choice, choice_setting, settings};
use super::walls::WallResponse;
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

settings! {
    /// Every setting the solver reads, in SI units. Unset fields in a scene file take their
    /// default; a value outside its bounds is refused when a scene loads and clamped when set at
    /// run time (a NaN falls back to the default).
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "app", derive(bevy::reflect::Reflect))]
    #[serde(default, deny_unknown_fields)]
    pub struct Physics / PhysicsBounds, section "physics" {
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
        /// PBF: XSPH viscosity c (1), PBF's only dissipation.
        pub xsph: f32 = 0.1, bounds 0.0..=1.0;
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

    /// The SPH parameters: h = ratio · dx, with the particle mass calibrated so a filled lattice
    /// sits exactly at the rest density, and the pressure force so the lattice recovers a
    /// pressure gradient exactly.
    pub fn sph_params(&self) -> SphParams {
        let (dx, h) = (self.spacing, self.h());
        let kernels = Kernels::new(h);
        SphParams {
            h,
            mass: self.rest_density * dx * dx / kernels.lattice_density_sum(dx),
            rest_density: self.rest_density,
            k_gas: self.k_gas,
            gamma: self.gamma,
            viscosity: self.viscosity,
            surface_tension: self.surface_tension,
            gravity: self.gravity,
            outline: Outline::new(dx),
            viscosity_scale: lattice_scale(kernels.lattice_viscosity_moment(dx)),
            core: DensityCore::new(&kernels, dx),
            pressure_scale: lattice_scale(kernels.lattice_poly6_moment(dx)),
        }
    }

    /// The PBF settings.
    pub fn pbf_params(&self) -> PbfParams {
        PbfParams {
            iterations: self.iterations,
            relaxation: self.relaxation,
            xsph: self.xsph,
            vorticity: self.vorticity,
            chebyshev: self.chebyshev,
            coarse: self.coarse,
            unreached_iterations: self.unreached_iterations,
            max_dt: self.max_dt,
            cfl: self.cfl,
            ..PbfParams::default()
        }
    }

    /// How particles respond to a wall hit.
    pub fn wall_response(&self) -> WallResponse {
        WallResponse { restitution: self.restitution, friction: self.friction }
    }
}

/// Named points on the measured speed/accuracy front (`mazeflow trade`, `docs/measurements.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "app", derive(bevy::reflect::Reflect, clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// PBF, 2 iterations, substeps up to 1/120 s: the cheapest run on the front.
    Fast,
    /// PBF, 7 iterations with Chebyshev's ρ 0.95, substeps up to 1/120 s and CFL 1.2, XSPH 0.3:
    /// the 8k dam break within 3 % of Martin & Moyce under 2 % mean density error.
    Balanced,
    /// WCSPH at full stiffness: about 0.1 % density error at thirty times `balanced`'s cost.
    Accurate,
    /// PBF, 2 iterations after the coarse-grid correction, substeps up to 1/120 s at CFL 2,
    /// XSPH 0.9, wall friction 0.3: the 8k dam break within 3 % of Martin & Moyce at 0.23 %
    /// density error in about half `balanced`'s time. Water the correction cannot reach (in a
    /// maze, whose channels are narrower than its cells) gets up to `balanced`'s 7 iterations
    /// with Chebyshev's ρ 0.95.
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

impl Preset {
    /// Sets the fields this preset chooses; everything else is left as it was. Every preset
    /// sets the walls' friction, which its measured figures depend on.
    pub fn apply(self, p: &mut Physics) {
        let d = Physics::default();
        p.friction = d.friction;
        match self {
            Self::Fast => {
                p.solver = SolverKind::Pbf;
                p.iterations = 2;
                p.max_dt = 1.0 / 120.0;
                p.cfl = d.cfl;
                p.xsph = d.xsph;
                p.chebyshev = d.chebyshev;
                p.coarse = d.coarse;
                p.unreached_iterations = d.unreached_iterations;
            }
            Self::Balanced => {
                // Chebyshev's extrapolation holds the density as well as 14 plain iterations for
                // 60 % of their instructions; at its largest ρ the same seven iterations hold
                // substeps a fifth longer (CFL 1.2) for 13 % fewer instructions. XSPH is PBF's
                // only dissipation: at 0.1 the surge runs 3.6 % ahead of the experiment, at 0.3
                // within 0.5 % (`docs/measurements.md`).
                p.solver = SolverKind::Pbf;
                p.iterations = 7;
                p.chebyshev = MAX_CHEBYSHEV;
                p.max_dt = d.max_dt;
                p.cfl = 1.2;
                p.xsph = 0.3;
                p.coarse = d.coarse;
                p.unreached_iterations = d.unreached_iterations;
            }
            Self::Open => {
                // The coarse correction holds the large-scale density, so two rounds clean up
                // the rest. Held that well, the surge runs 2.8 % ahead of the experiment at
                // T = 1.2 and 1.9 % behind at T = 3 with XSPH 0.9; the walls' grip centres that
                // (+2.3 %, −2.4 %). Water the correction cannot reach (walls crossing its cells)
                // gets `balanced`'s seven rounds with Chebyshev's ρ, which acts from the fourth
                // round on, so not in the two of open water (`docs/measurements.md`).
                p.solver = SolverKind::Pbf;
                p.iterations = 2;
                p.unreached_iterations = 7;
                p.chebyshev = MAX_CHEBYSHEV;
                p.max_dt = d.max_dt;
                p.cfl = 2.0;
                p.xsph = 0.9;
                p.coarse = 1.0;
                p.friction = 0.3;
            }
            Self::Accurate => {
                p.solver = SolverKind::Wcsph;
                p.k_gas = d.k_gas;
            }
        }
    }
}

/// A named fluid for the panel: the settings of both solvers that make it look like itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Shown on the button.
    pub name: &'static str,
    /// WCSPH stiffness k_gas (Pa).
    pub k_gas: f32,
    /// WCSPH viscosity μ (Pa·s).
    pub viscosity: f32,
    /// PBF XSPH viscosity (1).
    pub xsph: f32,
    /// PBF relaxation (1): larger is softer.
    pub relaxation: f32,
}

impl Material {
    /// The panel's materials.
    pub const ALL: [Material; 3] = [
        Material { name: "water", k_gas: 3.0e5, viscosity: 5.0, xsph: 0.1, relaxation: 0.01 },
        Material { name: "honey", k_gas: 3.0e5, viscosity: 150.0, xsph: 0.6, relaxation: 0.01 },
        Material { name: "soft", k_gas: 1.0e5, viscosity: 5.0, xsph: 0.1, relaxation: 0.2 },
    ];

    /// Sets the fields this material chooses.
    pub fn apply(&self, p: &mut Physics) {
        p.k_gas = self.k_gas;
        p.viscosity = self.viscosity;
        p.xsph = self.xsph;
        p.relaxation = self.relaxation;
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
                xsph: f(&b.xsph),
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
    fn the_calibrated_mass_puts_an_interior_lattice_at_the_rest_density() {
        // Measured by the density pass itself, not by the formula that set the mass.
        use crate::sim::fluid::grid::SpatialHash;
        use crate::sim::fluid::particles::ParticleStore;
        use crate::sim::fluid::threads::Threads;
        use crate::sim::fluid::wcsph::compute_density;
        use crate::sim::geom::Aabb;
        for ratio in [1.5, 2.0, 3.0] {
            let p = Physics { spacing: 0.02, smoothing_ratio: ratio, ..Physics::default() };
            let params = p.sph_params();
            let mut store = ParticleStore::default();
            for j in 0..30 {
                for i in 0..30 {
                    store.push(Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * p.spacing, Vec2::ZERO);
                }
            }
            let bounds = Aabb { min: Vec2::ZERO, max: Vec2::splat(30.0 * p.spacing) };
            let mut grid = SpatialHash::new(bounds, params.h);
            grid.build(&store.pos);
            store.reorder(grid.order());
            compute_density(Threads::Single, &params, &grid, None, &mut store);
            let centre = bounds.center();
            let inner: Vec<f32> = (0..store.len())
                .filter(|&i| (store.pos[i] - centre).abs().max_element() < 0.2)
                .map(|i| store.density[i])
                .collect();
            assert!(inner.len() > 100);
            for rho in inner {
                assert!((rho - p.rest_density).abs() < 1e-3 * p.rest_density, "h/dx = {ratio}: ρ = {rho}");
            }
        }
    }
}
