//! The implicit integrator of a flexible coil (seed §3.4.6, PHYSICS.md §2-3).
//!
//! One step of length `h` from `(x, v)`:
//! 1. damping half-step `(M + h/2 D) v' = M v` with the inextensible rows `G v' = 0` (one sparse
//!    KKT solve; D is the deformation-only damping of [`crate::mechanics`]);
//! 2. kick `v⁺ = v' + h/2 M⁻¹ F(x)` and drift `x₁ = x + h v⁺ − h²/2 M⁻¹ Gᵀ(x) σ` with the tensions
//!    `σ` solving `c(x₁) = α σ` by Newton (cyclic tridiagonal, O(N)): inextensible rows hold
//!    their length to round-off, elastic rows take the tension at the end of the step
//!    (unconditionally stable, so the axial wave speed never limits the step);
//! 3. kick `(M + h²/4 K_b) v₁ = M v½ + h/2 (F(x₁) − Gᵀσ_el)` with `G(x₁) v₁ = 0` (KKT; `K_b` the
//!    Gauss-Newton bending stiffness, which makes bending implicit);
//! 4. damping half-step as in 1.
//!
//! Without damping, bending or elastic rows this is RATTLE, symplectic and time-reversible. The
//! magnetic force `F` is explicit (lagged), with its net force and torque, a discretisation
//! residual, removed so that momentum is conserved exactly. The local error estimate
//! `h²/6 max |a₁ − a₀|` (change of node acceleration over the step) controls the step size
//! against `tolerance × R`, `R = P/2π`; steps that bring non-adjacent wire closer than `2a` are
//! rejected and retried at a quarter of the length.

use crate::error::{HoopError, Result};
use crate::kkt::KktSolver;
use crate::magnetics::self_force::{self_force, self_inductance, SelfForceParams};
use crate::mechanics::{Mechanics, Quintuples};
use crate::Vec3;
use faer::sparse::Triplet;
use nalgebra::Matrix3;

/// Which current is held during the motion (PHYSICS.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CurrentMode {
    /// A supply holds the current: energy `KE + U − ½ L I²` is conserved (with supply work).
    #[default]
    Constant,
    /// A closed superconducting loop: the flux `Φ = L I` is conserved, `I = Φ / L`.
    Persistent,
}

/// Everything constant during a run of one flexible coil.
#[derive(Debug, Clone)]
pub struct ExpandModel {
    /// Internal mechanics.
    pub mech: Mechanics,
    /// Magnetic parameters; `current_a` is the initial effective current.
    pub magnetic: SelfForceParams,
    /// Current law.
    pub mode: CurrentMode,
    /// Length scale `R = P / 2π` (m).
    pub radius: f64,
    /// Local error tolerance, relative to `R`.
    pub tolerance: f64,
    /// Largest step (s).
    pub dt_max: f64,
    /// Coils held fixed nearby, with their effective currents (A): their Biot-Savart force
    /// ([`crate::magnetics::mutual::mutual_force`]) acts on the flexible coil. Their mutual
    /// energy is not in the energy diagnostics.
    pub external: Vec<(crate::geometry::Polyline, f64)>,
}

/// The evolving state.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Node positions (m).
    pub x: Vec<[f64; 3]>,
    /// Node velocities (m/s).
    pub v: Vec<[f64; 3]>,
    /// Segment tensions (N), the multipliers of the last step.
    pub tension: Vec<f64>,
    /// Effective current (A).
    pub current: f64,
    /// Flux `L I` (Wb), conserved in persistent mode.
    pub flux: f64,
    /// Inductance at `x` (H); at constant current refreshed at outputs only
    /// ([`ExpandModel::refresh`]).
    pub inductance: f64,
    /// Inductance at the start (H).
    pub inductance0: f64,
    /// Next step size (s).
    pub dt: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Work done by the supply, `I² (L − L0)` at constant current (J); refreshed with
    /// `inductance`.
    pub supply_work: f64,
    /// Energy dissipated by damping (J).
    pub dissipated: f64,
    /// Largest node acceleration over the last step, `|v₁ − v₀| / h` (m/s²).
    pub max_accel: f64,
    /// Energy balance reference: total energy at the start (J).
    pub energy0: f64,
    /// Kinetic + elastic energy at the start (J), the integrator-only balance reference.
    pub energy0_mech: f64,
    /// Work done on the nodes by the explicit forces (magnetic, bending, contact), by the
    /// trapezoidal rule over each step (J): the integrator-only balance
    /// `KE + U_el + W_diss − W_forces = const` isolates time-stepping error from the
    /// force-versus-inductance consistency of the spatial discretisation.
    pub work_forces: f64,
}

