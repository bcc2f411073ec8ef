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
//!
//! The angles carry no inertia: at every force evaluation they are relaxed to their equilibrium
//! on the nodes ([`Rod::relax`], quasi-static twist as in Bergou et al. 2010), or with a twist
//! viscosity `c_t` they minimise `U + Σ_i (c_t/hℓ̄_i)(m_i − m⁰_i)²` over a step of `h` (the
//! implicit midpoint rule for `½ Σ (c_t/ℓ̄_i) ṁ_i²`).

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
    /// Twist viscosity `c_t` (N m² s): the dissipation `R = Σ_i (c_t/2ℓ̄_i) ṁ_i²`, `½ c_t ∫ τ̇² ds`
    /// in the twist density `τ`; 0: the twist is quasi-static (at its equilibrium on the nodes).
    pub twist_viscosity: f64,
}

/// The reference state of the frames: each segment's unit tangent `t⁰_j` and director `u⁰_j`
/// (unit, normal to `t⁰_j`), from which the frames of any nearby state are transported.
#[derive(Debug, Clone)]
pub struct Frames {
    /// Reference tangents.
    pub t0: Vec<Vec3>,
    /// Reference directors (`m1` at `θ = 0`).
    pub u0: Vec<Vec3>,
    /// Twist added at node 0 (rad): `Θ` for frames without the twist in them
    /// ([`Rod::start_frames`]: angles `θ_j = jΘ/N`); 0 for material frames carried from
    /// step to step, whose reference twist holds it (each node's twist within ±π).
    pub closure: f64,
    /// The twist at each node at the step's start (rad), the reference of the twist rate;
    /// empty when quasi-static.
    pub twist0: Vec<f64>,
    /// `c_t / h` (N m²) of a step of length `h` with twist viscosity; 0 when quasi-static.
    pub drag: f64,
}

impl Frames {
    /// Frames of the loop `x` with `u⁰_j = n̂ × t_j` normalised, `n̂` the loop's area normal: the
    /// in-plane normal toward the inside of a planar loop (its easy-way winding). A segment
    /// along `n̂` takes any director normal to it.
    pub fn in_plane(x: &[Vec3]) -> Self {
        let nrm = loop_normal(x);
        let t0 = tangents(x);
        let u0 = t0.iter().map(|t| in_plane_director(&nrm, t)).collect();
        Self::reference(t0, u0)
    }

    /// Twist-free (Bishop) frames along the loop `x`: `u⁰_0` the in-plane normal of
    /// [`Frames::in_plane`], each next director its predecessor parallel-transported to the next
    /// tangent, `u⁰_j = P(t_{j−1} → t_j) u⁰_{j−1}`; the loop's holonomy is left as the reference
    /// twist at node 0. For a plane curve these are the in-plane normals, continuous through
    /// inflections; a half fold's two layers, traversed in opposite senses, keep the same side
    /// of the tape toward the centre (the in-plane normal turns over on the second).
    pub fn bishop(x: &[Vec3]) -> Self {
        let t0 = tangents(x);
        let mut u0 = Vec::with_capacity(x.len());
        u0.push(in_plane_director(&loop_normal(x), &t0[0]));
        for j in 1..x.len() {
            let u = transport_f(&t0[j - 1], &t0[j], &u0[j - 1]);
            // re-orthogonalised against round-off
            let t = t0[j];
            u0.push((u - t * t.dot(&u)).normalize());
        }
        Self::reference(t0, u0)
    }

    /// The material directors `u0` (one per segment, carried from the last step) as the
    /// reference frames of the loop `x`.
    pub fn carried(x: &[Vec3], u0: Vec<Vec3>) -> Self {
        Self::reference(tangents(x), u0)
    }

    /// Frames of tangents `t0` and directors `u0` without closure or twist viscosity.
    fn reference(t0: Vec<Vec3>, u0: Vec<Vec3>) -> Self {
        Self {
            t0,
            u0,
            closure: 0.0,
            twist0: Vec::new(),
            drag: 0.0,
        }
    }

