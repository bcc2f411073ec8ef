//! A discrete elastic rod (Bergou et al., "Discrete Elastic Rods", 2008; "Discrete Viscous
//! Threads", 2010): the centre-line's nodes and one twist angle `θ_j` per segment, turning the
//! segment's material frame `(m1, m2)` from a reference frame carried by parallel transport
//! (issue 18, item 1).
//!
//! Segment `j` (nodes `j`, `j+1`) has the unit tangent `t_j` and the reference director
//! `u_j = P(t⁰_j → t_j) u⁰_j`, the least rotation taking the reference tangent `t⁰_j` to `t_j`
//! applied to `u⁰_j` (time-parallel transport from the reference state); `v_j = t_j × u_j`,
//! `m1_j = cos θ_j u_j + sin θ_j v_j`, `m2_j = −sin θ_j u_j + cos θ_j v_j`. At node `i`
//! (segments `a = i−1` and `i`), with `ℓ̄_i` its rest Voronoi length:
//! - curvature binormal `κb_i = 2 t_a × t_i / (1 + t_a·t_i)` (`|κb| = 2 tan(φ/2)`, φ the turning
//!   angle), material curvatures `ω_i^j = (κb_i·m2_j, −κb_i·m1_j)`, `j ∈ {a, i}`;
//! - bending `U_b = Σ_i (1/2ℓ̄_i) Σ_j ½ [EI₁ (ω₁ − ω̄₁)² + EI₂ (ω₂ − ω̄₂)²]`, `EI₁` for bending
//!   toward `m1` (in the coil's plane when `m1` is the in-plane normal), `EI₂` toward `m2`;
//!   `½ ∫ (EI₁ (κ₁ − κ̄₁)² + EI₂ κ₂²) ds` as `ℓ̄ → 0`;
//! - twist `U_t = Σ_i GJ m_i² / 2ℓ̄_i`, `m_i = θ_i − θ_a + m^ref_i` (+ `Θ` at node 0), where the
//!   reference twist `m^ref_i` is the signed angle about `t_i` from `P(t_a → t_i) u_a` to `u_i`
//!   and `Θ = 2π × twist_turns` the material frame's turns about the centre-line over the loop.
//!
//! The natural curvature of a winding wound on a circle of radius `R_n` the easy way is
//! `ω̄ = (2 tan(ℓ̄_i/2R_n), 0)`: zero stress on the deployed regular polygon. With
//! `EI₁ = EI₂ = EI`, `ω̄ = 0` and `GJ = 0` the bending is the isotropic string's
//! ([`Mechanics::bending_energy`](super::Mechanics::bending_energy)) to fourth order in φ:
//! `2 EI tan²(φ/2)/ℓ̄` against `EI (1 − cos φ)/ℓ̄`.
//!
//! The gradient is exact: each node's energy is evaluated in forward-mode dual numbers over its
//! 11 unknowns (three nodes, two angles).

use crate::Vec3;

/// The rod's constants beside the in-plane stiffness `EI₁` ([`super::Mechanics::ei`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Rod {
    /// Bending stiffness toward `m2`, out of the coil's plane, `EI₂` (N m²).
    pub ei_out: f64,
    /// Torsional stiffness `GJ` (N m²).
    pub gj: f64,
    /// Natural material curvature `ω̄₁` at each node (dimensionless, `2 tan(ℓ̄_i/2R_n)`); empty
    /// for a naturally straight winding.
    pub natural: Vec<f64>,
    /// Total twist `Θ` of the material frame over the loop (rad), `2π × twist_turns`.
    pub total_twist: f64,
}

/// The reference state of the frames: each segment's unit tangent `t⁰_j` and director `u⁰_j`
/// (unit, normal to `t⁰_j`), from which the frames of any nearby state are transported.
#[derive(Debug, Clone)]
pub struct Frames {
    /// Reference tangents.
    pub t0: Vec<Vec3>,
    /// Reference directors (`m1` at `θ = 0`).
    pub u0: Vec<Vec3>,
}

impl Frames {
    /// Frames of the loop `x` with `u⁰_j = n̂ × t_j` normalised, `n̂` the loop's area normal: the
    /// in-plane normal toward the inside of a planar loop (its easy-way winding). A segment
    /// along `n̂` takes any director normal to it.
    pub fn in_plane(x: &[Vec3]) -> Self {
        let n = x.len();
        let c: Vec3 = x.iter().sum::<Vec3>() / n as f64;
        let mut area = Vec3::zeros();
        for i in 0..n {
            area += (x[i] - c).cross(&(x[(i + 1) % n] - c));
        }
        let nrm = if area.norm() > 0.0 {
            area.normalize()
        } else {
            Vec3::z()
        };
        let t0: Vec<Vec3> = (0..n)
            .map(|j| (x[(j + 1) % n] - x[j]).normalize())
            .collect();
        let u0 = t0
            .iter()
            .map(|t| {
                let u = nrm.cross(t);
                if u.norm() > 1e-6 {
                    u.normalize()
                } else {
                    let e = if t.x.abs() < 0.9 {
                        Vec3::x()
                    } else {
                        Vec3::y()
                    };
                    (e - t * t.dot(&e)).normalize()
                }
            })
            .collect();
        Self { t0, u0 }
    }
}