/// Why a step attempt failed.
enum StepFail {
    Reject,
    Fatal(HoopError),
}

/// Reusable scratch: symbolic factorisations (the sparsity never changes during a run).
#[derive(Default)]
pub struct Workspace {
    kkt_damp: Option<KktSolver>,
    kkt_kick: Option<KktSolver>,
    f_cons: Option<Vec<Vec3>>,
    /// Quintuple projectors at the current positions (reused by the next step).
    quint: Option<Quintuples>,
}

/// Sparse 3x3 blocks `(row node, column node, block)`.
pub type Blocks = [(usize, usize, Matrix3<f64>)];

fn to_v(a: &[[f64; 3]]) -> Vec<Vec3> {
    a.iter().map(|p| Vec3::from(*p)).collect()
}
fn to_a(a: &[Vec3]) -> Vec<[f64; 3]> {
    a.iter().map(|p| [p.x, p.y, p.z]).collect()
}

impl ExpandModel {
    /// Inextensible rows (segments with zero compliance).
    fn rows(&self) -> Vec<usize> {
        (0..self.mech.len())
            .filter(|&j| self.mech.compliance[j] == 0.0)
            .collect()
    }

    /// Magnetic force at `x` for effective current `i_eff`, with net force and torque removed.
    pub fn magnetic_force(&self, x: &[Vec3], i_eff: f64) -> Result<Vec<Vec3>> {
        let coil = crate::geometry::Polyline::new(x.to_vec())?;
        let mut p = self.magnetic;
        p.current_a = i_eff;
        let mut f = self_force(&coil, &p);
        remove_rigid(&mut f, x, &self.mech.mass);
        for (src, i_src) in &self.external {
            let m = crate::magnetics::mutual::mutual_force(
                &coil,
                i_eff,
                src,
                *i_src,
                p.order,
                Vec3::zeros(),
            );
            for (a, b) in f.iter_mut().zip(&m.node_force) {
                *a += b;
            }
        }
        Ok(f)
    }

    /// Inductance at `x` (H).
    pub fn inductance(&self, x: &[Vec3]) -> Result<f64> {
        let coil = crate::geometry::Polyline::new(x.to_vec())?;
        Ok(self_inductance(&coil, &self.magnetic))
    }

    /// Current for positions with inductance `l`.
    fn current_for(&self, st: &State, l: f64) -> f64 {
        match self.mode {
            CurrentMode::Constant => self.magnetic.current_a,
            CurrentMode::Persistent => st.flux / l,
        }
    }

    /// Conservative forces (magnetic + bending + contact) and the contact energy.
    fn forces(&self, x: &[Vec3], i_eff: f64) -> Result<(Vec<Vec3>, f64)> {
        let mut f = vec![Vec3::zeros(); x.len()];
        let uc = self.mech.add_contact_force(x, &mut f);
        self.add_smooth_forces(x, i_eff, &mut f)?;
        Ok((f, uc))
    }

    /// Add the magnetic and bending forces at `x` to `f`.
    fn add_smooth_forces(&self, x: &[Vec3], i_eff: f64, f: &mut [Vec3]) -> Result<()> {
        for (a, b) in f.iter_mut().zip(self.magnetic_force(x, i_eff)?) {
            *a += b;
        }
        self.mech.add_bending_force(x, f);
        Ok(())
    }

