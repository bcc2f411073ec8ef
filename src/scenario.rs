//! The scenario file: the TOML contract every mode shares (seed Table 5 baselines as defaults).
//!
//! ```toml
//! mode = "expand"              # expand | separate | unfold | free
//! force_law = "biot-savart"    # or "dipole" (rigid coils)
//! self_force = "consistent"    # or "spline" (expand: see crate::integrate::SelfForceModel)
//! [[coil]]
//! shape = "circle"             # or a fold from the library, or mesh = "meshes/half_fold.txt"
//! radius = 0.5                 # m, for shape = "circle"
//! nodes = 17                   # discretisation
//! fold_gap = 0.0254            # m, layer gap and tip bend diameter of the built-in folds
//! center = [0.0, 0.0, 0.0]     # m
//! normal = [0.0, 0.0, 1.0]     # unit axis; the current circulates about it
//! current = 100.0              # A per turn; sign = sense about the normal
//! turns = 90
//! wire_radius = 0.002          # m, radius of the winding bundle
//! exclusion = "cutoff"         # or "neighbours:2" (legacy)
//! ```
//!
//! Coil geometry is given in the coil's own frame (centre at the origin, axis +z) and placed by
//! rotating +z onto `normal` and translating by `center`. A mesh file's nodes are taken in that
//! frame too (as written by `hoop mesh`).

use crate::error::{HoopError, Result};
use crate::geometry::{folds, mesh, min_clearance, Polyline};
use crate::magnetics::self_force::Exclusion;
use crate::Vec3;
use nalgebra::{Rotation3, Unit};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which deployment configuration a scenario describes (seed §1, Figure 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// A flexible coil opens under its own force (seed §3.4.6).
    #[default]
    Expand,
    /// Two rigid coils pushed apart against tethers (seed §3.2.1).
    Separate,
    /// Two coils on hinged panels (seed §3.2.2).
    Unfold,
    /// Rigid coils free in six degrees of freedom (seed §3.1.2).
    Free,
}

/// The force model between coils.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ForceLaw {
    /// Exact Biot-Savart on the node loops (default).
    #[default]
    BiotSavart,
    /// Point dipoles (seed §3.4.1), rigid coils only: Schweighart's force and the couple
    /// `m × B`, so the moment about a hinge includes the couple (PHYSICS.md §4).
    Dipole,
    /// The seed's dipole form (§3.4.5): the dipole force and its moment `r × F` only, no couple.
    DipoleSeed,
}

