//! Slack/taut events of the rigid coils' tethers: the mode of each tether over a step, the
//! guards `ℓ − L_t` whose crossing the controller locates, and the first guess of the event
//! time (a cubic Hermite root).

use crate::system::attachments::sign3;
use crate::system::rigid::{RigidState, RigidSystem};
use crate::Vec3;

/// Event location tolerance relative to the longest tether.
const EVENT_TOL_REL: f64 = 1e-9;

impl RigidSystem {
    /// Set the tether modes from the geometry; `at_event`: a tether at its natural length
    /// (within round-off) is taut when it is lengthening.
    pub(crate) fn set_modes(&self, st: &mut RigidState, at_event: bool) {
        let poses = self.poses(st);
        for (k, t) in self.tethers().enumerate() {
            let (l, ldot, ..) = t.geometry(&poses);
            let g = l - t.length_m;
            st.taut[k] = if at_event && g.abs() <= 1e-9 * t.length_m {
                ldot > 0.0
            } else {
                g > 0.0
            };
        }
    }

    /// Guard values `ℓ − L_t` (m) of every tether.
    pub(crate) fn guards(&self, st: &RigidState) -> Vec<f64> {
        let poses = self.poses(st);
        self.tethers()
            .map(|t| t.geometry(&poses).0 - t.length_m)
            .collect()
    }

    /// Relative velocity (m/s) of each tether's attachment points, `b` against `a`.
    pub(crate) fn relative_velocities(&self, st: &RigidState) -> Vec<Vec3> {
        let poses = self.poses(st);
        self.tethers()
            .map(|t| {
                let (.., pa, pb) = t.geometry(&poses);
                poses[t.b].velocity(&pb) - poses[t.a].velocity(&pa)
            })
            .collect()
    }

    /// Component signs of each tether's relative velocity.
    pub(crate) fn seed_signs(&self, st: &RigidState) -> Vec<[f64; 3]> {
        self.relative_velocities(st)
            .iter()
            .map(|v| sign3(v).into())
            .collect()
    }

    /// Guard rates `dℓ/dt` (m/s) of every tether.
    pub(crate) fn guard_rates(&self, st: &RigidState) -> Vec<f64> {
        let poses = self.poses(st);
        self.tethers().map(|t| t.geometry(&poses).1).collect()
    }

    /// First guess of the event time within a step `h`: the earliest root of the cubic
    /// Hermite interpolant of each crossing guard (values and rates at both ends).
    pub(crate) fn event_guess(&self, st0: &RigidState, s1: &RigidState, h: f64) -> f64 {
        let (g0, g1) = (self.guards(st0), self.guards(s1));
        let (d0, d1) = (self.guard_rates(st0), self.guard_rates(s1));
        let mut best = h;
        for (k, _) in self.tethers().enumerate() {
            let sign = if st0.taut[k] { 1.0 } else { -1.0 };
            let (a, b) = (sign * g0[k], sign * g1[k]);
            if b >= 0.0 {
                continue;
            }
            let herm = |x: f64| {
                let (x2, x3) = (x * x, x * x * x);
                sign * ((2.0 * x3 - 3.0 * x2 + 1.0) * g0[k]
                    + (x3 - 2.0 * x2 + x) * h * d0[k]
                    + (-2.0 * x3 + 3.0 * x2) * g1[k]
                    + (x3 - x2) * h * d1[k])
            };
            // the first sign change on a fine grid, then bisection
            let (mut lo, mut hi) = (0.0, 1.0);
            let mut prev = a.max(0.0);
            for i in 1..=32 {
                let x = i as f64 / 32.0;
                let v = herm(x);
                if v < 0.0 && prev >= 0.0 {
                    lo = (i - 1) as f64 / 32.0;
                    hi = x;
                    break;
                }
                prev = v;
            }
            for _ in 0..50 {
                let m = 0.5 * (lo + hi);
                if herm(m) >= 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            best = best.min(0.5 * (lo + hi) * h);
        }
        best
    }

    /// Every event guard of a step from `st0`, at state `s`, signed to be positive before its
    /// crossing, with the value below which it has crossed: each tether's stretch (m) for its
    /// slack/taut mode. (The seed damping formula's `sign(V)` is frozen over a step and
    /// refreshed between steps, not located: its lateral components of a tilting coil cross
    /// zero many times a second.)
    pub(crate) fn signed_guards(&self, st0: &RigidState, s: &RigidState) -> Vec<(f64, f64)> {
        let g = self.guards(s);
        let out: Vec<(f64, f64)> = g
            .iter()
            .zip(self.tethers())
            .enumerate()
            .map(|(k, (&v, t))| {
                let tol = EVENT_TOL_REL * t.length_m;
                (if st0.taut[k] { v } else { -v }, -tol)
            })
            .collect();
        out
    }

    /// The smallest signed guard at `s` of a step from `st0`: positive before the first
    /// crossing, zero at it.
    pub(crate) fn event_fn(&self, st0: &RigidState, s: &RigidState) -> f64 {
        self.signed_guards(st0, s)
            .iter()
            .map(|g| g.0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Event location tolerance (m): [`EVENT_TOL_REL`] of the longest tether.
    pub fn event_tol(&self) -> f64 {
        EVENT_TOL_REL * self.tethers().map(|t| t.length_m).fold(0.0, f64::max)
    }
}
