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
    /// The Jacobian at positions `x` (m).
    fn jacobian(&self, x: &[Vec3]) -> Jacobian;
}

/// Bending ([`Mechanics::add_bending_force`]): `U_b = Σ (EI/ℓ̄_i)(1 − t̂_{i−1}·t̂_i)`, its
/// Gauss-Newton Hessian the stiffness.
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
    fn add_force(&self, at: &At<'_>, f: &mut [Vec3]) -> bool {
        self.0.add_bending_force(at.x, f);
        true
    }
    fn energy(&self, at: &At<'_>) -> f64 {
        self.0.bending_energy(at.x)
    }
    fn jacobian(&self, x: &[Vec3]) -> Jacobian {
        Jacobian::Stiffness(self.0.bending_hessian(x))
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
    fn jacobian(&self, _x: &[Vec3]) -> Jacobian {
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
    fn jacobian(&self, x: &[Vec3]) -> Jacobian {
        Jacobian::Damping(self.0.damping_blocks(&self.0.quintuples(x)))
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
