//! The scenario file: the TOML contract every mode shares (seed Table 5 baselines as defaults).
//!
//! ```toml
//! mode = "expand"              # expand | separate | unfold | free
//! force_law = "biot-savart"    # or "dipole" (rigid coils)
//! self_force = "consistent"    # or "spline" (expand: see crate::magnetics::laws::SelfForceModel)
//! summation = "auto"           # or "direct" | "tree": the magnetic sums (tree above ~4k nodes)
//! summation_tolerance = 1e-6   # relative RMS error of the tree's far field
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

pub mod build;
pub mod overrides;
pub mod params;
pub mod presets;

use crate::error::{HoopError, Result};
pub use crate::magnetics::laws::{CurrentMode, ForceLaw, SelfForceModel};
pub use crate::magnetics::self_force::Exclusion;
pub use crate::magnetics::summation::{SumMethod, Summation};
pub use crate::system::rigid::TetherDamping;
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

/// A built-in coil shape (`[[coil]] shape`): the circle or a fold of the stowed-fold library
/// ([`crate::geometry::folds`]), scaled to perimeter `2π radius`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A circle of `radius` (the deployed state).
    #[default]
    Circle,
    /// The circle folded in half about a diameter.
    HalfFold,
    /// A three-layer accordion (zigzag) fold.
    Accordion3,
    /// A five-layer accordion fold.
    Accordion5,
    /// A peanut (two lobes, two inflection points).
    Peanut,
    /// An asymmetric planar fold with inflection points.
    Asymmetric,
    /// Three stacked coaxial loops with current in the same sense (need not deploy).
    PopUpTent,
}

impl Shape {
    /// Every shape, in the library's order.
    pub const ALL: [Shape; 7] = [
        Shape::Circle,
        Shape::HalfFold,
        Shape::Accordion3,
        Shape::Accordion5,
        Shape::Peanut,
        Shape::Asymmetric,
        Shape::PopUpTent,
    ];

    /// The name in scenario files (`half_fold`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Shape::Circle => "circle",
            Shape::HalfFold => "half_fold",
            Shape::Accordion3 => "accordion3",
            Shape::Accordion5 => "accordion5",
            Shape::Peanut => "peanut",
            Shape::Asymmetric => "asymmetric",
            Shape::PopUpTent => "pop_up_tent",
        }
    }

    /// Whether the shape is built with a gap between layers ([`CoilSpec::fold_gap`]).
    pub fn is_layered(self) -> bool {
        matches!(
            self,
            Shape::HalfFold | Shape::Accordion3 | Shape::Accordion5 | Shape::PopUpTent
        )
    }
}

impl std::fmt::Display for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Shape {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Shape::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Shape::ALL.iter().map(|k| k.name()).collect();
                format!("unknown shape `{s}`; expected one of {}", names.join(", "))
            })
    }
}

/// How a rigid coil moves (`[[coil]] motion`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// Six degrees of freedom (centre and orientation).
    #[default]
    Free,
    /// Translation along the coil's `normal` only, orientation held (the seed's Separate model).
    Axial,
    /// Held in place.
    Fixed,
}

impl Motion {
    /// The name in scenario files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Motion::Free => "free",
            Motion::Axial => "axial",
            Motion::Fixed => "fixed",
        }
    }
}

/// How the hinge dampers act (`[hinge] damping_model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HingeDampingModel {
    /// Each panel `−β θ̇_i` (the seed's form).
    #[default]
    Separate,
    /// One damper on the relative rate, `∓β (θ̇_2 − θ̇_1)`.
    Connected,
}

/// How the Unfold panels start (`[hinge] start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HingeStart {
    /// Both panels move, opening symmetrically.
    #[default]
    Symmetric,
    /// Panel 0 is held fixed (mounted on the spacecraft) and panel 1 moves.
    Asymmetric,
}

/// The keys of a built-in shape that a coil given by a `mesh` would ignore.
const MESH_IGNORES: [&str; 3] = ["nodes", "radius", "fold_gap"];

