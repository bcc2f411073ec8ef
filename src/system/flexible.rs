//! The flexible coil as a model (seed §3.4.6, PHYSICS.md §2-3): everything constant during a
//! run ([`ExpandModel`]), the evolving [`State`], and what both give without time stepping:
//! the magnetic force (the consistent gradient of `L_h`, or the spline cutoff force, with the
//! forces of the rigid coils of a mixed system), the inductance and current law, and the
//! energies. The step is in [`crate::integrate::flexible`].

use crate::error::{HoopError, Result};
use crate::geometry::rigid_motion::remove_rigid;
use crate::magnetics::consistent;
use crate::magnetics::laws::{CurrentMode, SelfForceModel};
use crate::magnetics::self_force::{self_force_with, self_inductance, SelfForceParams};
use crate::magnetics::summation::{SumKind, Summation};
use crate::mechanics::forces::Bending;
use crate::mechanics::{At, ForceTerm, Mechanics};
use crate::system::rigid::Wrench;
use crate::Vec3;

/// Everything constant during a run of one flexible coil.
#[derive(Debug, Clone)]
pub struct ExpandModel {
    /// Internal mechanics.
    pub mech: Mechanics,
    /// Magnetic parameters; `current_a` is the initial effective current.
    pub magnetic: SelfForceParams,
    /// Self-force discretisation (the spline model also when the exclusion is not the cutoff).
    pub self_force: SelfForceModel,
    /// How the magnetic sums are evaluated (the scenario's `summation` keys).
    pub summation: Summation,
    /// Current law.
    pub mode: CurrentMode,
    /// The effective current `nI(t)` (A) when prescribed in time (`current_profile` or
    /// `current_ramp_s`, constant-current mode only; [`crate::system::drive`]); none:
    /// `magnetic.current_a` throughout.
    pub profile: Option<crate::system::drive::CurrentProfile>,
    /// A feedback controller of the effective current `nI` on the opening (`[controller]`, the
    /// flexible coil alone, constant-current mode; [`crate::system::drive::Controller`], its
    /// currents, slew and gains here in effective amperes).
    pub controller: Option<crate::system::drive::Controller>,
    /// Length scale `R = P / 2π` (m).
    pub radius: f64,
    /// Local error tolerance, relative to `R`.
    pub tolerance: f64,
    /// A step's largest energy error relative to the energy it exchanges
    /// ([`crate::scenario::Solver::energy_tolerance`]).
    pub energy_tolerance: f64,
    /// Largest step (s).
    pub dt_max: f64,
    /// Rigid coils moving with the flexible one, with their tethers, springs and dampers
    /// ([`crate::system::coupling`], [`crate::system::rigid`]): a mixed system in one integrator. Constant
    /// current only; Biot-Savart between coils.
    pub rigid: crate::system::rigid::RigidSystem,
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
    /// Inductance at `x` (H); at constant current with the spline model refreshed at outputs
    /// only ([`ExpandModel::refresh`]).
    pub inductance: f64,
    /// Next step size (s).
    pub dt: f64,
    /// Mean node acceleration over the last step, `(v₁ − v₀)/h` (m/s²): the error estimate's
    /// predictor.
    #[serde(default)]
    pub accel: Vec<[f64; 3]>,
    /// Length of the last accepted step (s).
    #[serde(default)]
    pub h_last: f64,
    /// Cap on the next step after a failed attempt (s; 0: none): see
    /// [`crate::integrate::flexible::FAILED_STEP_CAP`].
    #[serde(default)]
    pub dt_cap: f64,
    /// State of the rigid coils ([`ExpandModel::rigid`]); its `accel` is the last step's mean
    /// generalised acceleration.
    #[serde(default)]
    pub rigid: crate::system::rigid::RigidState,
    /// Mutual magnetic energy `Σ I_a I_b M_ab` of all coil pairs (J), refreshed with
    /// `inductance`.
    #[serde(default)]
    pub mutual: f64,
    /// The controller's hold since its last sample (none without a controller).
    #[serde(default)]
    pub hold: Option<crate::system::drive::Hold>,
    /// The rod's material directors `m1` per segment (unit, normal to the segment; quasi-static,
    /// the twist at its equilibrium on `x`), the next step's reference frames; empty without the
    /// rod.
    #[serde(default)]
    pub frame: Vec<[f64; 3]>,
}

