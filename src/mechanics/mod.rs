//! Internal mechanics of a flexible coil (seed §3.4.6, PHYSICS.md §3): segment constraints
//! (inextensible or elastic), bending, deformation-only damping, contact.
//!
//! Nodes `x_i` carry lumped masses; segment `j` joins `x_j` and `x_{j+1}` with rest length `L_j`.
//! - Constraint `c_j = |x_{j+1} − x_j| − L_j`, gradient rows `G = ∂c/∂x`; the tension `σ_j` acts as
//!   `F = −Gᵀσ`. Inextensible: `c = 0` (σ a Lagrange multiplier). Elastic: `σ = EA c / L`.
//! - Bending: `U_b = Σ_i (EI / ℓ̄_i)(1 − t̂_{i−1}·t̂_i) = Σ_i ½ (EI/ℓ̄_i) |t̂_i − t̂_{i−1}|²`,
//!   `ℓ̄_i = (L_{i−1} + L_i)/2`; equal to `½ EI ∫ κ² ds` to second order in the turning angle.
//!   Wound on a circle of radius `R_n`: `U_b = Σ_i ½ (EI/ℓ̄_i)(θ_i − θ₀_i)²`, `θ₀_i = ℓ̄_i/R_n`.
//! - Damping: a Rayleigh dissipation `R = ½ Σ_i (c_b / 3.5 ℓ̄_i³) |(I − P_i) v_{i−2..i+2}|²`, where
//!   `P_i` projects the velocities of the node quintuple onto rigid motions of those five nodes.
//!   It is `½ c_b ∫ (∂κ/∂t)² ds` for bending, in and out of plane, and vanishes for every rigid
//!   motion, so the damping force `−D v` conserves linear and angular momentum exactly.
//! - Contact: non-adjacent parts of the wire (arc gap above `max(πa, 1.5 h)`) closer than
//!   `d̂ = 3a` repel with the barrier `U = κ_c (d − d̂)² ln((d̂ − 2a)/(d − 2a))`, infinite at the
//!   solid-wire distance `2a`; the integrator rejects any step that would bring them closer.

mod bending;
mod contact;
mod damping;
pub mod forces;
pub mod rod;
pub mod section;
mod segments;

pub use contact::{Candidates, ContactPair, FRICTION_SWEEPS};
pub use damping::{shape_damp, Quintuples};
pub use forces::{At, ForceTerm, Jacobian};

/// The smallest share of a per-node or per-pair loop a thread takes: the mechanics' loops are
/// mapped in parallel in chunks of at least this many items and reduced in order, so the
/// results are the serial ones bit for bit; below two chunks they run on one thread.
pub(crate) const PAR_CHUNK: usize = 1024;

/// Constant parameters of the internal mechanics.
#[derive(Debug, Clone)]
pub struct Mechanics {
    /// Rest length of each segment (m).
    pub rest: Vec<f64>,
    /// Lumped node masses (kg).
    pub mass: Vec<f64>,
    /// Compliance `L_j/(EA)` of each segment (m/N); 0 when inextensible.
    pub compliance: Vec<f64>,
    /// Bending stiffness EI (N m²).
    pub ei: f64,
    /// Natural turning angle at each node (rad), `ℓ̄_i/R_n` for a winding wound on a circle of
    /// radius `R_n`; empty for a naturally straight winding.
    pub rest_turn: Vec<f64>,
    /// Bending viscosity `c_b` (N m² s).
    pub damping: f64,
    /// Rate of the mass-proportional damping of the velocity relative to rigid motion (1/s).
    pub shape_damping: f64,
    /// Kelvin-Voigt retardation time `τ = c_a / EA` of elastic segments (s): the tension is
    /// `σ = EA ε + c_a ε̇`; 0 for none (and for inextensible segments).
    pub kv_time: f64,
    /// Wire (bundle) radius a (m).
    pub wire_radius: f64,
    /// Contact barrier scale κ_c (N).
    pub contact_scale: f64,
    /// The contact's normal damping per unit length of wire `c_n` (N s/m²) at the solid-wire
    /// distance 2a, falling linearly to 0 at 3a; 0 for none.
    pub contact_damping: f64,
    /// Coulomb friction coefficient of the wire on itself `μ_f` (dimensionless), against the
    /// barrier's normal force; 0 for none ([`Mechanics::contact_friction_pairs`]).
    pub friction: f64,
    /// The discrete elastic rod's twist and out-of-plane constants ([`rod`]); `None` for the
    /// isotropic centre-line. With it, `ei` is the in-plane stiffness `EI₁`.
    pub rod: Option<rod::Rod>,
}

