//! A tree code over the curve's own hierarchy with Cartesian Taylor expansions (a dual-tree
//! fast multipole method) for the regularised Laplace kernel
//!
//! `Φ(x) = Σ_j q_j K(x − y_j)`,  `K(r) = (|r|² + δ²)^{−1/2}`  (`δ = 0`: Coulomb),
//!
//! with vector charges `q_j ∈ R³` (segment vectors). Every magnetic sum of hoop is of this form:
//! the Biot-Savart field of straight segments is `B = ∇ × A` with `A` the potential of the
//! segments' Gauss points carrying `w_g e_k` (exact per segment), the consistent model's midpoint
//! rule is `Σ_j e_i·e_j K(m_i − m_j)` with `δ = a e^{−1/4}`.
//!
//! Tree: a binary tree over contiguous element index ranges (an arc of a coil is a compact
//! cluster), split at the middle index down to leaves of `leaf` elements; each node has a ball
//! (bounding-box centre, radius over every bounding point of its elements).
//!
//! Expansions (total degree `p`; `mono_n(v) = v^n/n!`, `D_n = ∂^n K`):
//! - P2M `M_k = Σ_j q_j mono_k(c_s − y_j)`, M2M exact;
//! - M2L `L_m = Σ_{|k| ≤ p−|m|} D_{m+k}(c_t − c_s) M_k`, with `D_n = n! b_n` from the
//!   recurrence of the Taylor coefficients of the regularised kernel,
//!   `|n| ρ² b_n = −(2|n|−1) Σ_i R_i b_{n−e_i} − (|n|−1) Σ_i b_{n−2e_i}`, `ρ² = |R|² + δ²`;
//! - L2L exact, L2P `Φ = Σ_m L_m mono_m(x − c_t)`, `∂_iΦ = Σ_n L_{n+e_i} mono_n(x − c_t)`.
//!
//! A pair of nodes is far when `θ |c_t − c_s| > r_t + r_s` and the caller's extra predicate holds
//! (the self-force's near window, the wire thickness). The traversal is target-centric and fused
//! with the downward pass: each target node takes its sources from its parent's unresolved list,
//! so every target's result is a fixed sequence of operations (identical on any thread count);
//! pairs of leaves that are not far are handed back to the caller, which sums them exactly.

use crate::Vec3;
use rayon::prelude::*;

/// Expansion order, opening angle and leaf size of one tree evaluation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TreeParams {
    /// Total degree `p` of the expansions.
    pub order: usize,
    /// Opening parameter θ: far when `θ |c_t − c_s| > r_t + r_s`.
    pub theta: f64,
    /// Elements per leaf (at most).
    pub leaf: usize,
}

impl TreeParams {
    /// Parameters for a relative RMS tolerance `tol` of the summed far field of a sum of
    /// `kind`. Measured on a 3-D curve at N = 65536 (θ = 0.1; the tree report):
    /// the Biot-Savart far field loses about a decade per order (p = 4: 6e-6, 6: 4e-8,
    /// 8: 2.5e-10); the consistent gradient gains only at odd orders (3: 1.3e-4, 5: 9.5e-7,
    /// 7: 7e-9, 9: 6e-11) and its error grows slowly with N (×2.5 from N = 16k to 65k), so it
    /// keeps two decades of margin.
    pub fn for_tolerance(tol: f64, kind: super::summation::SumKind) -> Self {
        let digits = (1.0 / tol.clamp(1e-14, 0.1)).log10();
        let order = match kind {
            super::summation::SumKind::Consistent => 2 * (digits / 2.0).floor() as usize + 1,
            _ => digits.ceil() as usize,
        };
        // larger leaves for the consistent sum: its exact near field (AVX-512 far sums) is
        // cheap next to the M2L (N = 65536: leaf 64 0.33-0.42 s against 32: 0.40-0.51 s)
        let leaf = match kind {
            super::summation::SumKind::Consistent => 64,
            _ => 32,
        };
        TreeParams {
            order: order.clamp(3, 16),
            theta: 0.1,
            leaf,
        }
    }
}

