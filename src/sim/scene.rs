//! Scene files: the domain, walls, fluid blocks, emitters, sinks and solver settings of a run.
//!
//! Scenes are RON (see the README for the format); the built-ins ship under `assets/scenes/` and
//! are compiled in, so the binary runs from any directory. Every value is checked on load and a
//! bad one is reported in one line naming the field.

use super::geom::Aabb;
use super::kernels::Kernels;
use super::pbf::PbfParams;
use super::walls::WallResponse;
use super::wcsph::SphParams;
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// The scenes compiled into the binary, by name.
pub const BUILTIN_SCENES: [(&str, &str); 2] = [
    ("dam-break", include_str!("../../assets/scenes/dam-break.ron")),
    ("hydrostatic", include_str!("../../assets/scenes/hydrostatic.ron")),
];

/// The most particles a scene may fill in; beyond this a run would not fit a toy's budget.
pub const MAX_PARTICLES: usize = 2_000_000;

/// Why a scene could not be used: one line for the user.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError(pub String);

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SceneError {}

fn err<T>(msg: impl Into<String>) -> Result<T, SceneError> {
    Err(SceneError(msg.into()))
}

/// A source of particles: fills its rectangle's lattice sites at `rate` particles per second.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Emitter {
    /// Where particles appear (m).
    pub area: Aabb,
    /// Particles per second (1/s).
    pub rate: f32,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: Vec2,
    /// Emit only while fewer particles than this are live, so drained water is poured in again
    /// and the count stays bounded. Default: no limit.
    #[serde(default)]
    pub max_live: Option<usize>,
}

/// A drain: particles inside its rectangle are removed and counted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sink {
    /// Where particles are removed (m).
    pub area: Aabb,
}

/// Which solver steps the fluid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// Weakly compressible SPH, the seed's solver: stiff, small steps.
    #[default]
    Wcsph,
    /// Position Based Fluids: a density constraint solved by iteration, large steps.
    Pbf,
}

impl SolverKind {
    /// The solver called `name` (`wcsph` or `pbf`).
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "wcsph" => Ok(Self::Wcsph),
            "pbf" => Ok(Self::Pbf),
            _ => Err(format!("unknown solver '{name}' (expected wcsph or pbf)")),
        }
    }
}

/// Solver settings a scene may override; every field has a default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// The solver (`wcsph` or `pbf`). Default wcsph.
    pub kind: SolverKind,
    /// PBF: constraint iterations per substep (0..=100). Default 4.
    pub iterations: u32,
    /// PBF: relaxation ε as a fraction of a full lattice's Σ|∇C|² (1, 1e-6..=10). Default 0.01.
    pub relaxation: f32,
    /// PBF: XSPH viscosity c (1, 0..=1). Default 0.1.
    pub xsph: f32,
    /// PBF: vorticity confinement ε_ω (0..=10; 0 = off). Default 0.
    pub vorticity: f32,
    /// PBF: longest substep (s, 1e-5..=0.1). Default 1/120.
    pub max_dt: f32,
    /// PBF: the fastest particle moves at most this many h per substep (0.1..=4). Default 1.
    pub cfl: f32,
    /// Support radius over particle spacing, h/dx (1). Default 2.0.
    pub smoothing_ratio: f32,
    /// Rest density ρ₀ (kg/m³). Default 1000.
    pub rest_density: f32,
    /// Tait stiffness k_gas (Pa). Default 5.7e5 (c_s ≈ 63 m/s).
    pub k_gas: f32,
    /// Tait exponent γ (1). Default 7.
    pub gamma: f32,
    /// Dynamic viscosity μ (Pa·s). Default 10 (ν = 0.01 m²/s: enough to keep WCSPH quiet).
    pub viscosity: f32,
    /// Surface tension σ (N/m). Default 0.
    pub surface_tension: f32,
    /// Wall restitution (1, 0..=1). Default 0.
    pub restitution: f32,
    /// Wall friction (1, 0..=1). Default 0.
    pub friction: f32,
    /// Fewest substeps per step. Default 1.
    pub min_substeps: u32,
    /// Most substeps per step. Default 4000.
    pub max_substeps: u32,
}