    /// The material frames of the state `x` at angles `theta` as the reference of the next
    /// step: `m1_j = cos θ_j u_j + sin θ_j v_j` with the directors transported to `x`, closure 0.
    pub fn advance(&self, x: &[Vec3], theta: &[f64]) -> Self {
        let (t, u) = transported(self, x);
        let u0 = (0..x.len())
            .map(|j| {
                let v = t[j].cross(&u[j]);
                (u[j] * theta[j].cos() + v * theta[j].sin()).normalize()
            })
            .collect();
        Self::reference(t, u0)
    }
}

/// The unit tangents of the segments of the loop `x`.
fn tangents(x: &[Vec3]) -> Vec<Vec3> {
    let n = x.len();
    (0..n)
        .map(|j| (x[(j + 1) % n] - x[j]).normalize())
        .collect()
}

/// The area normal of the loop `x` about its mean node ([`crate::geometry::area_normal`]).
fn loop_normal(x: &[Vec3]) -> Vec3 {
    let c: Vec3 = x.iter().sum::<Vec3>() / x.len() as f64;
    crate::geometry::area_normal(x, c)
}

/// The in-plane director `n̂ × t` of a segment along `t` in a loop of normal `n̂`; any unit
/// normal to `t` when it lies along `n̂`.
fn in_plane_director(nrm: &Vec3, t: &Vec3) -> Vec3 {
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
}

/// Iterations of [`Rod::relax`] from a step's reference (the last equilibrium).
pub const RELAX_STEP_ITERATIONS: usize = 100;
/// Iterations of [`Rod::relax`] from frames of the shape alone ([`Rod::start_frames`]).
pub const RELAX_START_ITERATIONS: usize = 20_000;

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
    ) -> (D, D) {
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
        let mut p = D::c(0.0);
        if s.gj != 0.0 || frames.drag > 0.0 {
            let w = transport(&ta, &ti, &ua);
            let mref = w.cross(&ui).dot(&ti).atan2(w.dot(&ui));
            let mut m = thi - tha + mref;
            if i == 0 {
                m = m + D::c(frames.closure);
            }
            e = e + m * m * (0.5 * s.gj / lbar);
            if frames.drag > 0.0 {
                // the twist viscosity's proximal term (c_t/hℓ̄)(m − m⁰)², [`Rod::relax`]
                let dm = m - D::c(frames.twist0[i]);
                p = dm * dm * (frames.drag / lbar);
            }
        }
        (e, p)
    }

    /// The rod's elastic energy (J) at nodes `x` (m) and angles `theta` (rad), with in-plane
    /// stiffness `ei` (N m²) and rest lengths `rest` (m).
    pub fn energy(&self, ei: f64, rest: &[f64], frames: &Frames, x: &[Vec3], theta: &[f64]) -> f64 {
        let s = self.stiff(ei);
        let n = x.len();
        (0..n)
            .map(|i| {
                let lbar = 0.5 * (rest[(i + n - 1) % n] + rest[i]);
                self.node(&s, lbar, i, frames, x, theta).0.v
            })
            .sum()
    }

    /// Add the forces `−∂U/∂x` (N) to `f` and the torques `−∂U/∂θ` (N m) to `tau`; with the
    /// frames' twist viscosity (`drag > 0`) those of `U + P`, `P` its proximal term
    /// ([`Rod::relax`]): the viscous torque's share of the force.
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
            let (e, p) = self.node(&s, lbar, i, frames, x, theta);
            let g = if frames.drag > 0.0 { (e + p).g } else { e.g };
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

/// One node's geometry for the angles alone: at the state `x` with the frames transported
/// there, `p_j = κb·u_j`, `q_j = κb·v_j` of both segments (`j = a, i`), the reference twist
/// and the closure, so that `ω₁ = q cos θ − p sin θ`, `ω₂ = −p cos θ − q sin θ`.
struct Twisted {
    p: [f64; 2],
    q: [f64; 2],
    mref: f64,
    lbar: f64,
    w1: f64,
    /// The twist at the step's start (rad) and the proximal weight `c_t/hℓ̄` (N m).
    m0: f64,
    wd: f64,
}

