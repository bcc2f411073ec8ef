//! The deployment time from the ring-down of the deformation speed (seed §4.3.2.1, §4.3.3).
//!
//! The seed's steady test asks for the largest node speed `s(t)` (× T/R) below ε. Read
//! literally, the deployment time is the last step at which it is not: for a coil ringing
//! down, `s ≈ A e^{−λt}|cos ωt|`, that is the last *peak* above ε, so it jumps by a peak spacing
//! `π/ω` whenever a peak crosses ε under a small change of the data (the "jagged" deployment
//! curves of seed Figures 35-36, which §4.3.3 puts partly down to the criterion). Picking the
//! peaks does not cure it: several modes ring at once and the peaks scatter by 10-20%.
//!
//! [`RingDown`] instead takes the last time `c` at which the speed's mean square, weighted by
//! a triangle of half-width `h = τ/2` about `c`, is at or above ε²/2:
//!
//! `r(c)² = 2 ∫ s²(c + u) (h − |u|)/h² du ≥ ε²`,  `|u| ≤ h`,
//!
//! with τ the steady test's hold (0.5 s), evaluated as the second difference
//! `(I₂(c + h) − 2 I₂(c) + I₂(c − h))/h²` of `I₂ = ∫∫ s²`. For a single ringing mode
//! `r = A e^{−λc} (2(cosh λτ − 1))^{1/2}/λτ`, the envelope within 4% at λτ = 1 (a box window
//! leaks the ringing into `r` at 1/(ωτ) and made it non-monotone; the triangle at 1/(ωτ)²); for
//! a monotone decay it is the time `s` falls to about ε/√2. `r` is an integral of the data, so
//! the time is continuous in them. Every window that ends after the last step above ε lies in
//! the quiet window, so the crossing is known once the run has been quiet for τ: when it stops.
//!
//! The two steady-state tests are here too: the flexible coil's window test ([`WindowTest`])
//! and the seed's per-step test of rigid coils ([`SeedTest`]).

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Running integrals of `s²` of a sampled signal and the last downward crossing of ε by `r(c)`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct RingDown {
    /// Window length τ (s).
    tau: f64,
    /// Samples `(t, I₁, I₂)`, `I₁ = ∫_0^t s²`, `I₂ = ∫_0^t I₁`, thinned to one per τ/400,
    /// covering the last τ.
    integral: Vec<(f64, f64, f64)>,
    /// `s²` of the last sample (its time and integrals are the last entry of `integral`).
    last_f: f64,
    /// The last evaluation `(c, r(c))`.
    prev: Option<(f64, f64)>,
    /// The last downward crossing of ε by `r` (s), `None` while `r` is at or above ε or never
    /// was.
    crossing: Option<f64>,
}

impl RingDown {
    /// A tracker with window `tau_s` (s).
    pub fn new(tau_s: f64) -> Self {
        RingDown {
            tau: tau_s,
            ..Default::default()
        }
    }

    /// Record the sample `s` (same units as `eps`) at time `t` (s); samples in time order.
    pub fn push(&mut self, t: f64, s: f64, eps: f64) {
        if self.tau <= 0.0 || !self.tau.is_finite() || !t.is_finite() || !s.is_finite() {
            return;
        }
        let (f, f0) = (s * s, self.last_f);
        let (i1, i2) = match self.integral.last() {
            Some(&(t0, _, _)) if t <= t0 => return,
            // s² linear over the step: I₁ quadratic, I₂ cubic
            Some(&(t0, i1, i2)) => {
                let d = t - t0;
                (
                    i1 + 0.5 * (f0 + f) * d,
                    i2 + i1 * d + f0 * d * d / 2.0 + (f - f0) * d * d / 6.0,
                )
            }
            None => (0.0, 0.0),
        };
        self.last_f = f;
        // the latest sample is kept exact; thinning merges the ones before it
        let len = self.integral.len();
        if len >= 2 && t - self.integral[len - 2].0 < self.tau / 400.0 {
            self.integral[len - 1] = (t, i1, i2);
        } else {
            self.integral.push((t, i1, i2));
        }
        // drop what no window needs: keep one sample at or before t − τ
        while self.integral.len() > 2 && self.integral[1].0 <= t - self.tau {
            self.integral.remove(0);
        }
        if t - self.tau < self.integral[0].0 - 1e-12 {
            return; // the window reaches before the first sample
        }
        let h = 0.5 * self.tau;
        let c = t - h;
        let m = (i2 - 2.0 * self.i2_at(c) + self.i2_at(t - self.tau)) / (h * h);
        let r = (2.0 * m.max(0.0)).sqrt();
        if r >= eps {
            self.crossing = None;
        } else if let Some((cp, rp)) = self.prev {
            if rp >= eps {
                self.crossing = Some(cp + (c - cp) * (rp - eps) / (rp - r));
            }
        }
        self.prev = Some((c, r));
    }