/// One coil as written in the scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoilSpec {
    /// Name used in outputs (default `coil<i>`).
    pub name: Option<String>,
    /// Built-in shape: `circle` or a fold of the library (`half_fold`, `accordion3`,
    /// `accordion5`, `peanut`, `asymmetric`, `pop_up_tent`), scaled to perimeter 2π·radius.
    pub shape: Option<String>,
    /// Mesh file (see `meshes/README.md`); relative paths are taken from the scenario's folder.
    pub mesh: Option<PathBuf>,
    /// Radius of the deployed circle (m): the circle's radius, or perimeter / 2π of a fold.
    pub radius: f64,
    /// Number of nodes for a built-in shape.
    pub nodes: usize,
    /// Gap between the layers of a built-in fold (`half_fold`, `accordion3`, `accordion5`,
    /// `pop_up_tent`) in m, which is also the bend diameter at the tips of the half fold and
    /// the accordions. Default: the HTS tape's minimum bend diameter, 25.4 mm
    /// ([`folds::DEFAULT_FOLD_GAP_M`]). Ignored by the other shapes and by `mesh`.
    pub fold_gap: Option<f64>,
    /// Centre (m).
    pub center: [f64; 3],
    /// Axis (unit vector after normalisation).
    pub normal: [f64; 3],
    /// Current per turn (A); its sign is the sense about `normal`.
    pub current: f64,
    /// Number of turns; the effective current is `turns × current`.
    pub turns: f64,
    /// Radius of the winding bundle `a` (m).
    pub wire_radius: f64,
    /// `cutoff` (physical) or `neighbours:K` (legacy).
    pub exclusion: String,
    /// Gauss points per target segment for forces.
    pub quadrature: usize,
    /// Linear density of the whole winding (kg/m); default 90 turns × 4e-7 m² × 8940 kg/m³.
    pub linear_density: f64,
    /// Distributed payload carried by the wire, a membrane or cryostat (kg/m).
    pub payload_density: f64,
    /// Inextensible segments (tension a Lagrange multiplier) or elastic (`youngs_modulus`).
    pub inextensible: bool,
    /// Young's modulus of the winding (Pa), for elastic segments.
    pub youngs_modulus: f64,
    /// Load-bearing cross-section of the whole winding (m²): EA and the stress diagnostic.
    pub cross_section: f64,
    /// Bending stiffness EI of the winding (N m²); one HTS tape is about 5e-5.
    pub bending_stiffness: f64,
    /// Radius of the circle the winding was wound on (m): its natural curvature `1/R_n`. The
    /// bending energy is then `½ EI ∫ (|κ| − 1/R_n)² ds` (a centre-line without a material frame
    /// carries the magnitude of the natural curvature, not its direction). Default: none (the
    /// winding is naturally straight).
    pub natural_radius: Option<f64>,
    /// Bending viscosity `c_b` (N m² s): dissipation `½ c_b ∫ (∂κ/∂t)² ds`, acting on
    /// deformation only. Default 2e-4: it damps the grid-scale modes at once (rate
    /// `c_b k⁴/ρ` ≈ 2e5 /s at 128 nodes) and relaxes a bend over `c_b/EI` ≈ 0.04 s. The former
    /// 2e-3 (0.4 s) made the opening of a fold's tips viscous, a flow that did not converge
    /// under refinement (docs/expand.md, Convergence).
    pub damping: f64,
    /// Rate (1/s) of a Rayleigh mass-proportional damping of the velocity relative to the
    /// coil's rigid motion: the structural damping of the low modes, chiefly the out-of-plane
    /// wobble of a ring, that a centre-line without twist cannot damp through bending rates.
    /// Conserves momentum and angular momentum. Default 4 (a mode's amplitude decays as
    /// `e^{−2t}`, so the built-in folds settle within about 5 s).
    pub shape_damping: f64,
    /// Kelvin-Voigt strain-rate damping of elastic segments, `c_a` (N s): the tension is
    /// `σ = EA ε + c_a ε̇` (ε the strain), a segment of rest length L dissipating
    /// `(c_a/L)(dℓ/dt)²` (W). Default 0; ignored for inextensible segments.
    pub axial_damping: f64,
    /// Mass of a rigid coil including its payload (kg). Default: `(linear_density +
    /// payload_density) × perimeter`. Seed Table 5: 10.2 kg (Separate); Table 8's I_Hinge
    /// implies about 0.1 kg (Unfold, PHYSICS.md §4).
    pub mass: Option<f64>,
    /// Initial velocity of a rigid coil's centre (m/s).
    pub initial_velocity: [f64; 3],
    /// Initial angular velocity of a free rigid coil (rad/s, world axes).
    pub initial_angular_velocity: [f64; 3],
    /// Rigid modes `separate`/`free`: `free` (6 DoF), `axial` (translation along `normal`
    /// only, orientation held: the seed's Separate model) or `fixed`. Expand: the first coil is
    /// the flexible one; every later coil is rigid, `free` (moved by the same integrator,
    /// [`crate::bodies`]) or `fixed`.
    pub motion: String,
}

/// Tethers between consecutive coils in `mode = "separate"` (seed §3.2.1).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TetherSpec {
    /// Number of tethers, attached at equal angles round each coil's rim.
    pub count: usize,
    /// Natural length L_t (m).
    pub length: f64,
    /// Stiffness of each tether (N/m).
    pub stiffness: f64,
    /// Damping coefficient of each tether (kg/s).
    pub damping: f64,
    /// `dashpot` (physical, along the tether: `−b (V·P̂) P̂`) or `seed` (the seed's literal
    /// `−b |V| [sign(V)/√3 · P̂] P̂`, for reproducing its figures). Both act only when taut.
    pub damping_model: String,
    /// Radius of the attachment circle (m); default the coil radius.
    pub attach_radius: Option<f64>,
}

