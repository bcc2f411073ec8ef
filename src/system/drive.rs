//! The coils' currents in time (issue 20; seed §3.2.1, "a current controller that reduces and
//! even switches the direction of current in the coils"): prescribed profiles of the current
//! per turn, and a sampled feedback controller of one coil's current with a zero-order hold.
//!
//! - [`CurrentProfile`]: a coil's current per turn `I(t)` (A), constant, piecewise linear
//!   through a table `(t_k, I_k)` (held before the first point and after the last), or the
//!   ramp shorthand `I(t) = I_end s(t/T)` with the C¹ smoothstep `s(τ) = 3τ² − 2τ³` (τ ≤ 1,
//!   `s = 1` after).
//! - [`Controller`]: every `1/f_s` seconds it reads one measured quantity `x` and its rate `ẋ`
//!   (the separation of the first two coils in m and m/s, the Unfold hinge angle in degrees
//!   and degrees/s, or Expand's enclosed area as a fraction of the circle's and its rate in
//!   1/s: what hoop reports) and sets a command `I_cmd` for its coil ([`ControlLaw`]),
//!   limited to `|I_cmd| ≤ I_max`. Between samples the current is a prescribed function of
//!   time ([`Hold`]): it moves from its value at the sample towards `I_cmd` at the slew limit
//!   `Ṡ` (a linear ramp, then held), or jumps to it when there is no slew limit.
//!
//! A time-varying current is a prescribed function of time for the integrator, so the force on
//! the coils is `I_i(t) I_j(t) ∇M_ij` and the supply's work enters the energy balance
//! ([`crate::system::rigid::RigidSystem::supply_step`]). The step lands on every breakpoint of
//! these functions ([`Drive::next_break`]), so no step straddles a kink or a jump.

use serde::{Deserialize, Serialize};

/// The time tolerance (s) within which a state is on a breakpoint at time `t` (s).
pub fn time_eps(t: f64) -> f64 {
    1e-12 * (1.0 + t.abs())
}

/// A coil's current per turn (A) as a function of time (s).
#[derive(Debug, Clone, PartialEq)]
pub enum CurrentProfile {
    /// Held at this value.
    Constant(f64),
    /// Piecewise linear through the points `(t_k, I_k)`, times strictly increasing: `I_0`
    /// before `t_0`, the last value after the last time.
    Table {
        /// Times (s).
        t: Vec<f64>,
        /// Currents per turn (A).
        i: Vec<f64>,
    },
    /// `I(t) = I_end (3τ² − 2τ³)` with `τ = t / T` for `0 ≤ t ≤ T`, `I_end` after: a smooth
    /// start from zero (C¹: current and its rate continuous, the rate zero at both ends).
    Ramp {
        /// Ramp time T (s).
        ramp_s: f64,
        /// Final current per turn (A).
        current_a: f64,
    },
}

