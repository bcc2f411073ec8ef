//! Contact between non-adjacent parts of the flexible coil: the barrier
//! `U = κ_c (d − d̂)² ln((d̂ − 2a)/(d − 2a))` for `2a < d < d̂ = 3a`, infinite at the solid-wire
//! distance `2a`, over candidate segment pairs found on a grid (O(N)).

use super::Mechanics;
use crate::geometry::{near_pairs, segment_segment_distance, Polyline};
use crate::Vec3;

/// A damped contact pair: its four nodes with their weights (positive on the i side), the unit
/// normal from j to i and the coefficient (N s/m).
pub type DampedPair = ([(usize, f64); 4], Vec3, f64);

impl Mechanics {
    /// The arc-length gap beyond which two parts of the wire are non-adjacent (m):
    /// `max(πa, 1.5 h_max)` (a hairpin of radius a, or more than one segment between them).
    pub fn contact_gap(&self) -> f64 {
        let hmax = self.rest.iter().cloned().fold(0.0, f64::max);
        (std::f64::consts::PI * self.wire_radius).max(1.5 * hmax)
    }

    /// Segment pairs that may come within the barrier range `3a` while no node moves more than
    /// `margin` (m): non-adjacent (arc gap above `max(πa, 1.5 h_max)`) and closer than
    /// `3a + 2 margin` at `x`.
    pub fn contact_candidates(&self, x: &[Vec3], margin: f64) -> Vec<(usize, usize)> {
        let reach = 3.0 * self.wire_radius + 2.0 * margin;
        let coil = match Polyline::new(x.to_vec()) {
            Ok(c) => c,
            Err(_) => return Vec::new(),
        };
        let n = x.len();
        near_pairs(&coil, self.contact_gap(), reach)
            .into_iter()
            .filter(|&(i, j)| {
                segment_segment_distance(x[i], x[(i + 1) % n], x[j], x[(j + 1) % n]).0 < reach
            })
            .collect()
    }

    /// Contact pairs closer than the barrier range `3a`: (segment i, segment j, distance,
    /// closest-point parameters), among `cands` ([`Mechanics::contact_candidates`]) or, without
    /// them, all non-adjacent pairs.
    pub fn contact_pairs(
        &self,
        x: &[Vec3],
        cands: Option<&[(usize, usize)]>,
    ) -> Vec<(usize, usize, f64, f64, f64)> {
        let dhat = 3.0 * self.wire_radius;
        let n = x.len();
        let own;
        let cands = match cands {
            Some(c) => c,
            None => {
                own = self.contact_candidates(x, 0.0);
                &own
            }
        };
        cands
            .iter()
            .filter_map(|&(i, j)| {
                let (d, u, v) =
                    segment_segment_distance(x[i], x[(i + 1) % n], x[j], x[(j + 1) % n]);
                (d < dhat).then_some((i, j, d, u, v))
            })
            .collect()
    }

    /// Contact barrier energy (J) and force added to `f`; returns the energy.
    pub fn add_contact_force(&self, x: &[Vec3], f: &mut [Vec3]) -> f64 {
        self.add_contact_force_among(x, None, f)
    }

    /// [`Mechanics::add_contact_force`] over the candidate pairs `cands` only.
    pub fn add_contact_force_among(
        &self,
        x: &[Vec3],
        cands: Option<&[(usize, usize)]>,
        f: &mut [Vec3],
    ) -> f64 {
        let a = self.wire_radius;
        let (d0, dhat) = (2.0 * a, 3.0 * a);
        let n = x.len();
        let mut energy = 0.0;
        for (i, j, d, u, v) in self.contact_pairs(x, cands) {
            if d <= d0 {
                energy = f64::INFINITY;
                continue;
            }
            let k = self.contact_scale;
            let s = d - dhat;
            let lg = ((dhat - d0) / (d - d0)).ln();
            energy += k * s * s * lg;
            // dU/dd = k (2 s lg - s^2/(d - d0))
            let du = k * (2.0 * s * lg - s * s / (d - d0));
            let pi = x[i] + (x[(i + 1) % n] - x[i]) * u;
            let pj = x[j] + (x[(j + 1) % n] - x[j]) * v;
            let dir = (pi - pj) / d;
            let fi = -dir * du; // force on the i side, away from j when du < 0
            f[i] += fi * (1.0 - u);
            f[(i + 1) % n] += fi * u;
            f[j] -= fi * (1.0 - v);
            f[(j + 1) % n] -= fi * v;
        }
        energy
    }

