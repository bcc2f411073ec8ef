//! The implicit step of a flexible coil (seed §3.4.6, PHYSICS.md §2-3).
//!
//! One step of length `h` from `(x₀, v₀)`, a Strang splitting of the explicit magnetic force `F`
//! around an implicit midpoint stage for everything stiff (docs/expand.md):
//! 1. shape damping and the contact's normal damping over h/2 (both exact decays); kick
//!    `v⁺ = v₀ + h/2 M⁻¹F(x₀)`;
//! 2. `M(v̄ − v⁺) = h/2 (F_b + F_c)(x̄) − h/2 D(x̄) v̄ − Gᵀλ`, `x̄ = x₀ + h v̄/2`, `x₁ = x₀ + h v̄`, with
//!    discrete-gradient segment directions and `c(x₁) = 0` (inextensible) or `(c₀ + c₁)/2 = ασ`
//!    (elastic), `λ = hσ/2`: chord Newton on the sparse saddle-point system
//!    ([`crate::linalg::kkt`], O(N)), Anderson-accelerated while the matrix is kept
//!    ([`crate::linalg::anderson`]), lengths restored after every update by an O(N) nonlinear
//!    projection;
//! 3. `v₁ = 2v̄ − v⁺ + h/2 M⁻¹F(x₁)`, the contact's normal damping over h/2, projected on
//!    `G(x₁) v = 0`; shape damping over h/2.
//!
//! Tension (axial and transverse), bending, contact and damping are implicit, so no wave speed
//! limits the step. `F` has its net force and torque, a discretisation residual, removed, and
//! every implicit force is central or rotation-invariant at `x̄`: momentum and angular momentum
//! are conserved. The error estimate is the distance from a Taylor predictor filtered through
//! the Newton matrix, against `tolerance × R`, `R = P/2π`, and the step's own energy error
//! against `energy_tolerance` of the energy it exchanges; steps that bring non-adjacent wire
//! closer than `2a` are rejected and retried at a quarter of the length.

use super::controller::{controlled_step, StepFail, StepStats};
use crate::error::{HoopError, Result};
use crate::geometry::rigid_motion::{deformation_speed_of, remove_rigid};
use crate::integrate::rigid::Lu;
use crate::linalg::anderson::Anderson;
use crate::linalg::kkt::{Entries, KktSolver, Values};
use crate::linalg::tridiagonal::solve_cyclic_tridiagonal;
use crate::mechanics::rod::Frames;
use crate::mechanics::{
    shape_damp, At, Candidates, ContactPair, Jacobian, Mechanics, FRICTION_SWEEPS,
};
use crate::system::flexible::{to_a, to_v, ExpandModel, State};
use crate::system::rigid::Wrench;
use crate::Vec3;
use nalgebra::Matrix3;

/// Reusable scratch: symbolic factorisations (the sparsity never changes during a run).
#[derive(Default)]
pub struct Workspace {
    kkt_kick: Option<KktSolver>,
    /// `M + h/2 D` for the viscous end velocity, the blocks of `D`, and the unit segment
    /// directions and the step (s) they were built at; `viscous_pending` while the blocks are
    /// newer than the factorisation (it is made at its first use: the opening never uses it).
    viscous: Option<KktSolver>,
    viscous_blocks: Vec<(usize, usize, Matrix3<f64>)>,
    viscous_dirs: Vec<Vec3>,
    viscous_h: f64,
    viscous_pending: bool,
    f_cons: Option<Vec<Vec3>>,
    /// Force and moment about its reference point on each rigid coil at the current state.
    b_cons: Option<Vec<Wrench>>,
    /// Step size (s), steps since, and Newton iterations of the last use of the factorised
    /// Newton matrix.
    jac_h: f64,
    jac_age: usize,
    jac_iters: usize,
    /// `(v̄ − v⁺)/h` of the last solved stage (m/s²): the next Newton iteration's first guess.
    internal_accel: Option<Vec<Vec3>>,
    /// The Newton matrix's values, kept between refreshes (about 270 per node: at N = 8192,
    /// 18 MB that a fresh allocation took from the kernel page by page at every refresh).
    values: Values,
    /// `M + h/2 D`'s values, kept likewise (about 230 per node; a fresh vector was 80% of a
    /// run's page faults at N = 8192).
    viscous_values: Values,
    /// The contact's damped pairs at the last attempt's end, with its positions: the next
    /// step's start when that attempt is accepted.
    damped_end: Option<(Vec<Vec3>, Vec<ContactPair>)>,
}

impl Workspace {
    /// Forget the step-to-step hints (the kept Newton matrix and the first guess), keeping the
    /// symbolic analysis and the cached magnetic force (a function of the state, recomputed
    /// identically after a restart): the next step is computed exactly as after a restart from
    /// a checkpoint of the current state.
    pub fn restart(&mut self) {
        self.jac_h = 0.0;
        self.viscous_h = 0.0;
        self.internal_accel = None;
    }
}

/// A step attempt's end state, the magnetic forces there (the flexible coil's, N, and the
/// rigid coils' wrenches), the energy dissipated (J), the constraint impulses' loss (J) and the
/// explicit forces' work (J).
struct Trial {
    state: State,
    f1: Vec<Vec3>,
    fb1: Vec<Wrench>,
    dissipated: f64,
    impulse: f64,
    work: f64,
}

/// The rigid coils after their implicit stage: state, work dissipated by their dampers (J),
/// and the stage's factorised Newton matrix (the error filter).
type RigidStage = (crate::system::rigid::RigidState, f64, Option<Lu>);

/// What the first stage of a step leaves: the magnetic forces at the start (N) and the rigid
/// coils' wrenches there, the velocities after the half kick `v⁺` (m/s), the rigid coils after
/// their stage, and the energy the shape damping dissipated (J).
struct FirstHalf {
    f0: Vec<Vec3>,
    fb0: Vec<Wrench>,
    vp: Vec<Vec3>,
    bodies: RigidStage,
    dissipated: f64,
}

/// What the last stage of a step leaves: the end velocities (m/s), the magnetic forces at the
/// end (N, and the rigid coils' wrenches), the current (A) and inductance (H) there, the rigid
/// coils' end state, their kicks' work (J) and error estimate (relative to R), the work their
/// dampers dissipated in the stage (J), and the constraint impulses' loss (J).
struct SecondHalf {
    v1: Vec<Vec3>,
    f1: Vec<Vec3>,
    /// What the next step's first half takes as its start force: `f1`, or with a prescribed
    /// current the force per unit `I²` at `x₁`.
    f1_cache: Vec<Vec3>,
    fb1: Vec<Wrench>,
    current: f64,
    inductance: f64,
    bodies: crate::system::rigid::RigidState,
    body_work: f64,
    body_err: f64,
    body_diss: f64,
    impulse: f64,
}

/// The differences Anderson acceleration keeps in the midpoint stage's chord Newton with a kept
/// matrix ([`crate::linalg::anderson`]). On the N = 1024 half fold's first 0.2 s it cut the kept
/// matrix's failures from 513 to 212 of 737 steps, and the triangular solves plus refreshes by a
/// third; 8 and 12 did no better (docs/performance.md).
const ANDERSON_DEPTH: usize = 5;

/// A loss `x` (J) of one sub-step, non-negative in exact arithmetic, for a loss counter: a
/// round-off negative (within `1e-9 × scale`, `scale` the energy it was computed from, J)
/// counts as zero, so the counters never decrease; beyond that it is a sub-step that adds
/// energy, a bug: debug builds stop, release builds reject the step (`what` names the
/// sub-step). Before issue 21 the losses were summed with their signs, and a damping force that
/// was not dissipative drove `dissipated_j` from 373 J to −1.1e4 J in one output.
fn booked_loss(x: f64, scale: f64, what: &'static str) -> std::result::Result<f64, StepFail> {
    if x >= 0.0 {
        return Ok(x);
    }
    let allowed = 1e-9 * scale.abs() + 1e-300;
    debug_assert!(
        x >= -allowed,
        "{what} added {:e} J (of {scale:e} J): a loss must not be negative",
        -x
    );
    if x >= -allowed {
        Ok(0.0)
    } else {
        Err(StepFail::Reject(what))
    }
}

