//! The seed's dimensionless groups (§4.2, Tables 7 and 8) of the rigid modes, and the
//! dimensional `--set` overrides that realise a chosen group value.
//!
//! Scales: length `R` = `coil[0].radius`, time `T` = 1 s (the seed's arbitrary choice). The
//! seed assumes equal coils; here `m` is the reduced-mass equivalent `2 m0 m1 / (m0 + m1)` of the
//! first two coils (equal to the coil mass when they are equal, so the relative coordinate obeys
//! the seed's equation exactly), and `I_hinge` the mean moment of inertia of the hinged panels
//! about the hinge (`I_hinge = m_coil (R²/2 + arm²) + panel_mass panel_length²/3`, as built from
//! the nodes by [`crate::scenario::build::build_rigid`]). `I_eff,i = current × turns` of coil `i`; the groups
//! use `|I_eff,0 I_eff,1|` (the sign only chooses repulsion or attraction).
//!
//! | group | definition | mode | realised by varying (one key) |
//! |---|---|---|---|
//! | `gamma` | `μ0 abs(I_eff,0 I_eff,1) T² / (4π m R)` | separate, free | `coil.current`: every coil × `sqrt(gamma / gamma_now)`, signs kept |
//! | `k*` | `k T² / m` (k per tether) | separate | `tethers.stiffness` = `k* m / T²` |
//! | `b*` | `b T / m` (b per tether) | separate | `tethers.damping` = `b* m / T` |
//! | `d*_start` | `d_start / R`, `d_start = ‖c1 − c0‖` | separate, free | `coil[1].center` = `c0 + d*_start R û` (û the present direction c0→c1, coil 0's normal if they coincide) |
//! | `L*_t` | `L_t / R` | separate | `tethers.length` = `L*_t R` |
//! | `xi` | `μ0 abs(I_eff,0 I_eff,1) T² R / (4π I_hinge)` | unfold | `coil.current`: every coil × `sqrt(xi / xi_now)`, signs kept |
//! | `kappa*` | `κ T² / I_hinge` | unfold | `hinge.stiffness` = `kappa* I_hinge / T²` |
//! | `beta*` | `β T / I_hinge` | unfold | `hinge.damping` = `beta* I_hinge / T` |
//! | `theta_init` | `θ_init` (rad) | unfold | `hinge.initial_angle_deg` = degrees of the value |
//! | `theta_0` | `θ_0` (rad) | unfold | `hinge.natural_angle_deg` = degrees of the value |
//!
//! Seed baselines (Table 8) and ours from the presets (10.2 kg coils, `I_hinge` = 1343.35 kg m²):
//! `gamma0` = 1.588 (1.5882), `k0*` = 0.010 (0.009804), `b0*` = 0.065 (0.06536), `xi0` = 0.003
//! (0.003015), `kappa0*` = 7.443e-4 (7.4441e-4), `beta0*` = 0.045 (0.04466).
//!
//! A group is realised on the scenario as it stands: the dimensional keys it depends on (masses,
//! radius, turns, the hinge geometry) must be set first.

use crate::error::{HoopError, Result};
use crate::scenario::{Mode, Scenario};
use crate::Vec3;
use std::fmt::Write as _;
use std::path::Path;

/// The characteristic time `T` (s) of the seed's scaling.
pub const T_SCALE_S: f64 = 1.0;

/// Groups of Separate mode, in table order.
pub const SEPARATE_GROUPS: [&str; 5] = ["gamma", "k*", "b*", "d*_start", "L*_t"];
/// Groups of free flight.
pub const FREE_GROUPS: [&str; 2] = ["gamma", "d*_start"];
/// Groups of Unfold mode.
pub const UNFOLD_GROUPS: [&str; 5] = ["xi", "kappa*", "beta*", "theta_init", "theta_0"];
/// Every group name (accepted as a sweep axis key).
pub const GROUP_NAMES: [&str; 10] = [
    "gamma",
    "k*",
    "b*",
    "d*_start",
    "L*_t",
    "xi",
    "kappa*",
    "beta*",
    "theta_init",
    "theta_0",
];

/// Whether `name` is a dimensionless group (rather than a scenario key).
pub fn is_group(name: &str) -> bool {
    GROUP_NAMES.contains(&name)
}