/// Keys refused beside others: a coil given by `mesh` takes its nodes and length from the
/// file, so `nodes`, `radius` and `fold_gap` beside it would be ignored; a coil's `tape`
/// derives its section ([`TAPE_DERIVES`]), and with the tape's `density` its
/// `linear_density`. Each is refused naming the key, and its line in `text` where it is
/// written once there.
fn refused_beside(doc: &toml::Table, text: &str, path: &Path) -> Result<()> {
    let Some(toml::Value::Array(coils)) = doc.get("coil") else {
        return Ok(());
    };
    for (i, c) in coils.iter().enumerate() {
        let Some(t) = c.as_table() else { continue };
        let tape = t.get("tape").and_then(|v| v.as_table());
        let found = if t.contains_key("mesh") {
            MESH_IGNORES
                .iter()
                .find(|k| t.contains_key(**k))
                .map(|key| {
                    (
                        *key,
                        "a coil given by `mesh` takes its nodes and length from the file, so \
                     `KEY` would be ignored: remove it",
                    )
                })
        } else {
            None
        };
        let found = found.or_else(|| {
            tape.and_then(|_| TAPE_DERIVES.iter().find(|k| t.contains_key(**k)))
                .map(|key| {
                    (
                        *key,
                        "the coil's `tape` derives `KEY` (mechanics::section): give one or the \
                         other",
                    )
                })
        });
        let found = found.or_else(|| {
            (tape.is_some_and(|tp| tp.contains_key("density")) && t.contains_key("linear_density"))
                .then_some((
                    "linear_density",
                    "the tape's `density` derives `KEY` (turns × width × thickness × density): \
                     give one or the other",
                ))
        });
        if let Some((key, why)) = found {
            // its line, where the key is written once in the file
            let is_key = |l: &&str| {
                let l = l.trim_start();
                l.strip_prefix(key)
                    .is_some_and(|r| r.trim_start().starts_with('='))
            };
            let lines: Vec<usize> = (1..)
                .zip(text.lines())
                .filter(|(_, l)| is_key(l))
                .map(|(n, _)| n)
                .collect();
            let line = match lines.as_slice() {
                [n] => format!("line {n}: "),
                _ => String::new(),
            };
            return Err(scen(
                path,
                format!("{line}`coil[{i}].{key}`: {}", why.replace("KEY", key)),
            ));
        }
    }
    Ok(())
}

/// The HTS tape a winding is made of (`[coil.tape]`), one tape per turn stacked through its
/// thickness and wound the easy way ([`crate::mechanics::section`]).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TapeSpec {
    /// Width `w` (m), along the coil's axis once wound (4e-3 to 12e-3).
    pub width: f64,
    /// Thickness `t` (m), about 1e-4.
    pub thickness: f64,
    /// Young's modulus `E` of the tape (Pa), about 1.5e11 (mostly its Hastelloy substrate).
    pub modulus: f64,
    /// Poisson's ratio `ν` (`G = E/2(1 + ν)`). Default 0.3.
    #[serde(default = "default_poisson")]
    pub poisson: f64,
    /// The pack is impregnated (bonded: it bends and twists as one solid `w × n t` beam)
    /// rather than dry-wound (the tapes slide, each bending about its own mid-surface).
    /// Default false.
    #[serde(default)]
    pub bonded: bool,
    /// Mass density of the tape (kg/m³): the winding's `linear_density` is then `n w t ρ`
    /// (refused beside it). Default: none (`linear_density` as given or its default).
    #[serde(default)]
    pub density: Option<f64>,
}

fn default_poisson() -> f64 {
    0.3
}

/// The keys of a coil that its `[coil.tape]` derives, refused beside it.
pub(crate) const TAPE_DERIVES: [&str; 5] = [
    "bending_stiffness",
    "bending_stiffness_out",
    "torsional_stiffness",
    "cross_section",
    "youngs_modulus",
];

/// The winding bundle's radius `a` where neither the scenario nor a mesh header gives one (m).
pub const DEFAULT_WIRE_RADIUS_M: f64 = 0.002;

