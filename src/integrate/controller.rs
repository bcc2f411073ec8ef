//! The adaptive step-size controller and event locator shared by every system (flexible,
//! rigid and mixed): one kind of step attempt, one acceptance rule, one event location.

use crate::error::{HoopError, Result};

/// What an accepted step did, for the run's books (the state itself keeps no totals).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// Energy dissipated over the step (J): the flexible coil's damping (shape damping, bending
    /// viscosity, Kelvin-Voigt, the viscous end velocity; each non-negative) and the rigid
    /// coils' dampers.
    pub dissipated_j: f64,
    /// Kinetic energy the constraint impulses removed (J): the velocity projection onto the
    /// inextensible lengths, the inelastic (Carnot) loss of a taut snap; non-negative.
    pub impulse_j: f64,
    /// Work of the flexible coil's explicit forces over the step, by the trapezoidal rule (J):
    /// the integrator-only energy balance.
    pub work_j: f64,
    /// The supplies' share of the mechanical energy over the step (J): with prescribed
    /// currents `I(t)`, the integral of `∂U/∂t` of the magnetic potential `U(q, t)`
    /// ([`crate::system::rigid::RigidSystem::supply_step`]); zero at constant current.
    pub supply_j: f64,
    /// Attempts rejected on the way.
    pub rejected: u64,
    /// Whether the step was cut to land on an event (a tether going slack or taut).
    pub event: bool,
}

/// Why a step attempt failed.
pub(crate) enum StepFail {
    /// Retry shorter; the reason is printed with `HOOP_DEBUG`.
    Reject(&'static str),
    /// Stop the run.
    Fatal(HoopError),
}

/// An accepted step of [`controlled_step`].
pub(crate) struct Accepted<S> {
    /// The end state.
    pub state: S,
    /// The proposed next step (s).
    pub next_h: f64,
    /// Whether the step was cut to land on an event.
    pub event: bool,
    /// Attempts rejected on the way.
    pub rejected: u64,
    /// The length of the last attempt that failed outright ([`StepFail::Reject`]: Newton did
    /// not converge, contact, ...) rather than by its error estimate, if any (s).
    pub failed_h: Option<f64>,
}

/// The adaptive step-size controller and event locator shared by every system: flexible,
/// rigid and mixed. `attempt(h)` tries a step of length `h` and returns the candidate and its
/// local error relative to the tolerance; a step is accepted when that is at most 1, and the
/// next step is `h · 0.9 err^(-1/3)` (within 0.3-2; a rejected step retries with 0.1-0.7 of
/// its length, a failed attempt with a quarter). `guard(s)` is positive before an event and
/// zero at it (`+∞` when there are none): an accepted step whose guard has fallen below
/// `-guard_tol` is cut to land on the event, `|guard| ≤ guard_tol`, by the Illinois secant
/// method from the first guess `guess(s, h)`.
pub(crate) fn controlled_step<S>(
    t: f64,
    h0: f64,
    mut attempt: impl FnMut(f64) -> std::result::Result<(S, f64), StepFail>,
    guard: impl Fn(&S) -> f64,
    guard_tol: f64,
    guess: impl Fn(&S, f64) -> f64,
) -> Result<Accepted<S>> {
    let debug = std::env::var_os("HOOP_DEBUG").is_some();
    let mut h = h0;
    let mut rejected = 0;
    let mut failed_h = None;
    loop {
        if h < 1e-14 * (1.0 + t) {
            return Err(HoopError::solver(format!(
                "step size fell below {:.1e} s at t = {t:.6e} s (stiffness or contact the \
                     step control cannot resolve)",
                1e-14 * (1.0 + t)
            )));
        }
        match attempt(h) {
            Ok((_, err)) if !err.is_finite() => {
                if debug {
                    eprintln!("non-finite error estimate at h = {h:e}");
                }
                rejected += 1;
                h *= 0.25;
            }
            Ok((s, err)) if err <= 1.0 => {
                let fac = if err > 0.0 {
                    (0.9 * err.powf(-1.0 / 3.0)).clamp(0.3, 2.0)
                } else {
                    2.0
                };
                let next_h = h * fac;
                if guard(&s) >= -guard_tol {
                    return Ok(Accepted {
                        state: s,
                        next_h,
                        event: false,
                        rejected,
                        failed_h,
                    });
                }
                // an event inside the step: cut it to land there
                let (state, h_event) =
                    locate_event(t, h, s, &mut attempt, &guard, guard_tol, &guess)?;
                return Ok(Accepted {
                    state,
                    next_h: next_h.max(h_event),
                    event: true,
                    rejected,
                    failed_h,
                });
            }
            Ok((_, err)) => {
                rejected += 1;
                if debug {
                    eprintln!("reject: h = {h:e}, error {err:e} of the tolerance");
                }
                h *= (0.9 * err.powf(-1.0 / 3.0)).clamp(0.1, 0.7);
            }
            Err(StepFail::Reject(why)) => {
                if debug {
                    eprintln!("reject: t = {t:.6}, h = {h:e} ({why})");
                }
                rejected += 1;
                failed_h = Some(h);
                h *= 0.25;
            }
            Err(StepFail::Fatal(e)) => return Err(e),
        }
    }
}

/// Cut a step of length `h` from time `t` (s) whose end state `s` has crossed an event
/// (`guard(s) < −guard_tol`) so that it lands on it: the Illinois secant method on the step
/// length from `guess(s, h)`, each trial a new `attempt`. Returns the state on the event and
/// its step length.
fn locate_event<S>(
    t: f64,
    h: f64,
    s: S,
    attempt: &mut impl FnMut(f64) -> std::result::Result<(S, f64), StepFail>,
    guard: &impl Fn(&S) -> f64,
    guard_tol: f64,
    guess: &impl Fn(&S, f64) -> f64,
) -> Result<(S, f64)> {
    let (mut lo, mut hi) = (0.0, h);
    let (mut flo, mut fhi) = (f64::INFINITY, guard(&s));
    let first = guess(&s, h);
    let mut side = 0;
    for it in 0..60 {
        let hm = if it == 0 && first > lo && first < hi {
            first
        } else if flo.is_finite() && (fhi - flo).abs() > 0.0 {
            (lo - flo * (hi - lo) / (fhi - flo)).clamp(lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo))
        } else {
            0.5 * (lo + hi)
        };
        let sm = match attempt(hm) {
            Ok((sm, _)) => sm,
            Err(StepFail::Fatal(e)) => return Err(e),
            Err(StepFail::Reject(why)) => {
                return Err(HoopError::solver(format!(
                    "event location failed at t = {t:.6} s ({why})"
                )))
            }
        };
        let fm = guard(&sm);
        if fm.abs() <= guard_tol || hi - lo < 1e-12 * (1.0 + t) {
            return Ok((sm, hm));
        }
        if fm > 0.0 {
            lo = hm;
            flo = fm;
            if side == 1 {
                fhi *= 0.5;
            }
            side = 1;
        } else {
            hi = hm;
            fhi = fm;
            if side == -1 && flo.is_finite() {
                flo *= 0.5;
            }
            side = -1;
        }
    }
    Err(HoopError::solver(format!(
        "event not located at t = {t:.6} s"
    )))
}