/// The kinetic energy `Σ ½ m_i |v_i|²` (J).
fn kinetic(v: &[Vec3], m: &[f64]) -> f64 {
    v.iter()
        .zip(m)
        .map(|(v, m)| 0.5 * m * v.norm_squared())
        .sum()
}

/// The solution of the implicit midpoint stage.
struct Midpoint {
    /// Mean velocity over the step (m/s).
    vb: Vec<Vec3>,
    /// Segment impulses `h σ/2` (N s).
    lam: Vec<f64>,
    /// End positions (m).
    x1: Vec<Vec3>,
    /// The conservative force terms (bending, contact) at the midpoint (N).
    fint: Vec<Vec3>,
    /// The dissipative ones, the viscosity `−D(x̄) v̄` (N).
    fd: Vec<Vec3>,
    /// Newton iterations.
    iters: usize,
}

/// The most alternations of friction and the velocity projection at a step's end (the first
/// without friction, or with no pair in range, is the only one).
const FRICTION_PASSES: usize = 8;
/// The alternation stops once friction's update at the start of a pass, after a projection,
/// would change its impulses by at most this fraction of the largest Coulomb limit.
const FRICTION_PASS_TOLERANCE: f64 = 1e-6;
/// The friction's sweeps in each alternation after the first ([`FRICTION_SWEEPS`] in that).
const FRICTION_PASS_SWEEPS: usize = 4;

/// Sparse 3x3 blocks `(row node, column node, block)`.
pub type Blocks = [(usize, usize, Matrix3<f64>)];
/// After an attempt of length `h_f` fails outright (Newton does not converge, contact), the
/// next steps are capped at `0.8 h_f`, the cap growing by 2% per step (about 11 steps back to
/// `h_f`) and dropped at `dt_max`.
pub const FAILED_STEP_CAP: (f64, f64) = (0.8, 1.02);

impl ExpandModel {
    /// Advance by one accepted step (retrying with smaller steps as needed): what the step
    /// dissipated, the explicit forces' work, rejections and whether it landed on an event.
    /// With prescribed currents (profiles, the controller) the step lands on their next
    /// breakpoint and returns the supplies' share of the mechanical energy,
    /// `S = ∫ ∂U/∂t dt` ([`ExpandModel::supply_step`], a controller's jump included).
    pub fn step(&self, st: &mut State, ws: &mut Workspace) -> Result<StepStats> {
        let jump_j = self.sample_controller(st);
        let rig = &self.rigid;
        let s0 = &st.rigid;
        let proposed = st.dt.min(self.dt_max);
        let eps = crate::system::drive::time_eps;
        let brk = self
            .next_break(st.t, st.hold.as_ref())
            .filter(|&b| st.t + proposed - b > 1e3 * eps(b));
        let done = controlled_step(
            st.t,
            brk.map_or(proposed, |b| (b - st.t).max(1e-12)),
            |h| self.try_step(st, ws, h),
            |trial: &Trial| rig.event_fn(s0, &trial.state.rigid),
            rig.event_tol(),
            |trial: &Trial, h| rig.event_guess(s0, &trial.state.rigid, h),
        )?;
        let Trial {
            state: mut new,
            f1,
            fb1,
            dissipated,
            impulse,
            work,
        } = done.state;
        // a step that failed outright (Newton, contact) caps the following ones at a fraction
        // of its length, the cap relaxing slowly: without, the controller grew back to the
        // failing length within two steps and failed again (half fold, N = 4096: 42 failures
        // in 106 steps of the first 5 ms)
        let (cap_frac, relax) = FAILED_STEP_CAP;
        new.dt_cap = match done.failed_h {
            Some(hf) => cap_frac * hf,
            None if st.dt_cap > 0.0 => st.dt_cap * relax,
            None => 0.0,
        };
        if new.dt_cap >= self.dt_max {
            new.dt_cap = 0.0;
        }
        let mut next_h = done.next_h;
        if let Some(b) = brk {
            // on the breakpoint: exactly there, the step after not shortened by the cut
            if (new.t - b).abs() <= eps(b) {
                new.t = b;
                new.rigid.t = b;
                next_h = next_h.max(proposed);
            }
        }
        new.dt = next_h.min(self.dt_max);
        if new.dt_cap > 0.0 {
            new.dt = new.dt.min(new.dt_cap);
        }
        let supply_j = if self.varying() {
            jump_j + self.supply_step(st, &new)?
        } else {
            0.0
        };
        let r = &mut new.rigid;
        rig.settle(r, done.event, &fb1);
        r.dt = new.dt;
        *st = new;
        // a mixed system under prescribed currents: its force is not one current's square
        // times a cache, so the next step's start force is computed afresh
        let fresh = self.varying() && !self.rigid.bodies.is_empty();
        ws.f_cons = (!fresh).then_some(f1);
        ws.b_cons = (!fresh).then_some(fb1);
        Ok(StepStats {
            dissipated_j: dissipated,
            impulse_j: impulse,
            work_j: work,
            supply_j,
            rejected: done.rejected,
            event: done.event,
        })
    }

    /// The controller's samples due at `st.t` (one, unless steps were missed): it measures the
    /// opening ([`ExpandModel::opening_measure`]) and sets its hold; where the current jumps (no
    /// slew limit) the state takes the new current, and the jump's supply share
    /// `U(x, t⁺) − U(x, t⁻) = −½ L (I⁺² − I⁻²)` (J) is returned.
    fn sample_controller(&self, st: &mut State) -> f64 {
        let Some(c) = &self.controller else {
            return 0.0;
        };
        let (x, v) = (&st.x, &st.v);
        if !c.sample_due(&mut st.hold, st.t, || self.opening_measure(x, v)) {
            return 0.0;
        }
        let (before, after) = (st.current, self.supply_current(st.hold.as_ref(), st.t));
        st.current = after;
        st.flux = st.inductance * after;
        -0.5 * st.inductance * (after * after - before * before)
    }

    /// The Newton matrix of the implicit stage (into `t`),
    /// `[M + h/2 D + h²/4 (K_b + K_σ), Gᵀ; G, −4α/h²]` at `x` (the step's start; `G` along the
    /// segments of `x_rows`), as triplets:
    /// `D` the force terms' damping blocks `damping`, `K` their stiffness blocks `stiffness`
    /// (the Gauss-Newton bending Hessian) and `K_σ` the geometric stiffness of the tensions
    /// `sigma`, `G` the segment rows, `α` the compliances. The pattern does not change in a run.
    #[allow(clippy::too_many_arguments)]
    fn newton_matrix(
        &self,
        x: &[Vec3],
        x_rows: &[Vec3],
        (damping, stiffness): (&Blocks, &[crate::mechanics::forces::Blocks]),
        sigma: &[f64],
        h: f64,
        t: &mut dyn Entries,
    ) {
        let n = x.len();
        t.reset(9 * 29 * n + 13 * n);
        push_mass(t, &self.mech.mass);
        push_blocks(t, damping, 0.5 * h);
        for k in stiffness {
            push_blocks(t, k, 0.25 * h * h);
        }
        push_blocks(t, &self.mech.geometric_blocks(x, sigma), 0.25 * h * h);
        let dirs = Mechanics::directions(x_rows);
        for (j, (e, al)) in dirs.iter().zip(&self.mech.compliance).enumerate() {
            let k = (j + 1) % n;
            for c in 0..3 {
                for (node, sgn) in [(j, -1.0), (k, 1.0)] {
                    t.push(3 * n + j, 3 * node + c, sgn * e[c]);
                    t.push(3 * node + c, 3 * n + j, sgn * e[c]);
                }
            }
            t.push(
                3 * n + j,
                3 * n + j,
                -4.0 * al / (h * h * (1.0 + 2.0 * self.mech.kv_time / h)),
            );
        }
    }

    /// The Newton matrix's elimination order for `n` nodes: each segment's row right after its
    /// second node (a banded order).
    fn kick_order(n: usize) -> Vec<usize> {
        let mut fwd = Vec::with_capacity(4 * n);
        for i in 0..n {
            fwd.extend([3 * i, 3 * i + 1, 3 * i + 2, 3 * n + (i + n - 1) % n]);
        }
        fwd
    }