    /// A state at rest at `x` (m).
    pub fn initial_state(&self, x: &[Vec3], ws: &mut Workspace) -> Result<State> {
        let l = self.inductance(x)?;
        let i0 = self.magnetic.current_a;
        let (f, uc) = self.forces(x, i0)?;
        ws.f_cons = Some(f);
        let n = x.len();
        let mut st = State {
            t: 0.0,
            x: to_a(x),
            v: vec![[0.0; 3]; n],
            tension: vec![0.0; n],
            current: i0,
            flux: l * i0,
            inductance: l,
            inductance0: l,
            dt: 1e-5 * self.radius.max(1e-3),
            steps: 0,
            rejected: 0,
            supply_work: 0.0,
            dissipated: 0.0,
            max_accel: 0.0,
            energy0: 0.0,
            energy0_mech: 0.0,
            work_forces: 0.0,
        };
        let e = self.energy(&st, uc);
        st.energy0 = e.total;
        st.energy0_mech = e.kinetic + e.elastic;
        Ok(st)
    }

    /// Bring the inductance and the supply work of a state up to date (constant current keeps
    /// them lazily; see [`ExpandModel::step`]).
    pub fn refresh(&self, st: &mut State) -> Result<()> {
        if self.mode == CurrentMode::Constant {
            let x = to_v(&st.x);
            st.inductance = self.inductance(&x)?;
            st.supply_work = st.current * st.current * (st.inductance - st.inductance0);
        }
        Ok(())
    }

    /// Energies of a state; `contact` the contact barrier energy (J).
    pub fn energy(&self, st: &State, contact: f64) -> Energy {
        let x = to_v(&st.x);
        let kinetic: f64 =
            st.v.iter()
                .zip(&self.mech.mass)
                .map(|(v, m)| 0.5 * m * Vec3::from(*v).norm_squared())
                .sum();
        let elastic = self.mech.elastic_energy(&x);
        let bending = self.mech.bending_energy(&x);
        let magnetic = match self.mode {
            CurrentMode::Constant => 0.5 * st.inductance * st.current * st.current,
            CurrentMode::Persistent => st.flux * st.flux / (2.0 * st.inductance),
        };
        // with a supply, the magnetic potential energy is −½ L I² (the supply does I² ΔL)
        let total =
            kinetic + elastic + bending + contact + magnetic + st.dissipated - st.supply_work;
        Energy {
            kinetic,
            elastic,
            bending,
            contact,
            magnetic,
            total,
        }
    }

    /// Advance by one accepted step (retrying with smaller steps as needed).
    pub fn step(&self, st: &mut State, ws: &mut Workspace) -> Result<()> {
        let mut h = st.dt.min(self.dt_max);
        loop {
            if h < 1e-14 * self.radius.max(1.0) {
                return Err(HoopError::param(
                    "solver",
                    format!("step size fell below 1e-14 s at t = {:.6e} s (stiffness or contact the step control cannot resolve)", st.t),
                ));
            }
            match self.try_step(st, ws, h) {
                Ok((_, _, _, err)) if !err.is_finite() => {
                    if std::env::var_os("HOOP_DEBUG").is_some() {
                        eprintln!("non-finite error estimate at h = {h:e}");
                    }
                    st.rejected += 1;
                    h *= 0.25;
                }
                Ok((new, f_new, q_new, err)) => {
                    let tol = self.tolerance * self.radius;
                    if err <= tol {
                        *st = new;
                        ws.f_cons = Some(f_new);
                        ws.quint = Some(q_new);
                        st.steps += 1;
                        let fac = if err > 0.0 {
                            (0.9 * (tol / err).powf(1.0 / 3.0)).clamp(0.3, 2.0)
                        } else {
                            2.0
                        };
                        st.dt = (h * fac).min(self.dt_max);
                        return Ok(());
                    }
                    st.rejected += 1;
                    if std::env::var_os("HOOP_DEBUG").is_some() {
                        eprintln!("reject: h = {h:e}, error {err:e} > tolerance {tol:e}");
                    }
                    h *= (0.9 * (tol / err).powf(1.0 / 3.0)).clamp(0.1, 0.7);
                }
                Err(StepFail::Reject) => {
                    if std::env::var_os("HOOP_DEBUG").is_some() {
                        eprintln!("reject: h = {h:e} (contact, Newton or a non-finite state)");
                    }
                    st.rejected += 1;
                    h *= 0.25;
                }
                Err(StepFail::Fatal(e)) => return Err(e),
            }
        }
    }