impl Default for SolverSettings {
    fn default() -> Self {
        let pbf = PbfParams::default();
        Self {
            kind: SolverKind::Wcsph,
            iterations: pbf.iterations,
            relaxation: pbf.relaxation,
            xsph: pbf.xsph,
            vorticity: pbf.vorticity,
            max_dt: pbf.max_dt,
            cfl: pbf.cfl,
            smoothing_ratio: 2.0,
            rest_density: 1000.0,
            k_gas: 5.7e5,
            gamma: 7.0,
            viscosity: 10.0,
            surface_tension: 0.0,
            restitution: 0.0,
            friction: 0.0,
            min_substeps: 1,
            max_substeps: 4000,
        }
    }
}

impl SolverSettings {
    /// Checks that every value is physical; the message names the first that is not.
    pub fn validate(&self) -> Result<(), SceneError> {
        let positive =
            [("smoothing_ratio", self.smoothing_ratio), ("rest_density", self.rest_density), ("gamma", self.gamma)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return err(format!("solver.{name} must be a positive number, got {v}"));
            }
        }
        if !(1.0..=5.0).contains(&self.smoothing_ratio) {
            return err(format!("solver.smoothing_ratio must be within 1..=5, got {}", self.smoothing_ratio));
        }
        for (name, v) in
            [("k_gas", self.k_gas), ("viscosity", self.viscosity), ("surface_tension", self.surface_tension)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return err(format!("solver.{name} must be zero or positive, got {v}"));
            }
        }
        for (name, v) in [("restitution", self.restitution), ("friction", self.friction)] {
            if !(0.0..=1.0).contains(&v) {
                return err(format!("solver.{name} must be within 0..=1, got {v}"));
            }
        }
        if self.iterations > 100 {
            return err(format!("solver.iterations must be within 0..=100, got {}", self.iterations));
        }
        for (name, v, lo, hi) in [
            ("relaxation", self.relaxation, 1e-6, 10.0),
            ("xsph", self.xsph, 0.0, 1.0),
            ("vorticity", self.vorticity, 0.0, 10.0),
            ("max_dt", self.max_dt, 1e-5, 0.1),
            ("cfl", self.cfl, 0.1, 4.0),
        ] {
            if !(lo..=hi).contains(&v) {
                return err(format!("solver.{name} must be within {lo}..={hi}, got {v}"));
            }
        }
        if self.min_substeps == 0 || self.min_substeps > self.max_substeps || self.max_substeps > 1_000_000 {
            return err(format!(
                "solver substeps need 1 <= min_substeps <= max_substeps <= 1000000, got {}..{}",
                self.min_substeps, self.max_substeps
            ));
        }
        Ok(())
    }

    /// The PBF settings these ask for.
    pub fn pbf_params(&self) -> PbfParams {
        PbfParams {
            iterations: self.iterations,
            relaxation: self.relaxation,
            xsph: self.xsph,
            vorticity: self.vorticity,
            max_dt: self.max_dt,
            cfl: self.cfl,
            ..PbfParams::default()
        }
    }

    /// The wall response these settings ask for.
    pub fn wall_response(&self) -> WallResponse {
        WallResponse { restitution: self.restitution, friction: self.friction }
    }

    /// WCSPH parameters for particle spacing `dx` (m) under `gravity`: h = ratio · dx, with the
    /// particle mass calibrated so a filled lattice sits exactly at the rest density and the
    /// pressure force so the lattice recovers a pressure gradient exactly.
    pub fn sph_params(&self, dx: f32, gravity: Vec2) -> SphParams {
        let h = self.smoothing_ratio * dx;
        let kernels = Kernels::new(h);
        let lattice = kernels.lattice_density_sum(dx);
        SphParams {
            h,
            mass: self.rest_density * dx * dx / lattice,
            rest_density: self.rest_density,
            k_gas: self.k_gas,
            gamma: self.gamma,
            viscosity: self.viscosity,
            surface_tension: self.surface_tension,
            gravity,
            pressure_scale: 1.0 / kernels.lattice_poly6_moment(dx),
        }
    }
}