impl Default for TetherSpec {
    fn default() -> Self {
        TetherSpec {
            count: 3,
            length: 6.0,
            stiffness: 0.1,
            damping: 2.0 / 3.0,
            damping_model: "dashpot".into(),
            attach_radius: None,
        }
    }
}

/// Two hinged panels carrying one coil each, `mode = "unfold"` (seed §3.2.2). The hinge is the
/// y axis through the origin; each coil lies in its panel's plane, centre at `arm` from the
/// hinge. The panels open symmetrically from `initial_angle_deg` apart, or (`start =
/// "asymmetric"`) panel 0 is held fixed (mounted on the spacecraft) and panel 1 moves.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HingeSpec {
    /// Moment arm L_m from the hinge to each coil's centre (m).
    pub arm: f64,
    /// Panel mass (kg), a uniform plate hinged at one edge: inertia m h² / 3.
    pub panel_mass: f64,
    /// Panel length h perpendicular to the hinge (m).
    pub panel_length: f64,
    /// Torsion spring κ (N m/rad) acting on the angle between the panels.
    pub stiffness: f64,
    /// Unstretched spring angle θ_0 (degrees).
    pub natural_angle_deg: f64,
    /// Initial angle between the panels θ_init (degrees).
    pub initial_angle_deg: f64,
    /// Hinge damping β (N m s/rad).
    pub damping: f64,
    /// `separate` (each panel `−β θ̇_i`, the seed's form) or `connected` (one damper on the
    /// relative rate, `∓β (θ̇_2 − θ̇_1)`).
    pub damping_model: String,
    /// `symmetric` or `asymmetric` (panel 0 fixed).
    pub start: String,
}

impl Default for HingeSpec {
    fn default() -> Self {
        HingeSpec {
            arm: 10.0,
            panel_mass: 10.0,
            panel_length: 20.0,
            stiffness: 1.0,
            natural_angle_deg: 45.0,
            initial_angle_deg: 45.0,
            damping: 60.0,
            damping_model: "separate".into(),
            start: "symmetric".into(),
        }
    }
}

impl Default for CoilSpec {
    fn default() -> Self {
        CoilSpec {
            name: None,
            shape: None,
            mesh: None,
            radius: 0.5,
            nodes: 17,
            fold_gap: None,
            center: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
            current: 100.0,
            turns: 90.0,
            wire_radius: 0.002,
            exclusion: "cutoff".into(),
            quadrature: 2,
            linear_density: 90.0 * 4e-7 * 8940.0,
            payload_density: 0.0,
            inextensible: true,
            youngs_modulus: 1.0e11,
            cross_section: 90.0 * 4e-7,
            bending_stiffness: 90.0 * 5e-5,
            natural_radius: None,
            damping: 2e-4,
            shape_damping: 4.0,
            axial_damping: 0.0,
            mass: None,
            initial_velocity: [0.0; 3],
            initial_angular_velocity: [0.0; 3],
            motion: "free".into(),
        }
    }
}

/// A scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Deployment configuration.
    pub mode: Mode,
    /// Force law between coils.
    pub force_law: ForceLaw,
    /// Current law during the motion.
    pub current_mode: crate::integrate::CurrentMode,
    /// Flexible coil's self-force discretisation (expand): `"consistent"` (default, the exact
    /// gradient of the discrete inductance) or `"spline"`.
    pub self_force: crate::integrate::SelfForceModel,
    /// The coils.
    pub coil: Vec<CoilSpec>,
    /// Integrator settings.
    pub solver: SolverSpec,
    /// Tethers (`mode = "separate"`); Table 5 values when absent.
    pub tethers: Option<TetherSpec>,
    /// Hinged panels (`mode = "unfold"`); Table 5 values when absent.
    pub hinge: Option<HingeSpec>,
}