impl CurrentProfile {
    /// The current per turn (A) at time `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            CurrentProfile::Constant(i) => *i,
            CurrentProfile::Table { t: ts, i } => {
                let n = ts.len();
                if n == 0 {
                    return 0.0;
                }
                if t <= ts[0] {
                    return i[0];
                }
                if t >= ts[n - 1] {
                    return i[n - 1];
                }
                // the segment [t_k, t_{k+1}) holding t
                let k = ts.partition_point(|&tk| tk <= t) - 1;
                let f = (t - ts[k]) / (ts[k + 1] - ts[k]);
                i[k] + f * (i[k + 1] - i[k])
            }
            CurrentProfile::Ramp { ramp_s, current_a } => {
                if t <= 0.0 {
                    0.0
                } else if t >= *ramp_s {
                    *current_a
                } else {
                    let s = t / ramp_s;
                    current_a * s * s * (3.0 - 2.0 * s)
                }
            }
        }
    }

    /// The first breakpoint (a kink of the current or of its rate, s) after `t` by more than
    /// [`time_eps`], if any.
    pub fn next_break(&self, t: f64) -> Option<f64> {
        let after = t + time_eps(t);
        match self {
            CurrentProfile::Constant(_) => None,
            CurrentProfile::Table { t: ts, .. } => ts.iter().copied().find(|&tk| tk > after),
            CurrentProfile::Ramp { ramp_s, .. } => [0.0, *ramp_s].into_iter().find(|&b| b > after),
        }
    }

    /// The same profile with every current multiplied by `k` (the effective current of `k`
    /// turns).
    pub fn scaled(&self, k: f64) -> CurrentProfile {
        match self {
            CurrentProfile::Constant(i) => CurrentProfile::Constant(k * i),
            CurrentProfile::Table { t, i } => CurrentProfile::Table {
                t: t.clone(),
                i: i.iter().map(|v| k * v).collect(),
            },
            CurrentProfile::Ramp { ramp_s, current_a } => CurrentProfile::Ramp {
                ramp_s: *ramp_s,
                current_a: k * current_a,
            },
        }
    }

    /// The largest current magnitude of the profile (A).
    pub fn peak(&self) -> f64 {
        match self {
            CurrentProfile::Constant(i) => i.abs(),
            CurrentProfile::Table { i, .. } => i.iter().fold(0.0, |a, v| a.max(v.abs())),
            CurrentProfile::Ramp { current_a, .. } => current_a.abs(),
        }
    }

    /// The time (s) after which the current is constant: the table's last time (of a table of
    /// two points or more), the ramp's end; none for a constant.
    pub fn end(&self) -> Option<f64> {
        match self {
            CurrentProfile::Constant(_) => None,
            CurrentProfile::Table { t, .. } => (t.len() > 1).then(|| t[t.len() - 1]),
            CurrentProfile::Ramp { ramp_s, .. } => Some(*ramp_s),
        }
    }

    /// The current per turn once the profile has ended (A).
    pub fn final_current(&self) -> f64 {
        match self {
            CurrentProfile::Constant(i) => *i,
            CurrentProfile::Table { i, .. } => i.last().copied().unwrap_or(0.0),
            CurrentProfile::Ramp { current_a, .. } => *current_a,
        }
    }
}

/// What a controller measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// The centre distance of the first two coils (m) and its rate (m/s).
    Separation,
    /// The angle between the Unfold panels (deg) and its rate (deg/s).
    HingeAngle,
    /// Expand: the flexible coil's enclosed area over the circle's `π R²` (1 when open) and its
    /// rate (1/s) ([`crate::run::expand::opening_fraction`]).
    Opening,
}

impl Measure {
    /// The unit of the measured quantity (`m`, `deg`).
    pub fn unit(self) -> &'static str {
        match self {
            Measure::Separation => "m",
            Measure::HingeAngle => "deg",
            Measure::Opening => "of the circle's area",
        }
    }
}

/// A feedback law: the command current per turn from the measured `x` and `ẋ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlLaw {
    /// The seed's braking law (§3.2.1): the nominal current, but `brake × I_nom` (reduced, or
    /// reversed for `brake < 0`: an attractive force) while the coils open too fast,
    /// `ẋ > rate_limit`, or while they overshoot, `x > target` and `ẋ > overshoot_rate`.
    Seed {
        /// Rate above which it brakes (m/s or deg/s); none: no speed limit.
        rate_limit: Option<f64>,
        /// The equilibrium past which an outward motion is braked (m or deg); none: no
        /// overshoot brake.
        target: Option<f64>,
        /// Past the target, the outward rate above which it brakes (m/s or deg/s).
        overshoot_rate: f64,
        /// The braking current as a fraction of the nominal one (−1: reversed).
        brake: f64,
    },
    /// PD on the distance to the target equilibrium:
    /// `I_cmd = I_nom + sign(I_nom) (k_p (x_target − x) − k_d ẋ)`; at rest on the target the
    /// current is the nominal one, so the equilibrium is the constant-current one when the
    /// target is.
    Pd {
        /// Target (m or deg).
        target: f64,
        /// Proportional gain (A per m or per deg).
        kp: f64,
        /// Derivative gain (A s per m or per deg).
        kd: f64,
    },
}