/// The dimensional key a group is realised by (the mapping table of the module doc).
pub fn varied_key(group: &str) -> Option<&'static str> {
    Some(match group {
        "gamma" | "xi" => "coil.current",
        "k*" => "tethers.stiffness",
        "b*" => "tethers.damping",
        "d*_start" => "coil[1].center",
        "L*_t" => "tethers.length",
        "kappa*" => "hinge.stiffness",
        "beta*" => "hinge.damping",
        "theta_init" => "hinge.initial_angle_deg",
        "theta_0" => "hinge.natural_angle_deg",
        _ => return None,
    })
}

/// The definition of a group, for tables.
pub fn definition(group: &str) -> &'static str {
    match group {
        "gamma" => "mu0 |Ieff0 Ieff1| T^2 / (4 pi m R)",
        "k*" => "k T^2 / m",
        "b*" => "b T / m",
        "d*_start" => "d_start / R",
        "L*_t" => "L_t / R",
        "xi" => "mu0 |Ieff0 Ieff1| T^2 R / (4 pi I_hinge)",
        "kappa*" => "kappa T^2 / I_hinge",
        "beta*" => "beta T / I_hinge",
        "theta_init" => "theta_init (rad)",
        "theta_0" => "theta_0 (rad)",
        _ => "",
    }
}

/// The groups of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Groups {
    /// The scenario's mode (which groups apply).
    pub mode: Mode,
    /// `(name, value)` in table order.
    pub values: Vec<(&'static str, f64)>,
}

impl Groups {
    /// The value of one group, if the mode has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| *n == name).map(|v| v.1)
    }
}

/// The dimensional quantities behind the groups (SI units).
#[derive(Debug, Clone)]
pub struct Dimensional {
    /// Mode.
    pub mode: Mode,
    /// Length scale R = `coil[0].radius` (m).
    pub radius_m: f64,
    /// Effective currents `current × turns` of coils 0 and 1 (A).
    pub i_eff_a: [f64; 2],
    /// Masses of coils 0 and 1 (kg).
    pub mass_kg: [f64; 2],
    /// Reduced-mass equivalent `2 m0 m1 / (m0 + m1)` (kg), separate/free.
    pub m_kg: f64,
    /// Centres of coils 0 and 1 (m).
    pub centers_m: [Vec3; 2],
    /// Tethers (separate): natural length (m), stiffness (N/m), damping (kg/s), count.
    pub tether: Option<(f64, f64, f64, usize)>,
    /// Hinge (unfold): I_hinge (kg m²), κ (N m/rad), β (N m s/rad), θ_init (deg), θ_0 (deg).
    pub hinge: Option<(f64, f64, f64, f64, f64)>,
}

