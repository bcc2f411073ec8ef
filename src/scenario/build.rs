//! Scenario → system: the coils of a scenario built and checked ([`Coil`]), and the problems
//! the run layer integrates: a flexible coil with any rigid coils moving with it
//! ([`ExpandProblem`]) and a rigid-only system ([`RigidProblem`]).

use super::{
    scen, CoilSpec, ControlLawName, HingeDampingModel, HingeSpec, HingeStart, Keys, Mode, Motion,
    Scenario, Shape, Solver, TapeSpec, TetherSpec,
};
use crate::error::{HoopError, Result};
use crate::geometry::{folds, mesh, min_clearance, Polyline};
use crate::limits;
use crate::magnetics::self_force::{Exclusion, SelfForceParams};
use crate::mechanics::rod::Rod;
use crate::mechanics::section::{Section, Tape};
use crate::mechanics::Mechanics;
use crate::system::drive::{ControlLaw, Controller, CurrentProfile, Drive, Measure};
use crate::system::flexible::ExpandModel;
use crate::system::rigid::{
    Attachment, Body, HingeDamper, HingeSpring, Joint, RigidState, RigidSystem, Tether,
};
use crate::{Vec3, MU0};
use nalgebra::{Rotation3, Unit};
use std::path::Path;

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

impl CoilSpec {
    fn build(&self, i: usize, path: &Path, base: &Path) -> Result<Coil> {
        let k = Keys::new(path, format!("coil[{i}]"));
        let bad = |key: &str, why: String| k.err(key, why);
        for (key, v) in [
            ("radius", self.radius),
            ("turns", self.turns),
            ("linear_density", self.linear_density),
            ("youngs_modulus", self.youngs_modulus),
            ("cross_section", self.cross_section),
        ] {
            k.positive(key, v)?;
        }
        if let Some(a) = self.wire_radius {
            k.positive("wire_radius", a)?;
        }
        k.non_negative("payload_density", self.payload_density)?;
        k.non_negative("bending_stiffness", self.bending_stiffness)?;
        if let Some(r) = self.natural_radius {
            k.positive("natural_radius", r)?;
        }
        for (key, v) in [
            ("bending_stiffness_out", self.bending_stiffness_out),
            ("torsional_stiffness", self.torsional_stiffness),
        ] {
            if let Some(v) = v {
                k.non_negative(key, v)?;
                if !self.rod {
                    return Err(bad(
                        key,
                        "is a key of the rod model: set `rod = true`".into(),
                    ));
                }
            }
        }
        let section = match &self.tape {
            Some(tape) => Some(tape_section(path, i, tape, self.turns)?),
            None => None,
        };
        k.non_negative("twist_viscosity", self.twist_viscosity)?;
        if self.twist_viscosity != 0.0 && !self.rod {
            return Err(bad(
                "twist_viscosity",
                "is a key of the rod model: set `rod = true`".into(),
            ));
        }
        if self.twist_turns != 0 && !self.rod {
            return Err(bad(
                "twist_turns",
                "is a key of the rod model: set `rod = true`".into(),
            ));
        }
        if let Some(g) = self.fold_gap {
            k.positive("fold_gap", g)?;
        }
        k.non_negative("damping", self.damping)?;
        k.non_negative("shape_damping", self.shape_damping)?;
        if let Some(c) = self.contact_damping {
            k.non_negative("contact_damping", c)?;
        }
        k.non_negative("friction", self.friction)?;
        k.non_negative("axial_damping", self.axial_damping)?;
        k.finite("current", &[self.current])?;
        k.finite("center", &self.center)?;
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
        let exclusion = self.exclusion;
        let name = self.name.clone().unwrap_or_else(|| format!("coil{i}"));
        let mut header_a = None;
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
                let m = mesh::read_mesh(&p)?;
                if let Some(text) = m.header.get("wire_radius_m") {
                    let a = text
                        .trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|a| a.is_finite() && *a > 0.0);
                    let Some(a) = a else {
                        return Err(scen_err(
                            &p,
                            format!(
                                "header `wire_radius_m: {text}` is not a positive number of \
                                 metres"
                            ),
                        ));
                    };
                    header_a = Some(a);
                }
                limits::check_memory("a coil", m.nodes.len(), limits::COIL_BYTES_PER_NODE)
                    .map_err(|e| scen_err(&p, limit_reason(e)))?;
                m.nodes
            }
            (shape, None) => {
                let shape = shape.unwrap_or_default();
                if self.nodes < 3 {
                    return Err(bad(
                        "nodes",
                        format!("a coil needs at least 3 nodes, got {}", self.nodes),
                    ));
                }
                // its memory estimated before the shape is built (a typo of a few zeros)
                limits::check_memory("a coil", self.nodes, limits::COIL_BYTES_PER_NODE)
                    .map_err(|e| bad("nodes", limit_reason(e)))?;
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
        // one rule: the scenario's `wire_radius`, else the mesh header's, else the default
        let a = self
            .wire_radius
            .or(header_a)
            .unwrap_or(crate::scenario::DEFAULT_WIRE_RADIUS_M);
        wire_fits(&geometry, a).map_err(|why| match (self.wire_radius, &self.mesh) {
            (None, Some(m)) if header_a.is_some() => {
                scen_err(m, format!("header `wire_radius_m`: {why}"))
            }
            _ => bad("wire_radius", why),
        })?;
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
        let perimeter = geometry.perimeter();
        Ok(Coil {
            name,
            geometry,
            current_eff_a: self.current * self.turns,
            wire_radius_m: a,
            exclusion,
            quadrature: self.quadrature,
            center: c,
            spec: {
                let mut spec = self.clone();
                if let (Some(sec), Some(tape)) = (section, &self.tape) {
                    spec.bending_stiffness = sec.ei_in;
                    if self.rod {
                        spec.bending_stiffness_out = Some(sec.ei_out);
                        spec.torsional_stiffness = Some(sec.gj);
                    }
                    spec.cross_section = sec.area;
                    spec.youngs_modulus = tape.modulus;
                    if let Some(rho) = tape.density {
                        spec.linear_density = rho * sec.area;
                    }
                }
                if self.mesh.is_some() {
                    // a mesh's deployed radius is its perimeter / 2π (`radius` is refused with it)
                    spec.radius = perimeter / (2.0 * std::f64::consts::PI);
                }
                spec
            },
        })
    }
}