/// Multi-index tables of total degree ≤ p.
pub(crate) struct Basis {
    /// Number of multi-indices of degree ≤ p.
    pub nc: usize,
    /// Number of multi-indices of degree ≤ p − 1.
    pub nc1: usize,
    fact: Vec<f64>,
    rm1: Vec<[u32; 3]>,
    rm2: Vec<[u32; 3]>,
    rc1: Vec<f64>,
    rc2: Vec<f64>,
    mpar: Vec<u32>,
    mdir: Vec<u8>,
    minv: Vec<f64>,
    m2l_start: Vec<u32>,
    m2l: Vec<(u32, u32)>,
    /// `(k, j, k − j)` for `j ≤ k` componentwise.
    shift: Vec<(u32, u32, u32)>,
    /// For degree ≤ p − 1: the index of `n + e_i`.
    up1: Vec<[u32; 3]>,
}

impl Basis {
    pub fn new(p: usize) -> Self {
        let mut idx: Vec<[usize; 3]> = Vec::new();
        for d in 0..=p {
            for a in (0..=d).rev() {
                for b in (0..=d - a).rev() {
                    idx.push([a, b, d - a - b]);
                }
            }
        }
        let nc = idx.len();
        let nc1 = idx.iter().filter(|n| n[0] + n[1] + n[2] < p).count();
        let w = p + 1;
        let mut lut = vec![u32::MAX; w * w * w];
        for (i, n) in idx.iter().enumerate() {
            lut[(n[0] * w + n[1]) * w + n[2]] = i as u32;
        }
        let find = |a: usize, b: usize, c: usize| -> u32 {
            if a + b + c > p {
                u32::MAX
            } else {
                lut[(a * w + b) * w + c]
            }
        };
        let f = |k: usize| (1..=k).map(|x| x as f64).product::<f64>();
        let fact = idx.iter().map(|n| f(n[0]) * f(n[1]) * f(n[2])).collect();
        let zero = nc as u32;
        let mut rm1 = vec![[zero; 3]; nc];
        let mut rm2 = vec![[zero; 3]; nc];
        let mut rc1 = vec![0.0; nc];
        let mut rc2 = vec![0.0; nc];
        let mut mpar = vec![0u32; nc];
        let mut mdir = vec![0u8; nc];
        let mut minv = vec![0.0; nc];
        for (i, n) in idx.iter().enumerate().skip(1) {
            let d = (n[0] + n[1] + n[2]) as f64;
            rc1[i] = (2.0 * d - 1.0) / d;
            rc2[i] = (d - 1.0) / d;
            for c in 0..3 {
                let mut m = *n;
                if m[c] >= 1 {
                    m[c] -= 1;
                    rm1[i][c] = find(m[0], m[1], m[2]);
                }
                let mut m = *n;
                if m[c] >= 2 {
                    m[c] -= 2;
                    rm2[i][c] = find(m[0], m[1], m[2]);
                }
            }
            let c = (0..3).find(|&c| n[c] > 0).unwrap();
            let mut m = *n;
            m[c] -= 1;
            mpar[i] = find(m[0], m[1], m[2]);
            mdir[i] = c as u8;
            minv[i] = 1.0 / n[c] as f64;
        }
        let mut m2l_start = Vec::with_capacity(nc + 1);
        let mut m2l = Vec::new();
        for m in &idx {
            m2l_start.push(m2l.len() as u32);
            let dm = m[0] + m[1] + m[2];
            for (ki, k) in idx.iter().enumerate() {
                if k[0] + k[1] + k[2] + dm > p {
                    break;
                }
                m2l.push((ki as u32, find(m[0] + k[0], m[1] + k[1], m[2] + k[2])));
            }
        }
        m2l_start.push(m2l.len() as u32);
        let mut shift = Vec::new();
        for (ki, k) in idx.iter().enumerate() {
            for (ji, j) in idx.iter().enumerate() {
                if j[0] <= k[0] && j[1] <= k[1] && j[2] <= k[2] {
                    shift.push((
                        ki as u32,
                        ji as u32,
                        find(k[0] - j[0], k[1] - j[1], k[2] - j[2]),
                    ));
                }
            }
        }
        let up1 = idx[..nc1]
            .iter()
            .map(|n| {
                [
                    find(n[0] + 1, n[1], n[2]),
                    find(n[0], n[1] + 1, n[2]),
                    find(n[0], n[1], n[2] + 1),
                ]
            })
            .collect();
        Basis {
            nc,
            nc1,
            fact,
            rm1,
            rm2,
            rc1,
            rc2,
            mpar,
            mdir,
            minv,
            m2l_start,
            m2l,
            shift,
            up1,
        }
    }