/// Number of unknowns of one node's energy: three nodes and two angles.
const K: usize = 11;

/// A value and its gradient over a node's [`K`] unknowns.
#[derive(Debug, Clone, Copy)]
struct D {
    v: f64,
    g: [f64; K],
}

impl D {
    fn c(v: f64) -> Self {
        Self { v, g: [0.0; K] }
    }
    fn var(v: f64, k: usize) -> Self {
        let mut d = Self::c(v);
        d.g[k] = 1.0;
        d
    }
    /// `f(v)` with derivative `df`.
    fn chain(self, v: f64, df: f64) -> Self {
        let mut g = self.g;
        g.iter_mut().for_each(|x| *x *= df);
        Self { v, g }
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy − y dx) / (x² + y²)
        let r2 = self.v * self.v + x.v * x.v;
        let mut g = [0.0; K];
        for (k, gk) in g.iter_mut().enumerate() {
            *gk = (x.v * self.g[k] - self.v * x.g[k]) / r2;
        }
        Self {
            v: self.v.atan2(x.v),
            g,
        }
    }
}

impl std::ops::Add for D {
    type Output = D;
    fn add(mut self, o: D) -> D {
        self.v += o.v;
        for k in 0..K {
            self.g[k] += o.g[k];
        }
        self
    }
}

impl std::ops::Sub for D {
    type Output = D;
    fn sub(mut self, o: D) -> D {
        self.v -= o.v;
        for k in 0..K {
            self.g[k] -= o.g[k];
        }
        self
    }
}

impl std::ops::Mul for D {
    type Output = D;
    fn mul(self, o: D) -> D {
        let mut g = [0.0; K];
        for (k, gk) in g.iter_mut().enumerate() {
            *gk = self.g[k] * o.v + self.v * o.g[k];
        }
        D { v: self.v * o.v, g }
    }
}

impl std::ops::Mul<f64> for D {
    type Output = D;
    fn mul(self, s: f64) -> D {
        self.chain(self.v * s, s)
    }
}

impl std::ops::Div for D {
    type Output = D;
    fn div(self, o: D) -> D {
        let inv = 1.0 / o.v;
        let q = self.v * inv;
        let mut g = [0.0; K];
        for (k, gk) in g.iter_mut().enumerate() {
            *gk = (self.g[k] - q * o.g[k]) * inv;
        }
        D { v: q, g }
    }
}

/// A 3-vector of [`D`].
#[derive(Debug, Clone, Copy)]
struct V([D; 3]);