    /// Remove the velocity along the inextensible segments, `G(x) v = 0`, by the M-orthogonal
    /// projection `v ← v − M⁻¹Gᵀμ`, `(G M⁻¹ Gᵀ) μ = G v` (cyclic tridiagonal, O(N)); the
    /// corrections are equal and opposite along each segment, so momentum and angular momentum
    /// are unchanged. Only when every segment is inextensible. Its kinetic energy loss is the
    /// inelastic loss of the impulses `μ`, `½ μᵀ(G M⁻¹ Gᵀ)μ ≥ 0` ([`StepStats::impulse_j`]). A
    /// failed solve (non-finite `μ`) rejects the step: the velocity would stay off the
    /// constraints.
    fn project_velocity(&self, x: &[Vec3], v: &mut [Vec3]) -> std::result::Result<(), StepFail> {
        let n = x.len();
        if n < 3 || self.mech.compliance.iter().any(|&a| a != 0.0) {
            return Ok(());
        }
        let m = &self.mech.mass;
        let e = Mechanics::directions(x);
        let [lo, di, up] = segment_schur(&e, &e, m);
        let b: Vec<f64> = (0..n).map(|j| e[j].dot(&(v[(j + 1) % n] - v[j]))).collect();
        let mu = solve_cyclic_tridiagonal(&lo, &di, &up, &b);
        if mu.iter().any(|x| !x.is_finite()) {
            return Err(StepFail::Reject("velocity projection failed"));
        }
        add_segment_impulses(&e, &mu, m, v);
        Ok(())
    }

    /// Move the end positions `y` onto the inextensible lengths along fixed segment directions
    /// `dirs`: `x₁ = y − M⁻¹Gᵀμ` (G rows `∓dirs_j` at nodes j, j+1) with `c(x₁) = 0`, Newton on
    /// `μ` (cyclic tridiagonal, O(N), quadratic convergence). Only when every segment is
    /// inextensible; `None` when it does not converge.
    fn project_positions(
        &self,
        dirs: &[Vec3],
        y: &[Vec3],
        len_tol: f64,
    ) -> Option<(Vec<Vec3>, Vec<f64>)> {
        let n = y.len();
        let m = &self.mech.mass;
        let mut mu = vec![0.0; n];
        for _ in 0..30 {
            let mut x1 = y.to_vec();
            add_segment_impulses(dirs, &mu, m, &mut x1);
            let c = self.mech.constraint(&x1);
            let cmax = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if !cmax.is_finite() {
                return None;
            }
            if cmax <= len_tol {
                return Some((x1, mu));
            }
            // ∂c/∂μ = −G(x₁) M⁻¹ G_dirsᵀ
            let [lo, di, up] = segment_schur(&Mechanics::directions(&x1), dirs, m);
            let d = solve_cyclic_tridiagonal(&lo, &di, &up, &c);
            if d.iter().any(|v| !v.is_finite()) {
                return None;
            }
            for j in 0..n {
                mu[j] += d[j];
            }
        }
        None
    }