/// A whole scene as a file describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name shown in summaries.
    pub name: String,
    /// The box particles live in (m).
    pub domain: Aabb,
    /// Gravity (m/s²). Default (0, −9.81).
    #[serde(default = "default_gravity")]
    pub gravity: Vec2,
    /// Particle spacing dx (m).
    pub spacing: f32,
    /// Rectangles filled with particles at the spacing at the start.
    #[serde(default)]
    pub fluid: Vec<Aabb>,
    /// Static walls (m); zero thickness allowed.
    #[serde(default)]
    pub walls: Vec<Aabb>,
    /// Particle sources.
    #[serde(default)]
    pub emitters: Vec<Emitter>,
    /// Particle drains.
    #[serde(default)]
    pub sinks: Vec<Sink>,
    /// Solver settings.
    #[serde(default)]
    pub solver: SolverSettings,
    /// A named trade of speed for accuracy, applied over `solver` when the scene loads.
    #[serde(default)]
    pub preset: Option<Preset>,
}

/// Named points on the measured speed/accuracy front (`mazeflow trade`, see the README).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// PBF, 2 iterations, substeps up to 1/120 s: the cheapest run on the front.
    Fast,
    /// PBF, 10 iterations, substeps up to 1/120 s, XSPH 0.8: the 8k dam break within 5 % of
    /// Martin & Moyce and under 3 % mean density error at about 1.6× fast's cost.
    Balanced,
    /// WCSPH at full stiffness: within 5 % of Martin & Moyce, 0.1 % density error, 10× the cost.
    Accurate,
}

impl Preset {
    /// Every preset, cheapest first.
    pub const ALL: [Preset; 3] = [Self::Fast, Self::Balanced, Self::Accurate];

    /// The name the CLI and scene files use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fast => "fast",
            Self::Balanced => "balanced",
            Self::Accurate => "accurate",
        }
    }

    /// The preset called `name`.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| format!("unknown preset '{name}' (expected fast, balanced or accurate)"))
    }

    /// Sets the solver fields this preset chooses; everything else is left as it was.
    pub fn apply(self, s: &mut SolverSettings) {
        let pbf = PbfParams::default();
        match self {
            Self::Fast => {
                s.kind = SolverKind::Pbf;
                s.iterations = 2;
                s.max_dt = 1.0 / 120.0;
                s.cfl = pbf.cfl;
                s.xsph = pbf.xsph;
            }
            Self::Balanced => {
                // XSPH is PBF's only dissipation: at 0.1, the iterations that hold the density
                // also let the surge run 10 % ahead of the experiment.
                s.kind = SolverKind::Pbf;
                s.iterations = 10;
                s.max_dt = pbf.max_dt;
                s.cfl = pbf.cfl;
                s.xsph = 0.8;
            }
            Self::Accurate => {
                s.kind = SolverKind::Wcsph;
                s.k_gas = SolverSettings::default().k_gas;
            }
        }
    }
}

fn default_gravity() -> Vec2 {
    Vec2::new(0.0, -9.81)
}

impl Scene {
    /// Parses RON text; `origin` names the text in messages.
    pub fn from_ron(text: &str, origin: &str) -> Result<Self, SceneError> {
        let mut scene: Scene = ron::from_str(text)
            .map_err(|e| SceneError(format!("{origin}:{}:{}: {}", e.span.start.line, e.span.start.col, e.code)))?;
        if let Some(preset) = scene.preset {
            preset.apply(&mut scene.solver);
        }
        scene.validate().map_err(|e| SceneError(format!("{origin}: {e}")))?;
        Ok(scene)
    }

    /// A built-in scene by name (`maze` is the pour scene through the default maze), or a RON
    /// file by path.
    pub fn load(name_or_path: &str) -> Result<Self, SceneError> {
        if name_or_path == "maze" {
            let maze = super::maze::Maze::generate(&super::maze::MazeSettings::default());
            return Ok(super::maze::pour_scene(&maze, super::maze::POUR_PARTICLES));
        }
        if let Some((name, text)) = BUILTIN_SCENES.iter().find(|(n, _)| *n == name_or_path) {
            return Self::from_ron(text, name);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            let names: Vec<&str> = BUILTIN_SCENES.iter().map(|(n, _)| *n).collect();
            return err(format!(
                "unknown scene '{name_or_path}': not a built-in (maze, {}) nor a file",
                names.join(", ")
            ));
        }
        let text = std::fs::read_to_string(path).map_err(|e| SceneError(format!("cannot read {name_or_path}: {e}")))?;
        Self::from_ron(&text, name_or_path)
    }