impl V {
    fn c(p: &Vec3) -> Self {
        V([D::c(p.x), D::c(p.y), D::c(p.z)])
    }
    fn var(p: &Vec3, k0: usize) -> Self {
        V([D::var(p.x, k0), D::var(p.y, k0 + 1), D::var(p.z, k0 + 2)])
    }
    fn dot(&self, o: &V) -> D {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    fn cross(&self, o: &V) -> V {
        let (a, b) = (&self.0, &o.0);
        V([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    fn scale(&self, s: D) -> V {
        V([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    fn add(&self, o: &V) -> V {
        V([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    fn sub(&self, o: &V) -> V {
        V([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    fn unit(&self) -> V {
        self.scale(D::c(1.0) / self.dot(self).sqrt())
    }
}

/// `P(a → b) w`: the least rotation taking the unit `a` to the unit `b`, applied to `w`,
/// `c w + k × w + (k·w) k/(1 + c)` with `c = a·b`, `k = a × b`.
fn transport(a: &V, b: &V, w: &V) -> V {
    let c = a.dot(b);
    let k = a.cross(b);
    w.scale(c)
        .add(&k.cross(w))
        .add(&k.scale(k.dot(w) / (D::c(1.0) + c)))
}

/// The stiffnesses of one node's energy.
struct Stiff {
    ei1: f64,
    ei2: f64,
    gj: f64,
}

impl Rod {
    /// The energy of node `i` (J) and its gradient over `(x_{i−1}, x_i, x_{i+1}, θ_{i−1}, θ_i)`.
    fn node(
        &self,
        s: &Stiff,
        lbar: f64,
        i: usize,
        frames: &Frames,
        x: &[Vec3],
        theta: &[f64],
    ) -> D {
        let n = x.len();
        let (a, b) = ((i + n - 1) % n, (i + 1) % n);
        let (xa, xi, xb) = (V::var(&x[a], 0), V::var(&x[i], 3), V::var(&x[b], 6));
        let (tha, thi) = (D::var(theta[a], 9), D::var(theta[i], 10));
        let ta = xi.sub(&xa).unit();
        let ti = xb.sub(&xi).unit();
        let ua = transport(&V::c(&frames.t0[a]), &ta, &V::c(&frames.u0[a]));
        let ui = transport(&V::c(&frames.t0[i]), &ti, &V::c(&frames.u0[i]));
        let kb = ta.cross(&ti).scale(D::c(2.0) / (D::c(1.0) + ta.dot(&ti)));
        let w1 = self.natural.get(i).copied().unwrap_or(0.0);
        let mut e = D::c(0.0);
        for (t, u, th) in [(&ta, &ua, tha), (&ti, &ui, thi)] {
            let v = t.cross(u);
            let (cs, sn) = (th.cos(), th.sin());
            let m1 = u.scale(cs).add(&v.scale(sn));
            let m2 = v.scale(cs).sub(&u.scale(sn));
            let o1 = kb.dot(&m2) - D::c(w1);
            let o2 = D::c(0.0) - kb.dot(&m1);
            e = e + (o1 * o1 * s.ei1 + o2 * o2 * s.ei2) * (0.25 / lbar);
        }
        if s.gj != 0.0 {
            let w = transport(&ta, &ti, &ua);
            let mref = w.cross(&ui).dot(&ti).atan2(w.dot(&ui));
            let mut m = thi - tha + mref;
            if i == 0 {
                m = m + D::c(self.total_twist);
            }
            e = e + m * m * (0.5 * s.gj / lbar);
        }
        e
    }

    /// The rod's elastic energy (J) at nodes `x` (m) and angles `theta` (rad), with in-plane
    /// stiffness `ei` (N m²) and rest lengths `rest` (m).
    pub fn energy(&self, ei: f64, rest: &[f64], frames: &Frames, x: &[Vec3], theta: &[f64]) -> f64 {
        let s = self.stiff(ei);
        let n = x.len();
        (0..n)
            .map(|i| {
                let lbar = 0.5 * (rest[(i + n - 1) % n] + rest[i]);
                self.node(&s, lbar, i, frames, x, theta).v
            })
            .sum()
    }

    /// Add the forces `−∂U/∂x` (N) to `f` and the torques `−∂U/∂θ` (N m) to `tau`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_forces(
        &self,
        ei: f64,
        rest: &[f64],
        frames: &Frames,
        x: &[Vec3],
        theta: &[f64],
        f: &mut [Vec3],
        tau: &mut [f64],
    ) {
        let s = self.stiff(ei);
        let n = x.len();
        for i in 0..n {
            let (a, b) = ((i + n - 1) % n, (i + 1) % n);
            let lbar = 0.5 * (rest[a] + rest[i]);
            let g = self.node(&s, lbar, i, frames, x, theta).g;
            for d in 0..3 {
                f[a][d] -= g[d];
                f[i][d] -= g[3 + d];
                f[b][d] -= g[6 + d];
            }
            tau[a] -= g[9];
            tau[i] -= g[10];
        }
    }

    fn stiff(&self, ei: f64) -> Stiff {
        Stiff {
            ei1: ei,
            ei2: self.ei_out,
            gj: self.gj,
        }
    }

    /// The natural material curvatures `2 tan(ℓ̄_i/2R_n)` of a winding wound on a circle of
    /// radius `rn` (m) the easy way, for rest lengths `rest` (m).
    pub fn natural_curvature(rest: &[f64], rn: f64) -> Vec<f64> {
        let n = rest.len();
        (0..n)
            .map(|i| 2.0 * (0.25 * (rest[(i + n - 1) % n] + rest[i]) / rn).tan())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(
                    0.5 * t.cos() * (1.0 + 0.1 * (2.0 * t).cos()),
                    0.4 * t.sin(),
                    0.05 * (3.0 * t).sin(),
                )
            })
            .collect()
    }

    fn rest_of(x: &[Vec3]) -> Vec<f64> {
        let n = x.len();
        (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect()
    }

    /// The forces and torques are minus the energy's gradient: central differences of the
    /// energy at a state away from the reference frames (nodes moved, angles twisted), where
    /// every term (transport, reference twist, natural curvature, closure) contributes.
    #[test]
    fn forces_are_the_energy_gradient() {
        let n = 24;
        let x0 = curve(n);
        let rest = rest_of(&x0);
        let frames = Frames::in_plane(&x0);
        let rod = Rod {
            ei_out: 3.0,
            gj: 0.7,
            natural: Rod::natural_curvature(&rest, 0.6),
            total_twist: 2.0 * std::f64::consts::PI,
        };
        let x: Vec<Vec3> = x0
            .iter()
            .enumerate()
            .map(|(i, p)| p + Vec3::new(0.01 * (i as f64).sin(), 0.0, 0.02 * (i as f64).cos()))
            .collect();
        let theta: Vec<f64> = (0..n).map(|j| 0.3 * (0.7 * j as f64).sin()).collect();
        let ei = 1.3;
        let mut f = vec![Vec3::zeros(); n];
        let mut tau = vec![0.0; n];
        rod.add_forces(ei, &rest, &frames, &x, &theta, &mut f, &mut tau);
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        let scale = f.iter().map(|p| p.norm()).fold(0.0, f64::max);
        for k in 0..n {
            for d in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[k][d] += h;
                xm[k][d] -= h;
                let fd = -(rod.energy(ei, &rest, &frames, &xp, &theta)
                    - rod.energy(ei, &rest, &frames, &xm, &theta))
                    / (2.0 * h);
                worst = worst.max((fd - f[k][d]).abs() / scale);
            }
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[k] += h;
            tm[k] -= h;
            let fd = -(rod.energy(ei, &rest, &frames, &x, &tp)
                - rod.energy(ei, &rest, &frames, &x, &tm))
                / (2.0 * h);
            worst = worst.max((fd - tau[k]).abs() / scale);
        }
        // central differences: O(h²) truncation and O(ε U/h) round-off, about 1e-9 here
        assert!(
            worst < 1e-6,
            "gradient error {worst:e} of the largest force"
        );
    }

    /// Isotropic, naturally straight, no torsion: `U = Σ 2 EI tan²(φ_i/2)/ℓ̄_i`, for any angles.
    #[test]
    fn isotropic_bending_is_the_curvature_squared() {
        let n = 30;
        let x = curve(n);
        let rest = rest_of(&x);
        let frames = Frames::in_plane(&x);
        let ei = 2.0;
        let rod = Rod {
            ei_out: ei,
            gj: 0.0,
            natural: Vec::new(),
            total_twist: 0.0,
        };
        let theta: Vec<f64> = (0..n).map(|j| j as f64).collect();
        let u = rod.energy(ei, &rest, &frames, &x, &theta);
        let want: f64 = (0..n)
            .map(|i| {
                let a = (i + n - 1) % n;
                let ta = (x[i] - x[a]).normalize();
                let ti = (x[(i + 1) % n] - x[i]).normalize();
                let phi = crate::geometry::turning_angle(&ta, &ti);
                2.0 * ei * (0.5 * phi).tan().powi(2) / (0.5 * (rest[a] + rest[i]))
            })
            .sum();
        assert!((u - want).abs() < 1e-12 * want, "{u} vs {want}");
    }

    /// Wound on its own circle, the deployed regular polygon is free of stress: no energy, no
    /// force, no torque (a rod wound on a larger circle is bent, and has energy).
    #[test]
    fn naturally_curved_ring_is_stress_free() {
        let n = 40;
        let r = 0.7;
        let x: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect();
        let rest = rest_of(&x);
        let frames = Frames::in_plane(&x);
        // the turning angle 2π/N is ℓ/R_n for R_n = Nℓ/2π
        let rn = rest.iter().sum::<f64>() / (2.0 * std::f64::consts::PI);
        let rod = Rod {
            ei_out: 5.0,
            gj: 1.0,
            natural: Rod::natural_curvature(&rest, rn),
            total_twist: 0.0,
        };
        let theta = vec![0.0; n];
        let u = rod.energy(1.0, &rest, &frames, &x, &theta);
        let mut f = vec![Vec3::zeros(); n];
        let mut tau = vec![0.0; n];
        rod.add_forces(1.0, &rest, &frames, &x, &theta, &mut f, &mut tau);
        let fmax = f.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let tmax = tau.iter().map(|t| t.abs()).fold(0.0, f64::max);
        // against the bent scale EI/(R ℓ) = 1/(0.7 × 0.11) ≈ 13 N
        assert!(
            u < 1e-20 && fmax < 1e-12 && tmax < 1e-12,
            "{u} {fmax} {tmax}"
        );
        let bent = Rod {
            natural: Rod::natural_curvature(&rest, 2.0 * rn),
            ..rod
        };
        assert!(bent.energy(1.0, &rest, &frames, &x, &theta) > 1.0);
    }
}