    /// The implicit midpoint stage: `M(v̄ − v⁺) = h/2 (F_b + F_c)(x̄) − h/2 D(x̄) v̄ − Gᵀλ` (the
    /// damping force's net torque about x̄ removed) with the
    /// discrete-gradient segment directions `(e₀ + e₁)/(|e₀| + |e₁|)`, `c(x₁) = 0` (inextensible)
    /// or `(c₀ + c₁)/2 = α σ` (elastic), `x̄ = x₀ + h v̄/2`, `x₁ = x₀ + h v̄`, `λ = h σ/2`; chord
    /// Newton with the factorised `kkt`, Anderson-accelerated with `depth` differences (0:
    /// plain): a matrix a few steps old, whose damping blocks have turned with the quintuples,
    /// still converges. `None` when it does not converge in `max_it`.
    #[allow(clippy::too_many_arguments)]
    fn midpoint_solve(
        &self,
        x0: &[Vec3],
        vp: &[Vec3],
        (vb0, lam0): (Vec<Vec3>, Vec<f64>),
        h: f64,
        (len_tol, pos_tol): (f64, f64),
        kkt: &mut KktSolver,
        (max_it, depth): (usize, usize),
        (cands, margin): (&Candidates, f64),
        rod: Option<&Frames>,
    ) -> std::result::Result<Option<Midpoint>, StepFail> {
        let n = x0.len();
        let m = &self.mech.mass;
        // the least-squares norm of the acceleration in position units: h v̄, and h λ/m
        let mut accel = (depth > 0).then(|| {
            let weights = (0..4 * n)
                .map(|i| {
                    if i < 3 * n {
                        h * h
                    } else {
                        (h / m[i - 3 * n]).powi(2)
                    }
                })
                .collect();
            Anderson::new(depth, weights)
        });
        let terms = self.mech.terms();
        let alpha = &self.mech.compliance;
        let c0 = self.mech.constraint(x0);
        let mut vb = vb0;
        let mut lam = lam0;
        let all_inextensible = alpha.iter().all(|&a| a == 0.0);
        // the lengths are held exactly at every iterate by a nonlinear projection (SHAKE-like,
        // O(N)), which leaves the Newton iteration only the bending, damping and tension coupling
        let project =
            |vb: &mut Vec<Vec3>, lam: &mut Vec<f64>| -> std::result::Result<(), StepFail> {
                if !all_inextensible {
                    return Ok(());
                }
                let y: Vec<Vec3> = (0..n).map(|i| x0[i] + vb[i] * h).collect();
                let dirs = Mechanics::directions(&y);
                let (x1, mu) = self
                    .project_positions(&dirs, &y, len_tol)
                    .ok_or(StepFail::Reject("length projection failed"))?;
                for i in 0..n {
                    vb[i] = (x1[i] - x0[i]) / h;
                }
                for j in 0..n {
                    lam[j] += mu[j] / h;
                }
                Ok(())
            };
        project(&mut vb, &mut lam)?;
        let mut last_dx = f64::INFINITY;
        let mut first_dx = f64::INFINITY;
        let mut converged = None;
        for it in 0..max_it {
            let x1: Vec<Vec3> = (0..n).map(|i| x0[i] + vb[i] * h).collect();
            let xm: Vec<Vec3> = (0..n).map(|i| x0[i] + vb[i] * (0.5 * h)).collect();
            // an accelerated iterate that leaves the candidates' reach, closes a contact or is
            // not finite is Anderson's extrapolation gone too far: the caller refreshes the
            // matrix and retries plainly; otherwise the step is too long
            let give_up = |why| {
                if depth > 0 && it > 0 {
                    Ok(None)
                } else {
                    Err(StepFail::Reject(why))
                }
            };
            if (0..n).any(|i| (vb[i] * h).norm() > margin) {
                // moved beyond the reach of the contact candidates
                return give_up("moved beyond the contact candidates");
            }
            // every force term at the midpoint: the conservative ones (contact, bending) into
            // `fint`, the dissipative ones (the viscosity −D(x̄) v̄) into `fd`; the damping matrix
            // at the midpoint: its null space is the rigid motions of x̄, and a rotation's mean
            // velocity is rigid about x̄ (with D(x₀) it is not: a group turning at ω saw a
            // spurious curvature rate ∝ h ω² κ, a first-order time error growing with N,
            // docs/expand.md); its small net torque about the midpoint removed: momentum stays
            // exact
            let at = At {
                x: &xm,
                v: &vb,
                pairs: Some(cands),
                rod,
            };
            let (mut fint, mut fd) = (vec![Vec3::zeros(); n], vec![Vec3::zeros(); n]);
            for term in terms.all() {
                let f = if term.dissipative() {
                    &mut fd
                } else {
                    &mut fint
                };
                if !term.add_force(&at, f) {
                    return give_up("contact at the midpoint, or the rod's twist unbalanced");
                }
            }
            remove_rigid(&mut fd, &xm, m);
            let c1 = self.mech.constraint(&x1);
            let mut r = vec![0.0; 4 * n];
            for i in 0..n {
                let ri = (vb[i] - vp[i]) * m[i] - (fint[i] + fd[i]) * (0.5 * h);
                for c in 0..3 {
                    r[3 * i + c] = ri[c];
                }
            }
            let mut cmax: f64 = 0.0;
            for j in 0..n {
                let k = (j + 1) % n;
                // discrete gradient of the length: (e₀ + e₁)/(|e₀| + |e₁|)
                let (e0, e1) = (x0[k] - x0[j], x1[k] - x1[j]);
                let g = (e0 + e1) / (e0.norm() + e1.norm());
                for c in 0..3 {
                    r[3 * j + c] -= g[c] * lam[j];
                    r[3 * k + c] += g[c] * lam[j];
                }
                // elastic, Kelvin-Voigt: ασ = (c₀ + c₁)/2 + τ (c₁ − c₀)/h, scaled so that the
                // row's G block is the discrete gradient (symmetric matrix)
                r[3 * n + j] = if alpha[j] == 0.0 {
                    cmax = cmax.max(c1[j].abs());
                    c1[j] / h
                } else {
                    let k2 = 2.0 * self.mech.kv_time / h;
                    ((c0[j] + c1[j]) + k2 * (c1[j] - c0[j])) / (h * (1.0 + k2))
                        - 4.0 * alpha[j] / (h * h * (1.0 + k2)) * lam[j]
                };
            }
            if !r.iter().all(|v| v.is_finite()) {
                return give_up("non-finite residual");
            }
            if cmax <= len_tol && last_dx <= pos_tol {
                converged = Some(Midpoint {
                    vb: vb.clone(),
                    lam: lam.clone(),
                    x1,
                    fint,
                    fd,
                    iters: it,
                });
                break;
            }
            let neg: Vec<f64> = r.iter().map(|v| -v).collect();
            let d = kkt
                .solve(&neg)
                .map_err(|_| StepFail::Reject("Newton solve"))?;
            let prev_dx = last_dx;
            last_dx = (0..n)
                .map(|i| Vec3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]).norm() * h)
                .fold(0.0, f64::max);
            if let Some(acc) = accel.as_mut() {
                let z: Vec<f64> = vb
                    .iter()
                    .flat_map(|v| v.data.0[0])
                    .chain(lam.iter().copied())
                    .collect();
                let z1 = acc.next(&z, &d);
                for i in 0..n {
                    vb[i] = Vec3::new(z1[3 * i], z1[3 * i + 1], z1[3 * i + 2]);
                }
                lam.copy_from_slice(&z1[3 * n..]);
            } else {
                for i in 0..n {
                    vb[i] += Vec3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
                }
                for j in 0..n {
                    lam[j] += d[3 * n + j];
                }
            }
            // a growing correction or a failed length projection: the matrix is too far off
            // (the caller refreshes it) or the step too long
            if it == 0 {
                first_dx = last_dx;
            }
            let growing = last_dx > 100.0 * pos_tol
                && ((it >= 2 && last_dx > 4.0 * prev_dx) || (it >= 3 && last_dx > 0.5 * first_dx));
            if growing || project(&mut vb, &mut lam).is_err() {
                return Ok(None);
            }
        }
        Ok(converged)
    }

    /// The end velocity of the viscous term, made L-stable: `v₁ ← v₁ − P²(v₁ − v̄)` with
    /// `P = (M + h/2 D)⁻¹ h/2 D` (`v₁` the end velocity after the second magnetic half kick).
    /// A mode with `h D/M ≫ 1` (`P → I`), which the midpoint rule flips each step at full
    /// amplitude (`v₁ ≈ 2v̄ − v⁺`, amplification → −1), ends at its mean velocity `v̄`; for
    /// `h D/M ≪ 1` the change is `O((h D/M)² h)`, so the step stays second order. `D`
    /// annihilates rigid motion, and the correction's rigid part about `x₁` is removed:
    /// momentum is unchanged.
    fn viscous_end_velocity(
        &self,
        (x0, v0): (&[Vec3], &[Vec3]),
        x1: &[Vec3],
        vb: &[Vec3],
        h: f64,
        ws: &mut Workspace,
        v1: &mut [Vec3],
    ) -> std::result::Result<(), StepFail> {
        let n = x0.len();
        let m = &self.mech.mass;
        // `D` and `M + h/2 D` are those of the Newton matrix's last refresh, used only while
        // no segment has turned by more than 1e-3 rad since and the step is within 50% of
        // theirs (a `D` whose quintuples have turned damps their rigid motion), and only on a
        // nearly settled coil, deformation speed below 0.05 R/s: during a fast opening the
        // ringing is slaved to the motion, and the correction there set off failed Newton
        // solves (docs/expand.md, The step); the ringing builds up over long steps of a
        // settled coil
        if ws.viscous_dirs.len() != n || ws.viscous_h <= 0.0 || (h / ws.viscous_h - 1.0).abs() > 0.5
        {
            return Ok(());
        }
        if deformation_speed_of(x0, v0, m) > 0.05 * self.radius {
            return Ok(());
        }
        let dirs = Mechanics::directions(x0);
        if (0..n).any(|j| (dirs[j] - ws.viscous_dirs[j]).norm() > 1e-3) {
            return Ok(());
        }
        if ws.viscous_pending {
            self.factorize_viscous(ws)?;
            ws.viscous_pending = false;
        }
        let w: Vec<Vec3> = (0..n).map(|i| v1[i] - vb[i]).collect();
        // with the step size of the factorisation on both sides: the stiff limit P = I holds
        let hv = ws.viscous_h;
        let blocks = &ws.viscous_blocks;
        let solver = ws.viscous.as_mut().ok_or(StepFail::Reject("workspace"))?;
        let mut apply = |u: &[Vec3]| -> std::result::Result<Vec<Vec3>, StepFail> {
            let mut du = vec![Vec3::zeros(); n];
            for (r, c, b) in blocks {
                du[*r] += b * u[*c];
            }
            let rhs: Vec<f64> = du.iter().flat_map(|f| (f * (0.5 * hv)).data.0[0]).collect();
            let d = solver
                .solve(&rhs)
                .map_err(|_| StepFail::Reject("viscous end velocity"))?;
            Ok((0..n)
                .map(|i| Vec3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]))
                .collect())
        };
        let pw = apply(&w)?;
        let p2w = apply(&pw)?;
        let mut imp: Vec<Vec3> = (0..n).map(|i| p2w[i] * m[i]).collect();
        remove_rigid(&mut imp, x1, m);
        // the correction δ = M⁻¹ imp must not add kinetic energy: `P` is M-symmetric with
        // eigenvalues in [0, 1), but `KE(v₁ − αδ) − KE(v₁) = −α⟨v₁, δ⟩ + ½α²|δ|²` (M inner
        // product) has no sign (a decaying mode whose end velocity is below its mean gains
        // energy when lifted to the mean); applied in full when that is ≤ 0 at α = 1, else
        // scaled to the minimising α = ⟨v₁, δ⟩/|δ|² (< ½; none when ⟨v₁, δ⟩ ≤ 0), so it only
        // ever removes kinetic energy, which is dissipated
        let vd: f64 = (0..n).map(|i| imp[i].dot(&v1[i])).sum();
        let dd: f64 = (0..n).map(|i| imp[i].norm_squared() / m[i]).sum();
        let alpha = if 2.0 * vd >= dd {
            1.0
        } else if vd > 0.0 {
            vd / dd
        } else {
            0.0
        };
        for i in 0..n {
            v1[i] -= imp[i] / m[i] * alpha;
        }
        Ok(())
    }

    /// Factorise `M + h/2 D` (the kept damping blocks and step) for
    /// [`Self::viscous_end_velocity`].
    fn factorize_viscous(&self, ws: &mut Workspace) -> std::result::Result<(), StepFail> {
        let size = 3 * self.mech.mass.len();
        let (blocks, h) = (&ws.viscous_blocks, ws.viscous_h);
        KktSolver::factorize_kept(
            &mut ws.viscous,
            &mut ws.viscous_values,
            size,
            || (0..size).collect(),
            |t| {
                t.reset(9 * blocks.len() + size);
                push_mass(t, &self.mech.mass);
                push_blocks(t, blocks, 0.5 * h);
            },
        )
        .map_err(StepFail::Fatal)
    }

    /// One attempt of the step of length `h` from `st`, in the stages of the module doc:
    /// [`Self::first_half`] (rigid coils' kick and stage, shape damping, magnetic half kick),
    /// [`Self::implicit_stage`] (the midpoint stage with the Newton matrix's refresh policy),
    /// [`Self::exact_momentum`], [`Self::stage_books`] (dissipation and work of the stage),
    /// [`Self::end_checks`] (contact at the end, coil-coil clearance), [`Self::second_half`]
    /// (current law and magnetic half kick, the viscous end velocity, velocity projection,
    /// shape damping) and [`Self::error_estimate`]. The candidate and its error relative to
    /// `tolerance × R`.
    fn try_step(
        &self,
        st: &State,
        ws: &mut Workspace,
        h: f64,
    ) -> std::result::Result<(Trial, f64), StepFail> {
        let n = st.x.len();
        let x0 = to_v(&st.x);
        let v0 = to_v(&st.v);
        let rod = match (
            self.rod_frames(st).map_err(StepFail::Fatal)?,
            &self.mech.rod,
        ) {
            (Some(f), Some(r)) => Some(r.with_drag(&self.mech.rest, f, &x0, h)),
            _ => None,
        };
        let FirstHalf {
            f0,
            fb0,
            vp,
            bodies,
            mut dissipated,
        } = self.first_half(st, ws, &x0, &v0, h)?;
        let (
            Midpoint {
                mut vb,
                lam,
                mut x1,
                fint,
                fd,
                ..
            },
            cands,
        ) = self.implicit_stage(st, ws, (&x0, &vp), h, rod.as_ref())?;
        self.exact_momentum(&x0, &vp, &mut vb, &mut x1, h);
        let v1: Vec<Vec3> = (0..n).map(|i| vb[i] * 2.0 - vp[i]).collect();
        let mut work_internal =
            self.stage_books(&x0, &x1, &vb, (&fint, &fd), h, &mut dissipated)?;
        let (uc1, pairs1) = self.end_checks(st, &x1, &cands, &bodies.0, h)?;
        // the stored energies of the implicit forces at both ends, (bending, contact) (their
        // work at x̄ is exact only to O(h³): a stiff contact's share of the step's energy error)
        let uc0 = self
            .mech
            .contact_energy_of(&x0, &self.mech.contact_pairs(&x0, Some(&cands)));
        let (ub0, ub1, frame1, twist_loss) = self.bending_ends(rod.as_ref(), &x0, &x1)?;
        // the twist viscosity's loss: the rod's force in `fint` is `−∂(U + P)/∂x`, whose work
        // and the loss together are the energy `U` released
        dissipated += twist_loss;
        work_internal += twist_loss;
        let stored = ((ub0, uc0), (ub1, uc1));
        let second = self.second_half(
            st,
            ws,
            (&x0, &v0),
            (&x1, &vb, v1),
            (bodies, &fb0),
            (h, &pairs1),
            &mut dissipated,
        )?;
        // the magnetic force's work by the trapezoidal rule
        let f1 = &second.f1;
        let w_mag: f64 = (0..n)
            .map(|i| 0.5 * (f0[i] + f1[i]).dot(&(x1[i] - x0[i])))
            .sum::<f64>();
        let energy_err = self.energy_check(
            st,
            (&x0, &v0),
            (&x1, &second.v1),
            &second,
            (dissipated, work_internal, w_mag),
            stored,
        )?;
        let (err, accel) = self.error_estimate(st, ws, (&x0, &v0), (&x1, &second.v1), h)?;
        // rigid coils: the same predictor, filtered through their stage's Newton matrix
        let err = err.max(second.body_err * self.radius);
        // predictor error ≈ h²(h/6 + h_prev/4) ȧ; the method's local error ≈ h³ ȧ / 12
        let h_prev = if st.h_last > 0.0 { st.h_last } else { h };
        let err = err * h / (2.0 * h + 3.0 * h_prev) / (self.tolerance * self.radius);
        let err = err.max(energy_err);
        let mut new = st.clone();
        new.t = st.t + h;
        new.x = to_a(&x1);
        new.v = to_a(&second.v1);
        new.tension = lam.iter().map(|l| 2.0 * l / h).collect();
        new.current = second.current;
        new.inductance = second.inductance;
        if self.varying() {
            // the flux of the prescribed current (the energy check's scale)
            new.flux = second.inductance * second.current;
        }
        new.accel = accel;
        new.h_last = h;
        if let Some(f) = frame1 {
            new.frame = to_a(&f.u0);
        }
        new.rigid = second.bodies;
        let work = second.body_work + work_internal + w_mag;
        let trial = Trial {
            state: new,
            f1: second.f1_cache,
            fb1: second.fb1,
            dissipated,
            impulse: second.impulse,
            work,
        };
        Ok((trial, err))
    }

    /// Stage 1: the magnetic forces at the start (cached from the last step), the rigid coils'
    /// half kick by them and their implicit stage (the forces among them, tethers, springs,
    /// dampers, free rotation; their second half kick follows the flexible coil's), the shape
    /// damping over h/2 and the flexible coil's magnetic half kick `v⁺ = v₀ + h/2 M⁻¹F(x₀)`.
    fn first_half(
        &self,
        st: &State,
        ws: &Workspace,
        x0: &[Vec3],
        v0: &[Vec3],
        h: f64,
    ) -> std::result::Result<FirstHalf, StepFail> {
        let n = x0.len();
        let m = &self.mech.mass;
        let fatal = StepFail::Fatal;
        // both half kicks take the midpoint time's currents, so that a coil the lengths hold (a
        // ring whose current changes) gets no unbalanced kick; the flexible coil alone under a
        // prescribed current caches the force per unit I², a mixed system computes it afresh
        let t_mid = st.t + 0.5 * h;
        let (f0, fb0) = if self.varying() && !self.rigid.bodies.is_empty() {
            let i = self.supply_current(st.hold.as_ref(), t_mid);
            let f = self.magnetic_force(x0, i).map_err(fatal)?;
            self.with_bodies(x0, i, &st.rigid, f, t_mid)
                .map_err(fatal)?
        } else {
            let i_cache = if self.own_varying() { 1.0 } else { st.current };
            let (f0, fb0) = match (&ws.f_cons, &ws.b_cons) {
                (Some(f), Some(b)) if b.len() == self.rigid.bodies.len() => (f.clone(), b.clone()),
                _ => {
                    let f = self.magnetic_force(x0, i_cache).map_err(fatal)?;
                    self.with_bodies(x0, i_cache, &st.rigid, f, st.t)
                        .map_err(fatal)?
                }
            };
            let f0 = if self.own_varying() {
                let s = self.supply_current(st.hold.as_ref(), t_mid).powi(2);
                f0.iter().map(|f| f * s).collect()
            } else {
                f0
            };
            (f0, fb0)
        };
        let rig = &self.rigid;
        let mut bs = st.rigid.clone();
        rig.kick(&mut bs, &fb0, 0.5 * h);
        let (bs, body_diss, body_lu) = rig
            .stage(&bs, h)
            .ok_or(StepFail::Reject("rigid stage: Newton did not converge"))?;
        let mut va = v0.to_vec();
        shape_damp(x0, &mut va, m, self.mech.shape_damping * 0.5 * h);
        let ke0 = kinetic(v0, m);
        let ke_shape = kinetic(&va, m);
        let mut dissipated = booked_loss(ke0 - ke_shape, ke0, "shape damping")?;
        // the damped pairs at x₀: those the accepted step before found at its end
        let own;
        let pairs = match &ws.damped_end {
            Some((x, p)) if x.as_slice() == x0 => p,
            _ => {
                own = self.mech.dissipative_pairs(x0, None);
                &own
            }
        };
        self.mech.contact_damp_pairs(pairs, &mut va, 0.5 * h);
        dissipated += booked_loss(ke_shape - kinetic(&va, m), ke_shape, "contact damping")?;
        let vp: Vec<Vec3> = (0..n).map(|i| va[i] + f0[i] * (0.5 * h / m[i])).collect();
        Ok(FirstHalf {
            f0,
            fb0,
            vp,
            bodies: (bs, body_diss, body_lu),
            dissipated,
        })
    }

    /// The bending energies (J) at the step's ends `x0`, `x1`; for the rod its material frames
    /// at `x1`, the next step's reference, and the twist viscosity's loss (J). Quasi-static, the
    /// angles at their equilibrium at each end. With the viscosity, the angles `θ̄` of the
    /// midpoint `x̄` (minimising `U + P` there, as the stage's force did) advance by the
    /// midpoint rule to `θ₁ = 2θ̄`, and the loss is `4P(x̄, θ̄)`.
    #[allow(clippy::type_complexity)]
    fn bending_ends(
        &self,
        rod: Option<&Frames>,
        x0: &[Vec3],
        x1: &[Vec3],
    ) -> std::result::Result<(f64, f64, Option<Frames>, f64), StepFail> {
        let m = &self.mech;
        let fail = |_| StepFail::Reject("the rod's twist found no equilibrium");
        match (&m.rod, rod) {
            (Some(r), Some(fr)) if fr.drag > 0.0 => {
                let n = x0.len();
                let (e0, _) = r.energy_parts(m.ei, &m.rest, fr, x0, &vec![0.0; n]);
                let xm: Vec<Vec3> = (0..n).map(|i| (x0[i] + x1[i]) * 0.5).collect();
                let (_, thm, _) = r.condensed(m.ei, &m.rest, Some(fr), &xm).map_err(fail)?;
                let (_, p) = r.energy_parts(m.ei, &m.rest, fr, &xm, &thm);
                let th1: Vec<f64> = thm.iter().map(|t| 2.0 * t).collect();
                let (e1, _) = r.energy_parts(m.ei, &m.rest, fr, x1, &th1);
                Ok((e0, e1, Some(fr.advance(x1, &th1)), 4.0 * p))
            }
            (Some(r), Some(fr)) => {
                let (e0, ..) = r.condensed(m.ei, &m.rest, Some(fr), x0).map_err(fail)?;
                let (e1, th1, _) = r.condensed(m.ei, &m.rest, Some(fr), x1).map_err(fail)?;
                Ok((e0, e1, Some(fr.advance(x1, &th1)), 0.0))
            }
            _ => Ok((m.bending_energy(x0), m.bending_energy(x1), None, 0.0)),
        }
    }

    /// Stage 2: the implicit midpoint of the internal mechanics, chord Newton in
    /// `(v̄, λ = h σ/2)` ([`Self::midpoint_solve`]). The factorised Newton matrix is kept while
    /// the step size stays within 50% (for 50 steps at most) and Newton converges quickly, and
    /// refreshed (and the solve retried) when it does not; its first guess is the last step's
    /// internal acceleration. With the solution, the contact candidates of the step (segment
    /// pairs within reach while no node moves more than the step's margin).
    fn implicit_stage(
        &self,
        st: &State,
        ws: &mut Workspace,
        (x0, vp): (&[Vec3], &[Vec3]),
        h: f64,
        rod: Option<&Frames>,
    ) -> std::result::Result<(Midpoint, Candidates), StepFail> {
        let n = x0.len();
        let fatal = StepFail::Fatal;
        let lmin = self.mech.rest.iter().cloned().fold(f64::INFINITY, f64::min);
        let xscale = x0.iter().map(|p| p.amax()).fold(0.0, f64::max);
        // Newton stops when its last correction moves the nodes by 1% of the local error
        // tolerance and every inextensible length is within 1e-11 (or round-off) of its rest
        let tols = (
            1e-11 * lmin + 8.0 * f64::EPSILON * xscale,
            1e-2 * self.tolerance * self.radius,
        );
        let lam0: Vec<f64> = st.tension.iter().map(|s| 0.5 * h * s).collect();
        // first guess: the internal acceleration of the last step, (v̄ − v⁺)/h, carried over
        let vb0: Vec<Vec3> = match &ws.internal_accel {
            Some(a) if a.len() == n => (0..n).map(|i| vp[i] + a[i] * h).collect(),
            _ => vp.to_vec(),
        };
        // contact candidates for the whole step: no node moves more than `margin`
        let vmax = vp.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let margin = 2.0 * h * vmax + 0.25 * self.mech.wire_radius;
        let cands = self.mech.contact_candidates(x0, margin);
        for fresh in [false, true] {
            let stale = ws.kkt_kick.is_none()
                || ws.jac_h <= 0.0
                || (h / ws.jac_h - 1.0).abs() > 0.5
                || ws.jac_iters > 12
                || ws.jac_age >= 50;
            if fresh || stale {
                // Jacobian at the step's start, segment rows and damping at the predicted
                // midpoint (the damping at x₀ here, against D(x̄) in the residual, mistook the
                // quintuples' rotation for deformation and stalled the chord iteration)
                let xp: Vec<Vec3> = (0..n).map(|i| x0[i] + vp[i] * (0.5 * h)).collect();
                let (mut damping, mut stiffness) = (Vec::new(), Vec::new());
                for term in self.mech.terms().all() {
                    let at = At {
                        x: if term.dissipative() { &xp } else { x0 },
                        v: &[],
                        pairs: None,
                        rod,
                    };
                    match term.jacobian(&at) {
                        Jacobian::Damping(b) => damping.extend(b),
                        Jacobian::Stiffness(b) => stiffness.push(b),
                        Jacobian::None => {}
                    }
                }
                KktSolver::factorize_kept(
                    &mut ws.kkt_kick,
                    &mut ws.values,
                    4 * n,
                    || Self::kick_order(n),
                    |t| self.newton_matrix(x0, &xp, (&damping, &stiffness), &st.tension, h, t),
                )
                .map_err(fatal)?;
                if self.mech.damping > 0.0 {
                    ws.viscous_blocks = damping;
                    ws.viscous_pending = true;
                    ws.viscous_dirs = Mechanics::directions(&xp);
                    ws.viscous_h = h;
                }
                ws.jac_h = h;
                ws.jac_age = 0;
            }
            let kkt = ws.kkt_kick.as_mut().ok_or(StepFail::Reject("workspace"))?;
            // a fresh matrix contracts by about 0.07 per iteration, and plain chord Newton ends
            // closer to the solution than Anderson's extrapolation does at the same stopping
            // test: with friction's end impulses (which switch with the sliding direction) the
            // accelerated fresh solves cost the 1 m pop-up tent 5x the rejected steps
            let (max_it, depth) = if fresh || stale {
                (25, 0)
            } else {
                (16, ANDERSON_DEPTH)
            };
            if let Some(sol) = self.midpoint_solve(
                x0,
                vp,
                (vb0.clone(), lam0.clone()),
                h,
                tols,
                kkt,
                (max_it, depth),
                (&cands, margin),
                rod,
            )? {
                ws.jac_iters = sol.iters;
                ws.internal_accel = Some((0..n).map(|i| (sol.vb[i] - vp[i]) / h).collect());
                ws.jac_age += 1;
                return Ok((sol, cands));
            }
            if fresh || stale {
                break;
            }
        }
        Err(StepFail::Reject("Newton did not converge"))
    }

    /// Stage 3: the stage's impulse `M(v̄ − v⁺)` has no net force or torque about `x̄` but for
    /// Newton's stopping residual: remove its rigid part, so momentum and angular momentum are
    /// exact whatever the external forces (the correction is a rigid motion of order the Newton
    /// tolerance, which changes lengths at second order only); twice, as the correction moves
    /// `x̄`.
    fn exact_momentum(&self, x0: &[Vec3], vp: &[Vec3], vb: &mut [Vec3], x1: &mut [Vec3], h: f64) {
        let n = x0.len();
        let m = &self.mech.mass;
        for _ in 0..2 {
            let xb: Vec<Vec3> = (0..n).map(|i| (x0[i] + x1[i]) * 0.5).collect();
            let mut imp: Vec<Vec3> = (0..n).map(|i| (vb[i] - vp[i]) * m[i]).collect();
            remove_rigid(&mut imp, &xb, m);
            for i in 0..n {
                vb[i] = vp[i] + imp[i] / m[i];
                x1[i] = x0[i] + vb[i] * h;
            }
        }
    }

    /// The stage's books: the energy the dissipative force terms (`−h v̄·F_d`, the viscosity's
    /// `h v̄·D v̄`) and Kelvin-Voigt
    /// (`σ_d Δℓ = (τ/α)(Δℓ)²/h` per elastic segment) dissipate, added to `dissipated` (J); and
    /// the work of the implicit conservative forces `fint` (bending, contact) at the midpoint
    /// (J).
    fn stage_books(
        &self,
        x0: &[Vec3],
        x1: &[Vec3],
        vb: &[Vec3],
        (fint, fd): (&[Vec3], &[Vec3]),
        h: f64,
        dissipated: &mut f64,
    ) -> std::result::Result<f64, StepFail> {
        let n = x0.len();
        // the dissipative terms' work over the stage, −h v̄·F_d (the viscosity's h v̄·D(x̄)v̄,
        // D positive semi-definite)
        *dissipated += booked_loss(
            -(h * (0..n).map(|i| vb[i].dot(&fd[i])).sum::<f64>()),
            h * (0..n).map(|i| vb[i].norm() * fd[i].norm()).sum::<f64>(),
            "bending viscosity",
        )?;
        if self.mech.kv_time > 0.0 {
            let (c0, c1) = (self.mech.constraint(x0), self.mech.constraint(x1));
            *dissipated += (0..n)
                .filter(|&j| self.mech.compliance[j] > 0.0)
                .map(|j| self.mech.kv_time / self.mech.compliance[j] * (c1[j] - c0[j]).powi(2) / h)
                .sum::<f64>();
        }
        Ok((0..n).map(|i| fint[i].dot(&(x1[i] - x0[i]))).sum())
    }

    /// The end position's checks, before any O(N²) work: non-adjacent wire within 2a rejects
    /// the step (retried shorter); another coil within 2a ends the run (contact between coils
    /// is not modelled). Returns the contact energy at `x₁` (J) and the pairs within the barrier
    /// range there ([`Mechanics::contact_pairs`] among the step's candidates `cands`).
    #[allow(clippy::type_complexity)]
    fn end_checks(
        &self,
        st: &State,
        x1: &[Vec3],
        cands: &Candidates,
        bs: &crate::system::rigid::RigidState,
        h: f64,
    ) -> std::result::Result<(f64, Vec<(usize, usize, f64, f64, f64)>), StepFail> {
        let pairs = self.mech.contact_pairs(x1, Some(cands));
        let uc1 = self.mech.contact_energy_of(x1, &pairs);
        if !uc1.is_finite() {
            return Err(StepFail::Reject("contact at the end"));
        }
        let rig = &self.rigid;
        if !rig.bodies.is_empty() {
            let (d, a, b) = crate::system::coupling::clearance(x1, rig, bs);
            let two_a = 2.0 * self.mech.wire_radius.max(rig.bodies[b - 1].wire_radius_m);
            if d < two_a {
                return Err(StepFail::Fatal(HoopError::geometry(
                    &rig.bodies[b - 1].name,
                    format!(
                        "at t = {:.6} s coils {a} and {b} are {d:.3e} m apart, closer than \
                         2a = {two_a:.3e} m: contact between different coils is not modelled",
                        st.t + h
                    ),
                )));
            }
        }
        Ok((uc1, pairs))
    }

    /// Stage 4: the current law and the magnetic forces at `x₁` (the spline model's
    /// inductance, O(N²), is needed every step only when it sets the current), the rigid coils'
    /// second half kick (their work by the trapezoidal rule, with the work among them in their
    /// stage), the flexible coil's `v₁ = 2v̄ − v⁺ + h/2 M⁻¹F(x₁)`, the L-stable end velocity of
    /// the viscous term, the projection on `G(x₁) v = 0` and the shape damping over h/2; the
    /// kinetic energy those remove and the rigid coils' dampers dissipate is added to
    /// `dissipated` (J).
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn second_half(
        &self,
        st: &State,
        ws: &mut Workspace,
        (x0, v0): (&[Vec3], &[Vec3]),
        (x1, vb, mut v1): (&[Vec3], &[Vec3], Vec<Vec3>),
        ((mut bs, body_diss, body_lu), fb0): (RigidStage, &[Wrench]),
        (h, pairs1): (f64, &[(usize, usize, f64, f64, f64)]),
        dissipated: &mut f64,
    ) -> std::result::Result<SecondHalf, StepFail> {
        let n = x0.len();
        let m = &self.mech.mass;
        let fatal = StepFail::Fatal;
        let rig = &self.rigid;
        let t_mid = st.t + 0.5 * h;
        let (l1, i1, f1, f1_cache) = if self.varying() {
            // the force per unit I² at x₁, the kick at the midpoint time's currents
            let (l1, g1) = self.unit_magnetics(x1).map_err(fatal)?;
            let hold = st.hold.as_ref();
            let s = self.supply_current(hold, t_mid).powi(2);
            let f1 = g1.iter().map(|g| g * s).collect();
            (l1, self.supply_current(hold, st.t + h), f1, g1)
        } else {
            let (l1, i1, f1) = self.magnetics_at(x1, st, st.t + h).map_err(fatal)?;
            (l1, i1, f1, Vec::new())
        };
        let (f1, fb1) = if self.varying() {
            let i = self.supply_current(st.hold.as_ref(), t_mid);
            self.with_bodies(x1, i, &bs, f1, t_mid).map_err(fatal)?
        } else {
            self.with_bodies(x1, i1, &bs, f1, st.t + h).map_err(fatal)?
        };
        let f1_cache = if self.own_varying() {
            f1_cache
        } else {
            f1.clone()
        };
        let (kick_work, body_err) =
            rig.finish(&st.rigid, &mut bs, (fb0, &fb1), h, body_lu.as_ref());
        let body_work = kick_work + rig.magnetic_work(&st.rigid, &bs);
        bs.t = st.t + h;
        *dissipated += body_diss;
        if !rig.finite(&bs) {
            return Err(StepFail::Reject("rigid state not finite"));
        }
        for i in 0..n {
            v1[i] += f1[i] * (0.5 * h / m[i]);
        }
        // the end velocity's corrections, each booked apart: the viscous end velocity and the
        // shape damping dissipate, the velocity projection is the constraint impulses' loss
        let before = kinetic(&v1, m);
        if self.mech.damping > 0.0 {
            self.viscous_end_velocity((x0, v0), x1, vb, h, ws, &mut v1)?;
        }
        let ke_visc = kinetic(&v1, m);
        *dissipated += booked_loss(before - ke_visc, before, "viscous end velocity")?;
        // every pair within 3a at x₁ is among the step's candidates (end_checks found them)
        let pairs = self.mech.dissipative_pairs_of(x1, pairs1);
        self.mech.contact_damp_pairs(&pairs, &mut v1, 0.5 * h);
        // Coulomb friction over the whole step at its end: the limit `μ_f N h` is reached
        // only against the velocity the step built up (split in halves, a pair at rest at the
        // start would stick only below `μ_f N/2`)
        let ke_damp = kinetic(&v1, m);
        *dissipated += booked_loss(ke_visc - ke_damp, ke_visc, "contact damping")?;
        // friction and the lengths' velocity projection, alternated (block Gauss-Seidel on
        // the least kinetic energy over both impulses): the projection removes what the
        // friction impulses put across the segments, and the friction then acts again on what
        // is left, within the Coulomb disks of its total impulses
        let frictional = self.mech.friction > 0.0 && !pairs.is_empty();
        let mut lambda = Vec::new();
        let mut ke = ke_damp;
        let mut impulse = 0.0;
        for pass in 0..FRICTION_PASSES {
            // the later passes start from the last impulses: a few sweeps each
            let sweeps = if pass == 0 {
                FRICTION_SWEEPS
            } else {
                FRICTION_PASS_SWEEPS
            };
            let start = self
                .mech
                .contact_friction_from(&pairs, &mut v1, h, &mut lambda, sweeps);
            let ke_fric = kinetic(&v1, m);
            *dissipated += booked_loss(ke - ke_fric, ke, "friction")?;
            self.project_velocity(x1, &mut v1)?;
            ke = kinetic(&v1, m);
            impulse += booked_loss(ke_fric - ke, ke_fric, "velocity projection")?;
            if !frictional || (pass > 0 && start <= FRICTION_PASS_TOLERANCE) {
                break;
            }
        }
        ws.damped_end = Some((x1.to_vec(), pairs));
        shape_damp(x1, &mut v1, m, self.mech.shape_damping * 0.5 * h);
        *dissipated += booked_loss(ke - kinetic(&v1, m), ke, "shape damping")?;
        if v1.iter().any(|v| !v.norm().is_finite()) {
            return Err(StepFail::Reject("non-finite velocity"));
        }
        Ok(SecondHalf {
            v1,
            f1,
            f1_cache,
            fb1,
            current: i1,
            inductance: l1,
            bodies: bs,
            body_work,
            body_err,
            body_diss,
            impulse,
        })
    }

    /// The step's own work balance, `ΔKE + ΔU_el + losses − W_forces` (the magnetic force's
    /// work by the trapezoidal rule, bending and contact at `x̄`; the tensions' work is `−ΔU_el`
    /// exactly), is the splitting's O(h³) error. A step that creates more than 1e-4 of the
    /// magnetic energy `½ Φ I` (or of the mechanical energy at its start, where that is larger:
    /// a coil with little or no current) is not dynamics but a broken sub-step, and is retried
    /// shorter: the position error estimate cannot see it, since a velocity error δv moves the
    /// nodes by `h δv` only and shorter steps pass it. (A damping force that was not
    /// dissipative once took steps of 1e-8 s that created 19 J each, issue 21.)
    ///
    /// Returned: the step's error relative to `energy_tolerance` times the energy it exchanges
    /// (`|W_internal| + |W_mag| + losses`, at least 1e-6 of that scale), to the power 3/2 so that
    /// it scales with `h` as the position error does. The position tolerance is relative to `R`:
    /// on a 10 m coil whose lobes are 0.06-0.8 m it let the energy balance reach 1.8e-3 in the
    /// first 10 ms (issue 21); this bound holds the sum of the steps' errors to about
    /// `energy_tolerance` of the energy moved.
    fn energy_check(
        &self,
        st: &State,
        (x0, v0): (&[Vec3], &[Vec3]),
        (x1, v1): (&[Vec3], &[Vec3]),
        second: &SecondHalf,
        (dissipated, work_internal, w_mag): (f64, f64, f64),
        ((bend0, contact0), (bend1, contact1)): ((f64, f64), (f64, f64)),
    ) -> std::result::Result<f64, StepFail> {
        let m = &self.mech.mass;
        let diss = dissipated - second.body_diss;
        let (ke0, ue0) = (kinetic(v0, m), self.mech.elastic_energy(x0));
        let moved =
            (kinetic(v1, m) - ke0) + (self.mech.elastic_energy(x1) - ue0) + diss + second.impulse;
        let created = moved - (work_internal + w_mag);
        // at constant current Φ I is L₀ I₀², at persistent current L I²; with little or no
        // current the mechanical energy at the step's start is the scale
        let mech = ke0 + ue0 + bend0;
        let scale = (0.5 * (st.flux * st.current).abs()).max(mech);
        if created > 1e-4 * scale {
            return Err(StepFail::Reject("energy created in the step"));
        }
        // the error relative to the energy the step exchanges falls as h² (a local O(h³)
        // error against O(h) exchanged): to the power 3/2 it scales as the position error.
        // The floor, 1e-6 of the energy scale, is far above the books' noise that no step
        // length reduces (the lengths restored to 1e-11, Newton's own tolerance: ~1e-12 of
        // ½LI² per step)
        let exchanged =
            (work_internal.abs() + w_mag.abs() + diss + second.impulse).max(1e-6 * scale);
        if exchanged <= 0.0 {
            return Ok(0.0);
        }
        // the books' own error of the step: the stored energies' change in place of the
        // implicit forces' work, and the magnetic energy's in place of the trapezoidal work
        // where the current is the coil's own (alone, no profile: ½I²ΔL at constant current,
        // ½Φ²(1/L₀ − 1/L₁) at persistent flux)
        let released = self.own_release(st, second.inductance).unwrap_or(w_mag);
        let books = moved + ((bend1 + contact1) - (bend0 + contact0)) - released;
        let err = created.abs().max(books.abs());
        Ok((err / (self.energy_tolerance * exchanged)).powf(1.5))
    }

    /// The error estimate: the distance from the Taylor predictor with the last step's mean
    /// acceleration, filtered through the Newton matrix (stiff components, which the implicit
    /// stage damps or holds bounded, do not limit the step), in m; and the step's mean
    /// accelerations `(v₁ − v₀)/h` (m/s², the next predictor).
    #[allow(clippy::type_complexity)]
    fn error_estimate(
        &self,
        st: &State,
        ws: &mut Workspace,
        (x0, v0): (&[Vec3], &[Vec3]),
        (x1, v1): (&[Vec3], &[Vec3]),
        h: f64,
    ) -> std::result::Result<(f64, Vec<[f64; 3]>), StepFail> {
        let n = x0.len();
        let m = &self.mech.mass;
        let mut rhs = vec![0.0; 4 * n];
        for i in 0..n {
            let a = st.accel.get(i).map_or(Vec3::zeros(), |a| Vec3::from(*a));
            let e = x1[i] - x0[i] - v0[i] * h - a * (0.5 * h * h);
            for c in 0..3 {
                rhs[3 * i + c] = m[i] * e[c];
            }
        }
        let ef = ws
            .kkt_kick
            .as_mut()
            .ok_or(StepFail::Reject("error filter"))?
            .solve(&rhs)
            .map_err(|_| StepFail::Reject("error filter"))?;
        let mut err: f64 = 0.0;
        let mut accel = Vec::with_capacity(n);
        for i in 0..n {
            err = err.max(Vec3::new(ef[3 * i], ef[3 * i + 1], ef[3 * i + 2]).norm());
            let a = (v1[i] - v0[i]) / h;
            accel.push([a.x, a.y, a.z]);
        }
        Ok((err, accel))
    }
}