    /// `out[n] = v^n / n!` for every multi-index (`out.len() ≥ nc`).
    #[inline]
    pub fn monomials(&self, v: Vec3, out: &mut [f64]) {
        out[0] = 1.0;
        let v = [v.x, v.y, v.z];
        for i in 1..self.nc {
            out[i] = out[self.mpar[i] as usize] * v[self.mdir[i] as usize] * self.minv[i];
        }
    }

    /// `out[n] = ∂^n K(r)` for `K = (|r|² + δ²)^{−1/2}` (`out.len() ≥ nc + 1`; the last slot is 0).
    #[inline]
    pub fn derivatives(&self, r: Vec3, d2: f64, out: &mut [f64]) {
        let nc = self.nc;
        let inv = 1.0 / (r.norm_squared() + d2);
        out[nc] = 0.0;
        out[0] = inv.sqrt();
        let (rx, ry, rz) = (r.x, r.y, r.z);
        for i in 1..nc {
            let a = self.rm1[i];
            let b = self.rm2[i];
            let s1 = rx * out[a[0] as usize] + ry * out[a[1] as usize] + rz * out[a[2] as usize];
            let s2 = out[b[0] as usize] + out[b[1] as usize] + out[b[2] as usize];
            out[i] = -(self.rc1[i] * s1 + self.rc2[i] * s2) * inv;
        }
        for (o, f) in out[1..nc].iter_mut().zip(&self.fact[1..]) {
            *o *= f;
        }
    }

    /// `l += M2L(d, m)` (three charge components interleaved).
    #[inline]
    fn m2l(&self, d: &[f64], m: &[f64], l: &mut [f64]) {
        for mi in 0..self.nc {
            let (s, e) = (self.m2l_start[mi] as usize, self.m2l_start[mi + 1] as usize);
            let (mut a0, mut a1, mut a2) = (0.0, 0.0, 0.0);
            for &(k, mk) in &self.m2l[s..e] {
                let dv = d[mk as usize];
                let k = 3 * k as usize;
                a0 += dv * m[k];
                a1 += dv * m[k + 1];
                a2 += dv * m[k + 2];
            }
            l[3 * mi] += a0;
            l[3 * mi + 1] += a1;
            l[3 * mi + 2] += a2;
        }
    }

    /// Shift moments from a child centre to its parent: `t = c_parent − c_child`.
    fn m2m(&self, t: Vec3, child: &[f64], parent: &mut [f64], mono: &mut [f64]) {
        self.monomials(t, mono);
        for &(k, j, kj) in &self.shift {
            let w = mono[kj as usize];
            let (k, j) = (3 * k as usize, 3 * j as usize);
            parent[k] += w * child[j];
            parent[k + 1] += w * child[j + 1];
            parent[k + 2] += w * child[j + 2];
        }
    }

    /// Shift a local expansion from a parent centre to a child: `s = c_child − c_parent`.
    fn l2l(&self, s: Vec3, parent: &[f64], child: &mut [f64], mono: &mut [f64]) {
        self.monomials(s, mono);
        for &(m, j, mj) in &self.shift {
            let w = mono[mj as usize];
            let (m, j) = (3 * m as usize, 3 * j as usize);
            child[j] += w * parent[m];
            child[j + 1] += w * parent[m + 1];
            child[j + 2] += w * parent[m + 2];
        }
    }
}