/// Integrator settings (`[solver]`). Every key is optional; the defaults depend on the mode
/// (see [`SolverSpec::resolve`]).
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    /// End time (s). Default 10 (expand), 400 (separate, free), 600 (unfold).
    pub t_end: Option<f64>,
    /// Local error tolerance per step, relative to the coil radius R (lengths) and R / 1 s
    /// (velocities). Default 1e-5 (expand), 1e-7 (rigid modes).
    pub tolerance: Option<f64>,
    /// Interval between output frames (s). Default 0.02 (expand), 1 (rigid modes).
    pub output_every: Option<f64>,
    /// Steady-state threshold ε in the seed's units (seed §4.3.2.1, T = 1 s, lengths in R,
    /// hinge angles in rad). Default 2e-6 for rigid coils, the seed's value. For a flexible coil,
    /// max node speed relative to the rigid motion · T/R and the window-mean acceleration ·
    /// T²/R; its grid-scale jitter sits near 1e-5 in speed and 2e-4 in acceleration at the
    /// default tolerance, so the Expand default is 1e-3 (0.5 mm/s on a 1 m coil).
    pub steady_eps: Option<f64>,
    /// How long the state must stay below `steady_eps` before the run stops (s). Default 0.5
    /// (expand), 100 (rigid modes: several periods of the slowest tether or hinge mode).
    pub steady_hold: Option<f64>,
    /// Largest step (s). Default 0.01 (expand: around the implicit stage the explicit magnetic
    /// half kicks drive a jitter on a settled ring at 0.05 s for 256 nodes and at 0.02 s for
    /// 1024), 5 (rigid modes).
    pub dt_max: Option<f64>,
    /// Free flight: stop when the centre distance of the first two coils reaches this (m); the
    /// time is `separation_time_s` in summary.json (seed Figure 26 uses 20 × d_start).
    pub stop_separation: Option<f64>,
}

/// Integrator settings with the mode's defaults filled in.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Solver {
    /// End time (s).
    pub t_end: f64,
    /// Relative local error tolerance.
    pub tolerance: f64,
    /// Output interval (s).
    pub output_every: f64,
    /// Steady-state threshold (seed units).
    pub steady_eps: f64,
    /// Steady-state hold time (s).
    pub steady_hold: f64,
    /// Largest step (s).
    pub dt_max: f64,
    /// Stop distance for free flight (m), if any.
    pub stop_separation: Option<f64>,
}

impl SolverSpec {
    /// The settings for `mode`, defaults filled in and every value checked (`path` names the
    /// scenario in messages).
    pub fn resolve(&self, mode: Mode, path: &Path) -> Result<Solver> {
        let expand = mode == Mode::Expand;
        let t_end_default = match mode {
            Mode::Expand => 10.0,
            Mode::Unfold => 600.0,
            Mode::Separate | Mode::Free => 400.0,
        };
        let pick = |v: Option<f64>, e: f64, r: f64| v.unwrap_or(if expand { e } else { r });
        let s = Solver {
            t_end: self.t_end.unwrap_or(t_end_default),
            tolerance: pick(self.tolerance, 1e-5, 1e-7),
            output_every: pick(self.output_every, 0.02, 1.0),
            steady_eps: pick(self.steady_eps, 1e-3, 2e-6),
            steady_hold: pick(self.steady_hold, 0.5, 100.0),
            dt_max: pick(self.dt_max, 0.01, 5.0),
            stop_separation: self.stop_separation,
        };
        let pos = |k: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(scen(
                    path,
                    format!("`solver.{k}`: must be a positive finite number, got {v}"),
                ))
            }
        };
        pos("t_end", s.t_end)?;
        pos("tolerance", s.tolerance)?;
        pos("output_every", s.output_every)?;
        pos("steady_eps", s.steady_eps)?;
        pos("dt_max", s.dt_max)?;
        if let Some(d) = s.stop_separation {
            pos("stop_separation", d)?;
        }
        if !(s.steady_hold.is_finite() && s.steady_hold >= 0.0) {
            return Err(scen(
                path,
                format!("`solver.steady_hold`: must be >= 0, got {}", s.steady_hold),
            ));
        }
        if s.tolerance >= 1.0 {
            return Err(scen(
                path,
                format!(
                    "`solver.tolerance`: {} is not a relative tolerance (must be < 1)",
                    s.tolerance
                ),
            ));
        }
        Ok(s)
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            mode: Mode::Expand,
            force_law: ForceLaw::BiotSavart,
            current_mode: Default::default(),
            self_force: Default::default(),
            coil: vec![CoilSpec::default()],
            solver: SolverSpec::default(),
            tethers: None,
            hinge: None,
        }
    }
}