    /// Checks every value; the message names the first bad one.
    pub fn validate(&self) -> Result<(), SceneError> {
        if !self.domain.is_valid() || self.domain.size().min_element() <= 0.0 {
            return err(format!("domain must be a finite box of positive size, got {}", self.domain));
        }
        if !self.gravity.is_finite() || self.gravity.length() > 1e4 {
            return err(format!("gravity must be finite and at most 1e4 m/s², got {}", self.gravity));
        }
        if !(self.spacing.is_finite() && self.spacing > 0.0) {
            return err(format!("spacing must be a positive length in metres, got {}", self.spacing));
        }
        if self.spacing > self.domain.size().min_element() {
            return err(format!("spacing {} is larger than the domain", self.spacing));
        }
        let inside = |what: &str, k: usize, r: &Aabb| -> Result<(), SceneError> {
            if !r.is_valid() {
                return err(format!("{what}[{k}] must have finite corners with min <= max, got {r}"));
            }
            if !(self.domain.contains(r.min) && self.domain.contains(r.max)) {
                return err(format!("{what}[{k}] {r} lies outside the domain {}", self.domain));
            }
            Ok(())
        };
        for (k, r) in self.walls.iter().enumerate() {
            inside("walls", k, r)?;
        }
        for (k, r) in self.fluid.iter().enumerate() {
            inside("fluid", k, r)?;
        }
        for (k, e) in self.emitters.iter().enumerate() {
            inside("emitters", k, &e.area)?;
            if !(e.rate.is_finite() && e.rate >= 0.0 && e.rate <= 1e7) {
                return err(format!("emitters[{k}].rate must be within 0..=1e7 particles/s, got {}", e.rate));
            }
            if !e.velocity.is_finite() {
                return err(format!("emitters[{k}].velocity must be finite, got {}", e.velocity));
            }
        }
        for (k, s) in self.sinks.iter().enumerate() {
            inside("sinks", k, &s.area)?;
        }
        self.solver.validate()?;
        let n = self.fill_count();
        if n > MAX_PARTICLES as f64 {
            return err(format!(
                "the fluid blocks would hold {n:.0} particles (limit {MAX_PARTICLES}); raise the spacing"
            ));
        }
        Ok(())
    }

    /// Lattice sites the fluid blocks hold at the current spacing (walls not subtracted).
    fn fill_count(&self) -> f64 {
        self.fluid
            .iter()
            .map(|r| {
                let s = r.size() / self.spacing;
                f64::from(s.x.floor().max(0.0)) * f64::from(s.y.floor().max(0.0))
            })
            .sum()
    }

    /// Sets the spacing so the fluid blocks hold about `n` particles.
    pub fn set_particle_count(&mut self, n: usize) -> Result<(), SceneError> {
        if n == 0 || n > MAX_PARTICLES {
            return err(format!("--particles must be within 1..={MAX_PARTICLES}, got {n}"));
        }
        let area: f32 = self.fluid.iter().map(Aabb::area).sum();
        if area <= 0.0 {
            return err(format!("scene '{}' has no fluid blocks for --particles to fill", self.name));
        }
        self.spacing = (area / n as f32).sqrt();
        self.validate()
    }