/// The winding pack's section from coil `i`'s tape of `turns` tapes, its values checked.
fn tape_section(path: &Path, i: usize, tape: &TapeSpec, turns: f64) -> Result<Section> {
    let k = Keys::new(path, format!("coil[{i}].tape"));
    for (key, v) in [
        ("width", tape.width),
        ("thickness", tape.thickness),
        ("modulus", tape.modulus),
    ] {
        k.positive(key, v)?;
    }
    if let Some(rho) = tape.density {
        k.positive("density", rho)?;
    }
    if !(tape.poisson.is_finite() && tape.poisson > -1.0 && tape.poisson <= 0.5) {
        return Err(k.err(
            "poisson",
            format!(
                "must lie in (-1, 0.5] for a stable isotropic solid, got {}",
                tape.poisson
            ),
        ));
    }
    if tape.thickness > tape.width {
        return Err(k.err(
            "thickness",
            format!(
                "{} m is more than the width {} m: a tape is wound on its flat side (swap them)",
                tape.thickness, tape.width
            ),
        ));
    }
    Ok(Tape {
        width: tape.width,
        thickness: tape.thickness,
        modulus: tape.modulus,
        poisson: tape.poisson,
        bonded: tape.bonded,
    }
    .section(turns))
}

/// The reason of a limit's refusal ([`limits::check_memory`]), to be named by its key.
fn limit_reason(e: HoopError) -> String {
    match e {
        HoopError::Parameter { key, reason } if key == "nodes" => reason,
        HoopError::Parameter { key, reason } => format!("{key}: {reason}"),
        other => other.to_string(),
    }
}

/// A wire of radius `a` (m) fits the centre-line `g` when every bend's radius of curvature
/// (the circle through each node and its neighbours) exceeds `a`: a tighter bend makes the
/// wire overlap itself, and a closed loop then has a perimeter above `2πa` (its total
/// curvature is at least 2π), so the self-force's and the clearance's excluded arcs (`πa`)
/// never cover the coil. `Err` says where and by how much.
fn wire_fits(g: &Polyline, a: f64) -> std::result::Result<(), String> {
    let kappa = g.curvature().kappa;
    let (at, k) = kappa
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &k)| if k > b.1 { (i, k) } else { b });
    if k * a >= 1.0 {
        return Err(format!(
            "{a} m does not fit the coil: its tightest bend (at node {at}) has radius of \
             curvature {:.4e} m, and a wire of radius a must bend at a radius above a (the \
             coil's perimeter is {:.4e} m)",
            1.0 / k,
            g.perimeter()
        ));
    }
    Ok(())
}