/// One coil as written in the scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoilSpec {
    /// Name used in outputs (default `coil<i>`).
    pub name: Option<String>,
    /// Built-in shape: `circle` or a fold of the library (`half_fold`, `accordion3`,
    /// `accordion5`, `peanut`, `asymmetric`, `pop_up_tent`), scaled to perimeter 2π·radius.
    pub shape: Option<Shape>,
    /// Mesh file (see `meshes/README.md`); relative paths are taken from the scenario's folder.
    pub mesh: Option<PathBuf>,
    /// Radius of the deployed circle (m): the circle's radius, or perimeter / 2π of a fold.
    pub radius: f64,
    /// Number of nodes for a built-in shape.
    pub nodes: usize,
    /// Gap between the layers of a built-in fold (`half_fold`, `accordion3`, `accordion5`,
    /// `pop_up_tent`) in m, which is also the bend diameter at the tips of the half fold and
    /// the accordions. Default: the HTS tape's minimum bend diameter, 25.4 mm
    /// ([`crate::geometry::folds::DEFAULT_FOLD_GAP_M`]). Ignored by the other shapes and by `mesh`.
    pub fold_gap: Option<f64>,
    /// Centre (m).
    #[serde(deserialize_with = "exactly_three")]
    pub center: [f64; 3],
    /// Axis (unit vector after normalisation).
    #[serde(deserialize_with = "exactly_three")]
    pub normal: [f64; 3],
    /// Current per turn (A); its sign is the sense about `normal`.
    pub current: f64,
    /// Number of turns; the effective current is `turns × current`.
    pub turns: f64,
    /// The current per turn in time, `[[t_s, I_A], ...]` (s, A per turn): piecewise linear
    /// through the points (times strictly increasing), the first value before the first time
    /// and the last after the last. Replaces `current` (rigid modes, and Expand's flexible coil
    /// at constant current). Default: none (`current` throughout).
    pub current_profile: Option<Vec<Vec<f64>>>,
    /// A smooth start (s): the current rises from 0 to `current` over this time as the C¹
    /// smoothstep `I(t) = current (3τ² − 2τ³)`, `τ = t / current_ramp_s`, and is held after.
    /// 0 or none: `current` from t = 0. Not with `current_profile`.
    pub current_ramp_s: Option<f64>,
    /// Radius of the winding bundle `a` (m); unset: a mesh file's header `wire_radius_m`, else
    /// [`DEFAULT_WIRE_RADIUS_M`].
    pub wire_radius: Option<f64>,
    /// `cutoff` (physical) or `neighbours:K` (legacy).
    pub exclusion: Exclusion,
    /// Gauss points per target segment for forces.
    pub quadrature: usize,
    /// Linear density of the whole winding (kg/m); default 90 turns × 4e-7 m² × 8940 kg/m³.
    pub linear_density: f64,
    /// Distributed payload carried by the wire, a membrane or cryostat (kg/m).
    pub payload_density: f64,
    /// The tape the winding is made of, one per turn (`[coil.tape]`): the pack's bending
    /// stiffnesses, torsion, cross-section and Young's modulus (and its linear density, with
    /// the tape's `density`) are derived from it
    /// ([`crate::mechanics::section`]), so `bending_stiffness`, `bending_stiffness_out`,
    /// `torsional_stiffness`, `cross_section` and `youngs_modulus` are refused beside it.
    /// Default: none (those keys given directly).
    pub tape: Option<TapeSpec>,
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
    /// The discrete elastic rod (issue 18): a material frame with twist per segment, bending
    /// stiffness `bending_stiffness` in the coil's plane (toward the tape's normal, the easy
    /// way) and `bending_stiffness_out` out of it, torsion `torsional_stiffness`, and the
    /// natural curvature `natural_radius` as a vector in the material frame
    /// ([`crate::mechanics::rod`]); the twist quasi-static (at its equilibrium on the nodes at
    /// every force evaluation). Default false (the isotropic centre-line).
    pub rod: bool,
    /// The rod's bending stiffness out of the coil's plane, `EI₂` (N m²). Default:
    /// `bending_stiffness` (isotropic). A winding of flat tapes wound the easy way is
    /// `(w/t)²` stiffer out of plane (1600 for 4 mm × 0.1 mm tape).
    pub bending_stiffness_out: Option<f64>,
    /// The rod's torsional stiffness `GJ` (N m²). Default: `2 bending_stiffness/(1 + ν)`,
    /// ν = 0.3, the thin strip's `GJ/EI₁ = 4G/E` (`G w t³/3` over `E w t³/12`).
    pub torsional_stiffness: Option<f64>,
    /// The rod's material frame turns this many times about the centre-line over the loop
    /// (total twist `2π × twist_turns`). Default 0.
    pub twist_turns: i32,
    /// The rod's twist viscosity `c_t` (N m² s): dissipation `½ c_t ∫ τ̇² ds` in the rate of
    /// the twist density `τ`, zero for rigid motion. Default 0: the twist quasi-static (at its
    /// equilibrium on the nodes at every instant).
    pub twist_viscosity: f64,
    /// Bending viscosity `c_b` (N m² s): dissipation `½ c_b ∫ (∂κ/∂t)² ds`, acting on
    /// deformation only. Default 2e-4: it damps the grid-scale modes at once (rate
    /// `c_b k⁴/ρ` ≈ 2e5 /s at 128 nodes) and relaxes a bend over `c_b/EI` ≈ 0.04 s. The former
    /// 2e-3 (0.4 s) made the opening of a fold's tips viscous, a flow that did not converge
    /// under refinement (docs/expand.md, Convergence).
    pub damping: f64,
    /// Rate (1/s) of a Rayleigh mass-proportional damping of the velocity relative to the
    /// coil's rigid motion: the damping of the low modes from losses the model does not carry
    /// (the structure the coil opens, eddy currents, a non-ideal supply). The material's
    /// viscosities cannot stand in for it: the deployed ring's stiffness is the hoop
    /// tension's, which they do not touch (a loss factor of 0.05 damps the n = 2 modes over
    /// minutes; docs/expand.md, "Can the material's damping replace `shape_damping`?").
    /// Conserves momentum and angular momentum. Default 4 (a mode's amplitude decays as
    /// `e^{−2t}`, so the built-in folds settle within about 5 s; without it the half fold jams).
    pub shape_damping: f64,
    /// Normal damping of contact per unit length of wire, `c_n` (N s/m²): two parts of the
    /// wire within the barrier range 3a resist their closing speed `v_n` with `c v_n` per unit
    /// length, `c` rising linearly from 0 at 3a to `c_n` at the solid-wire distance 2a
    /// (stacked tapes that meet do not bounce). Default `4 √(ρ_l T)/a`, which stops within
    /// the barrier a closing speed of twice `√(T/ρ_l)`, the speed the magnetic force gives the
    /// wire (`ρ_l` the mass per length, `T = μ0 I²/4π (ln(8R/a) − 3/4)` the deployed ring's
    /// hoop tension at the peak current): about 8e3 for the default coil at 1 m, 1e4 at 10 m
    /// ([`default_contact_damping`], docs/expand.md, Energy accuracy). 0 switches it off.
    pub contact_damping: Option<f64>,
    /// Coulomb friction coefficient of the wire on itself, `μ_f` (dimensionless): two parts of
    /// the wire in contact (within the barrier range 3a) slide on each other only when the
    /// force along their contact exceeds `μ_f` times the barrier's normal force; otherwise
    /// they stick. Default 0 (frictionless).
    pub friction: f64,
    /// Kelvin-Voigt strain-rate damping of elastic segments, `c_a` (N s): the tension is
    /// `σ = EA ε + c_a ε̇` (ε the strain), a segment of rest length L dissipating
    /// `(c_a/L)(dℓ/dt)²` (W). Default 0; ignored for inextensible segments.
    pub axial_damping: f64,
    /// Mass of a rigid coil including its payload (kg). Default: `(linear_density +
    /// payload_density) × perimeter`. Seed Table 5: 10.2 kg (Separate); Table 8's I_Hinge
    /// implies about 0.1 kg (Unfold, PHYSICS.md §4).
    pub mass: Option<f64>,
    /// Initial velocity of a rigid coil's centre (m/s).
    #[serde(deserialize_with = "exactly_three")]
    pub initial_velocity: [f64; 3],
    /// Initial angular velocity of a free rigid coil (rad/s, world axes).
    #[serde(deserialize_with = "exactly_three")]
    pub initial_angular_velocity: [f64; 3],
    /// Rigid modes `separate`/`free`: `free` (6 DoF), `axial` (translation along `normal`
    /// only, orientation held: the seed's Separate model) or `fixed`. Expand: the first coil is
    /// the flexible one; every later coil is rigid, `free` or `axial` (moved by the same
    /// integrator, [`crate::system::coupling`]) or `fixed`. Unfold: the hinge moves the coils
    /// (keep the default).
    pub motion: Motion,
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
    pub damping_model: TetherDamping,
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
            damping_model: TetherDamping::Dashpot,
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
    pub damping_model: HingeDampingModel,
    /// `symmetric` or `asymmetric` (panel 0 fixed).
    pub start: HingeStart,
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
            damping_model: HingeDampingModel::Separate,
            start: HingeStart::Symmetric,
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
            current_profile: None,
            current_ramp_s: None,
            wire_radius: None,
            exclusion: Exclusion::Cutoff,
            quadrature: 2,
            linear_density: 90.0 * 4e-7 * 8940.0,
            payload_density: 0.0,
            inextensible: true,
            youngs_modulus: 1.0e11,
            cross_section: 90.0 * 4e-7,
            bending_stiffness: 90.0 * 5e-5,
            natural_radius: None,
            tape: None,
            rod: false,
            bending_stiffness_out: None,
            torsional_stiffness: None,
            twist_turns: 0,
            twist_viscosity: 0.0,
            damping: 2e-4,
            shape_damping: 4.0,
            contact_damping: None,
            friction: 0.0,
            axial_damping: 0.0,
            mass: None,
            initial_velocity: [0.0; 3],
            initial_angular_velocity: [0.0; 3],
            motion: Motion::Free,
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
    pub current_mode: CurrentMode,
    /// Flexible coil's self-force discretisation (expand): `"consistent"` (default, the exact
    /// gradient of the discrete inductance) or `"spline"`.
    pub self_force: SelfForceModel,
    /// How the magnetic sums are evaluated (issue 15): `"auto"` (default: the tree code above
    /// a measured size, [`crate::magnetics::summation::SumKind::crossover_pairs`]), `"direct"`
    /// (every pair, O(N²)) or `"tree"`.
    pub summation: SumMethod,
    /// Relative RMS error of the tree's summed far field (default 1e-6); not with `"direct"`.
    pub summation_tolerance: Option<f64>,
    /// The coils.
    pub coil: Vec<CoilSpec>,
    /// Integrator settings.
    pub solver: SolverSpec,
    /// Tethers (`mode = "separate"`); Table 5 values when absent.
    pub tethers: Option<TetherSpec>,
    /// Hinged panels (`mode = "unfold"`); Table 5 values when absent.
    pub hinge: Option<HingeSpec>,
    /// A feedback controller of one coil's current (issue 20; in Expand the flexible coil's,
    /// on its opening).
    pub controller: Option<ControllerSpec>,
}