fn scen_err(path: &Path, reason: impl Into<String>) -> HoopError {
    HoopError::Scenario {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The dimensional quantities of a rigid scenario (building it checks every value).
pub fn dimensional(scen: &Scenario, path: &Path) -> Result<Dimensional> {
    if scen.mode == Mode::Expand {
        return Err(scen_err(
            path,
            "`mode`: the dimensionless groups cover separate/unfold/free so far, not expand \
             (docs/trades.md derives the Expand groups)",
        ));
    }
    let prob = crate::scenario::build::build_rigid(scen, path)?;
    let bodies = &prob.system.bodies;
    let c = &scen.coil;
    let radius_m = c[0].radius;
    let i_eff_a = [c[0].current * c[0].turns, c[1].current * c[1].turns];
    let mass_kg = [bodies[0].mass_kg, bodies[1].mass_kg];
    let m_kg = 2.0 * mass_kg[0] * mass_kg[1] / (mass_kg[0] + mass_kg[1]);
    let centers_m = [Vec3::from(c[0].center), Vec3::from(c[1].center)];
    let tether = (scen.mode == Mode::Separate).then(|| {
        let t = scen.tethers.clone().unwrap_or_default();
        (t.length, t.stiffness, t.damping, t.count)
    });
    let hinge = if scen.mode == Mode::Unfold {
        let h = scen.hinge.clone().unwrap_or_default();
        let hinged: Vec<f64> = bodies
            .iter()
            .filter(|b| matches!(b.joint, crate::system::rigid::Joint::Hinge { .. }))
            .map(|b| b.inertia_hinge)
            .collect();
        let i_h = hinged.iter().sum::<f64>() / hinged.len().max(1) as f64;
        if !(i_h.is_finite() && i_h > 0.0) {
            return Err(scen_err(
                path,
                format!("`hinge`: the panels' moment of inertia must be positive, got {i_h}"),
            ));
        }
        Some((
            i_h,
            h.stiffness,
            h.damping,
            h.initial_angle_deg,
            h.natural_angle_deg,
        ))
    } else {
        None
    };
    Ok(Dimensional {
        mode: scen.mode,
        radius_m,
        i_eff_a,
        mass_kg,
        m_kg,
        centers_m,
        tether,
        hinge,
    })
}

/// `μ0 |I_eff,0 I_eff,1| / 4π` (N).
fn mag_scale(d: &Dimensional) -> f64 {
    crate::MU0 * (d.i_eff_a[0] * d.i_eff_a[1]).abs() / (4.0 * std::f64::consts::PI)
}

fn groups_of(d: &Dimensional) -> Groups {
    let t = T_SCALE_S;
    let r = d.radius_m;
    let mag = mag_scale(d);
    let d_start = (d.centers_m[1] - d.centers_m[0]).norm();
    let values = match d.mode {
        Mode::Separate => {
            let (lt, k, b, _) = d.tether.unwrap_or((f64::NAN, f64::NAN, f64::NAN, 0));
            vec![
                ("gamma", mag * t * t / (d.m_kg * r)),
                ("k*", k * t * t / d.m_kg),
                ("b*", b * t / d.m_kg),
                ("d*_start", d_start / r),
                ("L*_t", lt / r),
            ]
        }
        Mode::Free => vec![
            ("gamma", mag * t * t / (d.m_kg * r)),
            ("d*_start", d_start / r),
        ],
        Mode::Unfold => {
            let (ih, kappa, beta, init, nat) =
                d.hinge
                    .unwrap_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN));
            vec![
                ("xi", mag * t * t * r / ih),
                ("kappa*", kappa * t * t / ih),
                ("beta*", beta * t / ih),
                ("theta_init", init.to_radians()),
                ("theta_0", nat.to_radians()),
            ]
        }
        Mode::Expand => Vec::new(),
    };
    Groups {
        mode: d.mode,
        values,
    }
}

/// The dimensionless groups of a scenario (`path` names it in messages).
pub fn groups(scen: &Scenario, path: &Path) -> Result<Groups> {
    Ok(groups_of(&dimensional(scen, path)?))
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Expand => "expand",
        Mode::Separate => "separate",
        Mode::Unfold => "unfold",
        Mode::Free => "free",
    }
}

/// The `--set KEY=VALUE` strings that give the scenario the group value `value`, varying the
/// one dimensional key of the mapping table (module doc). Errors name the group.
pub fn to_sets(scen: &Scenario, path: &Path, group: &str, value: f64) -> Result<Vec<String>> {
    if !is_group(group) {
        return Err(HoopError::param(
            group,
            format!(
                "not a dimensionless group; expected one of {}",
                GROUP_NAMES.join(", ")
            ),
        ));
    }
    let d = dimensional(scen, path)?;
    let g = groups_of(&d);
    let Some(now) = g.get(group) else {
        let modes = match group {
            "gamma" | "d*_start" => "separate and free",
            "k*" | "b*" | "L*_t" => "separate",
            _ => "unfold",
        };
        return Err(HoopError::param(
            group,
            format!(
                "a group of mode {modes}, but the scenario's mode is {}",
                mode_name(d.mode)
            ),
        ));
    };
    if !value.is_finite() {
        return Err(HoopError::param(
            group,
            format!("must be finite, got {value}"),
        ));
    }
    let non_neg = |v: f64| -> Result<()> {
        if v < 0.0 {
            Err(HoopError::param(group, format!("must be >= 0, got {v}")))
        } else {
            Ok(())
        }
    };
    let pos = |v: f64| -> Result<()> {
        if v <= 0.0 {
            Err(HoopError::param(group, format!("must be > 0, got {v}")))
        } else {
            Ok(())
        }
    };
    let t = T_SCALE_S;
    let r = d.radius_m;
    let ih = d.hinge.map(|h| h.0).unwrap_or(f64::NAN);
    Ok(match group {
        "gamma" | "xi" => {
            non_neg(value)?;
            if now <= 0.0 {
                return Err(HoopError::param(
                    group,
                    "the scenario's current is zero: scaling it cannot reach another value; \
                     set coil.current first",
                ));
            }
            let s = (value / now).sqrt();
            scen.coil
                .iter()
                .enumerate()
                .map(|(i, c)| format!("coil[{i}].current={:?}", c.current * s))
                .collect()
        }
        "k*" => {
            non_neg(value)?;
            vec![format!("tethers.stiffness={:?}", value * d.m_kg / (t * t))]
        }
        "b*" => {
            non_neg(value)?;
            vec![format!("tethers.damping={:?}", value * d.m_kg / t)]
        }
        "L*_t" => {
            pos(value)?;
            vec![format!("tethers.length={:?}", value * r)]
        }
        "d*_start" => {
            pos(value)?;
            let [c0, c1] = d.centers_m;
            let dir = c1 - c0;
            let u = if dir.norm() > 0.0 {
                dir / dir.norm()
            } else {
                Vec3::from(scen.coil[0].normal).normalize()
            };
            let c = c0 + u * (value * r);
            vec![format!("coil[1].center=[{:?}, {:?}, {:?}]", c.x, c.y, c.z)]
        }
        "kappa*" => {
            non_neg(value)?;
            vec![format!("hinge.stiffness={:?}", value * ih / (t * t))]
        }
        "beta*" => {
            non_neg(value)?;
            vec![format!("hinge.damping={:?}", value * ih / t)]
        }
        "theta_init" => vec![format!("hinge.initial_angle_deg={:?}", value.to_degrees())],
        "theta_0" => vec![format!("hinge.natural_angle_deg={:?}", value.to_degrees())],
        _ => unreachable!("checked by is_group"),
    })
}