impl State {
    /// Largest node acceleration over the last step, `|v₁ − v₀| / h` (m/s²); 0 before the
    /// first step.
    pub fn max_accel(&self) -> f64 {
        self.accel
            .iter()
            .map(|a| Vec3::from(*a).norm())
            .fold(0.0, f64::max)
    }
}

pub(crate) fn to_v(a: &[[f64; 3]]) -> Vec<Vec3> {
    a.iter().map(|p| Vec3::from(*p)).collect()
}
pub(crate) fn to_a(a: &[Vec3]) -> Vec<[f64; 3]> {
    a.iter().map(|p| [p.x, p.y, p.z]).collect()
}
impl ExpandModel {
    pub(crate) fn consistent(&self) -> bool {
        self.self_force == SelfForceModel::Consistent
            && self.magnetic.exclusion == crate::magnetics::self_force::Exclusion::Cutoff
    }

    /// What the self-force sums use at this coil's node count (for summaries):
    /// [`Summation::describe`].
    pub fn summation_used(&self) -> String {
        let n = self.mech.mass.len();
        if self.consistent() {
            self.summation.describe(SumKind::Consistent, n, n)
        } else {
            self.summation
                .describe(SumKind::SelfForce, self.magnetic.order * n, n)
        }
    }

    /// Magnetic force at `x` for effective current `i_eff`, with net force and torque removed.
    pub fn magnetic_force(&self, x: &[Vec3], i_eff: f64) -> Result<Vec<Vec3>> {
        if self.consistent() {
            let (_, g) = consistent::inductance_gradient_with(
                x,
                self.magnetic.wire_radius_m,
                &self.summation,
            );
            return self.finish_force(x, g, 0.5 * i_eff * i_eff);
        }
        let coil = crate::geometry::Polyline::new(x.to_vec())?;
        let mut p = self.magnetic;
        p.current_a = i_eff;
        let f = self_force_with(&coil, &p, &self.summation);
        self.finish_force(x, f, 1.0)
    }

    /// The self-force `scale · f` with net force and torque (a discretisation residual)
    /// removed.
    fn finish_force(&self, x: &[Vec3], mut f: Vec<Vec3>, scale: f64) -> Result<Vec<Vec3>> {
        if scale != 1.0 {
            f.iter_mut().for_each(|g| *g *= scale);
        }
        remove_rigid(&mut f, x, &self.mech.mass);
        Ok(f)
    }

    /// Inductance at `x` (H).
    pub fn inductance(&self, x: &[Vec3]) -> Result<f64> {
        if self.consistent() {
            return Ok(consistent::inductance_gradient_with(
                x,
                self.magnetic.wire_radius_m,
                &self.summation,
            )
            .0);
        }
        let coil = crate::geometry::Polyline::new(x.to_vec())?;
        Ok(self_inductance(&coil, &self.magnetic))
    }

    /// The inductance (H) and the magnetic force per unit effective current squared (N/A²) at
    /// `x`, in one pass where the model allows: the force is `I²` times it (a prescribed
    /// current, [`ExpandModel::profile`]).
    pub(crate) fn unit_magnetics(&self, x: &[Vec3]) -> Result<(f64, Vec<Vec3>)> {
        if self.consistent() {
            let (l, g) = consistent::inductance_gradient_with(
                x,
                self.magnetic.wire_radius_m,
                &self.summation,
            );
            return Ok((l, self.finish_force(x, g, 0.5)?));
        }
        Ok((self.inductance(x)?, self.magnetic_force(x, 1.0)?))
    }

    /// The magnetic energy a step from `st` to inductance `l1` (H) releases to the mechanics
    /// (J), where the coil's own current sets it and the model's force is its gradient (the
    /// consistent model, alone, no prescribed current): `½I²(L₁ − L₀)` at constant current,
    /// `½Φ²(1/L₀ − 1/L₁)` at persistent flux (PHYSICS.md §3).
    pub(crate) fn own_release(&self, st: &State, l1: f64) -> Option<f64> {
        if !self.consistent() || self.varying() || !self.rigid.bodies.is_empty() {
            return None;
        }
        let l0 = st.inductance;
        Some(match self.mode {
            CurrentMode::Constant => 0.5 * st.current * st.current * (l1 - l0),
            CurrentMode::Persistent => 0.5 * st.flux * st.flux * (1.0 / l0 - 1.0 / l1),
        })
    }

