//! One interface for the flexible coil's force terms (in the spirit of DisMech's
//! `computeForce`/`computeForceAndJacobian` and PyElastica's `apply_forces`): each term adds its
//! node forces into a shared buffer, has a potential energy (zero for a dissipative one), and
//! offers its Jacobian as 3x3 node blocks, a stiffness `−∂F/∂x` or a damping `−∂F/∂v`, for the
//! implicit stage's Newton matrix. The implicit midpoint stage takes every term of
//! [`Mechanics::terms`]; a new force is a new [`ForceTerm`] there.
//!
//! The magnetic force is not one of them: it is explicit (the Strang kicks around the stage)
//! and computed with the inductance it is the gradient of, under the current law
//! ([`crate::system::flexible`]). The segment constraints are rows of the saddle-point system,
//! not forces ([`super::segments`]).

use super::Mechanics;
use crate::Vec3;
use nalgebra::Matrix3;

/// Sparse 3x3 node blocks `(row node, column node, block)`.
pub type Blocks = Vec<(usize, usize, Matrix3<f64>)>;

/// What a term is evaluated at.
#[derive(Debug, Clone, Copy)]
pub struct At<'a> {
    /// Node positions (m).
    pub x: &'a [Vec3],
    /// Node velocities (m/s), for a rate-dependent term.
    pub v: &'a [Vec3],
    /// The contact candidates of the step (segment pairs within reach while no node moves
    /// more than the step's margin); `None`: every non-adjacent pair within reach at `x`.
    pub pairs: Option<&'a super::Candidates>,
    /// The rod's material frames at the step's start ([`super::rod`]), from which its angles
    /// at `x` are found; `None`: the string, or a rod's frames from `x` alone
    /// ([`super::rod::Rod::start_frames`]).
    pub rod: Option<&'a super::rod::Frames>,
}

/// How a term's Jacobian enters the Newton matrix `M + h/2 D + h²/4 K`.
#[derive(Debug, Clone)]
pub enum Jacobian {
    /// The term is explicit in the Newton matrix (contact: its barrier is stiff only within
    /// 3a, where the step control resolves it).
    None,
    /// A stiffness `K = −∂F/∂x` (positive semi-definite; Gauss-Newton where exact is not).
    Stiffness(Blocks),
    /// A damping `D = −∂F/∂v` (positive semi-definite).
    Damping(Blocks),
}

/// A force on the flexible coil's nodes.
pub trait ForceTerm {
    /// The term's name in outputs (`bending`, `contact`, `viscosity`).
    fn name(&self) -> &'static str;
    /// Whether the term dissipates (rate-dependent, no potential energy).
    fn dissipative(&self) -> bool;
    /// Add the force (N) at `at` to `f`. Returns false where the configuration is
    /// inadmissible (non-adjacent wire within 2a).
    fn add_force(&self, at: &At<'_>, f: &mut [Vec3]) -> bool;
    /// The potential energy at `at` (J): 0 for a dissipative term, +∞ where inadmissible.
    fn energy(&self, at: &At<'_>) -> f64;
    /// The Jacobian at `at.x` (m).
    fn jacobian(&self, at: &At<'_>) -> Jacobian;
}

/// Bending ([`Mechanics::add_bending_force`]): `U_b = Σ (EI/ℓ̄_i)(1 − t̂_{i−1}·t̂_i)`, its
/// Gauss-Newton Hessian the stiffness; or the rod's bending and twist with its angles at their
/// equilibrium on `x` ([`super::rod::Rod::condensed`]: quasi-static, or minimising `U + P` with
/// the twist viscosity's proximal term `P` of the step's frames), whose force is the gradient
/// of that at those angles (their torques vanish) and whose stiffness is
/// [`super::rod::Rod::gauss_newton`].
pub struct Bending<'a>(pub &'a Mechanics);

/// Contact between non-adjacent wire ([`Mechanics::add_contact_force_among`]): the barrier
/// `κ_c (d − 3a)² ln(a/(d − 2a))` for `2a < d < 3a`.
pub struct Contact<'a>(pub &'a Mechanics);

/// The bending viscosity ([`Mechanics::damping_force`]): `D(x) v` over node quintuples,
/// dissipation `½ c_b ∫ κ̇² ds`, zero for rigid motion.
pub struct Viscosity<'a>(pub &'a Mechanics);