/// A node of the tree: elements `lo..hi`, children `child, child + 1` (0 for a leaf).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub lo: usize,
    pub hi: usize,
    pub child: usize,
    pub center: Vec3,
    pub radius: f64,
    /// Largest element length (for range searches).
    pub hmax: f64,
}

impl Node {
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.child == 0
    }
}

/// `bound(k, f)`: calls `f` with points whose convex hull contains element `k`.
pub(crate) type Bound<'a> = dyn Fn(usize, &mut dyn FnMut(Vec3)) + Sync + 'a;

/// A binary tree over element index ranges, nodes in breadth-first order.
pub(crate) struct Tree {
    pub nodes: Vec<Node>,
    /// `levels[d]`: the node index range of depth `d`.
    pub levels: Vec<std::ops::Range<usize>>,
}

impl Tree {
    /// Build over `n` elements; `bound(k, f)` calls `f` with points whose convex hull contains
    /// everything of element `k`; `hlen(k)` its length.
    pub fn build(
        n: usize,
        leaf: usize,
        bound: &Bound,
        hlen: &(dyn Fn(usize) -> f64 + Sync),
    ) -> Tree {
        let leaf = leaf.max(1);
        let mut ranges: Vec<(usize, usize, usize)> = vec![(0, n, 0)];
        let mut child = vec![0usize];
        let mut levels = Vec::with_capacity(32);
        levels.push(0..1);
        let mut i = 0;
        while i < ranges.len() {
            let (lo, hi, d) = ranges[i];
            if hi - lo > leaf {
                let mid = (lo + hi) / 2;
                child[i] = ranges.len();
                if levels.len() == d + 1 {
                    levels.push(ranges.len()..ranges.len());
                }
                ranges.push((lo, mid, d + 1));
                ranges.push((mid, hi, d + 1));
                child.push(0);
                child.push(0);
                levels[d + 1].end = ranges.len();
            }
            i += 1;
        }
        let nodes = ranges
            .par_iter()
            .zip(child.par_iter())
            .map(|(&(lo, hi, _), &child)| {
                let mut bmin = Vec3::repeat(f64::INFINITY);
                let mut bmax = Vec3::repeat(f64::NEG_INFINITY);
                let mut hmax = 0.0f64;
                for k in lo..hi {
                    bound(k, &mut |p| {
                        bmin = bmin.inf(&p);
                        bmax = bmax.sup(&p);
                    });
                    hmax = hmax.max(hlen(k));
                }
                let center = (bmin + bmax) * 0.5;
                let mut r2 = 0.0f64;
                for k in lo..hi {
                    bound(k, &mut |p| r2 = r2.max((p - center).norm_squared()));
                }
                Node {
                    lo,
                    hi,
                    child,
                    center,
                    radius: r2.sqrt(),
                    hmax,
                }
            })
            .collect();
        Tree { nodes, levels }
    }
}

/// Point sources: element `k` owns `pts[off[k]..off[k+1]]` with vector charges `q`.
pub(crate) struct Points<'a> {
    pub pts: &'a [Vec3],
    pub q: &'a [Vec3],
    pub off: &'a [usize],
}

/// What the evaluation returns per target point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Output {
    /// `Φ` (3 values).
    Potential,
    /// `∇ × Φ` (3 values).
    Curl,
    /// `Φ` then `∂_iΦ_c` at `3 + 3i + c` (12 values).
    Full,
}

impl Output {
    pub fn stride(self) -> usize {
        match self {
            Output::Potential | Output::Curl => 3,
            Output::Full => 12,
        }
    }
}

/// A target leaf and the source leaves it must sum exactly.
pub(crate) struct NearList {
    /// Target leaf node.
    pub target: usize,
    /// Source element ranges (sorted, merged), to be summed exactly.
    pub ranges: Vec<std::ops::Range<usize>>,
}