/// A coil ready for computation: geometry placed in space and electrical parameters.
#[derive(Debug, Clone)]
pub struct Coil {
    /// Name.
    pub name: String,
    /// Centre-line (m).
    pub geometry: Polyline,
    /// Effective current `n I` (A), positive along the node order.
    pub current_eff_a: f64,
    /// Winding bundle radius (m).
    pub wire_radius_m: f64,
    /// Self-force exclusion rule.
    pub exclusion: Exclusion,
    /// Gauss points per target segment.
    pub quadrature: usize,
    /// The coil's centre as specified (m).
    pub center: Vec3,
    /// The specification it was built from (mechanical keys).
    pub spec: CoilSpec,
}

impl Scenario {
    /// Parse a scenario from TOML text; `path` names the file in messages and anchors
    /// relative mesh paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario> {
        toml::from_str(text).map_err(|e| HoopError::Scenario {
            path: path.to_path_buf(),
            reason: toml_message(text, &e),
        })
    }

    /// Parse a scenario with `--set KEY=VALUE` overrides (see [`crate::overrides`]) applied to
    /// the document first.
    pub fn from_toml_with(text: &str, path: &Path, sets: &[String]) -> Result<Scenario> {
        if sets.is_empty() {
            return Self::from_toml(text, path);
        }
        let mut doc: toml::Table = toml::from_str(text).map_err(|e| HoopError::Scenario {
            path: path.to_path_buf(),
            reason: toml_message(text, &e),
        })?;
        crate::overrides::apply_all(&mut doc, sets)?;
        toml::Value::Table(doc)
            .try_into()
            .map_err(|e: toml::de::Error| {
                scen(path, format!("(after --set) {}", e.message().trim()))
            })
    }

    /// Read a scenario file with `--set` overrides.
    pub fn read_with(path: &Path, sets: &[String]) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| HoopError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_with(&text, path, sets)
    }

    /// Read a scenario file.
    pub fn read(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| HoopError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Build the coils, validating every value (`path` names the scenario in messages).
    pub fn build_coils(&self, path: &Path) -> Result<Vec<Coil>> {
        if self.coil.is_empty() {
            return Err(scen(path, "no [[coil]] given"));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        self.coil
            .iter()
            .enumerate()
            .map(|(i, c)| {
                c.build(i, path, base).map_err(|e| match e {
                    HoopError::Geometry { .. } => scen(path, e.to_string()),
                    other => other,
                })
            })
            .collect()
    }
}

fn scen(path: &Path, reason: impl Into<String>) -> HoopError {
    HoopError::Scenario {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().trim().to_string();
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {msg}")
        }
        None => msg,
    }
}