    /// The inductance (H), current (A) and magnetic force (N) at `x` and time `t` (s) in one
    /// pass where the model allows (the spline model's inductance is computed only where the
    /// current law or a prescribed current needs it).
    pub(crate) fn magnetics_at(
        &self,
        x: &[Vec3],
        st: &State,
        t: f64,
    ) -> Result<(f64, f64, Vec<Vec3>)> {
        if self.consistent() {
            let (l, g) = consistent::inductance_gradient_with(
                x,
                self.magnetic.wire_radius_m,
                &self.summation,
            );
            let i = self.current_for(st, l, t);
            return Ok((l, i, self.finish_force(x, g, 0.5 * i * i)?));
        }
        let l = if self.mode == CurrentMode::Constant && !self.own_varying() {
            st.inductance
        } else {
            self.inductance(x)?
        };
        let i = self.current_for(st, l, t);
        Ok((l, i, self.magnetic_force(x, i)?))
    }

    /// The flexible coil's force (N) with the rigid coils' contributions, and each rigid coil's
    /// force (N) and moment about its reference point (N m), for flexible nodes `x` at effective
    /// current `i_eff` and rigid coil state `rs`, the rigid coils' currents those of time `t`
    /// (s); `f` the flexible coil's own and external force.
    pub(crate) fn with_bodies(
        &self,
        x: &[Vec3],
        i_eff: f64,
        rs: &crate::system::rigid::RigidState,
        mut f: Vec<Vec3>,
        t: f64,
    ) -> Result<(Vec<Vec3>, Vec<Wrench>)> {
        if self.rigid.bodies.is_empty() {
            return Ok((f, Vec::new()));
        }
        let coil = crate::geometry::Polyline::new(x.to_vec())?;
        let fb = crate::system::coupling::interactions(
            &coil,
            i_eff,
            &self.rigid.currents(rs, t),
            self.magnetic.order,
            &self.rigid,
            rs,
            &mut f,
        )?;
        Ok((f, fb))
    }

    /// Mutual magnetic energy of all coil pairs (J) at flexible nodes `x` and current `i_eff`,
    /// the rigid coils at their currents of time `t` (s).
    pub(crate) fn mutual_energy(
        &self,
        x: &[Vec3],
        i_eff: f64,
        rs: &crate::system::rigid::RigidState,
        t: f64,
    ) -> Result<f64> {
        if self.rigid.bodies.is_empty() {
            return Ok(0.0);
        }
        let coil = crate::geometry::Polyline::new(x.to_vec())?;
        crate::system::coupling::mutual_energy(
            &coil,
            i_eff,
            &self.rigid.currents(rs, t),
            self.magnetic.order,
            &self.rigid,
            rs,
        )
    }

    /// Whether any current is prescribed in time: the flexible coil's
    /// [`ExpandModel::profile`] or a rigid coil's (`self.rigid.drive`).
    pub fn varying(&self) -> bool {
        self.own_varying() || !self.rigid.drive.is_constant()
    }

    /// Whether the flexible coil's own current varies in time (a profile or the controller).
    pub fn own_varying(&self) -> bool {
        self.profile.is_some() || self.controller.is_some()
    }

    /// The flexible coil's effective current (A) at time `t` (s) under the constant-current
    /// law: its profile's, the controller's under `hold`, or `magnetic.current_a`.
    pub(crate) fn supply_current(&self, hold: Option<&crate::system::drive::Hold>, t: f64) -> f64 {
        if let (Some(c), Some(h)) = (&self.controller, hold) {
            return c.current(h, t);
        }
        self.profile
            .as_ref()
            .map_or(self.magnetic.current_a, |p| p.at(t))
    }

    /// The controller's measurement at nodes `x` (m) moving at `v` (m/s): [`opening`].
    pub fn opening_measure(&self, x: &[[f64; 3]], v: &[[f64; 3]]) -> (f64, f64) {
        opening(x, Some(v), self.radius)
    }

