//! Contact between non-adjacent parts of the flexible coil: the barrier
//! `U = κ_c (d − d̂)² ln((d̂ − 2a)/(d − 2a))` for `2a < d < d̂ = 3a`, infinite at the solid-wire
//! distance `2a`, over candidate segment pairs found on a grid (O(N)).

use super::{Mechanics, PAR_CHUNK};
use crate::geometry::{near_pairs, segment_segment_distance, Polyline};
use crate::Vec3;
use rayon::prelude::*;

/// Four nodes and their weights in a contact (the weights sum to zero).
type Weights = [(usize, f64); 4];

/// A contact within the barrier range, for its damping and friction: a pair's closest points
/// or one of its line contact's parts ([`Mechanics::dissipative_pairs_of`]), its nodes with
/// their weights (positive on the i side, or on the segment end of a part), the unit normal
/// from j to i, the damping coefficient `c(d)` (N s/m) and the barrier's normal force
/// `−dU/dd` (N), each times the contact's share.
#[derive(Clone, Copy, Debug)]
pub struct ContactPair {
    /// The segments' end nodes and their weights `w_k` (sum zero).
    pub w: [(usize, f64); 4],
    /// Unit normal from the j side's closest point to the i side's.
    pub n: Vec3,
    /// Normal damping coefficient `c(d)` (N s/m).
    pub c: f64,
    /// The barrier's normal force (N), pushing the pair apart.
    pub normal_force: f64,
    /// The closest points' relative inverse mass `μ = Σ w_k²/m_k` (1/kg).
    pub inv_mass: f64,
}

/// The contact candidates of a step ([`Mechanics::contact_candidates`]): segment pairs within
/// reach at the positions `x0`, with their distances `d0` there (m).
#[derive(Debug, Clone, Default)]
pub struct Candidates {
    x0: Vec<Vec3>,
    pairs: Vec<(usize, usize)>,
    d0: Vec<f64>,
}

impl Mechanics {
    /// The arc-length gap beyond which two parts of the wire are non-adjacent (m):
    /// `max(πa, 1.5 h_max)` (a hairpin of radius a, or more than one segment between them).
    pub fn contact_gap(&self) -> f64 {
        let hmax = self.rest.iter().cloned().fold(0.0, f64::max);
        (std::f64::consts::PI * self.wire_radius).max(1.5 * hmax)
    }

    /// Segment pairs that may come within the barrier range `3a` while no node moves more than
    /// `margin` (m): non-adjacent (arc gap above `max(πa, 1.5 h_max)`) and closer than
    /// `3a + 2 margin` at `x`, with their distances there.
    pub fn contact_candidates(&self, x: &[Vec3], margin: f64) -> Candidates {
        let reach = 3.0 * self.wire_radius + 2.0 * margin;
        let n = x.len();
        // the positions copied once: the polyline's nodes become the candidates' `x0`
        let (near, x0) = match Polyline::new(x.to_vec()) {
            Ok(c) => (near_pairs(&c, self.contact_gap(), reach), c.into_nodes()),
            Err(_) => (Vec::new(), x.to_vec()),
        };
        let (pairs, d0) = near
            .into_par_iter()
            .with_min_len(PAR_CHUNK)
            .filter_map(|(i, j)| {
                let d = segment_segment_distance(x[i], x[(i + 1) % n], x[j], x[(j + 1) % n]).0;
                (d < reach).then_some(((i, j), d))
            })
            .unzip();
        Candidates { x0, pairs, d0 }
    }