/// The far-field sum: targets of element `k` are `tpts[toff[k]..toff[k+1]]`; returns the far
/// values (`out.stride()` per target point) and the near lists of every target leaf.
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate(
    tt: &Tree,
    st: &Tree,
    src: &Points,
    tpts: &[Vec3],
    toff: &[usize],
    d2: f64,
    prm: &TreeParams,
    output: Output,
    extra: &(dyn Fn(&Node, &Node) -> bool + Sync),
) -> (Vec<f64>, Vec<NearList>) {
    let basis = Basis::new(prm.order);
    let moments = upward(st, src, &basis);
    let stride = output.stride();
    let mut out = vec![0.0; tpts.len() * stride];
    let ctx = Ctx {
        tt,
        st,
        basis: &basis,
        moments: &moments,
        tpts,
        toff,
        d2,
        theta: prm.theta,
        output,
        extra,
    };
    let near = ctx.down(0, None, vec![0], &mut out);
    (out, near)
}

/// Multipole moments of every source node (`nc · 3` per node).
fn upward(st: &Tree, src: &Points, b: &Basis) -> Vec<f64> {
    let w = b.nc * 3;
    let mut mom = vec![0.0; st.nodes.len() * w];
    for lev in st.levels.iter().rev() {
        let (head, tail) = mom.split_at_mut(lev.end * w);
        let this = &mut head[lev.start * w..];
        let base = lev.end;
        this.par_chunks_mut(w).enumerate().for_each(|(o, m)| {
            let node = &st.nodes[lev.start + o];
            let mut mono = vec![0.0; b.nc];
            if node.is_leaf() {
                for p in src.off[node.lo]..src.off[node.hi] {
                    b.monomials(node.center - src.pts[p], &mut mono);
                    let q = src.q[p];
                    for (i, &v) in mono.iter().enumerate() {
                        m[3 * i] += q.x * v;
                        m[3 * i + 1] += q.y * v;
                        m[3 * i + 2] += q.z * v;
                    }
                }
            } else {
                for c in [node.child, node.child + 1] {
                    let cm = &tail[(c - base) * w..(c - base + 1) * w];
                    b.m2m(node.center - st.nodes[c].center, cm, m, &mut mono);
                }
            }
        });
    }
    mom
}

struct Ctx<'a> {
    tt: &'a Tree,
    st: &'a Tree,
    basis: &'a Basis,
    moments: &'a [f64],
    tpts: &'a [Vec3],
    toff: &'a [usize],
    d2: f64,
    theta: f64,
    output: Output,
    extra: &'a (dyn Fn(&Node, &Node) -> bool + Sync),
}