/// The feedback law of a `[controller]` (`law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControlLawName {
    /// The seed's brake (§3.2.1): the current is reduced or reversed (`brake`) while the
    /// coils open faster than `rate_limit` or move outwards past `target`.
    Seed,
    /// PD on the distance to `target`: `I = current + sign(current) (kp (target − x) − kd ẋ)`.
    Pd,
}

/// A 3-vector key: exactly three numbers (serde's fixed-size arrays let a longer TOML array
/// through, its extra values dropped: `center = [0, 0, 5, 99]` ran as `[0, 0, 5]`).
fn exactly_three<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<[f64; 3], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice())
        .map_err(|_| serde::de::Error::invalid_length(v.len(), &"three numbers [x, y, z]"))
}

/// `[controller]`: a sampled feedback controller of one coil's current. It reads the
/// separation of the first two coils (m, m/s; Separate, free), the hinge angle (deg, deg/s;
/// Unfold) or the flexible coil's opening, its enclosed area over `π R²` (1, 1/s; Expand, the
/// flexible coil alone) every `1/sample_rate_hz` s, and the current follows its command
/// between samples (zero-order hold: at `max_slew` towards it, or at once without one).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// `"seed"` or `"pd"` (required).
    pub law: Option<ControlLawName>,
    /// The coil whose current it sets (index; default 1, Expand 0). Its `current` is the
    /// nominal one.
    pub coil: Option<usize>,
    /// Samples per second (Hz; default 10).
    pub sample_rate_hz: Option<f64>,
    /// The target equilibrium (m, deg in Unfold, the area fraction in Expand): required by
    /// `pd`; `seed` brakes any outward motion past it.
    pub target: Option<f64>,
    /// `seed`: the outward rate above which it brakes (m/s, deg/s, or 1/s in Expand).
    pub rate_limit: Option<f64>,
    /// `seed`: past `target`, the outward rate above which it brakes (m/s or deg/s; default 0).
    pub overshoot_rate: Option<f64>,
    /// `seed`: the current while braking as a fraction of `current` (−1 ≤ brake < 1;
    /// default −1, reversed: an attractive force; Expand 0, off: a single coil's force goes as
    /// I²).
    pub brake: Option<f64>,
    /// `pd`: proportional gain (A per m, or per deg; default 0).
    pub kp: Option<f64>,
    /// `pd`: derivative gain (A s per m, or per deg; default 0).
    pub kd: Option<f64>,
    /// Largest current magnitude per turn (A; the tape's critical current). Default: the
    /// magnitude of the coil's `current`.
    pub max_current: Option<f64>,
    /// Largest rate of change of the current (A/s per turn). Default: none (the current
    /// takes each command at its sample).
    pub max_slew: Option<f64>,
}