/// No two coils closer than twice the larger wire radius (segment to segment, so coils that
/// cross between nodes are seen): what every mode and `hoop force` check at the start.
pub fn check_coil_clearance(coils: &[Coil], path: &Path) -> Result<()> {
    for i in 0..coils.len() {
        for j in i + 1..coils.len() {
            let (ci, cj) = (&coils[i], &coils[j]);
            let two_a = 2.0 * ci.wire_radius_m.max(cj.wire_radius_m);
            // bounding boxes more than 2a apart: no pair can be closer
            let bbox = |c: &Coil| {
                let n = c.geometry.nodes();
                let lo = n.iter().fold(Vec3::repeat(f64::INFINITY), |m, p| m.inf(p));
                let hi = n
                    .iter()
                    .fold(Vec3::repeat(f64::NEG_INFINITY), |m, p| m.sup(p));
                (lo, hi)
            };
            let ((lo_i, hi_i), (lo_j, hi_j)) = (bbox(ci), bbox(cj));
            if (0..3).any(|k| lo_i[k] > hi_j[k] + two_a || lo_j[k] > hi_i[k] + two_a) {
                continue;
            }
            let loops = [ci.geometry.nodes(), cj.geometry.nodes()];
            if let Some(c) = crate::geometry::loops_clearance(&loops) {
                if c.distance_m < two_a {
                    return Err(scen_err(
                        path,
                        format!(
                            "`coil[{i}]` and `coil[{j}]` are {:.3e} m apart (segments {} and {}), \
                             closer than 2a = {two_a:.3e} m: the coils would cross or overlap",
                            c.distance_m, c.segments.0, c.segments.1
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// A built-in shape in the coil frame, with perimeter `2π radius` (a circle of that radius);
/// the folds keep `gap_m` (m) between layers ([`CoilSpec::fold_gap`]). A gap too large for the
/// fold is a [`HoopError::Parameter`] with key `fold_gap`.
pub fn builtin_shape(shape: Shape, radius: f64, nodes: usize, gap_m: f64) -> Result<Vec<Vec3>> {
    let len = 2.0 * std::f64::consts::PI * radius;
    let shape_result = match shape {
        Shape::Circle => folds::circle(radius, nodes),
        Shape::HalfFold => folds::half_fold(len, gap_m, nodes),
        Shape::Accordion3 => folds::accordion_fold(len, 3, gap_m, nodes),
        Shape::Accordion5 => folds::accordion_fold(len, 5, gap_m, nodes),
        Shape::Peanut => folds::peanut(len, nodes, 0.35),
        Shape::Asymmetric => folds::asymmetric(len, nodes),
        Shape::PopUpTent => folds::pop_up_tent(len, 3, gap_m, nodes),
    };
    shape_result.map_err(|e| match e {
        HoopError::Parameter { key, reason } if key == "gap_m" => {
            HoopError::param("fold_gap", format!("{reason} (shape `{}`)", shape.name()))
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
/// A built Expand problem.
pub struct ExpandProblem {
    /// The model.
    pub model: ExpandModel,
    /// Initial node positions (m).
    pub x0: Vec<Vec3>,
    /// The rigid coils' state at t = 0 (empty without rigid coils).
    pub rigid0: RigidState,
    /// Solver settings.
    pub solver: Solver,
    /// Cross-section for the stress diagnostic (m²).
    pub cross_section: f64,
}

impl ExpandProblem {
    /// The model's state at t = 0.
    pub fn initial_state(&self) -> Result<crate::system::flexible::State> {
        self.model.initial_state(&self.x0, &self.rigid0)
    }

    /// Hold `coil` in place beside the flexible coil: a fixed rigid body, whose field acts on
    /// the flexible coil and whose mutual energy is in the energy balance.
    pub fn add_fixed_coil(&mut self, coil: &Coil) -> Result<()> {
        let b = Body::new(
            &coil.name,
            coil.geometry.nodes(),
            coil.current_eff_a,
            coil.quadrature,
            coil.wire_radius_m,
            1.0,
            0.0,
            Joint::Fixed,
        )?;
        let zero = Vec3::zeros();
        self.rigid0
            .bodies
            .push(crate::system::rigid::BodyState::initial(
                &b, zero, zero, 0.0, 0.0,
            ));
        self.model.rigid.bodies.push(b);
        Ok(())
    }
}

/// Build the Expand problem of a scenario (`path` names it in messages).
pub fn build_expand(scen: &Scenario, path: &Path) -> Result<ExpandProblem> {
    let bad = |reason: String| HoopError::Scenario {
        path: path.to_path_buf(),
        reason,
    };
    if scen.mode != Mode::Expand {
        return Err(bad(format!(
            "`mode`: {:?} is a rigid-coil mode; build it with hoop::run_rigid",
            scen.mode
        )));
    }
    if scen.coil.is_empty() {
        return Err(bad(
            "`coil`: expand needs a [[coil]] (the flexible one)".into()
        ));
    }
    let solver = scen.solver.resolve(Mode::Expand, path)?;
    let summation = scen.summation(path)?;
    let controller = match &scen.controller {
        None => None,
        Some(spec) => {
            let k = Keys::new(path, "controller");
            if scen.coil.len() > 1 {
                return Err(k.err(
                    "law",
                    "in mode = \"expand\" a controller sets the flexible coil's current alone \
                     (no rigid coils beside it); prescribe their currents with \
                     `current_profile` instead",
                ));
            }
            if scen.current_mode == crate::magnetics::laws::CurrentMode::Persistent {
                return Err(k.err(
                    "law",
                    "a controller sets the current: it needs current_mode = \"constant\"",
                ));
            }
            if scen.coil[0].current_profile.is_some() || scen.coil[0].current_ramp_s.is_some() {
                let which = if scen.coil[0].current_ramp_s.is_some() {
                    "current_ramp_s"
                } else {
                    "current_profile"
                };
                return Err(Keys::new(path, "coil[0]").err(
                    which,
                    "this coil's current is set by the [controller]; remove the profile",
                ));
            }
            Some(
                build_controller(scen, spec, scen.coil.len(), &solver, path)?
                    .scaled(scen.coil[0].turns),
            )
        }
    };
    let mut profile = None;
    for (i, c) in scen.coil.iter().enumerate() {
        let Some(p) = current_profile(c, i, path)? else {
            continue;
        };
        let key = if c.current_ramp_s.is_some() {
            "current_ramp_s"
        } else {
            "current_profile"
        };
        let k = Keys::new(path, format!("coil[{i}]"));
        if scen.current_mode == crate::magnetics::laws::CurrentMode::Persistent {
            return Err(k.err(
                key,
                "a prescribed current needs current_mode = \"constant\" (a persistent loop \
                 holds its flux, not its current)",
            ));
        }
        if i == 0 {
            profile = Some(p.scaled(c.turns));
        }
    }
    let flexible = |nodes: usize| {
        limits::check_memory("an Expand run", nodes, limits::EXPAND_BYTES_PER_NODE)
            .map_err(|e| bad(format!("`coil[0].nodes`: {}", limit_reason(e))))
    };
    // the flexible coil's estimate before anything is built, a mesh's once it is read
    if scen.coil[0].mesh.is_none() {
        flexible(scen.coil[0].nodes)?;
    }
    let coils = scen.build_coils(path)?;
    let c = &coils[0];
    flexible(c.geometry.len())?;
    if scen.hinge.is_some() {
        return Err(bad(
            "`hinge`: hinged panels are not available in mode = \"expand\" (use mode = \
             \"unfold\")"
                .into(),
        ));
    }
    // coils after the first are rigid: they move with it (`motion = "free"` or `"axial"`) or
    // are held
    let (mut bodies, mut velocity, mut omega) = (Vec::new(), Vec::new(), Vec::new());
    for (i, ci) in coils.iter().enumerate().skip(1) {
        let joint = joint_of(ci.spec.motion, ci.spec.normal);
        let (b, v0, w0) = rigid_body(i, ci, joint, path)?;
        velocity.push(v0);
        omega.push(w0);
        bodies.push(b);
    }
    let perimeter: f64 = c.geometry.segment_lengths().iter().sum();
    let radius = perimeter / (2.0 * std::f64::consts::PI);
    // `[tethers]` join consecutive rigid coils (coil 1 to 2, 2 to 3, ...), as in Separate; a
    // tether on the flexible coil is not modelled
    let tethers = if scen.tethers.is_some() {
        if bodies.len() < 2 {
            return Err(bad(
                "`tethers`: in mode = \"expand\" tethers join rigid coils (coil 1 to 2, ...); \
                 this scenario has fewer than two, and a tether on the flexible coil is not \
                 modelled"
                    .into(),
            ));
        }
        let pairs: Vec<(usize, usize)> = (0..bodies.len() - 1).map(|k| (k, k + 1)).collect();
        crate::scenario::build::chain_tethers(scen, &coils[1..], &bodies, &pairs, path)?
    } else {
        Vec::new()
    };
    let rigid = crate::system::rigid::RigidSystem {
        bodies,
        attachments: tethers.into_iter().map(Attachment::Tether).collect(),
        law: crate::magnetics::laws::ForceLaw::BiotSavart,
        length_scale_m: radius,
        tolerance: solver.tolerance,
        dt_max: solver.dt_max,
        summation,
        // the rigid coils' prescribed currents (per turn, with their turns)
        drive: Drive {
            profiles: scen.coil[1..]
                .iter()
                .enumerate()
                .map(|(i, c)| current_profile(c, i + 1, path))
                .collect::<Result<Vec<_>>>()?,
            turns: scen.coil[1..].iter().map(|c| c.turns).collect(),
            self_inductance_h: Vec::new(),
            controller: None,
        },
    };
    let rigid0 = rigid.initial_state(&velocity, &omega, &[], &[])?;
    if !rigid.bodies.is_empty() {
        let (d, i, j) = crate::system::coupling::clearance(c.geometry.nodes(), &rigid, &rigid0);
        let two_a = 2.0 * c.wire_radius_m.max(rigid.bodies[j - 1].wire_radius_m);
        if d < two_a {
            return Err(bad(format!(
                "`coil[{i}]` and `coil[{j}]` are {d:.3e} m apart at the start, closer than \
                 2a = {two_a:.3e} m"
            )));
        }
    }
    if !rigid.bodies.is_empty()
        && scen.current_mode == crate::magnetics::laws::CurrentMode::Persistent
    {
        return Err(bad(
            "`current_mode`: persistent current with more than one coil is not supported in \
             expand (the mutual inductances would couple the fluxes); use \"constant\""
                .into(),
        ));
    }
    let s = &c.spec;
    let x0 = c.geometry.nodes().to_vec();
    let n = x0.len();
    let rest = c.geometry.segment_lengths();
    let rho = s.linear_density + s.payload_density;
    let mass: Vec<f64> = (0..n)
        .map(|i| rho * 0.5 * (rest[(i + n - 1) % n] + rest[i]))
        .collect();
    let ea = s.youngs_modulus * s.cross_section;
    let compliance = rest
        .iter()
        .map(|l| if s.inextensible { 0.0 } else { l / ea })
        .collect();
    // natural turning angle at node i: ℓ̄_i / R_n (sums to 2π for R_n = L/2π)
    // the rod carries its natural curvature in the material frame
    let rod = s.rod.then(|| Rod {
        ei_out: s.bending_stiffness_out.unwrap_or(s.bending_stiffness),
        gj: s
            .torsional_stiffness
            .unwrap_or(2.0 * s.bending_stiffness / (1.0 + ROD_POISSON)),
        natural: s
            .natural_radius
            .map(|rn| Rod::natural_curvature(&rest, rn))
            .unwrap_or_default(),
        total_twist: 2.0 * std::f64::consts::PI * f64::from(s.twist_turns),
        twist_viscosity: s.twist_viscosity,
    });
    let rest_turn = match s.natural_radius.filter(|_| !s.rod) {
        Some(rn) => (0..n)
            .map(|i| 0.5 * (rest[(i + n - 1) % n] + rest[i]) / rn)
            .collect(),
        None => Vec::new(),
    };
    let mut magnetic = SelfForceParams::new(c.current_eff_a, c.wire_radius_m);
    magnetic.exclusion = c.exclusion;
    magnetic.order = c.quadrature;
    // a prescribed current's peak sets the barrier's scale
    let i = match (&profile, &controller) {
        (Some(p), _) => p.peak(),
        (None, Some(k)) => k.max_current_a,
        (None, None) => c.current_eff_a,
    };
    let model = ExpandModel {
        mech: Mechanics {
            rest,
            mass,
            compliance,
            ei: s.bending_stiffness,
            rest_turn,
            damping: s.damping,
            shape_damping: s.shape_damping,
            kv_time: if s.inextensible {
                0.0
            } else {
                s.axial_damping / ea
            },
            wire_radius: c.wire_radius_m,
            // barrier scale: 1e4 × the magnetic force scale μ0 I²/4π (N), or the bending force
            // scale EI/R² of the deployed circle where that is larger (a coil with little or no
            // current is a mechanical problem; without, its barrier vanished)
            contact_scale: 1e4
                * (MU0 / (4.0 * std::f64::consts::PI) * i * i)
                    .max(s.bending_stiffness / (radius * radius)),
            contact_damping: s
                .contact_damping
                .unwrap_or_else(|| default_contact_damping(rho, i, radius, c.wire_radius_m)),
            friction: s.friction,
            rod,
        },
        magnetic,
        self_force: scen.self_force,
        summation,
        mode: scen.current_mode,
        profile,
        controller,
        radius,
        tolerance: solver.tolerance,
        energy_tolerance: solver.energy_tolerance,
        dt_max: solver.dt_max,
        rigid,
    };
    Ok(ExpandProblem {
        model,
        x0,
        rigid0,
        solver,
        cross_section: s.cross_section,
    })
}
/// The default normal damping of contact `c_n = 4 √(ρ_l T)/a` (N s/m²), `ρ_l` the mass per
/// length (kg/m), `T = μ0 I²/4π (ln(8R/a) − 3/4)` the hoop tension (N) of the deployed ring of
/// radius `R` at the total current `I` (A), `a` the wire radius (m). The damping's impulse
/// over the barrier's depth, `c_n a/2` per length, then stops a closing speed of
/// `2 √(T/ρ_l)`: twice the speed of the ring's transverse waves, the speed the magnetic force
/// gives the wire (the 10 m pop-up tent's turns close at 16 m/s, `√(T/ρ_l)` = 15 m/s there).
/// Zero without current.
pub fn default_contact_damping(
    rho_l: f64,
    current_a: f64,
    radius_m: f64,
    wire_radius_m: f64,
) -> f64 {
    let t = crate::magnetics::exact::ring_hoop_tension(radius_m, wire_radius_m, current_a);
    4.0 * (rho_l * t.max(0.0)).sqrt() / wire_radius_m
}

/// The current profile of coil `i` (A per turn in time): `current_profile`, the ramp
/// `current_ramp_s` to `current`, or none (constant `current`); every value checked, errors
/// naming the key.
pub fn current_profile(c: &CoilSpec, i: usize, path: &Path) -> Result<Option<CurrentProfile>> {
    let k = Keys::new(path, format!("coil[{i}]"));
    match (&c.current_profile, c.current_ramp_s) {
        (Some(_), Some(_)) => Err(k.err(
            "current_ramp_s",
            "give either `current_profile` or `current_ramp_s`, not both",
        )),
        (None, None) => Ok(None),
        (None, Some(r)) => {
            k.non_negative("current_ramp_s", r)?;
            Ok((r > 0.0).then_some(CurrentProfile::Ramp {
                ramp_s: r,
                current_a: c.current,
            }))
        }
        (Some(points), None) => {
            if points.is_empty() {
                return Err(k.err(
                    "current_profile",
                    "an empty table: give at least one point [t_s, I_A]",
                ));
            }
            for (n, p) in points.iter().enumerate() {
                if p.len() != 2 {
                    return Err(k.err(
                        "current_profile",
                        format!(
                            "point {n} is {p:?}: each point is a pair [t_s, I_A] (time in s, \
                             current per turn in A)"
                        ),
                    ));
                }
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return Err(k.err(
                        "current_profile",
                        format!("point {n} is {p:?}: times and currents must be finite"),
                    ));
                }
                if n > 0 && p[0] <= points[n - 1][0] {
                    return Err(k.err(
                        "current_profile",
                        format!(
                            "times must be strictly increasing: point {n} at t = {} s follows \
                             t = {} s",
                            p[0],
                            points[n - 1][0]
                        ),
                    ));
                }
            }
            Ok(Some(CurrentProfile::Table {
                t: points.iter().map(|p| p[0]).collect(),
                i: points.iter().map(|p| p[1]).collect(),
            }))
        }
    }
}

/// The most controller samples a run may take (a typo in `sample_rate_hz` would otherwise
/// plan billions of steps).
const MAX_SAMPLES: f64 = 1e7;

/// Poisson's ratio of the default torsional stiffness of the rod (`GJ = 2 EI/(1 + ν)`).
const ROD_POISSON: f64 = 0.3;

/// The currents of a rigid problem in time: each coil's profile and the `[controller]`,
/// checked (errors name the key).
fn build_drive(scen: &Scenario, coils: &[Coil], solver: &Solver, path: &Path) -> Result<Drive> {
    let mut profiles = scen
        .coil
        .iter()
        .enumerate()
        .map(|(i, c)| current_profile(c, i, path))
        .collect::<Result<Vec<_>>>()?;
    let turns = scen.coil.iter().map(|c| c.turns).collect();
    let controller = match &scen.controller {
        None => None,
        Some(spec) => Some(build_controller(scen, spec, coils.len(), solver, path)?),
    };
    if let Some(c) = &controller {
        if profiles[c.coil].is_some() {
            let which = if scen.coil[c.coil].current_ramp_s.is_some() {
                "current_ramp_s"
            } else {
                "current_profile"
            };
            return Err(Keys::new(path, format!("coil[{}]", c.coil)).err(
                which,
                "this coil's current is set by the [controller]; remove the profile (or \
                             control another coil)",
            ));
        }
        profiles[c.coil] = None;
    }
    Ok(Drive {
        profiles,
        turns,
        self_inductance_h: Vec::new(),
        controller,
    })
}

/// The `[controller]` of a rigid scenario, checked: the law and its keys (a key the law does
/// not use is refused), the controlled coil, the sample rate, the current and slew limits.
fn build_controller(
    scen: &Scenario,
    spec: &super::ControllerSpec,
    n_coils: usize,
    solver: &Solver,
    path: &Path,
) -> Result<Controller> {
    let k = Keys::new(path, "controller");
    let measure = match scen.mode {
        Mode::Separate | Mode::Free => Measure::Separation,
        Mode::Unfold => Measure::HingeAngle,
        Mode::Expand => Measure::Opening,
    };
    let Some(law) = spec.law else {
        return Err(k.err("law", "required: \"seed\" or \"pd\""));
    };
    // the second coil of a rigid pair, Expand's flexible coil
    let coil = spec
        .coil
        .unwrap_or(if measure == Measure::Opening { 0 } else { 1 });
    if measure == Measure::Opening && coil != 0 {
        return Err(k.err(
            "coil",
            "in mode = \"expand\" the controller sets the flexible coil's current (coil 0)",
        ));
    }
    if coil >= n_coils {
        return Err(k.err(
            "coil",
            format!("coil {coil} does not exist: the scenario has {n_coils} [[coil]]"),
        ));
    }
    let rate = spec.sample_rate_hz.unwrap_or(10.0);
    k.positive("sample_rate_hz", rate)?;
    if rate * solver.t_end > MAX_SAMPLES {
        return Err(k.err(
            "sample_rate_hz",
            format!(
                "{rate} Hz over t_end = {} s is {:.3e} samples, more than {MAX_SAMPLES:.0e}",
                solver.t_end,
                rate * solver.t_end
            ),
        ));
    }
    let unused = |key: &str, given: bool| -> Result<()> {
        if given {
            let name = match law {
                ControlLawName::Seed => "seed",
                ControlLawName::Pd => "pd",
            };
            Err(k.err(key, format!("not used by law = \"{name}\"; remove it")))
        } else {
            Ok(())
        }
    };
    if let Some(t) = spec.target {
        k.finite("target", &[t])?;
    }
    let law = match law {
        ControlLawName::Seed => {
            unused("kp", spec.kp.is_some())?;
            unused("kd", spec.kd.is_some())?;
            if let Some(v) = spec.rate_limit {
                k.non_negative("rate_limit", v)?;
            }
            if spec.rate_limit.is_none() && spec.target.is_none() {
                return Err(k.err(
                    "rate_limit",
                    "the seed law brakes above a `rate_limit`, past a `target`, or both: give \
                             at least one",
                ));
            }
            if spec.overshoot_rate.is_some() && spec.target.is_none() {
                return Err(k.err(
                    "overshoot_rate",
                    "applies past the `target`, which is not given",
                ));
            }
            let overshoot_rate = spec.overshoot_rate.unwrap_or(0.0);
            k.non_negative("overshoot_rate", overshoot_rate)?;
            // a single coil's force goes as I²: reversing it pushes the same, so Expand
            // switches the current off
            let brake = spec.brake.unwrap_or(if measure == Measure::Opening {
                0.0
            } else {
                -1.0
            });
            if !(brake.is_finite() && (-1.0..1.0).contains(&brake)) {
                return Err(k.err(
                    "brake",
                    format!(
                        "must be in [-1, 1) (a fraction of the coil's current: -1 reversed, 0 \
                         off), got {brake}"
                    ),
                ));
            }
            ControlLaw::Seed {
                rate_limit: spec.rate_limit,
                target: spec.target,
                overshoot_rate,
                brake,
            }
        }
        ControlLawName::Pd => {
            unused("rate_limit", spec.rate_limit.is_some())?;
            unused("overshoot_rate", spec.overshoot_rate.is_some())?;
            unused("brake", spec.brake.is_some())?;
            let Some(target) = spec.target else {
                return Err(k.err(
                    "target",
                    format!(
                        "required by law = \"pd\": the equilibrium to reach ({})",
                        measure.unit()
                    ),
                ));
            };
            let (kp, kd) = (spec.kp.unwrap_or(0.0), spec.kd.unwrap_or(0.0));
            k.non_negative("kp", kp)?;
            k.non_negative("kd", kd)?;
            ControlLaw::Pd { target, kp, kd }
        }
    };
    let nominal = scen.coil[coil].current;
    let max_current = spec.max_current.unwrap_or(nominal.abs());
    k.positive("max_current", max_current)?;
    if nominal.abs() > max_current {
        return Err(k.err(
            "max_current",
            format!(
                "{max_current} A is below the coil's current ({} A per turn, `coil[{coil}].current`)",
                nominal.abs()
            ),
        ));
    }
    if let Some(s) = spec.max_slew {
        k.positive("max_slew", s)?;
    }
    Ok(Controller {
        law,
        coil,
        sample_s: 1.0 / rate,
        nominal_a: nominal,
        max_current_a: max_current,
        max_slew_a_s: spec.max_slew,
        measure,
    })
}

/// A built rigid problem.
pub struct RigidProblem {
    /// The system.
    pub system: RigidSystem,
    /// Its initial state.
    pub state0: RigidState,
    /// Solver settings.
    pub solver: Solver,
    /// Mode.
    pub mode: Mode,
}

fn scen_err(path: &Path, reason: impl Into<String>) -> HoopError {
    HoopError::Scenario {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The joint of a rigid coil that moves by `motion`, its axis along `normal`.
fn joint_of(motion: Motion, normal: [f64; 3]) -> Joint {
    match motion {
        Motion::Free => Joint::Free,
        Motion::Axial => Joint::Slider {
            axis: Vec3::from(normal).normalize(),
        },
        Motion::Fixed => Joint::Fixed,
    }
}

/// Coil `i` of a scenario as a rigid body with `joint`: its mass ([`coil_mass`]), a checked
/// initial velocity (m/s) and angular velocity (rad/s), no extra hinge inertia.
pub fn rigid_body(i: usize, c: &Coil, joint: Joint, path: &Path) -> Result<(Body, Vec3, Vec3)> {
    let k = Keys::new(path, format!("coil[{i}]"));
    k.finite("initial_velocity", &c.spec.initial_velocity)?;
    k.finite("initial_angular_velocity", &c.spec.initial_angular_velocity)?;
    let m = coil_mass(c, i, path)?;
    let b = Body::new(
        &c.name,
        c.geometry.nodes(),
        c.current_eff_a,
        c.quadrature,
        c.wire_radius_m,
        m,
        0.0,
        joint,
    )?;
    Ok((
        b,
        c.spec.initial_velocity.into(),
        c.spec.initial_angular_velocity.into(),
    ))
}

/// Mass of a rigid coil (kg): `mass`, or `(linear_density + payload_density) × perimeter`.
fn coil_mass(c: &Coil, i: usize, path: &Path) -> Result<f64> {
    let s = &c.spec;
    let m = s
        .mass
        .unwrap_or((s.linear_density + s.payload_density) * c.geometry.perimeter());
    Keys::new(path, format!("coil[{i}]")).positive("mass", m)?;
    Ok(m)
}

fn check_tethers(t: &TetherSpec, path: &Path) -> Result<()> {
    let k = Keys::new(path, "tethers");
    if t.count == 0 {
        return Err(k.err("count", "must be at least 1"));
    }
    k.positive("length", t.length)?;
    k.non_negative("stiffness", t.stiffness)?;
    k.non_negative("damping", t.damping)?;
    if let Some(r) = t.attach_radius {
        k.non_negative("attach_radius", r)?;
    }
    Ok(())
}

fn check_hinge(h: &HingeSpec, path: &Path) -> Result<()> {
    let k = Keys::new(path, "hinge");
    k.positive("arm", h.arm)?;
    k.positive("panel_length", h.panel_length)?;
    k.non_negative("panel_mass", h.panel_mass)?;
    k.non_negative("stiffness", h.stiffness)?;
    k.non_negative("damping", h.damping)?;
    if !(h.initial_angle_deg.is_finite()
        && h.initial_angle_deg > 0.0
        && h.initial_angle_deg < 360.0)
    {
        return Err(k.err(
            "initial_angle_deg",
            format!("must be in (0, 360), got {}", h.initial_angle_deg),
        ));
    }
    k.finite("natural_angle_deg", &[h.natural_angle_deg])?;
    Ok(())
}

/// The `[tethers]` between coil pairs `(i, j)` (indices into `coils` and `bodies`, which
/// match): `count` tethers per pair at equal angles round the rims (seed §3.2.1), attached
/// relative to each body's reference point.
pub(crate) fn chain_tethers(
    scen: &Scenario,
    coils: &[crate::scenario::build::Coil],
    bodies: &[Body],
    pairs: &[(usize, usize)],
    path: &Path,
) -> Result<Vec<Tether>> {
    let t = scen.tethers.clone().unwrap_or_default();
    check_tethers(&t, path)?;
    let model = t.damping_model;
    let mut out = Vec::new();
    for &(i, j) in pairs {
        let (ca, cb) = (&coils[i], &coils[j]);
        let ra = crate::scenario::build::rotation_z_to(Vec3::from(ca.spec.normal));
        let rb = crate::scenario::build::rotation_z_to(Vec3::from(cb.spec.normal));
        for k in 0..t.count {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / t.count as f64;
            let rim = |c: &crate::scenario::build::Coil| {
                let r = t.attach_radius.unwrap_or(c.spec.radius);
                Vec3::new(r * phi.cos(), r * phi.sin(), 0.0)
            };
            out.push(Tether {
                a: i,
                b: j,
                pa: ca.center + ra * rim(ca) - bodies[i].rho0,
                pb: cb.center + rb * rim(cb) - bodies[j].rho0,
                length_m: t.length,
                stiffness_n_m: t.stiffness,
                damping_kg_s: t.damping,
                model,
            });
        }
    }
    Ok(out)
}

/// Unfold's two coils on hinged panels (seed §3.2.2): each coil in its panel's plane at
/// `hinge.arm` from the hinge (the y axis), the panels' inertia added about it, opening from
/// `initial_angle_deg` symmetrically or with panel 0 held (`start`); a torsion spring on the
/// angle between them and the hinge dampers. The bodies, their initial angles (rad) and the
/// attachments.
#[allow(clippy::type_complexity)]
fn hinged_panels(
    scen: &Scenario,
    coils: &[Coil],
    path: &Path,
) -> Result<(Vec<Body>, Vec<f64>, Vec<Attachment>)> {
    let h = scen.hinge.clone().unwrap_or_default();
    check_hinge(&h, path)?;
    let axis = Vec3::new(0.0, -1.0, 0.0);
    let deg = std::f64::consts::PI / 180.0;
    let init = h.initial_angle_deg * deg;
    let asym = h.start == HingeStart::Asymmetric;
    let theta = if asym {
        vec![0.0, init]
    } else {
        vec![-0.5 * init, 0.5 * init]
    };
    let mut bodies = Vec::new();
    for (i, c) in coils.iter().enumerate() {
        let s = &c.spec;
        if s.center != [0.0; 3]
            || Vec3::from(s.normal).normalize() != Vec3::z()
            || s.motion != Motion::Free
        {
            return Err(scen_err(
                path,
                format!(
                    "`coil[{i}].center`/`normal`/`motion`: not used with mode = \"unfold\" \
                     (the hinge places each coil in its panel at `hinge.arm`); remove them"
                ),
            ));
        }
        let m = coil_mass(c, i, path)?;
        // reference pose (angle 0): panel along +x in the xy plane, coil centre at arm
        let nodes: Vec<Vec3> = c
            .geometry
            .nodes()
            .iter()
            .map(|p| p + Vec3::new(h.arm, 0.0, 0.0))
            .collect();
        let joint = if asym && i == 0 {
            Joint::Fixed
        } else {
            Joint::Hinge {
                pivot: Vec3::zeros(),
                axis,
            }
        };
        let extra = h.panel_mass * h.panel_length * h.panel_length / 3.0;
        bodies.push(Body::new(
            &c.name,
            &nodes,
            c.current_eff_a,
            c.quadrature,
            c.wire_radius_m,
            m,
            extra,
            joint,
        )?);
    }
    let mut attachments = vec![Attachment::Spring(HingeSpring {
        a: 0,
        b: 1,
        stiffness_n_m_rad: h.stiffness,
        natural_rad: h.natural_angle_deg * deg,
    })];
    let connected = h.damping_model == HingeDampingModel::Connected;
    for (i, b) in bodies.iter().enumerate() {
        if matches!(b.joint, Joint::Hinge { .. }) {
            attachments.push(Attachment::Damper(HingeDamper {
                body: i,
                other: connected.then_some(1 - i),
                damping: h.damping,
            }));
        }
    }
    Ok((bodies, theta, attachments))
}

/// Build the rigid problem of a scenario (`path` names it in messages).
pub fn build_rigid(scen: &Scenario, path: &Path) -> Result<RigidProblem> {
    let mode = scen.mode;
    if mode == Mode::Expand {
        return Err(scen_err(
            path,
            "`mode`: expand is a flexible coil (hoop::run)",
        ));
    }
    let solver = scen.solver.resolve(mode, path)?;
    if mode != Mode::Separate && scen.tethers.is_some() {
        return Err(scen_err(
            path,
            format!("`tethers`: only used with mode = \"separate\", not {mode:?}"),
        ));
    }
    if mode != Mode::Unfold && scen.hinge.is_some() {
        return Err(scen_err(
            path,
            format!("`hinge`: only used with mode = \"unfold\", not {mode:?}"),
        ));
    }
    let coils = scen.build_coils(path)?;
    let need = match mode {
        Mode::Unfold => Some(2),
        _ => None,
    };
    if let Some(k) = need {
        if coils.len() != k {
            return Err(scen_err(
                path,
                format!(
                    "`coil`: mode = \"unfold\" takes {k} [[coil]], found {}",
                    coils.len()
                ),
            ));
        }
    }
    if coils.len() < 2 {
        return Err(scen_err(
            path,
            format!(
                "`coil`: rigid modes need at least 2 [[coil]], found {}",
                coils.len()
            ),
        ));
    }
    let mut bodies = Vec::new();
    let mut attachments = Vec::new();
    let mut theta = vec![0.0; coils.len()];
    let mut velocity = vec![Vec3::zeros(); coils.len()];
    let mut omega = vec![Vec3::zeros(); coils.len()];
    let radius = coils[0].spec.radius;
    match mode {
        Mode::Separate | Mode::Free => {
            for (i, c) in coils.iter().enumerate() {
                let joint = joint_of(c.spec.motion, c.spec.normal);
                let (b, v, w) = rigid_body(i, c, joint, path)?;
                velocity[i] = v;
                omega[i] = w;
                bodies.push(b);
            }
            if mode == Mode::Separate {
                let pairs: Vec<(usize, usize)> = (0..coils.len() - 1).map(|i| (i, i + 1)).collect();
                attachments = chain_tethers(scen, &coils, &bodies, &pairs, path)?
                    .into_iter()
                    .map(Attachment::Tether)
                    .collect();
            }
        }
        Mode::Unfold => {
            let panels = hinged_panels(scen, &coils, path)?;
            (bodies, theta) = (panels.0, panels.1);
            attachments = panels.2;
        }
        Mode::Expand => unreachable!("checked above"),
    }
    let summation = scen.summation(path)?;
    let mut drive = build_drive(scen, &coils, &solver, path)?;
    // the self-inductance per turn² of each coil (the regularised polygon inductance of
    // Expand), for the field energy ½ L (nI)² in the supply's books
    drive.self_inductance_h = coils
        .iter()
        .map(|c| {
            crate::magnetics::consistent::inductance_gradient_with(
                c.geometry.nodes(),
                c.wire_radius_m,
                &summation,
            )
            .0
        })
        .collect();
    let system = RigidSystem {
        bodies,
        attachments,
        law: scen.force_law,
        length_scale_m: radius,
        tolerance: solver.tolerance,
        dt_max: solver.dt_max,
        summation,
        drive,
    };
    let rates = vec![0.0; coils.len()];
    let state0 = system.initial_state(&velocity, &omega, &theta, &rates)?;
    if let Some((d, two_a)) = system.closest_approach(&state0) {
        if d < two_a {
            return Err(scen_err(
                path,
                format!(
                    "coils overlap at the start: {d:.3e} m apart, less than 2a = {two_a:.3e} m"
                ),
            ));
        }
    }
    Ok(RigidProblem {
        system,
        state0,
        solver,
        mode,
    })
}

/// The scenario's coils placed where the run starts them: as built, except that in Unfold the
/// hinge places each coil in its panel (for `hoop force`).
pub fn placed_coils(scen: &Scenario, path: &Path) -> Result<Vec<crate::scenario::build::Coil>> {
    let mut coils = scen.build_coils(path)?;
    if scen.mode == Mode::Unfold {
        let prob = build_rigid(scen, path)?;
        let poses = prob.system.poses(&prob.state0);
        for (i, c) in coils.iter_mut().enumerate() {
            let nodes = prob.system.nodes(i, &poses[i]);
            c.center = prob.system.centroid(i, &poses[i]);
            c.geometry = crate::geometry::Polyline::new_named(nodes, &c.name)?;
        }
    }
    check_coil_clearance(&coils, path)?;
    Ok(coils)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::CoilSpec;

    /// Largest angle (rad) between consecutive segments of the closed loop `x`.
    fn largest_turn(x: &[Vec3]) -> f64 {
        let n = x.len();
        (0..n)
            .map(|i| {
                crate::geometry::turning_angle(
                    &(x[i] - x[(i + n - 1) % n]),
                    &(x[(i + 1) % n] - x[i]),
                )
            })
            .fold(0.0, f64::max)
    }

    fn fold(shape: Shape, nodes: usize, fold_gap: Option<f64>) -> Result<Vec<Coil>> {
        let s = Scenario {
            coil: vec![CoilSpec {
                shape: Some(shape),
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
            crate::hts::HTS_MIN_BEND_DIAMETER_M
        );
        assert_eq!(folds::DEFAULT_FOLD_GAP_M, 0.0254);
        assert_eq!(CoilSpec::default().fold_gap, None);
    }

    #[test]
    fn every_fold_builds_with_the_default_gap_at_every_resolution() {
        // the scenario's own checks included: no two non-adjacent segments closer than 2a
        for shape in [
            Shape::HalfFold,
            Shape::Accordion3,
            Shape::Accordion5,
            Shape::PopUpTent,
        ] {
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
        let c = fold(Shape::HalfFold, n, None).unwrap();
        let turn = largest_turn(c[0].geometry.nodes());
        assert!(
            turn < bound,
            "{:.1}° >= {:.1}°",
            turn.to_degrees(),
            bound.to_degrees()
        );
        let old = fold(Shape::HalfFold, n, Some(0.01)).unwrap();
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
    fn fold_gap_is_checked_and_named() {
        for (gap, needle) in [
            (0.0, "positive finite"),
            (-0.01, "positive finite"),
            (f64::NAN, "positive finite"),
            (0.3, "too large"),
        ] {
            let e = fold(Shape::HalfFold, 64, Some(gap))
                .unwrap_err()
                .to_string();
            assert!(e.contains("coil[0].fold_gap") && e.contains(needle), "{e}");
        }
        // the pop-up tent needs a loop radius of 6 gaps: R/3 >= 6 g, g <= 27.8 mm at R = 0.5 m
        let e = fold(Shape::PopUpTent, 64, Some(0.03))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("coil[0].fold_gap") && e.contains("too large"),
            "{e}"
        );
        assert!(fold(Shape::PopUpTent, 64, Some(0.027)).is_ok());
        // a gap too large only by default says so
        let s = Scenario {
            coil: vec![CoilSpec {
                shape: Some(Shape::Accordion5),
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
        assert!(fold(Shape::Peanut, 64, Some(0.3)).is_ok());
    }

    #[test]
    fn a_tape_derives_the_section_and_refuses_the_keys_it_derives() {
        let p = Path::new("<test>");
        let tape = "[coil.tape]\nwidth = 4e-3\nthickness = 1e-4\nmodulus = 1.5e11\n";
        let coil = |extra: &str, tape_extra: &str| {
            format!("[[coil]]\nshape = \"circle\"\nnodes = 32\n{extra}{tape}{tape_extra}")
        };
        // 90 tapes of 4 mm × 0.1 mm at 150 GPa (8900 kg/m³): EI₁ = 90 E w t³/12, EI₂ 1600
        // times that, GJ = 90 G w t³/3 (1 − 0.630 t/w), A = 90 w t
        let s = Scenario::from_toml(&coil("rod = true\n", "density = 8900.0\n"), p).unwrap();
        let c = &s.build_coils(p).unwrap()[0].spec;
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(c.bending_stiffness, 90.0 * 5e-5) < 1e-12);
        assert!(rel(c.bending_stiffness_out.unwrap(), 7.2) < 1e-12);
        let gj = 90.0 * 1.5e11 / 2.6 * 4e-3 * 1e-12 / 3.0 * (1.0 - 0.630_25 * 0.025);
        assert!(rel(c.torsional_stiffness.unwrap(), gj) < 1e-6);
        assert!(rel(c.cross_section, 3.6e-5) < 1e-12);
        assert_eq!(c.youngs_modulus, 1.5e11);
        assert!(rel(c.linear_density, 3.6e-5 * 8900.0) < 1e-12);
        // the string takes EI₁ and leaves the rod's keys unset
        let s = Scenario::from_toml(&coil("", ""), p).unwrap();
        let c = &s.build_coils(p).unwrap()[0].spec;
        assert!(rel(c.bending_stiffness, 90.0 * 5e-5) < 1e-12);
        assert_eq!(c.bending_stiffness_out, None);
        // a key it derives, written beside it, is refused with its line
        for key in crate::scenario::TAPE_DERIVES {
            let e = Scenario::from_toml(&coil(&format!("{key} = 1.0\n"), ""), p)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&format!("line 4: `coil[0].{key}`")) && e.contains("tape"),
                "{e}"
            );
        }
        let e = Scenario::from_toml(&coil("linear_density = 3.0\n", "density = 8900.0\n"), p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("coil[0].linear_density") && e.contains("density"),
            "{e}"
        );
        // ... and through --set
        let e = Scenario::from_toml_with(&coil("", ""), p, &["coil.cross_section=1e-5".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("coil[0].cross_section"), "{e}");
        // bad tapes
        for (extra, needle) in [
            ("poisson = 0.7\n", "coil[0].tape.poisson"),
            ("bonded = 1\n", "bonded"),
            ("pitch = 2.0\n", "pitch"),
            ("density = -1.0\n", "coil[0].tape.density"),
        ] {
            let e = Scenario::from_toml(&coil("", extra), p)
                .and_then(|s| s.build_coils(p).map(|_| ()))
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{extra}: {e}");
        }
        let swapped = coil("", "").replace("width = 4e-3", "width = 1e-5");
        let e = Scenario::from_toml(&swapped, p)
            .unwrap()
            .build_coils(p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("coil[0].tape.thickness") && e.contains("swap"),
            "{e}"
        );
        // written out and read back: the derived keys are not written beside the tape
        let s = Scenario::from_toml(&coil("rod = true\n", "density = 8900.0\n"), p).unwrap();
        let back = Scenario::from_toml(&s.to_toml().unwrap(), p).unwrap();
        assert_eq!(back.coil[0].tape, s.coil[0].tape);
        // a scenario built in code takes a tape by --set
        let text = Scenario::default().to_toml_given().unwrap();
        let s = Scenario::from_toml_with(
            &text,
            p,
            &[
                "coil.tape.width=4e-3".into(),
                "coil.tape.thickness=1e-4".into(),
                "coil.tape.modulus=1.5e11".into(),
            ],
        )
        .unwrap();
        assert!(s.coil[0].tape.is_some());
    }
}