impl Ctx<'_> {
    /// Target node `t` with the parent's local expansion, the unresolved source nodes `cands`,
    /// and the output slice of its target points.
    fn down(
        &self,
        t: usize,
        parent: Option<(&[f64], Vec3)>,
        cands: Vec<usize>,
        out: &mut [f64],
    ) -> Vec<NearList> {
        let b = self.basis;
        let w = 3 * b.nc;
        let tn = &self.tt.nodes[t];
        let mut mono = vec![0.0; b.nc + 1];
        let mut local: Option<Vec<f64>> = parent.map(|(pl, pc)| {
            let mut l = vec![0.0; w];
            b.l2l(tn.center - pc, pl, &mut l, &mut mono);
            l
        });
        let mut work = cands;
        let mut pass = Vec::new();
        let mut near = Vec::new();
        while let Some(s) = work.pop() {
            let sn = &self.st.nodes[s];
            let r = tn.center - sn.center;
            let far = self.theta * r.norm() > tn.radius + sn.radius && (self.extra)(tn, sn);
            if far {
                let l = local.get_or_insert_with(|| vec![0.0; w]);
                b.derivatives(r, self.d2, &mut mono);
                b.m2l(&mono, &self.moments[s * w..(s + 1) * w], l);
            } else if tn.is_leaf() && sn.is_leaf() {
                near.push(s);
            } else if !sn.is_leaf() && (tn.is_leaf() || sn.radius > tn.radius) {
                work.push(sn.child + 1);
                work.push(sn.child);
            } else {
                pass.push(s);
            }
        }
        if tn.is_leaf() {
            if let Some(l) = &local {
                self.l2p(tn, l, out);
            }
            let mut r: Vec<std::ops::Range<usize>> = near
                .iter()
                .map(|&s| self.st.nodes[s].lo..self.st.nodes[s].hi)
                .collect();
            r.sort_by_key(|r| r.start);
            let mut ranges: Vec<std::ops::Range<usize>> = Vec::with_capacity(r.len());
            for x in r {
                match ranges.last_mut() {
                    Some(l) if l.end == x.start => l.end = x.end,
                    _ => ranges.push(x),
                }
            }
            return vec![NearList { target: t, ranges }];
        }
        let (c0, c1) = (tn.child, tn.child + 1);
        let stride = self.output.stride();
        let split = (self.toff[self.tt.nodes[c0].hi] - self.toff[tn.lo]) * stride;
        let (o0, o1) = out.split_at_mut(split);
        let pl = local.as_deref().map(|l| (l, tn.center));
        let big = self.toff[tn.hi] - self.toff[tn.lo] > 2048;
        let (mut a, bnear) = if big {
            let p2 = pass.clone();
            rayon::join(|| self.down(c0, pl, p2, o0), || self.down(c1, pl, pass, o1))
        } else {
            (
                self.down(c0, pl, pass.clone(), o0),
                self.down(c1, pl, pass, o1),
            )
        };
        a.extend(bnear);
        a
    }

    fn l2p(&self, tn: &Node, l: &[f64], out: &mut [f64]) {
        let b = self.basis;
        let stride = self.output.stride();
        let base = self.toff[tn.lo];
        let mut mono = vec![0.0; b.nc];
        // derived local coefficients: curl or gradient, degree ≤ p − 1
        let nc1 = b.nc1;
        let mut g = Vec::new();
        match self.output {
            Output::Curl => {
                g.resize(3 * nc1, 0.0);
                for n in 0..nc1 {
                    let [ix, iy, iz] = b.up1[n].map(|i| 3 * i as usize);
                    g[3 * n] = l[iy + 2] - l[iz + 1];
                    g[3 * n + 1] = l[iz] - l[ix + 2];
                    g[3 * n + 2] = l[ix + 1] - l[iy];
                }
            }
            Output::Full => {
                g.resize(9 * nc1, 0.0);
                for n in 0..nc1 {
                    for (i, &u) in b.up1[n].iter().enumerate() {
                        for c in 0..3 {
                            g[9 * n + 3 * i + c] = l[3 * u as usize + c];
                        }
                    }
                }
            }
            Output::Potential => {}
        }
        for p in self.toff[tn.lo]..self.toff[tn.hi] {
            b.monomials(self.tpts[p] - tn.center, &mut mono);
            let o = &mut out[(p - base) * stride..(p - base + 1) * stride];
            match self.output {
                Output::Curl => {
                    let (mut a0, mut a1, mut a2) = (0.0, 0.0, 0.0);
                    for n in 0..nc1 {
                        let v = mono[n];
                        a0 += g[3 * n] * v;
                        a1 += g[3 * n + 1] * v;
                        a2 += g[3 * n + 2] * v;
                    }
                    o[0] += a0;
                    o[1] += a1;
                    o[2] += a2;
                }
                Output::Potential | Output::Full => {
                    let (mut a0, mut a1, mut a2) = (0.0, 0.0, 0.0);
                    for n in 0..b.nc {
                        let v = mono[n];
                        a0 += l[3 * n] * v;
                        a1 += l[3 * n + 1] * v;
                        a2 += l[3 * n + 2] * v;
                    }
                    o[0] += a0;
                    o[1] += a1;
                    o[2] += a2;
                    if self.output == Output::Full {
                        let mut acc = [0.0; 9];
                        for n in 0..nc1 {
                            let v = mono[n];
                            for (a, gv) in acc.iter_mut().zip(&g[9 * n..9 * n + 9]) {
                                *a += gv * v;
                            }
                        }
                        for i in 0..9 {
                            o[3 + i] += acc[i];
                        }
                    }
                }
            }
        }
    }
}