/// Integrator settings (`[solver]`). Every key is optional; the defaults depend on the mode
/// (see [`SolverSpec::resolve`]).
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    /// End time (s). Default 10 (expand), 400 (separate, free), 600 (unfold).
    pub t_end: Option<f64>,
    /// Local error tolerance per step, relative to the coil radius R (lengths) and R / 1 s
    /// (velocities). Default 2e-6 (expand; 1e-5 before issue 17: energy balance up to 2.5e-3),
    /// 1e-7 (rigid modes).
    pub tolerance: Option<f64>,
    /// Expand only: the largest energy error of a step (the integrator's work balance
    /// `ΔKE + ΔU_el + W_diss − W_forces`) relative to the energy the step exchanges
    /// (`|W_forces| + W_diss`, its terms' magnitudes). Default 5e-4: the run's energy balance
    /// error stays near it where the time stepping sets it (docs/expand.md, Energy accuracy).
    pub energy_tolerance: Option<f64>,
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
    /// Expand: a step's energy error relative to the energy it exchanges.
    pub energy_tolerance: f64,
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
            // Expand's 2e-6 with energy_tolerance 5e-4 keeps the energy balance below 1e-3
            // on every fold of the library at 1 m and 10 m, 3-D folds and persistent current
            // included (docs/expand.md, Energy accuracy)
            tolerance: pick(self.tolerance, 2e-6, 1e-7),
            energy_tolerance: self.energy_tolerance.unwrap_or(5e-4),
            output_every: pick(self.output_every, 0.02, 1.0),
            steady_eps: pick(self.steady_eps, 1e-3, 2e-6),
            steady_hold: pick(self.steady_hold, 0.5, 100.0),
            dt_max: pick(self.dt_max, 0.01, 5.0),
            stop_separation: self.stop_separation,
        };
        let k = Keys::new(path, "solver");
        k.positive("t_end", s.t_end)?;
        k.relative_tolerance("tolerance", s.tolerance)?;
        k.positive("output_every", s.output_every)?;
        k.positive("steady_eps", s.steady_eps)?;
        k.positive("dt_max", s.dt_max)?;
        if let Some(d) = s.stop_separation {
            k.positive("stop_separation", d)?;
        }
        // a window shorter than what the test sees (outputs in Expand, one step in the rigid
        // modes) passes at rest, before anything moved: a folded coil "deployed" at t = 0
        k.positive("steady_hold", s.steady_hold)?;
        if expand && s.steady_hold < s.output_every {
            return Err(k.err(
                "steady_hold",
                format!(
                    "{} s is shorter than output_every ({} s): the steady test compares the \
                     outputs across its window, so it must span at least one output interval",
                    s.steady_hold, s.output_every
                ),
            ));
        }
        if !expand && self.energy_tolerance.is_some() {
            return Err(k.err(
                "energy_tolerance",
                "applies to Expand's flexible coil only: the rigid modes' step control is \
                 `tolerance`"
                    .to_string(),
            ));
        }
        k.relative_tolerance("energy_tolerance", s.energy_tolerance)?;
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
            summation: SumMethod::Auto,
            summation_tolerance: None,
            coil: vec![CoilSpec::default()],
            solver: SolverSpec::default(),
            tethers: None,
            hinge: None,
            controller: None,
        }
    }
}