/// A sampled controller of one coil's current.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The law.
    pub law: ControlLaw,
    /// The coil whose current it sets (index).
    pub coil: usize,
    /// Sample interval `1/f_s` (s).
    pub sample_s: f64,
    /// Nominal current per turn (A, signed: the coil's `current`).
    pub nominal_a: f64,
    /// Largest current magnitude per turn (A), the tape's critical current.
    pub max_current_a: f64,
    /// Largest rate of change of the current (A/s); none: the current jumps to the command.
    pub max_slew_a_s: Option<f64>,
    /// What it reads.
    pub measure: Measure,
}

/// The controller's state between samples (kept in the integrator's state and checkpoints):
/// the current is `i0` at `t0` and moves towards `cmd` at the slew limit (or is `cmd` from
/// `t0` on without one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hold {
    /// Samples taken so far; the next is at `samples × sample_s`.
    pub samples: u64,
    /// Time of the last sample (s).
    pub t0: f64,
    /// Current per turn at the last sample (A).
    pub i0: f64,
    /// The command of the last sample (A per turn).
    pub cmd: f64,
}

impl Controller {
    /// The same controller for `k` turns: its currents, slew limit and gains in effective
    /// amperes `k I` (the seed law's brake is a fraction and stays).
    pub fn scaled(mut self, k: f64) -> Controller {
        self.nominal_a *= k;
        self.max_current_a *= k;
        self.max_slew_a_s = self.max_slew_a_s.map(|s| s * k);
        if let ControlLaw::Pd { kp, kd, .. } = &mut self.law {
            *kp *= k;
            *kd *= k;
        }
        self
    }

    /// The law's command (A per turn) for the measured `x` and rate `rate` (m, m/s or deg,
    /// deg/s), limited to `±max_current_a`.
    pub fn command(&self, x: f64, rate: f64) -> f64 {
        let nom = self.nominal_a;
        let cmd = match self.law {
            ControlLaw::Seed {
                rate_limit,
                target,
                overshoot_rate,
                brake,
            } => {
                let fast = rate_limit.is_some_and(|v| rate > v);
                let over = target.is_some_and(|xt| x > xt && rate > overshoot_rate);
                if fast || over {
                    brake * nom
                } else {
                    nom
                }
            }
            ControlLaw::Pd { target, kp, kd } => {
                let sign = if nom < 0.0 { -1.0 } else { 1.0 };
                nom + sign * (kp * (target - x) - kd * rate)
            }
        };
        cmd.clamp(-self.max_current_a, self.max_current_a)
    }

    /// Time of sample number `k` (s).
    pub fn sample_time(&self, k: u64) -> f64 {
        k as f64 * self.sample_s
    }

    /// The hold after the sample at `t` (s) with measurement `(x, rate)`, the current being
    /// `i_now` (A per turn) just before it; `prev` the hold so far (none at the start).
    pub fn sample(&self, prev: Option<&Hold>, t: f64, i_now: f64, x: f64, rate: f64) -> Hold {
        let cmd = self.command(x, rate);
        Hold {
            samples: prev.map_or(0, |h| h.samples) + 1,
            t0: t,
            // without a slew limit the current is the command from the sample on
            i0: if self.max_slew_a_s.is_some() {
                i_now
            } else {
                cmd
            },
            cmd,
        }
    }

    /// Take the samples due at `t` (s) (one, unless steps were missed) into `hold`, each with
    /// the measurement `measure()` (`x`, `ẋ`); whether any was taken.
    pub fn sample_due(
        &self,
        hold: &mut Option<Hold>,
        t: f64,
        mut measure: impl FnMut() -> (f64, f64),
    ) -> bool {
        let mut taken = false;
        while let Some(h) = *hold {
            let ts = self.sample_time(h.samples);
            if t < ts - time_eps(ts) {
                break;
            }
            let (x, rate) = measure();
            *hold = Some(self.sample(Some(&h), t, self.current(&h, t), x, rate));
            taken = true;
        }
        taken
    }