/// Pairs `(i, j)`, `i < j`, of elements of one tree with `keep(i, j)`, among those whose nodes
/// are closer than `reach(node_a, node_b)` (ball gap); sorted.
pub(crate) fn pairs_within(
    t: &Tree,
    reach: &(dyn Fn(&Node, &Node) -> f64 + Sync),
    keep: &(dyn Fn(usize, usize) -> bool + Sync),
) -> Vec<(usize, usize)> {
    // leaf pairs (a ≤ b) whose balls are within reach, target-centric per leaf
    let leaves: Vec<usize> = (0..t.nodes.len())
        .filter(|&i| t.nodes[i].is_leaf())
        .collect();
    let per: Vec<Vec<(usize, usize)>> = leaves
        .par_iter()
        .map(|&a| {
            let na = &t.nodes[a];
            let mut out = Vec::new();
            let mut stack = vec![0usize];
            while let Some(s) = stack.pop() {
                let ns = &t.nodes[s];
                if ns.hi <= na.lo {
                    continue; // only sources at or after the target leaf
                }
                let gap = (na.center - ns.center).norm() - na.radius - ns.radius;
                if gap > reach(na, ns) {
                    continue;
                }
                if !ns.is_leaf() {
                    stack.push(ns.child + 1);
                    stack.push(ns.child);
                    continue;
                }
                for i in na.lo..na.hi {
                    for j in ns.lo.max(i + 1)..ns.hi {
                        if keep(i, j) {
                            out.push((i, j));
                        }
                    }
                }
            }
            out.sort_unstable();
            out
        })
        .collect();
    let mut all: Vec<(usize, usize)> = per.into_iter().flatten().collect();
    all.sort_unstable();
    all
}