/// The frames of `frames` transported to the tangents of `x` (time-parallel transport):
/// `(t_j, u_j)` per segment.
fn transported(frames: &Frames, x: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
    let n = x.len();
    let t = tangents(x);
    let u = (0..n)
        .map(|j| transport_f(&frames.t0[j], &t[j], &frames.u0[j]))
        .collect();
    (t, u)
}

/// [`transport`] in plain numbers.
fn transport_f(a: &Vec3, b: &Vec3, w: &Vec3) -> Vec3 {
    let c = a.dot(b);
    let k = a.cross(b);
    w * c + k.cross(w) + k * (k.dot(w) / (1.0 + c))
}

impl Rod {
    /// Each node's [`Twisted`] geometry at `x`.
    fn twisted(&self, rest: &[f64], frames: &Frames, x: &[Vec3]) -> Vec<Twisted> {
        let n = x.len();
        let (t, u) = transported(frames, x);
        (0..n)
            .map(|i| {
                let a = (i + n - 1) % n;
                let kb = t[a].cross(&t[i]) * (2.0 / (1.0 + t[a].dot(&t[i])));
                let (va, vi) = (t[a].cross(&u[a]), t[i].cross(&u[i]));
                let w = transport_f(&t[a], &t[i], &u[a]);
                let mref = w.cross(&u[i]).dot(&t[i]).atan2(w.dot(&u[i]))
                    + if i == 0 { frames.closure } else { 0.0 };
                let lbar = 0.5 * (rest[a] + rest[i]);
                Twisted {
                    p: [kb.dot(&u[a]), kb.dot(&u[i])],
                    q: [kb.dot(&va), kb.dot(&vi)],
                    mref,
                    lbar,
                    w1: self.natural.get(i).copied().unwrap_or(0.0),
                    m0: frames.twist0.get(i).copied().unwrap_or(0.0),
                    wd: frames.drag / lbar,
                }
            })
            .collect()
    }