    /// Damping half-step with velocity projection: `[M + τ D, Gᵀ; G, 0] [v'; μ] = [M v; 0]`.
    #[allow(clippy::too_many_arguments)]
    fn damp_project(
        &self,
        x: &[Vec3],
        quint: &Quintuples,
        v: &[Vec3],
        tau: f64,
        stiff: Option<(&Blocks, f64)>,
        extra_rhs: Option<&[Vec3]>,
        cache: &mut Option<KktSolver>,
    ) -> Result<Vec<Vec3>> {
        let n = x.len();
        let rows = self.rows();
        let m = &self.mech.mass;
        let size = 3 * n + rows.len();
        let mut t = Vec::with_capacity(9 * 9 * n + 12 * rows.len() + 3 * n);
        for (i, mi) in m.iter().enumerate() {
            for c in 0..3 {
                t.push(Triplet::new(3 * i + c, 3 * i + c, *mi));
            }
        }
        let mut add_blocks = |blocks: &Blocks, s: f64| {
            for (r, c, b) in blocks {
                for a in 0..3 {
                    for bb in 0..3 {
                        t.push(Triplet::new(3 * r + a, 3 * c + bb, s * b[(a, bb)]));
                    }
                }
            }
        };
        if tau > 0.0 && self.mech.damping > 0.0 {
            add_blocks(&self.mech.damping_blocks(quint), tau);
        }
        if let Some((kb, s)) = stiff {
            add_blocks(kb, s);
        }
        let dirs = Mechanics::directions(x);
        for (r, &j) in rows.iter().enumerate() {
            let e = dirs[j];
            let k = (j + 1) % n;
            for c in 0..3 {
                for (node, sgn) in [(j, -1.0), (k, 1.0)] {
                    t.push(Triplet::new(3 * n + r, 3 * node + c, sgn * e[c]));
                    t.push(Triplet::new(3 * node + c, 3 * n + r, sgn * e[c]));
                }
            }
        }
        let mut rhs = vec![0.0; size];
        for i in 0..n {
            for c in 0..3 {
                rhs[3 * i + c] = m[i] * v[i][c] + extra_rhs.map_or(0.0, |e| e[i][c]);
            }
        }
        if !cache.as_ref().is_some_and(|c| c.fits(size, &t)) {
            // each segment's multiplier right after its second node: banded elimination
            let mut fwd = Vec::with_capacity(size);
            let mut after = vec![Vec::new(); n];
            for (r, &j) in rows.iter().enumerate() {
                after[(j + 1) % n].push(3 * n + r);
            }
            for (i, extra) in after.iter().enumerate() {
                fwd.extend([3 * i, 3 * i + 1, 3 * i + 2]);
                fwd.extend(extra);
            }
            *cache = Some(KktSolver::new(size, &fwd, &t)?);
        }
        let solver = cache
            .as_mut()
            .ok_or_else(|| HoopError::param("solver", "sparse workspace missing"))?;
        let sol = solver.solve(&t, &rhs)?;
        Ok((0..n)
            .map(|i| Vec3::new(sol[3 * i], sol[3 * i + 1], sol[3 * i + 2]))
            .collect())
    }