impl ForceTerm for Bending<'_> {
    fn name(&self) -> &'static str {
        "bending"
    }
    fn dissipative(&self) -> bool {
        false
    }
    /// False where the rod's angles find no equilibrium.
    fn add_force(&self, at: &At<'_>, f: &mut [Vec3]) -> bool {
        let m = self.0;
        match &m.rod {
            None => {
                m.add_bending_force(at.x, f);
                true
            }
            Some(rod) => match rod.condensed(m.ei, &m.rest, at.rod, at.x) {
                Ok((_, theta, fr)) => {
                    let mut tau = vec![0.0; at.x.len()];
                    rod.add_forces(m.ei, &m.rest, &fr, at.x, &theta, f, &mut tau);
                    true
                }
                Err(_) => false,
            },
        }
    }
    /// +∞ where the rod's angles find no equilibrium.
    fn energy(&self, at: &At<'_>) -> f64 {
        let m = self.0;
        match &m.rod {
            None => m.bending_energy(at.x),
            Some(rod) => rod
                .condensed(m.ei, &m.rest, at.rod, at.x)
                .map_or(f64::INFINITY, |(e, ..)| e),
        }
    }
    fn jacobian(&self, at: &At<'_>) -> Jacobian {
        let m = self.0;
        Jacobian::Stiffness(match &m.rod {
            None => m.bending_hessian(at.x),
            Some(rod) => match at.rod {
                Some(fr) => rod.gauss_newton(m.ei, &m.rest, fr, at.x),
                None => rod.gauss_newton(m.ei, &m.rest, &rod.start_frames(at.x).0, at.x),
            },
        })
    }
}

impl ForceTerm for Contact<'_> {
    fn name(&self) -> &'static str {
        "contact"
    }
    fn dissipative(&self) -> bool {
        false
    }
    fn add_force(&self, at: &At<'_>, f: &mut [Vec3]) -> bool {
        self.0
            .add_contact_force_among(at.x, at.pairs, f)
            .is_finite()
    }
    fn energy(&self, at: &At<'_>) -> f64 {
        self.0
            .add_contact_force_among(at.x, at.pairs, &mut vec![Vec3::zeros(); at.x.len()])
    }
    fn jacobian(&self, _at: &At<'_>) -> Jacobian {
        Jacobian::None
    }
}

impl ForceTerm for Viscosity<'_> {
    fn name(&self) -> &'static str {
        "viscosity"
    }
    fn dissipative(&self) -> bool {
        true
    }
    /// Adds `−D(x) v`.
    fn add_force(&self, at: &At<'_>, f: &mut [Vec3]) -> bool {
        for (fi, d) in f.iter_mut().zip(self.0.damping_force(at.x, at.v)) {
            *fi -= d;
        }
        true
    }
    fn energy(&self, _at: &At<'_>) -> f64 {
        0.0
    }
    fn jacobian(&self, at: &At<'_>) -> Jacobian {
        Jacobian::Damping(self.0.damping_blocks(&self.0.quintuples(at.x)))
    }
}

/// The flexible coil's force terms.
pub struct Terms<'a> {
    contact: Contact<'a>,
    bending: Bending<'a>,
    viscosity: Viscosity<'a>,
}

impl Terms<'_> {
    /// Every term, in the order the forces add up: contact, bending, viscosity (the implicit
    /// stage takes the conservative ones at the midpoint `x̄` and the dissipative ones with the
    /// mean velocity `v̄` there, [`crate::integrate::flexible`]). The contact's normal damping
    /// is not among them: it is integrated exactly, split around the stage
    /// ([`Mechanics::contact_damp`]).
    pub fn all(&self) -> [&dyn ForceTerm; 3] {
        [&self.contact, &self.bending, &self.viscosity]
    }
}

impl Mechanics {
    /// The flexible coil's force terms ([`Terms::all`]).
    pub fn terms(&self) -> Terms<'_> {
        Terms {
            contact: Contact(self),
            bending: Bending(self),
            viscosity: Viscosity(self),
        }
    }
}