    /// `I₂(x)` by the cubic Hermite interpolant between the kept samples (`I₁` its slope).
    fn i2_at(&self, x: f64) -> f64 {
        let k = self.integral.partition_point(|&(t, _, _)| t <= x);
        match (
            k.checked_sub(1).map(|i| self.integral[i]),
            self.integral.get(k),
        ) {
            (Some((t0, a0, b0)), Some(&(t1, a1, b1))) => {
                let d = t1 - t0;
                let u = (x - t0) / d;
                let (h00, h10) = (1.0 + u * u * (2.0 * u - 3.0), u * (1.0 - u) * (1.0 - u));
                let (h01, h11) = (u * u * (3.0 - 2.0 * u), u * u * (u - 1.0));
                h00 * b0 + h10 * d * a0 + h01 * b1 + h11 * d * a1
            }
            (Some((t0, a0, b0)), None) => b0 + a0 * (x - t0),
            (None, Some(&(_, _, b1))) => b1,
            (None, None) => 0.0,
        }
    }

    /// The last downward crossing of ε by `r` (s), if `r` was ever at or above ε and is below
    /// it now.
    pub fn crossing(&self) -> Option<f64> {
        self.crossing
    }
}

/// The steady-state test of a flexible coil (seed §4.3.2.1), over a sliding window of
/// `hold` seconds: the deformation speed (× T/R) below ε at every step in the window
/// ([`WindowTest::after_step`]), and the mean acceleration across the window
/// `|v(t) − v(t − hold)| / hold` (× T²/R) below ε (T = 1 s; the window mean filters grid-scale
/// jitter), from the outputs ([`WindowTest::at_output`]). The literal deployment time is the
/// start of the first window that passes: the last step that was not quiet, or the window's
/// first output if the acceleration test failed for earlier windows; [`WindowTest::deployment_time`]
/// takes the ring-down crossing ([`RingDown`]) instead.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WindowTest {
    /// Whether the steady state has been reached.
    pub steady: bool,
    /// Last time at which the criterion failed (s): the seed's rule read literally.
    pub last_unsteady: f64,
    /// The deformation speed's running mean square, for the deployment time.
    pub ring_down: RingDown,
    /// Last step at which the deformation speed was at or above ε (s).
    pub last_fast: Option<f64>,
    /// Outputs of the current quiet period within the window: (t, velocities).
    pub window: Vec<(f64, Vec<[f64; 3]>)>,
    /// The last failed window-mean acceleration test: (output time, `a_mean T²/R`).
    pub accel_failed: Option<(f64, f64)>,
}

impl WindowTest {
    /// A test holding for `hold` seconds (s).
    pub fn new(hold: f64) -> Self {
        WindowTest {
            steady: false,
            last_unsteady: 0.0,
            ring_down: RingDown::new(hold),
            last_fast: None,
            window: Vec::new(),
            accel_failed: None,
        }
    }

    /// After a step to `t` (s) at deformation speed `speed` (× T/R): a step at or above `eps`
    /// restarts the quiet period (the deployment time is resolved to the step).
    pub fn after_step(&mut self, t: f64, speed: f64, eps: f64) {
        self.ring_down.push(t, speed, eps);
        if speed >= eps {
            self.window.clear();
            self.last_unsteady = t;
            self.accel_failed = None;
            self.last_fast = Some(t);
        }
    }