    /// Newton solve of the drift: `x₁ = y − h²/2 M⁻¹ G(x)ᵀ σ` with `c(x₁) = α σ`.
    fn drift(
        &self,
        x: &[Vec3],
        y: &[Vec3],
        h: f64,
        sigma0: &[f64],
    ) -> std::result::Result<(Vec<Vec3>, Vec<f64>), StepFail> {
        let n = x.len();
        let m = &self.mech.mass;
        let alpha = &self.mech.compliance;
        let g0 = Mechanics::directions(x);
        let k = 0.5 * h * h;
        let mut sigma = sigma0.to_vec();
        let pos = |sigma: &[f64]| -> Vec<Vec3> {
            let mut x1 = y.to_vec();
            for j in 0..n {
                let jp = (j + 1) % n;
                // force -G^T sigma: node j gets +sigma e, node j+1 gets -sigma e
                x1[j] += g0[j] * (k * sigma[j] / m[j]);
                x1[jp] -= g0[j] * (k * sigma[j] / m[jp]);
            }
            x1
        };
        // converged when every length is within 1e-12 of its rest length, or within the
        // round-off of lengths computed from coordinates of size |x|
        let lmin = self.mech.rest.iter().cloned().fold(f64::INFINITY, f64::min);
        let xscale = y.iter().map(|p| p.amax()).fold(0.0, f64::max);
        let thresh = 1e-12 * lmin + 8.0 * f64::EPSILON * xscale;
        for _ in 0..30 {
            let x1 = pos(&sigma);
            let c = self.mech.constraint(&x1);
            let r: Vec<f64> = (0..n).map(|j| c[j] - alpha[j] * sigma[j]).collect();
            let rmax = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if !rmax.is_finite() {
                return Err(StepFail::Reject);
            }
            if rmax <= thresh {
                return Ok((x1, sigma));
            }
            // dr_j/dsigma_l = G1_j . d x1/dsigma_l - alpha_j delta_jl
            let g1 = Mechanics::directions(&x1);
            let (mut lo, mut di, mut up) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for j in 0..n {
                let jp = (j + 1) % n;
                let jm = (j + n - 1) % n;
                // x1_j depends on sigma_j (+) and sigma_{j-1} (-); x1_{j+1} on sigma_j (-), sigma_{j+1} (+)
                // c_j = |x1_{j+1} - x1_j|
                let dd = -g1[j].dot(&g0[j]) * k * (1.0 / m[jp] + 1.0 / m[j]) - alpha[j];
                let dl = g1[j].dot(&g0[jm]) * k / m[j]; // via x1_j from sigma_{j-1}
                let du = g1[j].dot(&g0[jp]) * k / m[jp]; // via x1_{j+1} from sigma_{j+1}
                di[j] = dd;
                lo[j] = dl;
                up[j] = du;
            }
            let neg: Vec<f64> = r.iter().map(|v| -v).collect();
            // cyclic tridiagonal: O(N) Thomas + Sherman-Morrison
            let d = if n >= 3 {
                crate::geometry::spline::solve_cyclic_tridiagonal(&lo, &di, &up, &neg)
            } else {
                return Err(StepFail::Reject);
            };
            if d.iter().any(|v| !v.is_finite()) {
                return Err(StepFail::Reject);
            }
            for j in 0..n {
                sigma[j] += d[j];
            }
        }
        Err(StepFail::Reject)
    }