    /// The energy (J) of the angles `theta` on the geometry `geo`, with its gradient and the
    /// cyclic tridiagonal Hessian (lower, diagonal, upper) in the angles.
    #[allow(clippy::type_complexity)]
    fn twist_energy(
        &self,
        ei: f64,
        geo: &[Twisted],
        theta: &[f64],
    ) -> (f64, Vec<f64>, [Vec<f64>; 3]) {
        let n = geo.len();
        let (ei1, ei2, gj) = (ei, self.ei_out, self.gj);
        let mut e = 0.0;
        let mut g = vec![0.0; n];
        let (mut lo, mut di, mut up) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, s) in geo.iter().enumerate() {
            let a = (i + n - 1) % n;
            let c = 0.5 / s.lbar;
            for (k, j) in [(0, a), (1, i)] {
                let (cs, sn) = (theta[j].cos(), theta[j].sin());
                let o1 = s.q[k] * cs - s.p[k] * sn;
                let o2 = -s.p[k] * cs - s.q[k] * sn;
                // dω₁/dθ = ω₂, dω₂/dθ = −ω₁
                e += 0.5 * c * (ei1 * (o1 - s.w1).powi(2) + ei2 * o2 * o2);
                g[j] += c * o2 * ((ei1 - ei2) * o1 - ei1 * s.w1);
                di[j] += c * (ei1 * (o2 * o2 - o1 * (o1 - s.w1)) + ei2 * (o1 * o1 - o2 * o2));
            }
            // twist GJ m²/2ℓ̄ and the twist viscosity's proximal (c_t/hℓ̄)(m − m⁰)²
            if gj != 0.0 || s.wd > 0.0 {
                let m = theta[i] - theta[a] + s.mref;
                e += gj * m * m * c + s.wd * (m - s.m0).powi(2);
                let gm = 2.0 * gj * c * m + 2.0 * s.wd * (m - s.m0);
                let k = 2.0 * gj * c + 2.0 * s.wd;
                g[i] += gm;
                g[a] -= gm;
                di[i] += k;
                di[a] += k;
                // entry (a, i) = (i−1, i): upper of row a, lower of row i
                up[a] -= k;
                lo[i] -= k;
            }
        }
        (e, g, [lo, di, up])
    }

    /// The angles at their equilibrium on `x` from `theta` (rad, updated), and the energy there
    /// (J): Levenberg-Marquardt on the exact energy of the angles, `(H + μ S) Δθ = −g` with the
    /// cyclic tridiagonal Hessian `H` and `S` its diagonal's scale, μ = 0 (Newton) while that
    /// lowers the energy and raised until it does (a start where the angles sit on a
    /// maximum: a fold's tip bent the hard way turns the tape), until the torques are at
    /// round-off or a step turns no frame by 1e-10 rad. Errs with the RMS torque left (N m)
    /// when `max_it` iterations do not get there (a step's few from the last equilibrium; a
    /// start shape's twist may wander far along a long run, [`RELAX_START_ITERATIONS`]).
    pub fn relax(
        &self,
        ei: f64,
        rest: &[f64],
        frames: &Frames,
        x: &[Vec3],
        theta: &mut [f64],
        max_it: usize,
    ) -> std::result::Result<f64, f64> {
        use crate::linalg::tridiagonal::solve_cyclic_tridiagonal as solve;
        let n = x.len();
        let geo = self.twisted(rest, frames, x);
        let lmin = rest.iter().cloned().fold(f64::INFINITY, f64::min);
        // round-off of a torque: ε × the stiffness over a segment
        let tiny = 1e3 * f64::EPSILON * (ei + self.ei_out + self.gj) / lmin;
        let (mut e, mut g, mut hess) = self.twist_energy(ei, &geo, theta);
        let mut mu = 0.0;
        let mut kicks = 0;
        let amax = |v: &[f64]| v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        // set when not even a vanishing step down the torques lowers the energy: stationary to
        // within the energy's round-off
        let mut stalled = false;
        for _ in 0..max_it {
            let [lo, di, up] = &hess;
            let neg: Vec<f64> = g.iter().map(|v| -v).collect();
            // stationary: the torques at round-off, a Newton step that turns no frame by 1e-10
            // rad, or stalled. Where some angle sits there on a maximum (a fold's tip bent the
            // hard way, a start by symmetry), it is no equilibrium: turn those angles by 0.1 rad
            let newton = solve(lo, di, up, &neg);
            let still = stalled
                || amax(&g) <= tiny
                || (newton.iter().all(|s| s.is_finite()) && amax(&newton) < 1e-10);
            if still {
                let up_hill: Vec<usize> = (0..n).filter(|&j| di[j] < -tiny).collect();
                if up_hill.is_empty() || kicks >= 10 {
                    return Ok(e);
                }
                kicks += 1;
                for j in up_hill {
                    theta[j] += 0.1;
                }
                (e, g, hess) = self.twist_energy(ei, &geo, theta);
                (mu, stalled) = (0.0, false);
                continue;
            }
            let scale: Vec<f64> = (0..n)
                .map(|i| di[i].abs().max(lo[i].abs() + up[i].abs()).max(tiny))
                .collect();
            let next = loop {
                let step = if mu == 0.0 {
                    newton.clone()
                } else {
                    let d: Vec<f64> = (0..n).map(|i| di[i] + mu * scale[i]).collect();
                    solve(lo, &d, up, &neg)
                };
                if step.iter().all(|s| s.is_finite()) {
                    let trial: Vec<f64> = (0..n).map(|j| theta[j] + step[j]).collect();
                    let next = self.twist_energy(ei, &geo, &trial);
                    if next.0 < e {
                        break Some((trial, next));
                    }
                }
                mu = if mu == 0.0 { 1e-3 } else { 4.0 * mu };
                if mu > 1e12 {
                    break None;
                }
            };
            match next {
                Some((trial, next)) => {
                    theta.copy_from_slice(&trial);
                    (e, g, hess) = next;
                    mu = if mu < 1e-6 { 0.0 } else { mu / 3.0 };
                }
                None => stalled = true,
            }
        }
        Err((g.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt())
    }

    /// The energy `U` (J) at `x` and angles `theta`, and the twist viscosity's proximal term
    /// `P = Σ_i (c_t/hℓ̄_i)(m_i − m⁰_i)²` (J) of the frames (0 when quasi-static). At the midpoint
    /// of a step, `4P` is the step's viscous loss `h Σ (c_t/ℓ̄) ṁ²`, `ṁ = 2(m̄ − m⁰)/h`.
    pub fn energy_parts(
        &self,
        ei: f64,
        rest: &[f64],
        frames: &Frames,
        x: &[Vec3],
        theta: &[f64],
    ) -> (f64, f64) {
        let n = x.len();
        let geo = self.twisted(rest, frames, x);
        let p: f64 = geo
            .iter()
            .enumerate()
            .map(|(i, s)| s.wd * (theta[i] - theta[(i + n - 1) % n] + s.mref - s.m0).powi(2))
            .sum();
        let (e, ..) = self.twist_energy(ei, &geo, theta);
        (e - p, p)
    }

    /// The twist `m_i` (rad) at each node at `x`, angles `theta`, with the frames `frames`.
    pub fn twists(&self, rest: &[f64], frames: &Frames, x: &[Vec3], theta: &[f64]) -> Vec<f64> {
        let n = x.len();
        self.twisted(rest, frames, x)
            .iter()
            .enumerate()
            .map(|(i, s)| theta[i] - theta[(i + n - 1) % n] + s.mref)
            .collect()
    }

    /// The step's frames with the twist viscosity: the twist at the start `x0` (angles 0) as
    /// the rate's reference and `c_t/h` for a step of `h` (s); unchanged when quasi-static.
    pub fn with_drag(&self, rest: &[f64], frames: Frames, x0: &[Vec3], h: f64) -> Frames {
        if self.twist_viscosity <= 0.0 {
            return frames;
        }
        let twist0 = self
            .twisted(rest, &frames, x0)
            .iter()
            .map(|g| g.mref)
            .collect();
        Frames {
            twist0,
            drag: self.twist_viscosity / h,
            ..frames
        }
    }

    /// Reference frames for the state `x` alone: twist-free directors ([`Frames::bishop`]) with
    /// the closure `Θ`, and angles spreading it evenly, `θ_j = jΘ/N` (the twist equilibrium of
    /// a circle).
    pub fn start_frames(&self, x: &[Vec3]) -> (Frames, Vec<f64>) {
        let n = x.len();
        let mut f = Frames::bishop(x);
        f.closure = self.total_twist;
        let theta = (0..n)
            .map(|j| self.total_twist * j as f64 / n as f64)
            .collect();
        (f, theta)
    }

    /// The energy (J) at `x` with the angles at their equilibrium there ([`Rod::relax`] from
    /// 0 on `frames`, or from [`Rod::start_frames`] without), those angles and the frames they
    /// turn; with the frames' twist viscosity the angles minimise `U + P` and the energy is
    /// that sum ([`Rod::energy_parts`] splits it).
    pub fn condensed(
        &self,
        ei: f64,
        rest: &[f64],
        frames: Option<&Frames>,
        x: &[Vec3],
    ) -> std::result::Result<(f64, Vec<f64>, Frames), f64> {
        if let Some(f) = frames {
            let mut theta = vec![0.0; x.len()];
            let e = self.relax(ei, rest, f, x, &mut theta, RELAX_STEP_ITERATIONS)?;
            return Ok((e, theta, f.clone()));
        }
        // from the shape alone the angles' energy has many minima once EI₂ ≫ EI₁ (a fold's tip
        // bent the hard way may turn either way, and the turn spreads along the runs): relax
        // the isotropic rod first and raise EI₂ to its value in eight geometric stages
        let (fr, mut theta) = self.start_frames(x);
        let stages = if self.ei_out == ei || ei <= 0.0 || self.ei_out <= 0.0 {
            0
        } else {
            8
        };
        let mut e = 0.0;
        for k in 0..=stages {
            let w = if stages == 0 {
                1.0
            } else {
                k as f64 / stages as f64
            };
            let stage = Rod {
                ei_out: ei * (self.ei_out / ei).powf(w),
                ..self.clone()
            };
            e = stage.relax(ei, rest, &fr, x, &mut theta, RELAX_START_ITERATIONS)?;
        }
        Ok((e, theta, fr))
    }

    /// The Gauss-Newton Hessian of the bending at `x` with the directors of `frames`
    /// transported there (angles 0): `Σ_i J_iᵀ (EI₁ n₁n₁ᵀ + EI₂ n₂n₂ᵀ) J_i / ℓ̄_i`, `J_i` the
    /// Jacobian of `t̂_i − t̂_{i−1}` ([`super::Mechanics::bending_hessian`]) and `n₁`, `n₂` the
    /// two segments' mean material directors normal to their mean tangent: the stiffness of the
    /// turn toward each director, without the twist's coupling (the Newton matrix only).
    pub fn gauss_newton(
        &self,
        ei: f64,
        rest: &[f64],
        frames: &Frames,
        x: &[Vec3],
    ) -> Vec<(usize, usize, nalgebra::Matrix3<f64>)> {
        let n = x.len();
        let (t, u) = transported(frames, x);
        let mut out = Vec::with_capacity(9 * n);
        let id = nalgebra::Matrix3::<f64>::identity();
        for i in 0..n {
            let (a, b) = ((i + n - 1) % n, (i + 1) % n);
            let (la, li) = ((x[i] - x[a]).norm(), (x[b] - x[i]).norm());
            let pa = (id - t[a] * t[a].transpose()) / la;
            let pi = (id - t[i] * t[i].transpose()) / li;
            let tb = (t[a] + t[i]).normalize();
            let m = u[a] + u[i];
            let m = m - tb * tb.dot(&m);
            let n1 = if m.norm() > 1e-9 {
                m.normalize()
            } else {
                (u[i] - tb * tb.dot(&u[i])).normalize()
            };
            let n2 = tb.cross(&n1);
            let lbar = 0.5 * (rest[a] + rest[i]);
            let s = (n1 * n1.transpose() * ei + n2 * n2.transpose() * self.ei_out) / lbar;
            let jac = [(a, pa), (i, -pi - pa), (b, pi)];
            for (r, jr) in &jac {
                for (c, jc) in &jac {
                    out.push((*r, *c, jr.transpose() * s * jc));
                }
            }
        }
        out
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
        let frames = Frames {
            closure: 2.0 * std::f64::consts::PI,
            ..Frames::in_plane(&x0)
        };
        let rod = Rod {
            ei_out: 3.0,
            gj: 0.7,
            natural: Rod::natural_curvature(&rest, 0.6),
            total_twist: 2.0 * std::f64::consts::PI,
            twist_viscosity: 0.0,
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
            twist_viscosity: 0.0,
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
            twist_viscosity: 0.0,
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

    /// [`Rod::relax`]'s own derivatives in the angles agree with the dual numbers': at the
    /// angles it returns, the torques of [`Rod::add_forces`] vanish, on a non-planar curve
    /// with anisotropy, natural curvature and a closure, from a start far from equilibrium.
    #[test]
    fn relaxed_angles_carry_no_torque() {
        let n = 36;
        let x = curve(n);
        let rest = rest_of(&x);
        let rod = Rod {
            ei_out: 20.0,
            gj: 0.7,
            natural: Rod::natural_curvature(&rest, 0.6),
            total_twist: 2.0 * std::f64::consts::PI,
            twist_viscosity: 0.0,
        };
        let ei = 1.0;
        let (e, theta, fr) = rod.condensed(ei, &rest, None, &x).expect("relaxed");
        let mut f = vec![Vec3::zeros(); n];
        let mut tau = vec![0.0; n];
        rod.add_forces(ei, &rest, &fr, &x, &theta, &mut f, &mut tau);
        let tmax = tau.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        let fmax = f.iter().map(|p| p.norm()).fold(0.0, f64::max);
        assert!(tmax < 1e-9 * fmax, "torque {tmax:e} against force {fmax:e}");
        assert!((rod.energy(ei, &rest, &fr, &x, &theta) - e).abs() < 1e-12 * e);
        // the frames advanced to the relaxed angles are the next reference: angles 0 there
        let next = fr.advance(&x, &theta);
        let (e2, th2, _) = rod.condensed(ei, &rest, Some(&next), &x).expect("again");
        assert!((e2 - e).abs() < 1e-10 * e, "{e2} vs {e}");
        assert!(th2.iter().all(|t| t.abs() < 1e-8), "{th2:?}");
    }
}