    /// At an output at `t` (s) with deformation speed `speed` (× T/R) and node velocities `v`
    /// (m/s): the window-mean acceleration test over `hold` (s), accelerations in units of
    /// `r` (m) / T², outputs every `every` (s).
    pub fn at_output(
        &mut self,
        t: f64,
        speed: f64,
        v: &[[f64; 3]],
        (eps, hold, every, r): (f64, f64, f64, f64),
    ) {
        if speed >= eps {
            self.window.clear();
            self.last_unsteady = t;
            self.last_fast = Some(t);
            return;
        }
        self.window.push((t, v.to_vec()));
        let mut slid = false;
        while self.window.len() > 1 && t - self.window[1].0 >= hold - 1e-12 {
            self.window.remove(0);
            slid = true;
        }
        let (t0, v0) = &self.window[0];
        let span = t - t0;
        if span < hold - 1e-12 {
            return;
        }
        let a_mean = v
            .iter()
            .zip(v0)
            .map(|(a, b)| (Vec3::from(*a) - Vec3::from(*b)).norm() / span)
            .fold(0.0, f64::max);
        let a = a_mean / r;
        if a < eps {
            self.steady = true;
            let first_quiet_output = *t0 - self.last_unsteady <= every + 1e-9 && !slid;
            if !first_quiet_output {
                // the window that passes first ends where the window-mean acceleration
                // crosses ε, interpolated between this output and the last one that failed
                let start = match self.accel_failed {
                    Some((tf, af)) if af > a && tf < t => {
                        let tc = tf + (t - tf) * (af - eps) / (af - a);
                        tc - span
                    }
                    _ => *t0,
                };
                self.last_unsteady = start.max(self.last_unsteady);
            }
        } else {
            self.accel_failed = Some((t, a));
        }
    }

    /// The deployment time (s) of a steady run: the last time at which √2 × the deformation
    /// speed's RMS, weighted by a triangle `hold` wide centred on it, was at or above ε
    /// ([`RingDown`]), or, when that never was (a coil starting nearly at rest) or the hold is
    /// zero, the last step at which the speed itself was. The window-mean acceleration test
    /// decides when the run stops, not this time: sampled at the outputs, it moves with the
    /// ringing's phase.
    pub fn deployment_time(&self) -> f64 {
        let literal = self.last_fast.unwrap_or(self.last_unsteady);
        self.ring_down.crossing().unwrap_or(literal)
    }
}

/// The seed's steady-state test of rigid coils (§4.3.2.1) at every accepted step: the largest
/// relative speed and acceleration (seed units) below ε for `hold` seconds. The deployment time
/// is the last time it failed, the crossing of `g = max(v, a)/ε − 1` interpolated linearly within
/// the step.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SeedTest {
    /// Whether the steady state has been reached.
    pub steady: bool,
    /// Last time the test failed (s).
    pub last_unsteady: f64,
    /// `max(v, a)/ε − 1` after the last step.
    pub last_g: f64,
}

impl SeedTest {
    /// After a step from `t0` to `t1` (s) whose end has measures `(v, a)`: the test at `eps`
    /// held for `hold` (s).
    pub fn after_step(&mut self, (t0, t1): (f64, f64), (v, a): (f64, f64), eps: f64, hold: f64) {
        let g = v.max(a) / eps - 1.0;
        if g > 0.0 {
            self.last_unsteady = t1;
        } else {
            if self.last_g > 0.0 && self.last_unsteady == t0 {
                let f = self.last_g / (self.last_g - g);
                self.last_unsteady = t0 + f.clamp(0.0, 1.0) * (t1 - t0);
            }
            if t1 - self.last_unsteady >= hold {
                self.steady = true;
            }
        }
        self.last_g = g;
    }