    fn try_step(
        &self,
        st: &State,
        ws: &mut Workspace,
        h: f64,
    ) -> std::result::Result<(State, Vec<Vec3>, Quintuples, f64), StepFail> {
        let n = st.x.len();
        let x0 = to_v(&st.x);
        let v0 = to_v(&st.v);
        let m = &self.mech.mass;
        let q0_fresh;
        let q0 = match &ws.quint {
            Some(q) => q,
            None => {
                q0_fresh = self.mech.quintuples(&x0);
                &q0_fresh
            }
        };
        let f0 = match &ws.f_cons {
            Some(f) => f.clone(),
            None => self.forces(&x0, st.current).map_err(StepFail::Fatal)?.0,
        };
        let ke = |v: &[Vec3]| -> f64 {
            v.iter()
                .zip(m)
                .map(|(v, m)| 0.5 * m * v.norm_squared())
                .sum()
        };
        // 1. damping half-step
        let mut va = self
            .damp_project(&x0, q0, &v0, 0.5 * h, None, None, &mut ws.kkt_damp)
            .map_err(StepFail::Fatal)?;
        shape_damp(&x0, &mut va, m, self.mech.shape_damping * 0.5 * h);
        let mut dissipated = ke(&v0) - ke(&va);
        // 2. kick + constrained drift
        let vk: Vec<Vec3> = (0..n).map(|i| va[i] + f0[i] * (0.5 * h / m[i])).collect();
        let y: Vec<Vec3> = (0..n).map(|i| x0[i] + vk[i] * h).collect();
        let (x1, sigma) = self.drift(&x0, &y, h, &st.tension)?;
        let vhalf: Vec<Vec3> = (0..n).map(|i| (x1[i] - x0[i]) / h).collect();
        if x1
            .iter()
            .any(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
        {
            return Err(StepFail::Reject);
        }
        // contact first: a step that brings non-adjacent wire to 2a (infinite barrier energy)
        // is rejected before any O(N²) work
        let mut f1 = vec![Vec3::zeros(); n];
        let uc = self.mech.add_contact_force(&x1, &mut f1);
        if !uc.is_finite() {
            return Err(StepFail::Reject);
        }
        // 3. forces at x1, current law
        // the inductance (O(N²)) is needed every step only when it sets the current; at constant
        // current the supply work I²(L − L0) is a function of state, evaluated at outputs
        let l1 = match self.mode {
            CurrentMode::Persistent => self.inductance(&x1).map_err(StepFail::Fatal)?,
            CurrentMode::Constant => st.inductance,
        };
        let i1 = self.current_for(st, l1);
        self.add_smooth_forces(&x1, i1, &mut f1)
            .map_err(StepFail::Fatal)?;
        let mut rhs: Vec<Vec3> = f1.iter().map(|f| f * (0.5 * h)).collect();
        // elastic rows: tension at x1 as a force
        let dirs1 = Mechanics::directions(&x1);
        let c1 = self.mech.constraint(&x1);
        let mut tension = sigma.clone();
        for j in 0..n {
            let al = self.mech.compliance[j];
            if al > 0.0 {
                let s = c1[j] / al;
                tension[j] = s;
                let jp = (j + 1) % n;
                rhs[j] += dirs1[j] * (0.5 * h * s);
                rhs[jp] -= dirs1[j] * (0.5 * h * s);
            }
        }
        let q1 = self.mech.quintuples(&x1);
        let kb = self.mech.bending_blocks(&q1);
        let stiff = (!kb.is_empty()).then_some((kb.as_slice(), 0.25 * h * h));
        let vb = self
            .damp_project(&x1, &q1, &vhalf, 0.0, stiff, Some(&rhs), &mut ws.kkt_kick)
            .map_err(StepFail::Fatal)?;
        // 4. damping half-step
        let mut v1 = self
            .damp_project(&x1, &q1, &vb, 0.5 * h, None, None, &mut ws.kkt_damp)
            .map_err(StepFail::Fatal)?;
        shape_damp(&x1, &mut v1, m, self.mech.shape_damping * 0.5 * h);
        dissipated += ke(&vb) - ke(&v1);
        if v1.iter().any(|v| !v.norm().is_finite()) {
            return Err(StepFail::Reject);
        }
        // error estimate from the change of acceleration
        let mut err: f64 = 0.0;
        let mut amax: f64 = 0.0;
        for i in 0..n {
            let a0 = (vhalf[i] - va[i]) * (2.0 / h);
            let a1 = (vb[i] - vhalf[i]) * (2.0 / h);
            err = err.max((a1 - a0).norm());
            // the acceleration over the whole step (net force and torque are zero, so there is
            // no rigid part to remove)
            amax = amax.max(((v1[i] - v0[i]) / h).norm());
        }
        let err = h * h / 6.0 * err;
        let mut new = st.clone();
        new.t = st.t + h;
        new.x = to_a(&x1);
        new.v = to_a(&v1);
        new.tension = tension;
        new.current = i1;
        new.inductance = l1;
        new.dissipated += dissipated;
        new.max_accel = amax;
        new.work_forces += (0..n)
            .map(|i| 0.5 * (f0[i] + f1[i]).dot(&(x1[i] - x0[i])))
            .sum::<f64>();
        Ok((new, f1, q1, err))
    }
}

/// Energies of a state (J).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Energy {
    /// Kinetic.
    pub kinetic: f64,
    /// Elastic (segments).
    pub elastic: f64,
    /// Bending.
    pub bending: f64,
    /// Contact barrier.
    pub contact: f64,
    /// Magnetic, `½ L I²` (constant current) or `Φ²/2L` (persistent).
    pub magnetic: f64,
    /// Kinetic + elastic + bending + contact + magnetic + dissipated − supply work: conserved.
    pub total: f64,
}