    /// Contact pairs closer than the barrier range `3a`: (segment i, segment j, distance,
    /// closest-point parameters), among `cands` ([`Mechanics::contact_candidates`]) or, without
    /// them, all non-adjacent pairs.
    ///
    /// A segment distance moves by at most twice the largest node displacement `D` from the
    /// candidates' positions (every point of a segment is a convex combination of its ends), so
    /// a candidate with `d₀ − 2D` above `3a` (with a slack of 1e-6 of it, far above round-off)
    /// is out of range without computing its distance: the same pairs, at N = 8192 about 10
    /// candidates per segment (arc neighbours just beyond the contact gap) of which few are
    /// near.
    pub fn contact_pairs(
        &self,
        x: &[Vec3],
        cands: Option<&Candidates>,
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
        let far = if cands.x0.len() == n {
            let d2 = (0..n)
                .map(|i| (x[i] - cands.x0[i]).norm_squared())
                .fold(0.0, f64::max);
            dhat * (1.0 + 1e-6) + 2.0 * d2.sqrt()
        } else {
            f64::INFINITY
        };
        cands
            .pairs
            .par_iter()
            .zip(&cands.d0)
            .with_min_len(PAR_CHUNK)
            .filter_map(|(&(i, j), &d0)| {
                if d0 > far {
                    return None;
                }
                let (d, u, v) =
                    segment_segment_distance(x[i], x[(i + 1) % n], x[j], x[(j + 1) % n]);
                (d < dhat).then_some((i, j, d, u, v))
            })
            .collect()
    }

    /// A pair's barrier at the distance `d` (m), `2a < d < 3a`: the energy
    /// `U = κ_c (d − d̂)² ln((d̂ − 2a)/(d − 2a))` (J) and `dU/dd = κ_c (2 s lg − s²/(d − 2a))`
    /// (N, ≤ 0), `s = d − d̂`, `lg` the logarithm.
    fn barrier(&self, d: f64) -> (f64, f64) {
        let a = self.wire_radius;
        let (d0, dhat) = (2.0 * a, 3.0 * a);
        let k = self.contact_scale;
        let s = d - dhat;
        let lg = ((dhat - d0) / (d - d0)).ln();
        (k * s * s * lg, k * (2.0 * s * lg - s * s / (d - d0)))
    }

    /// The point contact's share `β` of the segment pair `e1`, `e2` (m) and `dβ/dq`, with
    /// `sin²θ` and `½(ℓ₁² + ℓ₂²)`: `q = δ²/a²`, the tilt's offset over a segment
    /// `δ² = ½(ℓ₁² + ℓ₂²) sin²θ` ([`Mechanics::pair_barrier`]).
    fn point_share(&self, e1: Vec3, e2: Vec3) -> (f64, f64, f64, f64) {
        let (l1, l2) = (e1.norm(), e2.norm());
        let cs = e1.dot(&e2) / (l1 * l2);
        let sin2 = (1.0 - cs * cs).max(0.0);
        let half = 0.5 * (l1 * l1 + l2 * l2);
        let (beta, dbeta) = parallel_blend(half * sin2 / (self.wire_radius * self.wire_radius));
        (beta, dbeta, sin2, half)
    }

    /// The line contact's four parts of segments `i`, `j` at `x`: each segment end `k` against
    /// the other segment, with its closest-point weights (1 on the end, `−(1 − t)` and `−t` on
    /// the other segment's nodes, a fourth slot of weight 0), its unit normal and distance.
    fn line_parts(x: &[Vec3], i: usize, j: usize) -> [(Weights, Vec3, f64); 4] {
        let n = x.len();
        let (i1, j1) = ((i + 1) % n, (j + 1) % n);
        [(i, (j, j1)), (i1, (j, j1)), (j, (i, i1)), (j1, (i, i1))].map(|(node, (s0, s1))| {
            let (d, t, nk) = point_segment(x[node], x[s0], x[s1]);
            (
                [(node, 1.0), (s0, -(1.0 - t)), (s1, -t), (node, 0.0)],
                nk,
                d,
            )
        })
    }

    /// A pair's closest-point weights on its four nodes (positive on the i side, sum zero) and
    /// its unit normal from j to i, for segments `i`, `j` at distance `d` > 0 (m) with
    /// closest-point parameters `u`, `v` ([`Mechanics::contact_pairs`]).
    fn pair_frame(
        x: &[Vec3],
        (i, j, d, u, v): (usize, usize, f64, f64, f64),
    ) -> ([(usize, f64); 4], Vec3) {
        let n = x.len();
        let pi = x[i] + (x[(i + 1) % n] - x[i]) * u;
        let pj = x[j] + (x[(j + 1) % n] - x[j]) * v;
        let w = [
            (i, 1.0 - u),
            ((i + 1) % n, u),
            (j, -(1.0 - v)),
            ((j + 1) % n, -v),
        ];
        (w, (pi - pj) / d)
    }