impl CoilSpec {
    fn build(&self, i: usize, path: &Path, base: &Path) -> Result<Coil> {
        let key = |k: &str| format!("coil[{i}].{k}");
        let bad = |k: &str, why: String| scen(path, format!("`{}`: {why}", key(k)));
        let finite_pos = |k: &str, v: f64| -> Result<()> {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(k, format!("must be a positive finite number, got {v}")));
            }
            Ok(())
        };
        finite_pos("radius", self.radius)?;
        finite_pos("turns", self.turns)?;
        finite_pos("wire_radius", self.wire_radius)?;
        finite_pos("linear_density", self.linear_density)?;
        finite_pos("youngs_modulus", self.youngs_modulus)?;
        finite_pos("cross_section", self.cross_section)?;
        let non_neg = |k: &str, v: f64| -> Result<()> {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(k, format!("must be a finite number >= 0, got {v}")));
            }
            Ok(())
        };
        non_neg("payload_density", self.payload_density)?;
        non_neg("bending_stiffness", self.bending_stiffness)?;
        if let Some(r) = self.natural_radius {
            finite_pos("natural_radius", r)?;
        }
        if let Some(g) = self.fold_gap {
            finite_pos("fold_gap", g)?;
        }
        non_neg("damping", self.damping)?;
        non_neg("shape_damping", self.shape_damping)?;
        non_neg("axial_damping", self.axial_damping)?;
        if !self.current.is_finite() {
            return Err(bad(
                "current",
                format!("must be finite, got {}", self.current),
            ));
        }
        if self.center.iter().any(|v| !v.is_finite()) {
            return Err(bad("center", "must be finite".into()));
        }
        let nrm = Vec3::from(self.normal);
        if !(nrm.iter().all(|v| v.is_finite()) && nrm.norm() > 0.0) {
            return Err(bad("normal", "must be a finite non-zero vector".into()));
        }
        if self.quadrature == 0 || self.quadrature > 32 {
            return Err(bad(
                "quadrature",
                format!("must be 1..=32 Gauss points, got {}", self.quadrature),
            ));
        }
        let exclusion: Exclusion = self.exclusion.parse().map_err(|e| bad("exclusion", e))?;
        let name = self.name.clone().unwrap_or_else(|| format!("coil{i}"));
        let local: Vec<Vec3> = match (&self.shape, &self.mesh) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    "mesh",
                    "give either `shape` or `mesh`, not both".into(),
                ))
            }
            (None, Some(m)) => {
                let p = if m.is_absolute() {
                    m.clone()
                } else {
                    base.join(m)
                };
                mesh::read_mesh(&p)?.nodes
            }
            (shape, None) => {
                let shape = shape.as_deref().unwrap_or("circle");
                if self.nodes < 3 {
                    return Err(bad(
                        "nodes",
                        format!("a coil needs at least 3 nodes, got {}", self.nodes),
                    ));
                }
                let gap = self.fold_gap.unwrap_or(folds::DEFAULT_FOLD_GAP_M);
                builtin_shape(shape, self.radius, self.nodes, gap).map_err(|e| match e {
                    HoopError::Parameter { key: k, reason }
                        if k == "fold_gap" && self.fold_gap.is_none() =>
                    {
                        let why = format!(
                            "{reason}; this is the default gap, the tape's minimum bend \
                             diameter: give a smaller `fold_gap`"
                        );
                        bad(&k, why)
                    }
                    HoopError::Parameter { key: k, reason } => bad(&k, reason),
                    other => other,
                })?
            }
        };
        let rot = rotation_z_to(nrm);
        let c = Vec3::from(self.center);
        let nodes: Vec<Vec3> = local.iter().map(|r| rot * r + c).collect();
        let geometry = Polyline::new_named(nodes, &name)?;
        let a = self.wire_radius;
        if let Some(c) = min_clearance(&geometry, std::f64::consts::PI * a, 2.0 * a) {
            if c.distance_m < 2.0 * a {
                return Err(HoopError::geometry(
                    &name,
                    format!(
                        "segments {} and {} are {:.3e} m apart, closer than twice the wire radius \
                         (2a = {:.3e} m): the wire would cross or penetrate itself",
                        c.segments.0,
                        c.segments.1,
                        c.distance_m,
                        2.0 * a
                    ),
                ));
            }
        }
        Ok(Coil {
            name,
            geometry,
            current_eff_a: self.current * self.turns,
            wire_radius_m: self.wire_radius,
            exclusion,
            quadrature: self.quadrature,
            center: c,
            spec: self.clone(),
        })
    }
}

