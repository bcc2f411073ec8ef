//! The attachments between rigid coils, one mechanism (as Rapier's joints are): tethers,
//! unilateral spring-dampers between rim points (seed §3.2.1), torsion springs on the angle
//! between two hinged bodies, and hinge dampers (seed §3.2.2). Each applies its force and
//! moment to the bodies' loads, stores strain energy and dissipates.

use super::body::{Body, Joint, Load, Pose};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// How tether damping is modelled (seed §3.2.1, PHYSICS.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TetherDamping {
    /// A dashpot along the tether, `−b (V·P̂) P̂` (default).
    Dashpot,
    /// The seed's literal `−b |V| [sign(V)/√3 · P̂] P̂`.
    Seed,
}

/// A unilateral spring-damper between points of two bodies (seed §3.2.1).
#[derive(Debug, Clone)]
pub struct Tether {
    /// Body indices (force on `b` along `P̂` from `a` to `b` is `−T P̂`).
    pub a: usize,
    /// See `a`.
    pub b: usize,
    /// Attachment on `a`, relative to its reference point, reference pose (m).
    pub pa: Vec3,
    /// Attachment on `b` (m).
    pub pb: Vec3,
    /// Natural length (m).
    pub length_m: f64,
    /// Stiffness (N/m).
    pub stiffness_n_m: f64,
    /// Damping (kg/s).
    pub damping_kg_s: f64,
    /// Damping model.
    pub model: TetherDamping,
}

/// A torsion spring on the angle between two hinged bodies: `U = ½ κ (θ_b − θ_a − θ_0)²`.
#[derive(Debug, Clone)]
pub struct HingeSpring {
    /// Bodies (both hinged or fixed about the same axis).
    pub a: usize,
    /// See `a`.
    pub b: usize,
    /// κ (N m/rad).
    pub stiffness_n_m_rad: f64,
    /// θ_0 (rad).
    pub natural_rad: f64,
}

/// Hinge damping: on one body `−β θ̇` (`other = None`), or between two `−β (θ̇ − θ̇_other)`.
#[derive(Debug, Clone)]
pub struct HingeDamper {
    /// The damped body.
    pub body: usize,
    /// The other body of a connected damper.
    pub other: Option<usize>,
    /// β (N m s/rad).
    pub damping: f64,
}

/// Relative speeds below this (m/s) count as zero in the seed's `sign(V)`.
const SIGN_ZERO_M_S: f64 = 1e-9;

/// Component signs of `v`, zero for a component below [`SIGN_ZERO_M_S`].
pub(crate) fn sign3(v: &Vec3) -> Vec3 {
    v.map(|x| {
        if x > SIGN_ZERO_M_S {
            1.0
        } else if x < -SIGN_ZERO_M_S {
            -1.0
        } else {
            0.0
        }
    })
}

impl Tether {
    /// Length (m), its rate (m/s), the unit direction from `a` to `b` and the attachment points
    /// (m) at the bodies' `poses`.
    pub fn geometry(&self, poses: &[Pose]) -> (f64, f64, Vec3, Vec3, Vec3) {
        let pa = poses[self.a].point(&self.pa);
        let pb = poses[self.b].point(&self.pb);
        let d = pb - pa;
        let l = d.norm();
        let u = if l > 0.0 { d / l } else { Vec3::z() };
        let vrel = poses[self.b].velocity(&pb) - poses[self.a].velocity(&pa);
        (l, vrel.dot(&u), u, pa, pb)
    }
}

/// One attachment between (or on) rigid bodies.
#[derive(Debug, Clone)]
pub enum Attachment {
    /// A tether between rim points of two bodies.
    Tether(Tether),
    /// A torsion spring on the angle between two hinged bodies.
    Spring(HingeSpring),
    /// A damper on a hinge rate (or on the rate between two hinged bodies).
    Damper(HingeDamper),
}

/// The configuration the attachments act in: the bodies, their poses and their hinge angles
/// and rates (rad, rad/s).
pub struct Config<'a> {
    /// The bodies.
    pub bodies: &'a [Body],
    /// Their poses.
    pub poses: &'a [Pose],
    /// Hinge angles (rad).
    pub thetas: &'a [f64],
    /// Hinge rates (rad/s).
    pub rates: &'a [f64],
}

impl Attachment {
    /// Apply the attachment's force and moment (about each body's reference point) to `loads`
    /// in `cfg`: a tether only when `taut`, its seed-damping component signs `signs` held over
    /// the step (`None`: the current ones). Returns the power it dissipates (W) and a tether's
    /// tension (N, 0 when slack or not a tether).
    pub fn apply(
        &self,
        cfg: &Config<'_>,
        taut: bool,
        signs: Option<[f64; 3]>,
        loads: &mut [Load],
    ) -> (f64, f64) {
        let (poses, bodies) = (cfg.poses, cfg.bodies);
        match self {
            Attachment::Tether(t) => {
                if !taut {
                    return (0.0, 0.0);
                }
                let (l, ldot, u, pa, pb) = t.geometry(poses);
                let vrel = poses[t.b].velocity(&pb) - poses[t.a].velocity(&pa);
                let damp = match t.model {
                    TetherDamping::Dashpot => t.damping_kg_s * ldot,
                    TetherDamping::Seed => {
                        let s = match signs {
                            Some(f) => Vec3::from(f),
                            None => sign3(&vrel),
                        };
                        t.damping_kg_s * vrel.norm() * s.dot(&u) / 3f64.sqrt()
                    }
                };
                let tension = t.stiffness_n_m * (l - t.length_m) + damp;
                let fb = -u * tension;
                loads[t.b].f += fb;
                loads[t.b].tau += (pb - poses[t.b].rho).cross(&fb);
                loads[t.a].f -= fb;
                loads[t.a].tau -= (pa - poses[t.a].rho).cross(&fb);
                (damp * ldot, tension)
            }
            Attachment::Spring(s) => {
                let m = s.stiffness_n_m_rad * (cfg.thetas[s.b] - cfg.thetas[s.a] - s.natural_rad);
                if let Joint::Hinge { axis, .. } = bodies[s.b].joint {
                    loads[s.b].tau -= axis * m;
                }
                if let Joint::Hinge { axis, .. } = bodies[s.a].joint {
                    loads[s.a].tau += axis * m;
                }
                (0.0, 0.0)
            }
            Attachment::Damper(d) => {
                let rates = cfg.rates;
                let rel = rates[d.body] - d.other.map_or(0.0, |o| rates[o]);
                if let Joint::Hinge { axis, .. } = bodies[d.body].joint {
                    loads[d.body].tau -= axis * (d.damping * rel);
                }
                let work_rate = if d.other.is_some() {
                    rates[d.body]
                } else {
                    rel
                };
                (d.damping * rel * work_rate, 0.0)
            }
        }
    }

    /// Strain energy (J): a stretched tether's `½ k (ℓ − L_t)²`, a torsion spring's
    /// `½ κ (θ_b − θ_a − θ_0)²`; a damper stores none.
    pub fn energy(&self, cfg: &Config<'_>) -> f64 {
        match self {
            Attachment::Tether(t) => {
                let g = t.geometry(cfg.poses).0 - t.length_m;
                if g > 0.0 {
                    0.5 * t.stiffness_n_m * g * g
                } else {
                    0.0
                }
            }
            Attachment::Spring(s) => {
                let d = cfg.thetas[s.b] - cfg.thetas[s.a] - s.natural_rad;
                0.5 * s.stiffness_n_m_rad * d * d
            }
            Attachment::Damper(_) => 0.0,
        }
    }
}