    /// The contact's normal damping over a time `h` (s), integrated exactly pair by pair: for
    /// each pair within the barrier range, the closing speed `v_n = n·(v_i(u) − v_j(w))` of its
    /// closest points (`n` from j to i) is resisted by `−c(d) v_n n` on the i side and the
    /// opposite on the j side, spread over the segments' ends with the closest-point weights
    /// `w_k`; `c(d) = c_n ℓ (d̂ − d)/(d̂ − 2a)` rises from 0 at `d̂ = 3a`, `c_n` per unit length
    /// of wire (N s/m²), `ℓ` the pair's mean segment length. Alone, that force gives
    /// `v̇_n = −c μ v_n` (`μ = Σ w_k²/m_k`), so `v_n` decays as `e^{−c μ h}`: the impulse
    /// `p = v_n (1 − e^{−c μ h})/μ` along `n`, `−p w_k/m_k n` on node k. Pairs in sequence; each
    /// lowers the kinetic energy, and is central (`Σ w_k = 0`, the closest points on the line
    /// of `n`): momentum and angular momentum are unchanged. The caller books the kinetic
    /// energy removed as dissipation.
    pub fn contact_damp(&self, x: &[Vec3], v: &mut [Vec3], h: f64) {
        self.contact_damp_pairs(&self.damped_pairs(x, None), v, h);
    }

    /// [`Mechanics::contact_damp`] over the damped pairs `pairs` of the positions
    /// ([`Mechanics::damped_pairs`]).
    pub fn contact_damp_pairs(&self, pairs: &[DampedPair], v: &mut [Vec3], h: f64) {
        if self.contact_damping <= 0.0 || h <= 0.0 {
            return;
        }
        let m = &self.mass;
        for &(w, nrm, c) in pairs {
            let vn: f64 = w.iter().map(|&(k, a)| a * nrm.dot(&v[k])).sum();
            let mu: f64 = w.iter().map(|&(k, a)| a * a / m[k]).sum();
            if mu <= 0.0 || !mu.is_finite() {
                continue;
            }
            let p = vn * -(-c * mu * h).exp_m1() / mu;
            for &(k, a) in &w {
                v[k] -= nrm * (p * a / m[k]);
            }
        }
    }

    /// The damped pairs at `x`, among `cands` ([`Mechanics::contact_candidates`]) or, without
    /// them, all non-adjacent pairs: the four nodes with their weights (positive on the i
    /// side), the unit normal from j to i and the pair's coefficient `c(d)` (N s/m); none when
    /// `c_n` is 0.
    pub fn damped_pairs(&self, x: &[Vec3], cands: Option<&[(usize, usize)]>) -> Vec<DampedPair> {
        if self.contact_damping <= 0.0 {
            return Vec::new();
        }
        let a = self.wire_radius;
        let (d0, dhat) = (2.0 * a, 3.0 * a);
        let n = x.len();
        self.contact_pairs(x, cands)
            .into_iter()
            .filter(|&(_, _, d, _, _)| d > d0)
            .map(|(i, j, d, u, w)| {
                let pi = x[i] + (x[(i + 1) % n] - x[i]) * u;
                let pj = x[j] + (x[(j + 1) % n] - x[j]) * w;
                let nrm = (pi - pj) / d;
                let len = 0.5 * (self.rest[i] + self.rest[j]);
                let c = self.contact_damping * len * (dhat - d) / (dhat - d0);
                (
                    [
                        (i, 1.0 - u),
                        ((i + 1) % n, u),
                        (j, -(1.0 - w)),
                        ((j + 1) % n, -w),
                    ],
                    nrm,
                    c,
                )
            })
            .collect()
    }
}