/// The names accepted by `shape`.
pub const SHAPES: [&str; 7] = [
    "circle",
    "half_fold",
    "accordion3",
    "accordion5",
    "peanut",
    "asymmetric",
    "pop_up_tent",
];

/// The built-in shapes built with a gap between layers ([`CoilSpec::fold_gap`]).
pub const FOLDED_SHAPES: [&str; 4] = ["half_fold", "accordion3", "accordion5", "pop_up_tent"];

/// A built-in shape in the coil frame, with perimeter `2π radius` (a circle of that radius);
/// the folds keep `gap_m` (m) between layers ([`CoilSpec::fold_gap`]). A gap too large for the
/// fold is a [`HoopError::Parameter`] with key `fold_gap`.
pub fn builtin_shape(shape: &str, radius: f64, nodes: usize, gap_m: f64) -> Result<Vec<Vec3>> {
    let len = 2.0 * std::f64::consts::PI * radius;
    let shape_result = match shape {
        "circle" => folds::circle(radius, nodes),
        "half_fold" => folds::half_fold(len, gap_m, nodes),
        "accordion3" => folds::accordion_fold(len, 3, gap_m, nodes),
        "accordion5" => folds::accordion_fold(len, 5, gap_m, nodes),
        "peanut" => folds::peanut(len, nodes, 0.35),
        "asymmetric" => folds::asymmetric(len, nodes),
        "pop_up_tent" => folds::pop_up_tent(len, 3, gap_m, nodes),
        other => Err(HoopError::param(
            "shape",
            format!(
                "unknown shape `{other}`; expected one of {}",
                SHAPES.join(", ")
            ),
        )),
    };
    shape_result.map_err(|e| match e {
        HoopError::Parameter { key, reason } if key == "gap_m" => {
            HoopError::param("fold_gap", format!("{reason} (shape `{shape}`)"))
        }
        other => other,
    })
}