    /// The first breakpoint of any prescribed current after `t` (s), the controller's under
    /// `hold` included.
    pub fn next_break(&self, t: f64, hold: Option<&crate::system::drive::Hold>) -> Option<f64> {
        let mut own = self.profile.as_ref().and_then(|p| p.next_break(t));
        if let (Some(c), Some(h)) = (&self.controller, hold) {
            let b = c.next_break(h, t);
            own = Some(own.map_or(b, |a: f64| a.min(b)));
        }
        match (own, self.rigid.drive.next_break(t, None)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The time (s) after which every prescribed current is constant; none without one.
    pub fn profiles_end(&self) -> Option<f64> {
        let own = self.profile.as_ref().and_then(|p| p.end());
        match (own, self.rigid.drive.profiles_end()) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }

    /// The supplies' share of the mechanical energy over a step from `s0` to `s1` (J) with
    /// prescribed currents, `S = ∫ ∂U/∂t dt` of the potential
    /// `U = −½ L I_f² − Σ_k I_f I_k M_fk − Σ_{k<l} I_k I_l M_kl` (the flexible coil `f`, the rigid
    /// coils `k`, `l`), by the trapezoidal rule in the inductances:
    /// `S ≈ −¼ (L₀ + L₁)(I_f1² − I_f0²) − Σ_k ½ (M_fk,0 + M_fk,1)(I_f1 I_k1 − I_f0 I_k0)` plus the
    /// rigid pairs' [`crate::system::rigid::RigidSystem::supply_step`]. Zero at constant
    /// currents.
    pub fn supply_step(&self, s0: &State, s1: &State) -> Result<f64> {
        let (i0, i1) = (s0.current, s1.current);
        let mut s = -0.25 * (s0.inductance + s1.inductance) * (i1 * i1 - i0 * i0);
        if self.rigid.bodies.is_empty() {
            return Ok(s);
        }
        let rig = &self.rigid;
        let order = self.magnetic.order;
        let m = |st: &State| {
            let coil = crate::geometry::Polyline::new(to_v(&st.x))?;
            crate::system::coupling::mutual_inductances(&coil, order, rig, &st.rigid)
        };
        let (m0, m1) = (m(s0)?, m(s1)?);
        let (c0, c1) = (rig.currents(&s0.rigid, s0.t), rig.currents(&s1.rigid, s1.t));
        for k in 0..m0.len() {
            s -= 0.5 * (m0[k] + m1[k]) * (i1 * c1[k] - i0 * c0[k]);
        }
        Ok(s + rig.supply_step(&s0.rigid, &s1.rigid))
    }

    /// The effective current (A) at time `t` (s) for positions with inductance `l` (H): the
    /// supply's `I` (constant, prescribed `I(t)` or the controller's), or `Φ / l` (persistent).
    pub(crate) fn current_for(&self, st: &State, l: f64, t: f64) -> f64 {
        match self.mode {
            CurrentMode::Constant => self.supply_current(st.hold.as_ref(), t),
            CurrentMode::Persistent => st.flux / l,
        }
    }

    /// A state at rest at `x` (m), the rigid coils of a mixed system at `rigid0`.
    pub fn initial_state(
        &self,
        x: &[Vec3],
        rigid0: &crate::system::rigid::RigidState,
    ) -> Result<State> {
        let n = x.len();
        let l = self.inductance(x)?;
        // the controller's first sample, at rest at the start
        let hold = self.controller.as_ref().map(|c| {
            let (m, r) = self.opening_measure(&to_a(x), &vec![[0.0; 3]; x.len()]);
            c.sample(None, 0.0, c.nominal_a, m, r)
        });
        let i0 = self.supply_current(hold.as_ref(), 0.0);
        if !self.rigid.bodies.is_empty() && self.mode == CurrentMode::Persistent {
            return Err(HoopError::param(
                "current_mode",
                "persistent current with other coils present is not supported (their mutual \
                 inductance would couple the fluxes); use constant",
            ));
        }
        let b0 = rigid0.clone();
        let mutual = self.mutual_energy(x, i0, &b0, 0.0)?;
        Ok(State {
            t: 0.0,
            x: to_a(x),
            v: vec![[0.0; 3]; n],
            tension: vec![0.0; n],
            current: i0,
            flux: l * i0,
            inductance: l,
            dt: 1e-5 * self.radius.max(1e-3),
            accel: Vec::new(),
            h_last: 0.0,
            dt_cap: 0.0,
            rigid: b0,
            mutual,
            hold,
            frame: self.initial_frame(x)?,
        })
    }

    /// The rod's material directors at the start: twist-free frames along `x`, the total twist
    /// spread evenly and the angles relaxed to their equilibrium there
    /// ([`crate::mechanics::rod::Rod::condensed`]); empty without the rod.
    fn initial_frame(&self, x: &[Vec3]) -> Result<Vec<[f64; 3]>> {
        let m = &self.mech;
        let Some(rod) = &m.rod else {
            return Ok(Vec::new());
        };
        let (_, theta, fr) = rod.condensed(m.ei, &m.rest, None, x).map_err(|rms| {
            HoopError::param(
                "coil.rod",
                format!(
                    "the rod's twist found no equilibrium on the start shape ({rms:.3e} N m rms \
                     of torque left)"
                ),
            )
        })?;
        Ok(to_a(&fr.advance(x, &theta).u0))
    }

    /// The rod's frames at the start of a step from `st`: its tangents and material directors
    /// (`None` without the rod). Errs when the state carries no directors for every segment (a
    /// checkpoint of another model).
    pub fn rod_frames(&self, st: &State) -> Result<Option<crate::mechanics::rod::Frames>> {
        if self.mech.rod.is_none() {
            return Ok(None);
        }
        let n = st.x.len();
        if st.frame.len() != n {
            return Err(HoopError::param(
                "frame",
                format!(
                    "the state has {} rod directors for {n} segments (a checkpoint of the \
                     string model?)",
                    st.frame.len()
                ),
            ));
        }
        Ok(Some(crate::mechanics::rod::Frames::carried(
            &to_v(&st.x),
            to_v(&st.frame),
        )))
    }

    /// Bring the inductance and the mutual energy of a state up to date (at constant current
    /// the step keeps them lazily: the spline model's inductance, O(N²), is needed every step
    /// only when it sets the current).
    pub fn refresh(&self, st: &mut State) -> Result<()> {
        if self.mode == CurrentMode::Constant {
            // the consistent model keeps the inductance of every step
            if !self.consistent() {
                st.inductance = self.inductance(&to_v(&st.x))?;
            }
            st.mutual = self.mutual_energy(&to_v(&st.x), st.current, &st.rigid, st.t)?;
        }
        Ok(())
    }

    /// Energies of a state; `contact` the contact barrier energy (J).
    pub fn energy(&self, st: &State, contact: f64) -> Energy {
        let x = to_v(&st.x);
        let rigid = self.rigid.mechanical_energy(&st.rigid);
        let kinetic: f64 =
            st.v.iter()
                .zip(&self.mech.mass)
                .map(|(v, m)| 0.5 * m * Vec3::from(*v).norm_squared())
                .sum::<f64>()
                + rigid.kinetic_j;
        // the rigid coils' tethers and torsion springs count as elastic
        let elastic = self.mech.elastic_energy(&x) + rigid.tether_j + rigid.spring_j;
        let frames = self.rod_frames(st).ok().flatten();
        let at = At {
            x: &x,
            v: &[],
            pairs: None,
            rod: frames.as_ref(),
        };
        let bending = Bending(&self.mech).energy(&at);
        let magnetic = match self.mode {
            CurrentMode::Constant => 0.5 * st.inductance * st.current * st.current,
            CurrentMode::Persistent => st.flux * st.flux / (2.0 * st.inductance),
        } + st.mutual;
        Energy {
            kinetic,
            elastic,
            bending,
            contact,
            magnetic,
        }
    }
}

/// The opening of a coil at nodes `x` (m): its enclosed area `|½ Σ r_i × r_{i+1}|` (`r` about
/// the mean node) over the area `π R²` of the circle of radius `radius_m`, and, with the node
/// velocities `v` (m/s), its rate (1/s), `â · ½ Σ (v_i × r_{i+1} + r_i × v_{i+1})` over `π R²`.
pub fn opening(x: &[[f64; 3]], v: Option<&[[f64; 3]]>, radius_m: f64) -> (f64, f64) {
    let n = x.len();
    if n < 3 || radius_m <= 0.0 {
        return (0.0, 0.0);
    }
    let c = x.iter().map(|p| Vec3::from(*p)).sum::<Vec3>() / n as f64;
    let r = |i: usize| Vec3::from(x[i % n]) - c;
    let mut a = Vec3::zeros();
    for i in 0..n {
        a += r(i).cross(&r(i + 1));
    }
    let circle = std::f64::consts::PI * radius_m * radius_m;
    let norm = a.norm();
    let rate = match v {
        Some(v) if v.len() == n && norm > 0.0 => {
            let u = |i: usize| Vec3::from(v[i % n]);
            let da: Vec3 = (0..n)
                .map(|i| u(i).cross(&r(i + 1)) + r(i).cross(&u(i + 1)))
                .sum();
            a.dot(&da) / norm
        }
        _ => 0.0,
    };
    (0.5 * norm / circle, 0.5 * rate / circle)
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
}