    /// The barrier energy (J) of the pairs `pairs` at `x` ([`Mechanics::contact_pairs`],
    /// [`Mechanics::pair_barrier`]): infinite when one is at or within the solid-wire distance
    /// `2a`.
    pub fn contact_energy_of(&self, x: &[Vec3], pairs: &[(usize, usize, f64, f64, f64)]) -> f64 {
        pairs
            .iter()
            .map(|&pair| self.pair_barrier(x, pair, |_, _| {}))
            .sum()
    }

    /// Contact barrier energy (J) and force added to `f`; returns the energy.
    pub fn add_contact_force(&self, x: &[Vec3], f: &mut [Vec3]) -> f64 {
        self.add_contact_force_among(x, None, f)
    }

    /// [`Mechanics::add_contact_force`] over the candidate pairs `cands` only.
    pub fn add_contact_force_among(
        &self,
        x: &[Vec3],
        cands: Option<&Candidates>,
        f: &mut [Vec3],
    ) -> f64 {
        let mut energy = 0.0;
        for pair in self.contact_pairs(x, cands) {
            energy += self.pair_barrier(x, pair, |k, fk| f[k] += fk);
        }
        energy
    }

    /// One pair's barrier energy (J), its node forces (N) passed to `add(node, force)`.
    ///
    /// Segments at an angle: the barrier `U(d)` of their distance `d` (closest points). Nearly
    /// parallel segments (stacked layers) have no single closest pair of points: as their tilt
    /// changes sign, `d`'s closest points jump from one end of their overlap to the other, so
    /// the force jumps a segment's length, and the implicit stage's Newton iteration flips
    /// between the two for ever (the 1 m pop-up tent's layers: the closest-point parameters of
    /// a pair at `sin θ` = 3e-5 alternating between 0 and 1 at every iteration). Where the
    /// tilt's offset over a segment, `δ = ℓ sin θ` (`ℓ² = ½(ℓ₁² + ℓ₂²)`), is small against the
    /// barrier's range `a`, the contact is a line contact, and the barrier is spread over the
    /// four nodes: `U_∥ = ¼ Σ_k U(d_k)`, `d_k` the distance of each segment end from the other
    /// segment (a two-point quadrature of the contact along the overlap, `U(d)` for two
    /// aligned parallel segments; smooth in the nodes). Between `δ = a/4` and `a/2` the two
    /// are blended, `U = β U(d) + (1 − β) U_∥`, `β` the smoothstep in `δ²/a²`, and the force
    /// is the exact gradient, `β′ (U(d) − U_∥) ∂(δ²/a²)/∂x` included (zero net force and
    /// torque: each part is central or rotation invariant). Infinite (inadmissible) when
    /// `d ≤ 2a`.
    pub fn pair_barrier(
        &self,
        x: &[Vec3],
        pair: (usize, usize, f64, f64, f64),
        mut add: impl FnMut(usize, Vec3),
    ) -> f64 {
        let n = x.len();
        let a = self.wire_radius;
        let (d0, dhat) = (2.0 * a, 3.0 * a);
        let (i, j, d) = (pair.0, pair.1, pair.2);
        if d <= d0 {
            return f64::INFINITY;
        }
        let (i1, j1) = ((i + 1) % n, (j + 1) % n);
        let (e1, e2) = (x[i1] - x[i], x[j1] - x[j]);
        let (l1, l2) = (e1.norm(), e2.norm());
        let (u1, u2) = (e1 / l1, e2 / l2);
        let cs = u1.dot(&u2);
        let (beta, dbeta, sin2, half) = self.point_share(e1, e2);
        let mut energy = 0.0;
        let mut u_min = 0.0;
        if beta > 0.0 {
            let (u, du) = self.barrier(d);
            u_min = u;
            energy += beta * u;
            let (w, dir) = Self::pair_frame(x, pair);
            let fi = -dir * (du * beta); // on the i side, away from j (du < 0)
            for (k, wk) in w {
                add(k, fi * wk);
            }
        }
        let mut u_par = 0.0;
        if beta < 1.0 {
            for (w, nk, dk) in Self::line_parts(x, i, j) {
                if dk >= dhat {
                    continue;
                }
                if dk <= d0 {
                    return f64::INFINITY;
                }
                let (u, du) = self.barrier(dk);
                u_par += 0.25 * u;
                let g = nk * (-0.25 * du * (1.0 - beta));
                for (k, wk) in w {
                    add(k, g * wk);
                }
            }
            energy += (1.0 - beta) * u_par;
        }
        if dbeta != 0.0 {
            // −∂U/∂x through β: −β′ (U(d) − U_∥) ∂q/∂x, q = ½(ℓ₁² + ℓ₂²)(1 − cos²θ)/a²
            let k = -dbeta * (u_min - u_par) / (a * a);
            let g1 = e1 * sin2 + (u2 - u1 * cs) * (-2.0 * cs * half / l1);
            let g2 = e2 * sin2 + (u1 - u2 * cs) * (-2.0 * cs * half / l2);
            add(i1, g1 * k);
            add(i, -g1 * k);
            add(j1, g2 * k);
            add(j, -g2 * k);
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
        self.contact_damp_pairs(&self.dissipative_pairs(x, None), v, h);
    }

    /// [`Mechanics::contact_damp`] over the pairs `pairs` of the positions
    /// ([`Mechanics::dissipative_pairs`]).
    pub fn contact_damp_pairs(&self, pairs: &[ContactPair], v: &mut [Vec3], h: f64) {
        if self.contact_damping <= 0.0 || h <= 0.0 {
            return;
        }
        let m = &self.mass;
        for p in pairs {
            let vn: f64 = p.w.iter().map(|&(k, a)| a * p.n.dot(&v[k])).sum();
            let mu = p.inv_mass;
            if mu <= 0.0 || !mu.is_finite() {
                continue;
            }
            let imp = vn * -(-p.c * mu * h).exp_m1() / mu;
            for &(k, a) in &p.w {
                v[k] -= p.n * (imp * a / m[k]);
            }
        }
    }

    /// Coulomb friction between the wire's parts in contact over a time `tau` (s), as impulses
    /// at the contacts ([`ContactPair`]): the tangential impulses `λ_p`, each within its
    /// Coulomb disk `|λ_p| ≤ μ_f N_p tau` (`N_p` the barrier's normal force at the positions,
    /// `μ_f` the coefficient [`Mechanics::friction`]), that leave the least kinetic energy
    /// (maximal dissipation). Each contact sticks (`v_t = (I − n nᵀ) Σ w_k v_k` stopped) when
    /// that needs no more than its limit and otherwise slips with the limit against `v_t`.
    /// Solved by projected Gauss-Seidel on the accumulated impulses: contact by contact,
    /// `λ_p ← proj(λ_p + v_t/μ_p)` (`μ_p = Σ w_k²/m_k`), the change applied as `−Δλ w_k/m_k`
    /// on node k, the sweeps repeated until no contact's update would change its impulse by
    /// more than [`FRICTION_TOLERANCE`] of the largest limit (at most [`FRICTION_SWEEPS`]).
    /// Each update minimises the kinetic energy over its disk, so the energy never rises. A
    /// single sweep is not enough where contacts share nodes (stacked layers: a contact that
    /// stops its point drives on a node another has stopped, and a layer pushed at half the
    /// limit moves backwards at 8-12% of a step's push). Each impulse sums to zero over its
    /// four nodes (momentum unchanged); its moment `d n × p` about the pair, the couple that
    /// would spin the two wires about their axes (not modelled), changes the angular momentum
    /// by `2a` to `3a` times the impulse. The caller books the kinetic energy removed as
    /// dissipation.
    pub fn contact_friction_pairs(&self, pairs: &[ContactPair], v: &mut [Vec3], tau: f64) {
        self.contact_friction_from(pairs, v, tau, &mut Vec::new(), FRICTION_SWEEPS);
    }

    /// [`Mechanics::contact_friction_pairs`] from the impulses `lambda` (N s, one per contact
    /// of `pairs`, already applied to `v`; empty for none), left there at the end, in at most
    /// `sweeps` sweeps. Returns the largest change an update would have made to them at the
    /// start, over the largest limit (0 for none). Between two calls another block of the
    /// step's impulses may change `v` (the inextensible lengths' velocity projection), and the
    /// sweeps then minimise the kinetic energy over the friction impulses given that block:
    /// alternated, the two converge to the least kinetic energy over both, with the Coulomb
    /// disks on the total friction impulses.
    pub fn contact_friction_from(
        &self,
        pairs: &[ContactPair],
        v: &mut [Vec3],
        tau: f64,
        lambda: &mut Vec<Vec3>,
        sweeps: usize,
    ) -> f64 {
        if self.friction <= 0.0 || tau <= 0.0 {
            return 0.0;
        }
        let m = &self.mass;
        // contacts that can take an impulse, and their indices in `pairs`
        let active: Vec<(usize, &ContactPair)> = pairs
            .iter()
            .enumerate()
            .filter(|(_, p)| p.inv_mass > 0.0 && p.inv_mass.is_finite() && p.normal_force > 0.0)
            .collect();
        if lambda.len() != pairs.len() {
            *lambda = vec![Vec3::zeros(); pairs.len()];
        }
        if active.is_empty() {
            return 0.0;
        }
        let limit: Vec<f64> = active
            .iter()
            .map(|(_, p)| self.friction * p.normal_force * tau)
            .collect();
        let largest = limit.iter().cloned().fold(0.0, f64::max);
        let tol = FRICTION_TOLERANCE * largest;
        // a contact's update `proj(λ + v_t/μ)`, at the velocities `v`
        let update = |p: &ContactPair, lim: f64, lam: Vec3, v: &[Vec3]| -> Vec3 {
            let vr: Vec3 = p.w.iter().map(|&(k, a)| v[k] * a).sum();
            let next = lam + (vr - p.n * p.n.dot(&vr)) / p.inv_mass;
            let size = next.norm();
            if size > lim {
                next * (lim / size)
            } else {
                next
            }
        };
        // converged when every contact is its own update's fixed point at the velocities
        // (within a sweep the impulses may drift along combinations that leave the velocities
        // unchanged: contacts that share nodes are redundant)
        let residual = |lambda: &[Vec3], v: &[Vec3]| {
            active
                .iter()
                .zip(&limit)
                .map(|(&(i, p), &lim)| (update(p, lim, lambda[i], v) - lambda[i]).norm())
                .fold(0.0, f64::max)
        };
        let start = residual(lambda, v);
        if start <= tol {
            return start / largest;
        }
        for _ in 0..sweeps {
            for (&(i, p), &lim) in active.iter().zip(&limit) {
                let next = update(p, lim, lambda[i], v);
                let d = next - lambda[i];
                for &(k, a) in &p.w {
                    v[k] -= d * (a / m[k]);
                }
                lambda[i] = next;
            }
            if residual(lambda, v) <= tol {
                break;
            }
        }
        start / largest
    }

    /// The pairs within the barrier range at `x` ([`ContactPair`]), among `cands`
    /// ([`Mechanics::contact_candidates`]) or, without them, all non-adjacent pairs; none when
    /// neither the contact's damping nor its friction is on.
    pub fn dissipative_pairs(&self, x: &[Vec3], cands: Option<&Candidates>) -> Vec<ContactPair> {
        if self.contact_damping <= 0.0 && self.friction <= 0.0 {
            return Vec::new();
        }
        self.dissipative_pairs_of(x, &self.contact_pairs(x, cands))
    }

    /// [`Mechanics::dissipative_pairs`] of the pairs `pairs` at `x`
    /// ([`Mechanics::contact_pairs`]), shared as the barrier is ([`Mechanics::pair_barrier`]):
    /// the closest points with the point contact's share `β`, each of the line contact's four
    /// parts in range with `(1 − β)/4`.
    pub fn dissipative_pairs_of(
        &self,
        x: &[Vec3],
        pairs: &[(usize, usize, f64, f64, f64)],
    ) -> Vec<ContactPair> {
        if self.contact_damping <= 0.0 && self.friction <= 0.0 {
            return Vec::new();
        }
        let a = self.wire_radius;
        let (d0, dhat) = (2.0 * a, 3.0 * a);
        let nn = x.len();
        let part = |w: Weights, n: Vec3, d: f64, len: f64, share: f64| ContactPair {
            w,
            inv_mass: w.iter().map(|&(k, a)| a * a / self.mass[k]).sum(),
            n,
            c: share * self.contact_damping * len * (dhat - d) / (dhat - d0),
            normal_force: -share * self.barrier(d).1,
        };
        let mut out = Vec::with_capacity(pairs.len());
        for &pair in pairs.iter().filter(|&&(_, _, d, _, _)| d > d0) {
            let (i, j, d) = (pair.0, pair.1, pair.2);
            let len = 0.5 * (self.rest[i] + self.rest[j]);
            // as the barrier: at the closest points, or over the line contact's four parts
            let (beta, ..) = self.point_share(x[(i + 1) % nn] - x[i], x[(j + 1) % nn] - x[j]);
            if beta > 0.0 {
                let (w, n) = Self::pair_frame(x, pair);
                out.push(part(w, n, d, len, beta));
            }
            if beta < 1.0 {
                for (w, n, dk) in Self::line_parts(x, i, j) {
                    if dk > d0 && dk < dhat {
                        out.push(part(w, n, dk, len, 0.25 * (1.0 - beta)));
                    }
                }
            }
        }
        out
    }
}

/// The projected Gauss-Seidel sweeps of [`Mechanics::contact_friction_pairs`] stop when no
/// contact's update would change its impulse by more than this fraction of the largest Coulomb
/// limit.
pub const FRICTION_TOLERANCE: f64 = 1e-9;
/// The most sweeps of [`Mechanics::contact_friction_pairs`]: on the 1 m pop-up tent with friction
/// (about 330 parts in range) 20 sweeps give the 100 sweeps' run (docs/expand.md, Friction).
pub const FRICTION_SWEEPS: usize = 20;

/// The tilt offset `δ/a` below which a pair is a line contact and above which a point contact
/// ([`Mechanics::pair_barrier`]): the four ends then lie within `a/4` of the closest distance,
/// far inside the barrier's range `a`, so the line contact's quadrature keeps the barrier.
const PARALLEL_OFFSET: (f64, f64) = (0.25, 0.5);

/// The point contact's share `β` of a pair at `q = δ²/a²` and `dβ/dq`: the smoothstep from 0
/// at [`PARALLEL_OFFSET`]`.0²` to 1 at `.1²`.
fn parallel_blend(q: f64) -> (f64, f64) {
    let (lo, hi) = (PARALLEL_OFFSET.0.powi(2), PARALLEL_OFFSET.1.powi(2));
    if q >= hi {
        return (1.0, 0.0);
    }
    if q <= lo {
        return (0.0, 0.0);
    }
    let t = (q - lo) / (hi - lo);
    (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t) / (hi - lo))
}

/// The distance (m) of `p` from the segment `a`-`b`, the parameter `t` ∈ [0, 1] of its closest
/// point, and the unit vector from that point to `p`.
fn point_segment(p: Vec3, a: Vec3, b: Vec3) -> (f64, f64, Vec3) {
    let e = b - a;
    let t = ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
    let r = p - (a + e * t);
    let d = r.norm();
    (d, t, r / d)
}