/// The rotation taking +z onto `n` (normalised); a half turn about x when `n` is −z.
pub fn rotation_z_to(n: Vec3) -> Rotation3<f64> {
    let z = Vec3::z();
    let n = n.normalize();
    Rotation3::rotation_between(&z, &n).unwrap_or_else(|| {
        Rotation3::from_axis_angle(&Unit::new_normalize(Vec3::x()), std::f64::consts::PI)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest angle (rad) between consecutive segments of the closed loop `x`.
    fn largest_turn(x: &[Vec3]) -> f64 {
        let n = x.len();
        (0..n)
            .map(|i| {
                crate::mechanics::turning_angle(
                    &(x[i] - x[(i + n - 1) % n]),
                    &(x[(i + 1) % n] - x[i]),
                )
            })
            .fold(0.0, f64::max)
    }

    fn fold(shape: &str, nodes: usize, fold_gap: Option<f64>) -> Result<Vec<Coil>> {
        let s = Scenario {
            coil: vec![CoilSpec {
                shape: Some(shape.into()),
                nodes,
                fold_gap,
                ..CoilSpec::default()
            }],
            ..Scenario::default()
        };
        s.build_coils(Path::new("<test>"))
    }

    #[test]
    fn the_default_fold_gap_is_the_tape_minimum_bend_diameter() {
        assert_eq!(
            folds::DEFAULT_FOLD_GAP_M,
            crate::run::HTS_MIN_BEND_DIAMETER_M
        );
        assert_eq!(folds::DEFAULT_FOLD_GAP_M, 0.0254);
        assert_eq!(CoilSpec::default().fold_gap, None);
    }

    #[test]
    fn every_fold_builds_with_the_default_gap_at_every_resolution() {
        // the scenario's own checks included: no two non-adjacent segments closer than 2a
        for shape in ["half_fold", "accordion3", "accordion5", "pop_up_tent"] {
            for nodes in [64, 128, 256, 512, 1024] {
                let c = fold(shape, nodes, None)
                    .unwrap_or_else(|e| panic!("{shape}, {nodes} nodes: {e}"));
                assert_eq!(c[0].geometry.len(), nodes, "{shape}");
            }
        }
    }

    #[test]
    fn the_default_half_fold_tips_are_resolved_at_256_nodes() {
        // A tip is a half circle of radius r = gap/2 (12.7 mm, 39.9 mm of wire). Equal chords
        // h = π m / 256 = 12.27 mm on it turn by 2 asin(h / 2r) = 57.8° each, three or four
        // segments per tip; the bound allows chords 10% longer than h: 2 asin(1.1 h / 2r) =
        // 64.2°. The old gap (10 mm, r = 5 mm < h/2) cannot be followed by chords of h: the
        // tip is a single corner of 132°.
        let n = 256;
        let h = std::f64::consts::PI / n as f64;
        let g = folds::DEFAULT_FOLD_GAP_M;
        let bound = 2.0 * (1.1 * h / g).asin();
        let c = fold("half_fold", n, None).unwrap();
        let turn = largest_turn(c[0].geometry.nodes());
        assert!(
            turn < bound,
            "{:.1}° >= {:.1}°",
            turn.to_degrees(),
            bound.to_degrees()
        );
        let old = fold("half_fold", n, Some(0.01)).unwrap();
        let turn_old = largest_turn(old[0].geometry.nodes());
        assert!(turn_old > bound, "{:.1}°", turn_old.to_degrees());
    }

    #[test]
    fn fold_gap_can_be_set_on_the_command_line() {
        let p = Path::new("<test>");
        let text = "[[coil]]\nshape = \"half_fold\"\n";
        let s = Scenario::from_toml_with(text, p, &["coil.fold_gap=0.03".into()]).unwrap();
        assert_eq!(s.coil[0].fold_gap, Some(0.03));
        let s = Scenario::from_toml_with(text, p, &["coil[0].fold_gap=1".into()]).unwrap();
        assert_eq!(s.coil[0].fold_gap, Some(1.0));
    }

    #[test]
    fn a_run_folder_records_the_gap_its_fold_was_built_with() {
        let d = tempfile::tempdir().unwrap();
        let mut s = crate::run::default_scenario();
        s.coil.push(CoilSpec::default()); // a circle: no gap recorded
        crate::run::save_scenario(&s, Path::new("<test>"), d.path()).unwrap();
        let (back, _) = crate::run::saved_scenario(d.path()).unwrap();
        assert_eq!(back.coil[0].fold_gap, Some(folds::DEFAULT_FOLD_GAP_M));
        assert_eq!(back.coil[1].fold_gap, None);
    }

    #[test]
    fn fold_gap_is_checked_and_named() {
        for (gap, needle) in [
            (0.0, "positive finite"),
            (-0.01, "positive finite"),
            (f64::NAN, "positive finite"),
            (0.3, "too large"),
        ] {
            let e = fold("half_fold", 64, Some(gap)).unwrap_err().to_string();
            assert!(e.contains("coil[0].fold_gap") && e.contains(needle), "{e}");
        }
        // the pop-up tent needs a loop radius of 6 gaps: R/3 >= 6 g, g <= 27.8 mm at R = 0.5 m
        let e = fold("pop_up_tent", 64, Some(0.03)).unwrap_err().to_string();
        assert!(
            e.contains("coil[0].fold_gap") && e.contains("too large"),
            "{e}"
        );
        assert!(fold("pop_up_tent", 64, Some(0.027)).is_ok());
        // a gap too large only by default says so
        let s = Scenario {
            coil: vec![CoilSpec {
                shape: Some("accordion5".into()),
                radius: 0.15,
                ..CoilSpec::default()
            }],
            ..Scenario::default()
        };
        let e = s.build_coils(Path::new("<test>")).unwrap_err().to_string();
        assert!(
            e.contains("coil[0].fold_gap") && e.contains("default"),
            "{e}"
        );
        // shapes without layers ignore it
        assert!(fold("peanut", 64, Some(0.3)).is_ok());
    }
}