    /// The current per turn (A) at `t` (s) under `hold`: `i0 + sign(cmd − i0) min(Ṡ (t − t0),
    /// |cmd − i0|)`, or `cmd` without a slew limit.
    pub fn current(&self, hold: &Hold, t: f64) -> f64 {
        match self.max_slew_a_s {
            None => hold.cmd,
            Some(slew) => {
                let d = hold.cmd - hold.i0;
                let moved = (slew * (t - hold.t0).max(0.0)).min(d.abs());
                hold.i0 + moved.copysign(d)
            }
        }
    }

    /// The next breakpoint after `t` (s): the next sample, or the end of the slew ramp.
    pub fn next_break(&self, hold: &Hold, t: f64) -> f64 {
        let mut b = self.sample_time(hold.samples);
        if let Some(slew) = self.max_slew_a_s {
            let end = hold.t0 + (hold.cmd - hold.i0).abs() / slew;
            if end > t + time_eps(t) {
                b = b.min(end);
            }
        }
        b
    }
}

/// Every coil's current in time: constant (`current_eff_a` of the body), a profile, or the
/// controller's; and what the electrical books need.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drive {
    /// Per body: a profile of the current per turn, or none (constant).
    pub profiles: Vec<Option<CurrentProfile>>,
    /// Per body: turns (the effective current is `turns × I`).
    pub turns: Vec<f64>,
    /// Per body: self-inductance of the coil per turn² (H), for the field energy `½ L (nI)²`.
    pub self_inductance_h: Vec<f64>,
    /// The controller, if any.
    pub controller: Option<Controller>,
}

impl Drive {
    /// Whether every current is constant in time (no profile, no controller).
    pub fn is_constant(&self) -> bool {
        self.controller.is_none() && self.profiles.iter().all(|p| p.is_none())
    }

    /// The effective current `nI` (A) of body `k` at `t` (s) under the controller's `hold`;
    /// `constant` is the body's own (the constant case).
    pub fn current_eff(&self, k: usize, constant: f64, t: f64, hold: Option<&Hold>) -> f64 {
        let turns = self.turns.get(k).copied().unwrap_or(1.0);
        if let (Some(c), Some(h)) = (&self.controller, hold) {
            if c.coil == k {
                return turns * c.current(h, t);
            }
        }
        match self.profiles.get(k) {
            Some(Some(p)) => turns * p.at(t),
            _ => constant,
        }
    }

    /// The time (s) after which every prescribed current is constant (the controller aside):
    /// the latest [`CurrentProfile::end`]; none without a profile.
    pub fn profiles_end(&self) -> Option<f64> {
        self.profiles
            .iter()
            .flatten()
            .filter_map(|p| p.end())
            .reduce(f64::max)
    }

