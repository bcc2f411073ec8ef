//! The deployment time from the envelope of the deformation speed (seed §4.3.2.1, §4.3.3).
//!
//! The seed's steady test asks for the largest node speed `s(t) T/R` below ε. Read literally,
//! the deployment time is the last step at which it is not: for a coil ringing down,
//! `s ≈ A e^{−λt} |cos ωt|`, that is the last peak above ε, so it jumps by a peak spacing
//! `π/ω` whenever a peak crosses ε under a small change of the data (the "jagged" deployment
//! curves of seed Figures 35-36, which §4.3.3 puts partly down to the criterion).
//!
//! [`Envelope`] instead takes the time at which the peaks' envelope crosses ε: with `(t_a, p_a)`
//! the last local maximum of `s` at or above ε and `(t_b, p_b)` the largest local maximum after
//! it,
//!
//! `T = t_a + (t_b − t_a) ln(p_a/ε) / ln(p_a/p_b)`,
//!
//! exact for an exponential envelope. `T` is continuous in the data: as `p_a` falls to ε, `T`
//! tends to `t_a` from either side. Without both peaks (a monotone decay, or no peak above ε)
//! it is `None` and the literal rule applies.

use serde::{Deserialize, Serialize};

/// Running record of the local maxima of a sampled signal against a threshold.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Envelope {
    /// The last two samples `(t, s)`, older first.
    recent: Vec<(f64, f64)>,
    /// The last local maximum at or above the threshold.
    above: Option<(f64, f64)>,
    /// The largest local maximum after `above`.
    below: Option<(f64, f64)>,
}

impl Envelope {
    /// Record the sample `s` (same units as `eps`) at time `t` (s); samples in time order.
    pub fn push(&mut self, t: f64, s: f64, eps: f64) {
        if let [(t0, s0), (t1, s1)] = self.recent[..] {
            // a local maximum at the middle sample (a flat top counts once, at its start)
            if s1 > s0 && s1 >= s {
                let (tp, sp) = vertex([(t0, s0), (t1, s1), (t, s)]);
                if sp >= eps {
                    self.above = Some((tp, sp));
                    self.below = None;
                } else if self.above.is_some() && self.below.is_none_or(|(_, b)| sp > b) {
                    self.below = Some((tp, sp));
                }
            }
        }
        if self.recent.len() == 2 {
            self.recent.remove(0);
        }
        self.recent.push((t, s));
    }

    /// The envelope's crossing of `eps` (s), when a peak above it and one below it are known.
    pub fn crossing(&self, eps: f64) -> Option<f64> {
        let ((ta, pa), (tb, pb)) = (self.above?, self.below?);
        if pb <= 0.0 {
            return Some(ta);
        }
        let f = (pa / eps).ln() / (pa / pb).ln();
        Some(ta + (tb - ta) * f.clamp(0.0, 1.0))
    }
}

/// The top `(t, s)` of the parabola through three samples whose middle one is the largest
/// (the peak between steps: its value error falls from O(h²) to O(h³)); the middle sample when
/// the parabola does not open downwards.
fn vertex([(t0, s0), (t1, s1), (t2, s2)]: [(f64, f64); 3]) -> (f64, f64) {
    let d1 = (s1 - s0) / (t1 - t0);
    let d2 = (s2 - s1) / (t2 - t1);
    let a = (d2 - d1) / (t2 - t0);
    if !a.is_finite() || a >= 0.0 {
        return (t1, s1);
    }
    let t = (0.5 * (t0 + t1) - d1 / (2.0 * a)).clamp(t0, t2);
    let s = s0 + d1 * (t - t0) + a * (t - t0) * (t - t1);
    (t, s.max(s1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A e^{−λt}|cos ωt|` sampled every `dt` from 0 to `t_end` (s).
    fn ring_down(a: f64, lambda: f64, omega: f64, dt: f64, t_end: f64) -> Vec<(f64, f64)> {
        (0..=(t_end / dt).round() as usize)
            .map(|k| {
                let t = k as f64 * dt;
                (t, a * (-lambda * t).exp() * (omega * t).cos().abs())
            })
            .collect()
    }

    fn crossing_and_last(samples: &[(f64, f64)], eps: f64) -> (Option<f64>, f64) {
        let mut e = Envelope::default();
        let mut last = 0.0;
        for &(t, s) in samples {
            e.push(t, s, eps);
            if s >= eps {
                last = t;
            }
        }
        (e.crossing(eps), last)
    }

    #[test]
    fn a_ringing_decay_crosses_where_its_envelope_does() {
        // the half fold's final wobble: 2 /s decay, speed peaks every 0.125 s, steps of 4.7 ms
        let (lambda, omega, eps): (f64, f64, f64) = (2.0, std::f64::consts::PI / 0.125, 5e-4);
        for a in [0.1, 0.13, 0.2, 0.37] {
            let exact = (a / eps).ln() / lambda;
            let (t, _) = crossing_and_last(&ring_down(a, lambda, omega, 0.0047, 6.0), eps);
            let t = t.expect("peaks on both sides of eps");
            // a peak from three samples by a parabola: relative error O((ω dt)³) ≈ 3e-3 in p,
            // 1.5e-3 s in T; the damped peaks sit off the envelope by (λ/ω)²/2 = 3e-3
            assert!((t - exact).abs() < 3e-3, "a = {a}: {t} s against {exact} s");
        }
    }

    #[test]
    fn the_crossing_moves_continuously_where_the_last_exceedance_jumps() {
        let (lambda, omega, eps): (f64, f64, f64) = (2.0, std::f64::consts::PI / 0.125, 5e-4);
        let (mut worst_env, mut worst_last) = (0.0f64, 0.0f64);
        let mut prev: Option<(f64, f64)> = None;
        // amplitudes 0.15 … 0.25 in steps of 0.1%: the envelope crossing moves by
        // ln(1.001)/λ = 5e-4 s per step, the last exceedance by a peak spacing at times
        for k in 0..=500 {
            let a = 0.15 * 1.001f64.powi(k);
            let (t, last) = crossing_and_last(&ring_down(a, lambda, omega, 0.005, 6.0), eps);
            let t = t.expect("peaks on both sides of eps");
            if let Some((t0, l0)) = prev {
                worst_env = worst_env.max((t - t0).abs());
                worst_last = worst_last.max((last - l0).abs());
            }
            prev = Some((t, last));
        }
        assert!(worst_env < 5e-3, "envelope crossing jumped {worst_env} s");
        assert!(
            worst_last > 0.1,
            "the literal rule did not jump ({worst_last} s)"
        );
    }

    #[test]
    fn a_monotone_decay_has_no_envelope_crossing() {
        let s: Vec<(f64, f64)> = (0..1000)
            .map(|k| (k as f64 * 0.01, (-(k as f64) * 0.01).exp()))
            .collect();
        assert_eq!(crossing_and_last(&s, 1e-3).0, None);
    }

    #[test]
    fn the_envelope_resumes_from_its_serialised_state() {
        let s = ring_down(0.2, 2.0, 25.0, 0.005, 6.0);
        let mut whole = Envelope::default();
        let mut split = Envelope::default();
        for (k, &(t, v)) in s.iter().enumerate() {
            whole.push(t, v, 5e-4);
            split.push(t, v, 5e-4);
            if k == 700 {
                let json = serde_json::to_string(&split).unwrap();
                split = serde_json::from_str(&json).unwrap();
            }
        }
        assert_eq!(whole, split);
        assert!(whole.crossing(5e-4).is_some());
    }
}