/// Cyclic index gap between element ranges `a` and `b` of a closed loop of `n` elements
/// (0 when they overlap): the smallest `|i − j|` mod n over `i ∈ a, j ∈ b`.
pub(crate) fn cyclic_gap(a: &Node, b: &Node, n: usize) -> usize {
    if a.lo < b.hi && b.lo < a.hi {
        return 0;
    }
    let (f, s) = if a.hi <= b.lo { (a, b) } else { (b, a) };
    // f before s: forward gap s.lo − (f.hi − 1), backward (wrapping) f.lo + n − (s.hi − 1)
    (s.lo + 1 - f.hi).min(f.lo + n + 1 - s.hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_the_kernel_taylor_series() {
        for &d2 in &[0.0, 0.3] {
            let b = Basis::new(8);
            let r = Vec3::new(0.7, -1.1, 0.4);
            let mut d = vec![0.0; b.nc + 1];
            b.derivatives(r, d2, &mut d);
            let w = Vec3::new(0.05, 0.03, -0.04);
            let mut mono = vec![0.0; b.nc];
            b.monomials(w, &mut mono);
            let s: f64 = (0..b.nc).map(|i| d[i] * mono[i]).sum();
            let ex = 1.0 / ((r + w).norm_squared() + d2).sqrt();
            assert!((s - ex).abs() < 1e-11 * ex, "{s} vs {ex}");
        }
    }

    #[test]
    fn exact_near_work_per_target_is_bounded_as_n_grows() {
        // scaling shape: the exact (near) pairs per target stay O(1), so the tree is O(N)
        // apart from the O(log N) expansions, while direct summation is O(N) per target
        let per_target = |n: usize| {
            let pts: Vec<Vec3> = (0..n)
                .map(|i| {
                    let t = i as f64 / n as f64 * std::f64::consts::TAU;
                    let r = 0.5 * (1.0 + 0.2 * (5.0 * t).cos());
                    Vec3::new(r * t.cos(), r * t.sin(), 0.12 * (3.0 * t).sin())
                })
                .collect();
            let q = vec![Vec3::new(1.0, 0.0, 0.0); n];
            let off: Vec<usize> = (0..=n).collect();
            let bound = |k: usize, f: &mut dyn FnMut(Vec3)| f(pts[k]);
            let h = |_: usize| 0.0;
            let prm =
                TreeParams::for_tolerance(1e-6, crate::magnetics::summation::SumKind::Consistent);
            let tree = Tree::build(n, prm.leaf, &bound, &h);
            let src = Points {
                pts: &pts,
                q: &q,
                off: &off,
            };
            let (_, near) = evaluate(
                &tree,
                &tree,
                &src,
                &pts,
                &off,
                0.0,
                &prm,
                Output::Potential,
                &|_, _| true,
            );
            let pairs: usize = near
                .iter()
                .map(|nl| {
                    let tn = &tree.nodes[nl.target];
                    (tn.hi - tn.lo) * nl.ranges.iter().map(|r| r.len()).sum::<usize>()
                })
                .sum();
            pairs as f64 / n as f64
        };
        let (a, b) = (per_target(4096), per_target(65536));
        eprintln!("exact pairs per target: {a:.0} at 4096, {b:.0} at 65536");
        assert!(b < 1.5 * a && b < 2000.0, "{a} {b}");
    }

    #[test]
    fn tree_matches_direct_sum_on_random_points() {
        // pseudo-random points on a wiggly 3-D curve, vector charges
        let n = 3000;
        let pts: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                Vec3::new(t.cos(), t.sin() * 0.8, 0.3 * (3.0 * t).sin())
            })
            .collect();
        let q: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new((i as f64).sin(), (i as f64 * 0.7).cos(), 0.3))
            .collect();
        let off: Vec<usize> = (0..=n).collect();
        let bound = |k: usize, f: &mut dyn FnMut(Vec3)| f(pts[k]);
        let h = |_: usize| 0.0;
        let tree = Tree::build(n, 16, &bound, &h);
        let src = Points {
            pts: &pts,
            q: &q,
            off: &off,
        };
        let d2 = 1e-4;
        for p in [4usize, 8, 12] {
            let prm = TreeParams {
                order: p,
                theta: 0.5,
                leaf: 16,
            };
            let (far, near) = evaluate(
                &tree,
                &tree,
                &src,
                &pts,
                &off,
                d2,
                &prm,
                Output::Full,
                &|_, _| true,
            );
            let mut err = 0.0;
            let mut nrm = 0.0;
            for nl in &near {
                let tn = &tree.nodes[nl.target];
                for i in tn.lo..tn.hi {
                    let mut v = [0.0; 12];
                    for r in &nl.ranges {
                        for j in r.clone() {
                            let d = pts[i] - pts[j];
                            let k = 1.0 / (d.norm_squared() + d2).sqrt();
                            for c in 0..3 {
                                v[c] += q[j][c] * k;
                                for a in 0..3 {
                                    v[3 + 3 * a + c] -= q[j][c] * k * k * k * d[a];
                                }
                            }
                        }
                    }
                    let mut ex = [0.0; 12];
                    for j in 0..n {
                        let d = pts[i] - pts[j];
                        let k = 1.0 / (d.norm_squared() + d2).sqrt();
                        for c in 0..3 {
                            ex[c] += q[j][c] * k;
                            for a in 0..3 {
                                ex[3 + 3 * a + c] -= q[j][c] * k * k * k * d[a];
                            }
                        }
                    }
                    for c in 0..12 {
                        let e = v[c] + far[12 * i + c] - ex[c];
                        err += e * e;
                        nrm += ex[c] * ex[c];
                    }
                }
            }
            let rel = (err / nrm).sqrt();
            eprintln!("p {p}: rms rel {rel:.2e}");
            // θ = 0.5 (measured 1.4e-2, 4.6e-4, 2.1e-5)
            let bound = match p {
                4 => 5e-2,
                8 => 2e-3,
                _ => 1e-4,
            };
            assert!(rel < bound, "p {p}: {rel}");
        }
    }
}