impl Scenario {
    /// Parse a scenario from TOML text; `path` names the file in messages and anchors
    /// relative mesh paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario> {
        let s: Scenario = toml::from_str(text).map_err(|e| HoopError::Scenario {
            path: path.to_path_buf(),
            reason: toml_message(text, &e),
        })?;
        if let Ok(doc) = toml::from_str::<toml::Table>(text) {
            refused_beside(&doc, text, path)?;
        }
        Ok(s)
    }

    /// The scenario as TOML text, what [`Scenario::from_toml`] reads back to the same
    /// scenario (a coil from a mesh without the built-in shape's `nodes` and `radius`).
    pub fn to_toml(&self) -> Result<String> {
        let err = |e: String| HoopError::Parameter {
            key: "scenario".into(),
            reason: format!("cannot serialise the scenario: {e}"),
        };
        let mut doc = toml::Table::try_from(self).map_err(|e| err(e.to_string()))?;
        if let Some(toml::Value::Array(coils)) = doc.get_mut("coil") {
            for c in coils.iter_mut() {
                if let Some(t) = c.as_table_mut() {
                    if t.contains_key("mesh") {
                        for key in MESH_IGNORES {
                            t.remove(key);
                        }
                    }
                    // the keys a tape derives are not written beside it (their defaults)
                    if let Some(tape) = t.get("tape").and_then(|v| v.as_table()) {
                        let density = tape.contains_key("density");
                        for key in TAPE_DERIVES {
                            t.remove(key);
                        }
                        if density {
                            t.remove("linear_density");
                        }
                    }
                }
            }
        }
        toml::to_string(&doc).map_err(|e| err(e.to_string()))
    }

    /// The scenario as TOML text without the coil keys at their defaults: the keys a scenario
    /// built in code gives, so that `--set` on it can add a key (a coil's `tape`) that is
    /// refused beside one written out ([`TAPE_DERIVES`]).
    pub fn to_toml_given(&self) -> Result<String> {
        let err = |e: String| HoopError::Parameter {
            key: "scenario".into(),
            reason: format!("cannot serialise the scenario: {e}"),
        };
        let mut doc = toml::Table::try_from(self).map_err(|e| err(e.to_string()))?;
        let default = toml::Table::try_from(CoilSpec::default()).map_err(|e| err(e.to_string()))?;
        if let Some(toml::Value::Array(coils)) = doc.get_mut("coil") {
            for t in coils.iter_mut().filter_map(|c| c.as_table_mut()) {
                t.retain(|k, v| default.get(k) != Some(v));
            }
        }
        toml::to_string(&doc).map_err(|e| err(e.to_string()))
    }

    /// Parse a scenario with `--set KEY=VALUE` overrides (see [`crate::scenario::overrides`]) applied to
    /// the document first.
    pub fn from_toml_with(text: &str, path: &Path, sets: &[String]) -> Result<Scenario> {
        if sets.is_empty() {
            return Self::from_toml(text, path);
        }
        let mut doc: toml::Table = toml::from_str(text).map_err(|e| HoopError::Scenario {
            path: path.to_path_buf(),
            reason: toml_message(text, &e),
        })?;
        overrides::apply_all(&mut doc, sets)?;
        let edited_doc = doc.clone();
        // read back from text, so that an error has a span and names its key
        let edited = toml::to_string(&doc).map_err(|e| scen(path, format!("(after --set) {e}")))?;
        let scen = toml::from_str::<Scenario>(&edited).map_err(|e| {
            // an error the file has without the overrides keeps the file's line
            if let Err(own) = toml::from_str::<Scenario>(text) {
                let (k0, k1) = (
                    own.span().and_then(|s| key_at(text, s.start)),
                    e.span().and_then(|s| key_at(&edited, s.start)),
                );
                if k0 == k1 {
                    return scen(path, toml_message(text, &own));
                }
            }
            let msg = e.message().trim();
            match e.span().and_then(|s| key_at(&edited, s.start)) {
                Some(key) => scen(path, format!("(after --set) `{key}`: {msg}")),
                None => scen(path, format!("(after --set) {msg}")),
            }
        })?;
        refused_beside(&edited_doc, text, path)?;
        Ok(scen)
    }

    /// The magnetic summation of the `summation` and `summation_tolerance` keys, checked.
    pub fn summation(&self, path: &Path) -> Result<Summation> {
        Summation::from_method(self.summation, self.summation_tolerance)
            .map_err(|(key, why)| Keys::new(path, "").err(key, why))
    }

    /// Read a scenario file with `--set` overrides.
    pub fn read_with(path: &Path, sets: &[String]) -> Result<Scenario> {
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_TEXT_FILE_BYTES)?;
        Self::from_toml_with(&text, path, sets)
    }

    /// Read a scenario file.
    pub fn read(path: &Path) -> Result<Scenario> {
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_TEXT_FILE_BYTES)?;
        Self::from_toml(&text, path)
    }
}