/// Push the lumped masses `m` (kg) as the diagonal of a 3N-row block.
fn push_mass(t: &mut dyn Entries, m: &[f64]) {
    for (i, mi) in m.iter().enumerate() {
        for c in 0..3 {
            t.push(3 * i + c, 3 * i + c, *mi);
        }
    }
}

/// Push `s` times the 3x3 node blocks `blocks`.
fn push_blocks(t: &mut dyn Entries, blocks: &Blocks, s: f64) {
    for (r, c, b) in blocks {
        t.push_block(*r, *c, b, s);
    }
}

/// The cyclic tridiagonal `G_r M⁻¹ G_cᵀ` (lower, diagonal, upper) of segment rows: row j has
/// `−r_j` at node j and `+r_j` at node j+1, `G_c` likewise from `cols`.
fn segment_schur(rows: &[Vec3], cols: &[Vec3], m: &[f64]) -> [Vec<f64>; 3] {
    let n = rows.len();
    let (mut lo, mut di, mut up) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let k = (j + 1) % n;
        let jm = (j + n - 1) % n;
        di[j] = rows[j].dot(&cols[j]) * (1.0 / m[j] + 1.0 / m[k]);
        lo[j] = -rows[j].dot(&cols[jm]) / m[j];
        up[j] = -rows[j].dot(&cols[k]) / m[k];
    }
    [lo, di, up]
}

/// `u ← u − M⁻¹Gᵀμ` for segment rows along `dirs` (node j gets `+dirs_j μ_j/m_j`, node j+1
/// `−dirs_j μ_j/m_{j+1}`): equal and opposite impulses along each segment.
fn add_segment_impulses(dirs: &[Vec3], mu: &[f64], m: &[f64], u: &mut [Vec3]) {
    let n = u.len();
    for j in 0..n {
        let k = (j + 1) % n;
        u[j] += dirs[j] * (mu[j] / m[j]);
        u[k] -= dirs[j] * (mu[j] / m[k]);
    }
}