    /// The deployment time (s), when steady.
    pub fn deployment_time(&self) -> Option<f64> {
        self.steady.then_some(self.last_unsteady)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(t)` sampled every `dt` from 0 to `t_end` (s).
    fn sampled(f: impl Fn(f64) -> f64, dt: f64, t_end: f64) -> Vec<(f64, f64)> {
        (0..=(t_end / dt).round() as usize)
            .map(|k| {
                let t = k as f64 * dt;
                (t, f(t))
            })
            .collect()
    }

    fn crossing_and_last(samples: &[(f64, f64)], eps: f64, tau: f64) -> (Option<f64>, f64) {
        let mut e = RingDown::new(tau);
        let mut last = 0.0;
        for &(t, s) in samples {
            e.push(t, s, eps);
            if s >= eps {
                last = t;
            }
        }
        (e.crossing(), last)
    }

    // the half fold's final wobble: 2 /s decay, speed peaks every 0.125 s, steps of 4.7 ms
    const LAMBDA: f64 = 2.0;
    const OMEGA: f64 = std::f64::consts::PI / 0.125;
    const EPS: f64 = 5e-4;

    fn ring(a: f64) -> Vec<(f64, f64)> {
        sampled(
            |t| a * (-LAMBDA * t).exp() * (OMEGA * t).cos().abs(),
            0.0047,
            6.0,
        )
    }

    #[test]
    fn a_ringing_decay_crosses_where_its_mean_square_envelope_does() {
        let tau = 0.5;
        let lt = LAMBDA * tau;
        let gain = (2.0 * (lt.cosh() - 1.0)).sqrt() / lt;
        for a in [0.1, 0.13, 0.2, 0.37] {
            let exact = (a * gain / EPS).ln() / LAMBDA;
            let (t, _) = crossing_and_last(&ring(a), EPS, tau);
            let t = t.expect("a crossing");
            // cos² leaks through the triangle at (sin ωh/ωh)², zero at this ω; the samples'
            // linear s² between steps of ω dt = 0.12 rad: r² off by ~(ω dt)²/12, 6e-4 s in T
            assert!((t - exact).abs() < 2e-3, "a = {a}: {t} s against {exact} s");
        }
    }

    #[test]
    fn the_crossing_moves_continuously_where_the_last_exceedance_jumps() {
        let (mut worst, mut worst_last) = (0.0f64, 0.0f64);
        let mut prev: Option<(f64, f64)> = None;
        // amplitudes 0.15 … 0.25 in steps of 0.1%: the crossing moves by ln(1.001)/λ = 5e-4 s
        // per step, the last exceedance by a peak spacing at times
        for k in 0..=500 {
            let (t, last) = crossing_and_last(&ring(0.15 * 1.001f64.powi(k)), EPS, 0.5);
            let t = t.expect("a crossing");
            if let Some((t0, l0)) = prev {
                worst = worst.max((t - t0).abs());
                worst_last = worst_last.max((last - l0).abs());
            }
            prev = Some((t, last));
        }
        assert!(worst < 1.5e-3, "the crossing jumped {worst} s");
        assert!(
            worst_last > 0.1,
            "the literal rule did not jump ({worst_last} s)"
        );
    }

    #[test]
    fn a_monotone_decay_crosses_where_its_mean_square_does() {
        // s = e^{−t}: r(c)² = 2 e^{−2c} · 2(cosh 2h − 1)/(2h)², h = τ/2
        let tau: f64 = 0.5;
        let s = sampled(|t| (-t).exp(), 0.01, 10.0);
        let exact = (2.0 * 2.0 * (tau.cosh() - 1.0) / (tau * tau)).sqrt().ln() - 1e-3f64.ln();
        let t = crossing_and_last(&s, 1e-3, tau).0.expect("a crossing");
        assert!((t - exact).abs() < 1e-3, "{t} s against {exact} s");
    }

    #[test]
    fn no_crossing_before_the_quiet_window_or_without_a_window() {
        let s = ring(0.2);
        let cut: Vec<(f64, f64)> = s.iter().cloned().filter(|&(t, _)| t < 2.0).collect();
        assert_eq!(crossing_and_last(&cut, EPS, 0.5).0, None);
        assert_eq!(crossing_and_last(&s, EPS, 0.0).0, None);
    }

    #[test]
    fn the_tracker_resumes_from_its_serialised_state() {
        let s = ring(0.2);
        let mut whole = RingDown::new(0.5);
        let mut split = RingDown::new(0.5);
        for (k, &(t, v)) in s.iter().enumerate() {
            whole.push(t, v, EPS);
            split.push(t, v, EPS);
            if k == 700 {
                let json = serde_json::to_string(&split).unwrap();
                split = serde_json::from_str(&json).unwrap();
            }
        }
        assert_eq!(whole, split);
        assert!(whole.crossing().is_some());
        // thinned: one sample per τ/400 at most, plus the ends
        assert!(whole.integral.len() <= 403, "{}", whole.integral.len());
    }
}