pub(crate) fn scen(path: &Path, reason: impl Into<String>) -> HoopError {
    HoopError::Scenario {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The checks of scenario values, one error form for all: each failure is a
/// [`HoopError::Scenario`] naming the file and the key, "`coil[0].radius`: must be a positive
/// finite number, got -0.5".
pub(crate) struct Keys<'a> {
    path: &'a Path,
    prefix: String,
}

impl<'a> Keys<'a> {
    /// Keys of the table `prefix` (`"coil[0]"`, `"tethers"`; `""` for the top level) of the
    /// scenario `path`.
    pub(crate) fn new(path: &'a Path, prefix: impl Into<String>) -> Self {
        Keys {
            path,
            prefix: prefix.into(),
        }
    }

    /// The full name of `key`.
    pub(crate) fn name(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// `key` is wrong: `why`.
    pub(crate) fn err(&self, key: &str, why: impl std::fmt::Display) -> HoopError {
        scen(self.path, format!("`{}`: {why}", self.name(key)))
    }

    /// `v` must be finite and > 0.
    pub(crate) fn positive(&self, key: &str, v: f64) -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, format!("must be a positive finite number, got {v}")))
        }
    }

    /// `v` must be a relative tolerance: finite, > 0 and < 1.
    pub(crate) fn relative_tolerance(&self, key: &str, v: f64) -> Result<()> {
        self.positive(key, v)?;
        if v >= 1.0 {
            return Err(self.err(
                key,
                format!("{v} is not a relative tolerance (must be < 1)"),
            ));
        }
        Ok(())
    }

    /// `v` must be finite and >= 0.
    pub(crate) fn non_negative(&self, key: &str, v: f64) -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.err(key, format!("must be a finite number >= 0, got {v}")))
        }
    }

    /// Every component of `v` must be finite.
    pub(crate) fn finite(&self, key: &str, v: &[f64]) -> Result<()> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.err(key, format!("must be finite, got {v:?}")))
        }
    }
}