/// A text table of a scenario's dimensional quantities (with units) and its groups, with the
/// key each group is varied by (for `hoop params SCENARIO`).
pub fn params_table(scen: &Scenario, path: &Path) -> Result<String> {
    let d = dimensional(scen, path)?;
    let g = groups_of(&d);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: mode = {}, T = {T_SCALE_S} s, R = coil[0].radius",
        path.display(),
        mode_name(d.mode)
    );
    let _ = writeln!(s, "\ndimensional");
    let mut row = |name: &str, key: &str, v: f64, unit: &str| {
        let _ = writeln!(s, "  {name:<10} {key:<36} {v:>14.6e} {unit}");
    };
    row("R", "coil[0].radius", d.radius_m, "m");
    row(
        "I_eff,0",
        "coil[0].current x coil[0].turns",
        d.i_eff_a[0],
        "A",
    );
    row(
        "I_eff,1",
        "coil[1].current x coil[1].turns",
        d.i_eff_a[1],
        "A",
    );
    match d.mode {
        Mode::Separate | Mode::Free => {
            row("m0", "coil[0].mass", d.mass_kg[0], "kg");
            row("m1", "coil[1].mass", d.mass_kg[1], "kg");
            row("m", "2 m0 m1 / (m0 + m1)", d.m_kg, "kg");
            row(
                "d_start",
                "|coil[1].center - coil[0].center|",
                (d.centers_m[1] - d.centers_m[0]).norm(),
                "m",
            );
            if let Some((lt, k, b, n)) = d.tether {
                row("n", "tethers.count", n as f64, "");
                row("L_t", "tethers.length", lt, "m");
                row("k", "tethers.stiffness (each)", k, "N/m");
                row("b", "tethers.damping (each)", b, "kg/s");
            }
        }
        Mode::Unfold => {
            if let Some((ih, kappa, beta, init, nat)) = d.hinge {
                row("m_coil", "coil[1].mass", d.mass_kg[1], "kg");
                row("I_hinge", "m (R^2/2 + arm^2) + m_p h^2/3", ih, "kg m^2");
                row("kappa", "hinge.stiffness", kappa, "N m/rad");
                row("beta", "hinge.damping", beta, "N m s/rad");
                row("theta_init", "hinge.initial_angle_deg", init, "deg");
                row("theta_0", "hinge.natural_angle_deg", nat, "deg");
            }
        }
        Mode::Expand => {}
    }
    let _ = writeln!(s, "\ngroups");
    for (name, v) in &g.values {
        let _ = writeln!(
            s,
            "  {name:<10} {:<40} {v:>14.6e}   varied by {}",
            definition(name),
            varied_key(name).unwrap_or("")
        );
    }
    Ok(s)
}