/// The rigid-body field carrying the totals of a mass-weighted nodal field `p_i` (momenta
/// `m_i v_i`, or forces): the centre of mass `x_c`, the mean `ū = Σ p / Σ m` and the angular
/// rate `ω = J⁻¹ Σ (x_i − x_c) × p_i` (`J` the inertia tensor about `x_c`; pseudo-inverse, so a
/// collinear set is handled). The rigid field per unit mass at node i is `ū + ω × (x_i − x_c)`.
pub fn rigid_fit(x: &[Vec3], p: &[Vec3], m: &[f64]) -> (Vec3, Vec3, Vec3) {
    let mt: f64 = m.iter().sum();
    let xc: Vec3 = x.iter().zip(m).map(|(x, m)| x * *m).sum::<Vec3>() / mt;
    let mean: Vec3 = p.iter().sum::<Vec3>() / mt;
    let mut j = Matrix3::zeros();
    let mut l = Vec3::zeros();
    for ((xi, pi), mi) in x.iter().zip(p).zip(m) {
        let r = xi - xc;
        j += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *mi;
        l += r.cross(&(pi - mean * *mi));
    }
    let om = j
        .svd(true, true)
        .solve(&l, 1e-12 * j.norm())
        .unwrap_or_else(|_| Vec3::zeros());
    (xc, mean, om)
}

/// Rayleigh mass-proportional damping of the velocity relative to the coil's rigid motion,
/// integrated exactly over `c h`: `v ← v_rigid + e^{−c h} (v − v_rigid)`, `v_rigid` the
/// mass-weighted best rigid motion. Momentum and angular momentum are unchanged (the rigid part
/// carries all of both), and the constraints `G v = 0` still hold (both parts satisfy them).
pub fn shape_damp(x: &[Vec3], v: &mut [Vec3], m: &[f64], ch: f64) {
    if ch <= 0.0 {
        return;
    }
    let p: Vec<Vec3> = v.iter().zip(m).map(|(v, m)| v * *m).collect();
    let (xc, vc, om) = rigid_fit(x, &p, m);
    let f = (-ch).exp();
    for (xi, vi) in x.iter().zip(v.iter_mut()) {
        let vr = vc + om.cross(&(xi - xc));
        *vi = vr + (*vi - vr) * f;
    }
}

/// Remove the net force and net torque (about the centre of mass) from a nodal force field by
/// subtracting `m_i (a + α × (x_i − x_c))`, the rigid-body field that carries them.
pub fn remove_rigid(f: &mut [Vec3], x: &[Vec3], m: &[f64]) {
    let (xc, a, alpha) = rigid_fit(x, f, m);
    for ((fi, xi), mi) in f.iter_mut().zip(x).zip(m) {
        *fi -= (a + alpha.cross(&(xi - xc))) * *mi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> (Vec<Vec3>, Vec<Vec3>, Vec<f64>) {
        let x: Vec<Vec3> = (0..9)
            .map(|i| {
                let t = i as f64;
                Vec3::new(t.cos(), (1.3 * t).sin(), 0.2 * t)
            })
            .collect();
        let v: Vec<Vec3> = (0..9)
            .map(|i| Vec3::new((i as f64).sin(), 0.5, -(i as f64) * 0.1))
            .collect();
        let m: Vec<f64> = (0..9).map(|i| 1.0 + 0.1 * i as f64).collect();
        (x, v, m)
    }

    #[test]
    fn remove_rigid_leaves_no_net_force_or_torque() {
        let (x, mut f, m) = cloud();
        remove_rigid(&mut f, &x, &m);
        let net: Vec3 = f.iter().sum();
        let tq: Vec3 = x.iter().zip(&f).map(|(x, f)| x.cross(f)).sum();
        assert!(net.norm() < 1e-13 && tq.norm() < 1e-13, "{net} {tq}");
    }

    #[test]
    fn shape_damping_keeps_momentum_and_damps_deformation() {
        let (x, mut v, m) = cloud();
        let mom = |v: &[Vec3]| -> (Vec3, Vec3) {
            (
                v.iter().zip(&m).map(|(v, m)| v * *m).sum(),
                x.iter()
                    .zip(v)
                    .zip(&m)
                    .map(|((x, v), m)| x.cross(&(v * *m)))
                    .sum(),
            )
        };
        let (p0, l0) = mom(&v);
        let before = crate::run::deformation_speed_of(&x, &v, &m);
        shape_damp(&x, &mut v, &m, 0.7);
        let (p1, l1) = mom(&v);
        assert!((p1 - p0).norm() < 1e-13 && (l1 - l0).norm() < 1e-13);
        let after = crate::run::deformation_speed_of(&x, &v, &m);
        assert!(
            (after / before - (-0.7f64).exp()).abs() < 1e-12,
            "{before} {after}"
        );
    }
}