impl Mechanics {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// True when there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Mean segment length around node `i`, `ℓ̄_i` (m).
    pub fn node_length(&self, i: usize) -> f64 {
        let n = self.len();
        0.5 * (self.rest[(i + n - 1) % n] + self.rest[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    fn mech(n: usize, ei: f64) -> (Mechanics, Vec<Vec3>) {
        let x: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(
                    0.5 * t.cos() * (1.0 + 0.1 * (2.0 * t).cos()),
                    0.4 * t.sin(),
                    0.05 * (3.0 * t).sin(),
                )
            })
            .collect();
        let rest = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
        (
            Mechanics {
                rest,
                mass: vec![0.01; n],
                compliance: vec![0.0; n],
                ei,
                rest_turn: Vec::new(),
                damping: 0.01,
                shape_damping: 0.0,
                kv_time: 0.0,
                wire_radius: 0.002,
                contact_scale: 1.0,
                contact_damping: 0.5,
                friction: 0.0,
                rod: None,
            },
            x,
        )
    }

    /// Two parallel runs 2.5a apart (the contact barrier acts) joined by two corners (bending).
    fn strands() -> (Mechanics, Vec<Vec3>) {
        runs(2.5, 0.003, 0.0001)
    }

    /// Two runs of 20 nodes 1 cm apart along x, the second `gap` wire radii above the first,
    /// shifted by `shift` (m) along x and rising by `rise` (m) per node, joined at their ends.
    fn runs(gap: f64, shift: f64, rise: f64) -> (Mechanics, Vec<Vec3>) {
        let (mut m, _) = mech(40, 0.3);
        let a = m.wire_radius;
        let mut x: Vec<Vec3> = (0..20)
            .map(|k| Vec3::new(0.01 * k as f64, 0.0, 0.0))
            .collect();
        x.extend(
            (0..20)
                .rev()
                .map(|k| Vec3::new(0.01 * k as f64 + shift, gap * a, rise * k as f64)),
        );
        let n = x.len();
        m.rest = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
        (m, x)
    }

    #[test]
    fn contact_damping_resists_closing_only_and_conserves_momentum() {
        // two strands 2.5a apart (within the barrier range) closing at 2 m/s: over a short
        // time the kinetic energy falls at the force law's power Σ c v_n² (c = c_n ℓ/2 at
        // 2.5a), momentum and angular momentum unchanged; over a long time each pair's closing
        // speed is gone; sliding along each other is hardly damped
        let (mut m, x) = strands();
        m.contact_damping = 1e3;
        let n = x.len();
        let half = n / 2;
        let closing: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(0.0, if i < half { 1.0 } else { -1.0 }, 0.0))
            .collect();
        let sliding: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(if i < half { 1.0 } else { -1.0 }, 0.0, 0.0))
            .collect();
        let ke = |v: &[Vec3]| -> f64 {
            v.iter()
                .zip(&m.mass)
                .map(|(v, m)| 0.5 * m * v.norm_squared())
                .sum()
        };
        // the force law's power over the contact's parts (the strands are nearly parallel: a
        // line contact, each segment end against the other segment); the closing speed
        // `v_n = n·Σ w_k v_k` of each part, 2 n_y here
        let parts = m.dissipative_pairs(&x, None);
        assert!(parts
            .iter()
            .all(|p| p.w.iter().map(|w| w.1).sum::<f64>().abs() < 1e-15));
        let power: f64 = parts
            .iter()
            .map(|p| {
                let vn: f64 = p.w.iter().map(|&(k, a)| a * p.n.dot(&closing[k])).sum();
                assert!((vn.abs() - 2.0 * p.n.y.abs()).abs() < 1e-12);
                p.c * vn * vn
            })
            .sum();
        // per unit length of overlap the parts carry c_n (3a − d)/a, d = 2.5a: c_n/2 over the
        // strands' 0.19 m of overlap, at v_n ≈ 2 m/s
        let expect = m.contact_damping * 0.5 * 0.19 * 4.0;
        assert!(
            power > 0.0 && (power / expect - 1.0).abs() < 0.2,
            "{power} against {expect}"
        );
        let h = 1e-9;
        let mut v = closing.clone();
        m.contact_damp(&x, &mut v, h);
        let rate = (ke(&closing) - ke(&v)) / h;
        assert!(
            (rate - power).abs() < 2e-2 * power,
            "loss rate {rate} W against Σ c v_n² = {power} W"
        );
        let mut v = closing.clone();
        m.contact_damp(&x, &mut v, 1e3);
        let mom = |v: &[Vec3]| -> (Vec3, Vec3) {
            let p = (0..n).map(|i| v[i] * m.mass[i]).sum();
            let l = (0..n).map(|i| x[i].cross(&(v[i] * m.mass[i]))).sum();
            (p, l)
        };
        let (p0, l0) = mom(&closing);
        let (p1, l1) = mom(&v);
        let scale: f64 = (0..n).map(|i| m.mass[i]).sum();
        assert!((p1 - p0).norm() < 1e-12 * scale && (l1 - l0).norm() < 1e-12 * scale);
        assert!(ke(&v) < 0.5 * ke(&closing), "long damping kept {}", ke(&v));
        let mut s = sliding.clone();
        m.contact_damp(&x, &mut s, h);
        let slide = (ke(&sliding) - ke(&s)) / h;
        // sliding in x closes only where a strand turns at the corners, the pairs there
        // seeing part of it as closing
        assert!(
            slide < 0.05 * power,
            "sliding {slide} W against closing {power} W"
        );
        m.contact_damping = 0.0;
        let mut v = closing.clone();
        m.contact_damp(&x, &mut v, 1e3);
        assert_eq!(v, closing);
    }

    /// `k` nodes from `a` towards `b` (m), `b` left for the next leg.
    fn leg(a: Vec3, b: Vec3, k: usize) -> Vec<Vec3> {
        (0..k)
            .map(|s| a + (b - a) * (s as f64 / k as f64))
            .collect()
    }

    /// A loop whose strand A (along x, z = 0) passes under its strand B (along y, z = 2.5a) at
    /// the origin, both segments centred there: the only pair within the barrier range 3a.
    /// Strand A's nodes weigh 0.01 kg, the rest 1e9 kg (a fixed layer). Returns the indices of
    /// A's two nodes at the crossing.
    fn crossing() -> (Mechanics, Vec<Vec3>, [usize; 2]) {
        let (mut m, _) = mech(8, 0.0);
        let z = 2.5 * m.wire_radius;
        let l = 0.105;
        let steps = 21;
        let side = |a: Vec3, b: Vec3| leg(a, b, steps);
        let mut x = side(Vec3::new(-l, 0.0, 0.0), Vec3::new(l, 0.0, 0.0));
        let a_end = x.len();
        x.extend(side(Vec3::new(l, 0.0, 0.0), Vec3::new(l, -l, z)));
        x.extend(side(Vec3::new(l, -l, z), Vec3::new(0.0, -l, z)));
        x.extend(side(Vec3::new(0.0, -l, z), Vec3::new(0.0, l, z)));
        x.extend(side(Vec3::new(0.0, l, z), Vec3::new(-l, l, z)));
        x.extend(side(Vec3::new(-l, l, z), Vec3::new(-l, 0.0, 0.0)));
        let n = x.len();
        m.rest = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
        m.mass = (0..n).map(|i| if i < a_end { 0.01 } else { 1e9 }).collect();
        m.contact_damping = 0.0;
        m.friction = 0.4;
        (m, x, [10, 11])
    }

    #[test]
    fn friction_sticks_below_the_coulomb_limit_and_slips_above_it() {
        // a block on a table: a tangential force F on the light strand's closest point, each
        // step of τ its impulse F τ then the friction over τ. Below μN the strand never moves
        // along the contact; above, its closest point slides at (F − μN) τ μ_A per step
        // (μ_A = Σ w²/m of its two nodes, the table's share 1e-11 of it). N is the barrier's
        // force on the strand (add_contact_force, apart from the friction)
        let (m, x, [k0, k1]) = crossing();
        let pairs = m.dissipative_pairs(&x, None);
        assert_eq!(pairs.len(), 1, "{pairs:?}");
        let mut f = vec![Vec3::zeros(); x.len()];
        m.add_contact_force(&x, &mut f);
        let normal = (f[k0] + f[k1]).norm();
        assert!(normal > 0.0 && (normal - pairs[0].normal_force).abs() < 1e-9 * normal);
        let w: Vec<f64> = [k0, k1]
            .iter()
            .map(|&k| pairs[0].w.iter().find(|e| e.0 == k).map_or(0.0, |e| e.1))
            .collect();
        let mu_a = w[0] * w[0] / m.mass[k0] + w[1] * w[1] / m.mass[k1];
        let limit = m.friction * normal;
        let tau = 1e-4;
        let steps = 50;
        let slide = |force: f64| -> (f64, f64) {
            let mut v = vec![Vec3::zeros(); x.len()];
            let p0: Vec3 = Vec3::zeros();
            for _ in 0..steps {
                for (&k, wk) in [k0, k1].iter().zip(&w) {
                    v[k].x += wk * force * tau / m.mass[k];
                }
                let before: Vec3 = (0..x.len()).map(|i| v[i] * m.mass[i]).sum();
                m.contact_friction_pairs(&pairs, &mut v, tau);
                let after: Vec3 = (0..x.len()).map(|i| v[i] * m.mass[i]).sum();
                assert!((after - before).norm() <= 1e-12 * (before - p0).norm().max(1e-300));
            }
            let speed = w[0] * v[k0].x + w[1] * v[k1].x;
            (speed, steps as f64 * (force - limit) * tau * mu_a)
        };
        for r in [0.0, 0.5, 0.99] {
            let (speed, _) = slide(r * limit);
            assert!(speed.abs() < 1e-12, "F = {r} μN slides at {speed} m/s");
        }
        for r in [1.01, 1.5, 3.0] {
            let (speed, expect) = slide(r * limit);
            assert!(
                (speed - expect).abs() < 1e-6 * expect,
                "F = {r} μN: {speed} m/s against the Coulomb {expect} m/s"
            );
        }
    }

    /// Two stacked layers, the line contact's case: strand A along x (20 segments of 1 cm, its
    /// 19 interior nodes of 0.01 kg free) under a parallel layer B `2.5a` above it, whose
    /// nodes sit half a segment off A's (each of B's ends presses on the middle of one of A's
    /// segments, shared by two of A's nodes); B, A's two end nodes and the legs that close the
    /// loop weigh 1e9 kg (a fixed layer). Returns the indices of A's free nodes.
    fn layers() -> (Mechanics, Vec<Vec3>, Vec<usize>) {
        let (mut m, _) = mech(8, 0.0);
        let z = 2.5 * m.wire_radius;
        let p = |x: f64, y: f64, h: f64| Vec3::new(x, y, h);
        let mut x = leg(p(-0.1, 0.0, 0.0), p(0.1, 0.0, 0.0), 20);
        x.extend(leg(p(0.1, 0.0, 0.0), p(0.1, 0.1, 0.0), 10));
        x.extend(leg(p(0.1, 0.1, 0.0), p(0.125, 0.1, z), 3));
        x.extend(leg(p(0.125, 0.1, z), p(0.125, 0.0, z), 10));
        x.extend(leg(p(0.125, 0.0, z), p(-0.125, 0.0, z), 25));
        x.extend(leg(p(-0.125, 0.0, z), p(-0.125, -0.1, z), 10));
        x.extend(leg(p(-0.125, -0.1, z), p(-0.1, -0.1, 0.0), 3));
        x.extend(leg(p(-0.1, -0.1, 0.0), p(-0.1, 0.0, 0.0), 10));
        let n = x.len();
        m.rest = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
        let free: Vec<usize> = (1..20).collect();
        m.mass = (0..n)
            .map(|i| if free.contains(&i) { 0.01 } else { 1e9 })
            .collect();
        m.contact_damping = 0.0;
        m.friction = 0.4;
        (m, x, free)
    }

    #[test]
    fn friction_between_stacked_layers_sticks_below_the_coulomb_limit_and_slips_above_it() {
        // a layer pushed along the layer it rests on: each free node k of A is pushed along x by
        // r μ N_k, N_k its normal load, the barrier's force on it (add_contact_force, apart from
        // the friction), each step of τ its impulse then the friction over τ. Coulomb: for r < 1
        // the layer sticks; for r > 1 every node slides at (r − 1) μ N_k τ/m_k per step. The
        // contact is the line contact (β = 0), whose parts at B's ends share two of A's nodes
        let (m, x, free) = layers();
        let pairs = m.dissipative_pairs(&x, None);
        let a_pairs = pairs
            .iter()
            .filter(|p| p.w.iter().any(|&(k, w)| w != 0.0 && free.contains(&k)))
            .count();
        assert!(
            a_pairs >= 4 * free.len(),
            "{a_pairs} parts on A: not the line contact"
        );
        let mut f = vec![Vec3::zeros(); x.len()];
        m.add_contact_force(&x, &mut f);
        let load: Vec<f64> = free.iter().map(|&k| -f[k].z).collect();
        for (&k, &nk) in free.iter().zip(&load) {
            assert!(
                nk > 0.0 && f[k].x.abs() < 1e-12 * nk,
                "node {k}: {:?}",
                f[k]
            );
        }
        let tau = 1e-4;
        let steps = 50;
        let slide = |r: f64| -> Vec<f64> {
            let mut v = vec![Vec3::zeros(); x.len()];
            for _ in 0..steps {
                for (&k, &nk) in free.iter().zip(&load) {
                    v[k].x += r * m.friction * nk * tau / m.mass[k];
                }
                let before: Vec3 = (0..x.len()).map(|i| v[i] * m.mass[i]).sum();
                let ke0: f64 = free.iter().map(|&k| v[k].norm_squared()).sum();
                m.contact_friction_pairs(&pairs, &mut v, tau);
                let after: Vec3 = (0..x.len()).map(|i| v[i] * m.mass[i]).sum();
                let ke1: f64 = free.iter().map(|&k| v[k].norm_squared()).sum();
                assert!((after - before).norm() <= 1e-9 * before.norm().max(1e-300));
                assert!(ke1 <= ke0 * (1.0 + 1e-12), "friction raised the energy");
            }
            free.iter().map(|&k| v[k].x).collect()
        };
        let kick: f64 = free
            .iter()
            .zip(&load)
            .map(|(&k, &nk)| m.friction * nk * tau / m.mass[k])
            .fold(0.0, f64::max);
        for r in [0.0, 0.5, 0.99] {
            let v = slide(r);
            let worst = v.iter().map(|s| s.abs()).fold(0.0, f64::max);
            assert!(
                worst < 1e-7 * kick,
                "r = {r}: the layer creeps at {worst} m/s (kick {kick} m/s a step): {v:?}"
            );
        }
        for r in [1.01, 1.5, 3.0] {
            let v = slide(r);
            for ((&k, &nk), s) in free.iter().zip(&load).zip(&v) {
                let expect = steps as f64 * (r - 1.0) * m.friction * nk * tau / m.mass[k];
                assert!(
                    (s - expect).abs() < 1e-6 * expect,
                    "r = {r}, node {k}: {s} m/s against the Coulomb {expect} m/s"
                );
            }
        }
    }

    #[test]
    fn friction_alternated_with_a_projection_holds_the_whole_layer_to_the_coulomb_limit() {
        // the stacked layers with A moving as one body (the projection onto equal velocities
        // of its free nodes, M-orthogonal: the lengths' projection in the step is another such
        // block), pushed at its first node by F = r μ N, N the layer's whole load. A body: it
        // sticks below μN and slides at (r − 1) μ N τ/M above, although the pushed node,
        // under a nineteenth of the load, would slip alone. Friction alternated with the
        // projection (contact_friction_from keeps its impulses) reaches that; one pass of
        // each lets the pushed node slip and the layer creep
        let (m, x, free) = layers();
        let pairs = m.dissipative_pairs(&x, None);
        let mut f = vec![Vec3::zeros(); x.len()];
        m.add_contact_force(&x, &mut f);
        let total: f64 = free.iter().map(|&k| -f[k].z).sum();
        let mass: f64 = free.iter().map(|&k| m.mass[k]).sum();
        let project = |v: &mut [Vec3]| {
            let mean: Vec3 = free.iter().map(|&k| v[k] * m.mass[k]).sum::<Vec3>() / mass;
            for &k in &free {
                v[k] = mean;
            }
        };
        let tau = 1e-4;
        let steps = 50;
        let slide = |r: f64, passes: usize| -> f64 {
            let mut v = vec![Vec3::zeros(); x.len()];
            for _ in 0..steps {
                v[free[0]].x += r * m.friction * total * tau / m.mass[free[0]];
                let mut lambda = Vec::new();
                for pass in 0..passes {
                    let start =
                        m.contact_friction_from(&pairs, &mut v, tau, &mut lambda, FRICTION_SWEEPS);
                    project(&mut v);
                    if pass > 0 && start <= 1e-9 {
                        break;
                    }
                }
            }
            v[free[0]].x
        };
        let kick = m.friction * total * tau / mass;
        for r in [0.0, 0.5, 0.99] {
            let s = slide(r, 100);
            assert!(
                s.abs() < 1e-6 * kick,
                "r = {r}: the layer creeps at {s} m/s"
            );
        }
        for r in [1.01, 1.5, 3.0] {
            let (s, expect) = (slide(r, 100), steps as f64 * (r - 1.0) * kick);
            assert!(
                (s - expect).abs() < 1e-6 * expect,
                "r = {r}: {s} m/s against the Coulomb {expect} m/s"
            );
        }
        // one pass: the end nodes slip alone, and the layer creeps
        let s = slide(0.99, 1);
        assert!(s > 1e-3 * kick, "r = 0.99, one pass: {s} m/s");
    }

    #[test]
    fn bending_force_is_minus_gradient() {
        let (m, x) = mech(24, 0.3);
        let mut f = vec![Vec3::zeros(); x.len()];
        m.add_bending_force(&x, &mut f);
        let h = 1e-6;
        for i in [0usize, 5, 17] {
            for c in 0..3 {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[i][c] += h;
                xm[i][c] -= h;
                let g = (m.bending_energy(&xp) - m.bending_energy(&xm)) / (2.0 * h);
                assert!(
                    (f[i][c] + g).abs() < 1e-6 * (1.0 + g.abs()),
                    "{i} {c}: {} vs {}",
                    f[i][c],
                    -g
                );
            }
        }
    }

    #[test]
    fn natural_curvature_force_is_minus_gradient_and_a_wound_circle_is_free() {
        let (mut m, x) = mech(24, 0.3);
        let n = x.len();
        let len: f64 = m.rest.iter().sum();
        m.rest_turn = (0..n)
            .map(|i| m.node_length(i) * 2.0 * std::f64::consts::PI / len)
            .collect();
        let mut f = vec![Vec3::zeros(); n];
        m.add_bending_force(&x, &mut f);
        let h = 1e-6;
        for i in [0usize, 5, 17] {
            for c in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i][c] += h;
                xm[i][c] -= h;
                let g = (m.bending_energy(&xp) - m.bending_energy(&xm)) / (2.0 * h);
                assert!((f[i][c] + g).abs() < 1e-6 * (1.0 + g.abs()), "{i} {c}");
            }
        }
        // the regular polygon wound on its own circle: no bending energy, no force
        let r = 0.5;
        let xc: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect();
        let mut mc = m.clone();
        mc.rest = (0..n).map(|j| (xc[(j + 1) % n] - xc[j]).norm()).collect();
        let lc: f64 = mc.rest.iter().sum();
        mc.rest_turn = (0..n)
            .map(|i| mc.node_length(i) * 2.0 * std::f64::consts::PI / lc)
            .collect();
        assert!(mc.bending_energy(&xc).abs() < 1e-20);
        let mut fc = vec![Vec3::zeros(); n];
        mc.add_bending_force(&xc, &mut fc);
        assert!(fc.iter().all(|v| v.norm() < 1e-9), "{:?}", fc[0]);
    }

    #[test]
    fn bending_hessian_matches_the_force_derivative_on_a_smooth_curve() {
        // Gauss-Newton drops terms of the order of the turning angle (2π/64 here)
        let (m, x) = mech(64, 0.3);
        let blocks = m.bending_hessian(&x);
        let mut f0 = vec![Vec3::zeros(); x.len()];
        m.add_bending_force(&x, &mut f0);
        let (node, c, h) = (7usize, 1usize, 1e-7);
        let mut xp = x.clone();
        xp[node][c] += h;
        let mut f1 = vec![Vec3::zeros(); x.len()];
        m.add_bending_force(&xp, &mut f1);
        let mut hcol = vec![Vec3::zeros(); x.len()];
        for (r, col, b) in &blocks {
            if *col == node {
                hcol[*r] += b.column(c).into_owned();
            }
        }
        let scale = hcol.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let fd = -(f1[i] - f0[i]) / h;
            assert!(
                (fd - hcol[i]).norm() < 0.15 * scale,
                "node {i}: {fd} vs {}",
                hcol[i]
            );
        }
    }

    #[test]
    fn damping_annihilates_rigid_motion() {
        let (m, x) = mech(16, 0.0);
        let blocks = m.damping_blocks(&m.quintuples(&x));
        let om = Vec3::new(0.3, -1.2, 0.7);
        let vt = Vec3::new(1.0, 2.0, -0.5);
        let v: Vec<Vec3> = x.iter().map(|r| vt + om.cross(r)).collect();
        let mut dv = vec![Vec3::zeros(); x.len()];
        for (r, c, b) in &blocks {
            dv[*r] += b * v[*c];
        }
        let scale: f64 = blocks.iter().map(|(_, _, b)| b.norm()).fold(0.0, f64::max);
        for d in dv {
            assert!(d.norm() < 1e-9 * scale, "{}", d.norm());
        }
    }

    #[test]
    fn damping_force_equals_the_damping_matrix() {
        let (m, x) = mech(16, 0.0);
        let blocks = m.damping_blocks(&m.quintuples(&x));
        let v: Vec<Vec3> = (0..x.len())
            .map(|i| Vec3::new((i as f64).sin(), (0.7 * i as f64).cos(), 0.1 * i as f64))
            .collect();
        let mut dv = vec![Vec3::zeros(); x.len()];
        for (r, c, b) in &blocks {
            dv[*r] += b * v[*c];
        }
        let f = m.damping_force(&x, &v);
        let scale = dv.iter().map(|d| d.norm()).fold(0.0, f64::max);
        for (a, b) in f.iter().zip(&dv) {
            assert!((a - b).norm() < 1e-12 * scale, "{a} vs {b}");
        }
    }

    /// The candidates' shortcut (a pair skipped when `d₀ − 2D > 3a`) finds the pairs a full
    /// search finds, at every displacement within the margin: here two runs 3.3a apart (out of
    /// range, within the reach `3a + 2 · 0.25a`) moved towards each other by 0.2a each, which a
    /// bound of `d₀ − D` would miss, and random displacements within the margin.
    #[test]
    fn contact_candidates_find_every_pair_within_the_margin() {
        let (m, x) = runs(3.3, 0.0, 0.0);
        let a = m.wire_radius;
        let margin = 0.25 * a;
        let cands = m.contact_candidates(&x, margin);
        assert!(m.contact_pairs(&x, Some(&cands)).is_empty());
        let sorted = |mut p: Vec<(usize, usize, f64, f64, f64)>| {
            p.sort_by_key(|u| (u.0, u.1));
            p.iter()
                .map(|q| (q.0, q.1, q.2.to_bits()))
                .collect::<Vec<_>>()
        };
        let mut closer = x.clone();
        for (k, p) in closer.iter_mut().enumerate() {
            p.y += if k < 20 { 0.2 * a } else { -0.2 * a };
        }
        let found = sorted(m.contact_pairs(&closer, Some(&cands)));
        assert!(!found.is_empty(), "the runs 2.9a apart are in range");
        assert_eq!(found, sorted(m.contact_pairs(&closer, None)));
        let mut h: u64 = 0x2545_f491_4f6c_dd1d;
        let mut unit = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..50 {
            let moved: Vec<Vec3> = x
                .iter()
                .map(|p| {
                    let d = Vec3::new(unit(), unit(), unit());
                    p + d * (margin / d.norm().max(0.5))
                })
                .collect();
            assert_eq!(
                sorted(m.contact_pairs(&moved, Some(&cands))),
                sorted(m.contact_pairs(&moved, None))
            );
        }
    }

    #[test]
    fn contact_is_smooth_and_conservative_across_the_parallel_blend() {
        // two runs 2.5a apart, the second's segments tilted toward the first by ±`rise` per
        // 1 cm (in the plane of their separation) and slightly out of it: a line contact below
        // a tilt offset of a/4 over a segment (2.9° here), blended to a/2 (5.7°), a point
        // contact above. At each tilt the force is minus the energy's
        // gradient (central differences, every node and component) with no net force or
        // torque; and it is continuous as the tilt changes sign, where the closest points of
        // nearly parallel segments jump from one end of the overlap to the other
        let force = |rise: f64| {
            let (mut m, mut x) = runs(2.5, 0.003, 1e-6);
            let n = x.len();
            // a zig-zag: every segment of the second run tilted by ±rise/1 cm
            for (k, p) in x[20..].iter_mut().enumerate() {
                p.y += rise * (k % 2) as f64;
            }
            m.rest = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
            let mut f = vec![Vec3::zeros(); x.len()];
            let e = m.add_contact_force(&x, &mut f);
            (m, x, f, e)
        };
        for deg in [1.0_f64, 3.5, 4.3, 5.2, 8.0] {
            let rise = 0.01 * deg.to_radians().tan();
            let (m, x, f, e) = force(rise);
            assert!(e > 0.0 && e.is_finite(), "{deg}°: {e}");
            let fmax = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let h = 1e-9;
            let mut tmp = vec![Vec3::zeros(); x.len()];
            for i in 0..x.len() {
                for c in 0..3 {
                    let (mut xp, mut xm) = (x.clone(), x.clone());
                    xp[i][c] += h;
                    xm[i][c] -= h;
                    let g = (m.add_contact_force(&xp, &mut tmp)
                        - m.add_contact_force(&xm, &mut tmp))
                        / (2.0 * h);
                    assert!(
                        (f[i][c] + g).abs() < 1e-5 * fmax,
                        "{deg}°: node {i}, component {c}: {} against {}",
                        f[i][c],
                        -g
                    );
                }
            }
            let net: Vec3 = f.iter().sum();
            let torque: Vec3 = x.iter().zip(&f).map(|(p, fi)| p.cross(fi)).sum();
            assert!(net.norm() < 1e-12 * fmax, "{deg}°: net force {net}");
            assert!(torque.norm() < 1e-12 * fmax, "{deg}°: torque {torque}");
        }
        let (_, _, fp, _) = force(1e-9);
        let (_, _, fm, _) = force(-1e-9);
        let fmax = fp.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let jump = fp
            .iter()
            .zip(&fm)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(jump < 1e-4 * fmax, "the force jumps by {jump} of {fmax}");
    }

    #[test]
    fn contact_force_is_minus_gradient() {
        // two parallel straight runs 2.5a apart, joined far away
        let a = 0.002;
        let mut x = Vec::new();
        for k in 0..20 {
            x.push(Vec3::new(0.01 * k as f64, 0.0, 0.0));
        }
        for k in (0..20).rev() {
            x.push(Vec3::new(
                0.01 * k as f64 + 0.003,
                2.5 * a,
                0.0001 * k as f64,
            ));
        }
        let rest = (0..x.len())
            .map(|j| (x[(j + 1) % x.len()] - x[j]).norm())
            .collect();
        let m = Mechanics {
            rest,
            mass: vec![0.01; x.len()],
            compliance: vec![0.0; x.len()],
            ei: 0.0,
            rest_turn: Vec::new(),
            damping: 0.0,
            shape_damping: 0.0,
            kv_time: 0.0,
            wire_radius: a,
            contact_scale: 1.0,
            contact_damping: 0.0,
            friction: 0.0,
            rod: None,
        };
        let mut f = vec![Vec3::zeros(); x.len()];
        let e0 = m.add_contact_force(&x, &mut f);
        assert!(e0 > 0.0 && e0.is_finite());
        let h = 1e-8;
        let i = 10;
        let mut xp = x.clone();
        xp[i].y += h;
        let mut xm = x.clone();
        xm[i].y -= h;
        let mut tmp = vec![Vec3::zeros(); x.len()];
        let g =
            (m.add_contact_force(&xp, &mut tmp) - m.add_contact_force(&xm, &mut tmp)) / (2.0 * h);
        assert!(
            (f[i].y + g).abs() < 1e-4 * g.abs().max(1e-9),
            "{} vs {}",
            f[i].y,
            -g
        );
        assert!(f[i].y < 0.0, "the lower run is pushed away from the upper");
    }

    #[test]
    fn every_force_term_is_consistent_with_its_energy_and_jacobian() {
        // through the interface: a conservative term's force is minus the gradient of its
        // energy (central differences; the bending Hessian has its own test); a dissipative
        // term's force is −D v from its damping blocks and does negative work
        let (m, x) = strands();
        let n = x.len();
        let far = 10;
        let v: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new((i as f64).sin(), 0.3, (0.7 * i as f64).cos()))
            .collect();
        let at = |x: &[Vec3]| -> Vec<Vec3> { x.to_vec() };
        let terms = m.terms();
        let mut names = Vec::new();
        for term in terms.all() {
            names.push(term.name());
            let here = At {
                x: &x,
                v: &v,
                pairs: None,
                rod: None,
            };
            let mut f = vec![Vec3::zeros(); n];
            assert!(term.add_force(&here, &mut f), "{}", term.name());
            if term.dissipative() {
                assert_eq!(term.energy(&here), 0.0);
                let Jacobian::Damping(d) = term.jacobian(&here) else {
                    panic!("{}: a dissipative term has damping blocks", term.name())
                };
                let mut dv = vec![Vec3::zeros(); n];
                for (r, c, b) in &d {
                    dv[*r] += b * v[*c];
                }
                let scale = dv.iter().map(|a| a.norm()).fold(0.0, f64::max);
                for i in 0..n {
                    assert!((f[i] + dv[i]).norm() <= 1e-12 * scale, "{}", term.name());
                }
                let power: f64 = f.iter().zip(&v).map(|(f, v)| f.dot(v)).sum();
                assert!(power < 0.0, "{}: power {power}", term.name());
                continue;
            }
            let e = 1e-7;
            let fmax = f.iter().map(|a| a.norm()).fold(0.0, f64::max);
            assert!(fmax > 0.0, "{}: no force to check", term.name());
            for i in [0, 19, far] {
                for c in 0..3 {
                    let (mut xp, mut xm) = (at(&x), at(&x));
                    xp[i][c] += e;
                    xm[i][c] -= e;
                    let ep = term.energy(&At { x: &xp, ..here });
                    let em = term.energy(&At { x: &xm, ..here });
                    let g = (ep - em) / (2.0 * e);
                    assert!(
                        (g + f[i][c]).abs() <= 1e-5 * fmax,
                        "{} node {i} axis {c}: -dU/dx {} vs F {}",
                        term.name(),
                        -g,
                        f[i][c]
                    );
                }
            }
        }
        assert_eq!(names, ["contact", "bending", "viscosity"]);
    }
}