    /// The first breakpoint of any current after `t` (s): a profile's point, a sample or the
    /// end of a slew ramp.
    pub fn next_break(&self, t: f64, hold: Option<&Hold>) -> Option<f64> {
        let mut b: Option<f64> = None;
        let mut take = |x: f64| b = Some(b.map_or(x, |y: f64| y.min(x)));
        for p in self.profiles.iter().flatten() {
            if let Some(x) = p.next_break(t) {
                take(x);
            }
        }
        if let (Some(c), Some(h)) = (&self.controller, hold) {
            take(c.next_break(h, t));
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_piecewise_linear_and_held_at_its_ends() {
        let p = CurrentProfile::Table {
            t: vec![1.0, 3.0, 4.0],
            i: vec![10.0, 30.0, -10.0],
        };
        assert_eq!(p.at(-5.0), 10.0);
        assert_eq!(p.at(1.0), 10.0);
        assert_eq!(p.at(2.0), 20.0);
        assert_eq!(p.at(3.0), 30.0);
        assert_eq!(p.at(3.5), 10.0);
        assert_eq!(p.at(4.0), -10.0);
        assert_eq!(p.at(100.0), -10.0);
        assert_eq!(p.next_break(0.0), Some(1.0));
        assert_eq!(p.next_break(1.0), Some(3.0));
        assert_eq!(p.next_break(3.0 - 1e-14), Some(4.0));
        assert_eq!(p.next_break(4.0), None);
        assert_eq!(p.final_current(), -10.0);
    }

    #[test]
    fn the_ramp_is_a_c1_smoothstep_from_zero() {
        let p = CurrentProfile::Ramp {
            ramp_s: 10.0,
            current_a: 100.0,
        };
        assert_eq!(p.at(0.0), 0.0);
        assert_eq!(p.at(5.0), 50.0);
        assert_eq!(p.at(10.0), 100.0);
        assert_eq!(p.at(20.0), 100.0);
        // the rate vanishes at both ends: one-sided differences
        let h = 1e-6;
        assert!(p.at(h) / h < 1e-3);
        assert!((p.at(10.0) - p.at(10.0 - h)) / h < 1e-3);
        // the largest rate is 1.5 I/T at T/2
        let r = (p.at(5.0 + h) - p.at(5.0 - h)) / (2.0 * h);
        assert!((r - 15.0).abs() < 1e-6, "{r}");
        assert_eq!(p.next_break(0.0), Some(10.0));
        assert_eq!(p.next_break(10.0), None);
    }

    fn pd(slew: Option<f64>) -> Controller {
        Controller {
            law: ControlLaw::Pd {
                target: 6.0,
                kp: 100.0,
                kd: 1000.0,
            },
            coil: 1,
            sample_s: 0.1,
            nominal_a: -100.0,
            max_current_a: 110.0,
            max_slew_a_s: slew,
            measure: Measure::Separation,
        }
    }

    #[test]
    fn the_pd_law_is_nominal_on_the_target_and_limited() {
        let c = pd(None);
        assert_eq!(c.command(6.0, 0.0), -100.0);
        // short of the target: more current in the nominal sense, limited to 110 A
        assert_eq!(c.command(5.0, 0.0), -110.0);
        // opening fast: less, reversed
        assert!((c.command(6.0, 0.1) - 0.0).abs() < 1e-12);
        assert_eq!(c.command(6.0, 1.0), 110.0);
    }

    #[test]
    fn the_seed_law_brakes_when_fast_or_past_the_target() {
        let c = Controller {
            law: ControlLaw::Seed {
                rate_limit: Some(0.05),
                target: Some(6.0),
                overshoot_rate: 0.0,
                brake: -1.0,
            },
            ..pd(None)
        };
        assert_eq!(c.command(5.5, 0.01), -100.0);
        assert_eq!(c.command(5.5, 0.06), 100.0);
        assert_eq!(c.command(6.1, 0.01), 100.0);
        assert_eq!(c.command(6.1, -0.01), -100.0);
    }

    #[test]
    fn the_hold_slews_then_holds_and_lands_on_its_breaks() {
        let c = pd(Some(50.0));
        let h = c.sample(None, 0.0, -100.0, 6.0, 0.1);
        assert_eq!(h.samples, 1);
        assert_eq!(c.current(&h, 0.0), -100.0);
        assert!((c.current(&h, 1.0) + 50.0).abs() < 1e-12);
        assert!(c.current(&h, 2.0).abs() < 1e-12);
        assert!(c.current(&h, 3.0).abs() < 1e-12);
        // the next sample comes first; after it, the ramp's end
        assert!((c.next_break(&h, 0.0) - 0.1).abs() < 1e-15);
        let h2 = Hold { samples: 100, ..h };
        assert!((c.next_break(&h2, 0.5) - 2.0).abs() < 1e-12);
        // without a slew limit the current is the command at once
        let c = pd(None);
        let h = c.sample(None, 0.0, -100.0, 6.0, 0.1);
        assert!(c.current(&h, 0.0).abs() < 1e-12);
    }
}