/// A TOML error of `text` as one line: `line N: `key`: message` (the line and the dotted key of
/// the error's span, [`key_at`]), or the message alone where it has no span.
pub(crate) fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().trim().to_string();
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            match key_at(text, span.start) {
                Some(key) if !msg.contains(&format!("`{key}`")) => {
                    format!("line {line}: `{key}`: {msg}")
                }
                _ => format!("line {line}: {msg}"),
            }
        }
        None => msg,
    }
}

/// The dotted key (`coil[1].motion`, `solver.t_end`) of the line holding byte `offset` of the
/// TOML document `text`: the key before `=` on that line (or the header on a header line),
/// under the last table header above it, arrays of tables indexed from 0.
pub(crate) fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let header = |l: &str| -> Option<(String, bool)> {
        let t = l.trim();
        if let Some(r) = t.strip_prefix("[[") {
            return r
                .split_once("]]")
                .map(|(n, _)| (n.trim().to_string(), true));
        }
        t.strip_prefix('[')
            .and_then(|r| r.split_once(']'))
            .map(|(n, _)| (n.trim().to_string(), false))
    };
    let mut table = String::new();
    let mut counts = std::collections::HashMap::<String, usize>::new();
    for l in text[..end].lines() {
        if let Some((name, array)) = header(l) {
            table = if array {
                let c = counts.entry(name.clone()).or_insert(0);
                *c += 1;
                format!("{name}[{}]", *c - 1)
            } else {
                name
            };
        }
    }
    let line = &text[start..end];
    if header(line).is_some() {
        return (!table.is_empty()).then_some(table);
    }
    let key = line.split_once('=')?.0.trim().trim_matches('"').to_string();
    if key.is_empty() {
        return None;
    }
    Some(if table.is_empty() {
        key
    } else {
        format!("{table}.{key}")
    })
}