    /// Lattice sites of one block at the spacing, cell-centred.
    pub fn lattice(&self, block: &Aabb) -> Vec<Vec2> {
        let dx = self.spacing;
        let nx = (block.size().x / dx).floor() as usize;
        let ny = (block.size().y / dx).floor() as usize;
        let mut sites = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                sites.push(block.min + Vec2::new((i as f32 + 0.5) * dx, (j as f32 + 0.5) * dx));
            }
        }
        sites
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_apply_and_load_from_a_scene_file() {
        for p in Preset::ALL {
            assert_eq!(Preset::parse(p.name()), Ok(p));
            let mut s = SolverSettings::default();
            p.apply(&mut s);
            assert!(s.validate().is_ok(), "{p:?} gives valid settings");
        }
        assert!(Preset::parse("turbo").unwrap_err().contains("fast, balanced or accurate"));
        let text = r#"(name: "p", domain: (min: (0, 0), max: (1, 1)), spacing: 0.05, preset: Some(fast))"#;
        let scene = Scene::from_ron(text, "p.ron").unwrap();
        assert_eq!((scene.solver.kind, scene.solver.iterations), (SolverKind::Pbf, 2));
    }

    #[test]
    fn builtins_parse_and_validate() {
        for (name, _) in BUILTIN_SCENES {
            let s = Scene::load(name).unwrap();
            assert!(!s.fluid.is_empty(), "{name}");
        }
        let maze = Scene::load("maze").unwrap();
        maze.validate().unwrap();
        assert!(!maze.walls.is_empty() && !maze.emitters.is_empty() && !maze.sinks.is_empty());
    }

    #[test]
    fn dam_break_is_the_martin_moyce_setup() {
        let s = Scene::load("dam-break").unwrap();
        let a = s.fluid[0].size().x;
        assert_eq!(s.fluid[0].size(), Vec2::new(a, 2.0 * a));
        assert_eq!(s.domain.size(), Vec2::new(4.0 * a, 3.0 * a));
        assert_eq!(s.fluid[0].min, s.domain.min);
    }

    #[test]
    fn parse_errors_give_line_and_column() {
        let e = Scene::from_ron("(\n  name: \"x\",\n  domain: oops,\n)", "bad.ron").unwrap_err();
        assert!(e.0.starts_with("bad.ron:3:"), "{e}");
        assert!(!e.0.contains('\n'));
    }

    #[test]
    fn non_physical_values_are_named() {
        let base = Scene::load("dam-break").unwrap();
        type Edit = Box<dyn Fn(&mut Scene)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|s| s.spacing = 0.0), "spacing"),
            (Box::new(|s| s.spacing = -1.0), "spacing"),
            (Box::new(|s| s.spacing = f32::NAN), "spacing"),
            (Box::new(|s| s.solver.rest_density = 0.0), "rest_density"),
            (Box::new(|s| s.solver.smoothing_ratio = -2.0), "smoothing_ratio"),
            (Box::new(|s| s.solver.k_gas = f32::NAN), "k_gas"),
            (Box::new(|s| s.solver.friction = 2.0), "friction"),
            (
                Box::new(|s| s.walls.push(Aabb::from_corners(Vec2::new(3.0, 1.0), Vec2::new(9.0, 2.0)))),
                "outside the domain",
            ),
            (Box::new(|s| s.spacing = 1e-5), "limit"),
            (
                Box::new(|s| {
                    s.emitters.push(Emitter {
                        area: s.fluid[0],
                        rate: f32::INFINITY,
                        velocity: Vec2::ZERO,
                        max_live: None,
                    })
                }),
                "rate",
            ),
        ];
        for (edit, needle) in cases {
            let mut s = base.clone();
            edit(&mut s);
            let e = s.validate().unwrap_err();
            assert!(e.0.contains(needle), "expected '{needle}' in '{e}'");
        }
    }

    #[test]
    fn particle_count_sets_the_spacing() {
        let mut s = Scene::load("dam-break").unwrap();
        s.set_particle_count(2000).unwrap();
        let n: usize = s.fluid.iter().map(|b| s.lattice(b).len()).sum();
        assert!((1800..=2200).contains(&n), "{n}");
        assert!(s.set_particle_count(0).is_err());
    }

    #[test]
    fn calibrated_mass_puts_a_lattice_at_rest_density() {
        let s = SolverSettings::default();
        let dx = 0.01;
        let p = s.sph_params(dx, Vec2::ZERO);
        let lattice = Kernels::new(p.h).lattice_density_sum(dx);
        assert!((p.mass * lattice / (dx * dx) - p.rest_density).abs() < 1e-2);
    }

    #[test]
    fn unknown_scene_and_missing_file_are_one_line_errors() {
        let e = Scene::load("no-such-scene").unwrap_err();
        assert!(e.0.contains("unknown scene") && e.0.contains("dam-break"), "{e}");
    }
}
