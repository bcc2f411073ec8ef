//! Energy-consistent self-force: the exact gradient of a discrete self-inductance.
//!
//! The polygon's inductance with a regularised Neumann kernel (PHYSICS.md §1, seed §3.4.6):
//!
//! `L_h = μ0/4π Σ_i Σ_j ê_i·ê_j ∫_i ∫_j ds ds' / √(|r − r'|² + δ²)`,  `δ = a e^{−1/4}`,
//!
//! over the straight segments `i, j`. For a ring of radius `R ≫ δ` the kernel gives
//! `μ0 R (ln(8R/δ) − 2) = μ0 R (ln(8R/a) − 7/4)`, the inductance of a wire of radius `a` with
//! uniform current, and a straight segment of length `h ≫ δ` gets `μ0/4π · 2h (ln(2h/a) − 3/4)`,
//! its partial self-inductance: the regularisation is tied to the wire radius at every node
//! spacing. The self-force is `F_k = (I²/2) ∂L_h/∂x_k` (constant current, and persistent current
//! with `I = Φ/L_h`), so `½ L_h I²` and the force's work balance exactly: the energy error of a
//! run is the integrator's alone.
//!
//! Quadrature, a fixed smooth function of the nodes (no switching, so `L_h` stays C²):
//! - `i = j`: closed form `2 [h asinh(h/δ) − √(h²+δ²) + δ]`;
//! - near pairs: the inner integral in closed form (the regularised potential of a segment,
//!   `ln((R1+R2+h)/(R1+R2−h))`, `R_k = √(|p − x_k|² + δ²)`), the outer by Gauss-Legendre,
//!   graded towards the shared node of adjacent segments, averaged over both orders;
//! - far pairs: the midpoint rule, `e_i·e_j / √(|m_i − m_j|² + δ²)`;
//! - between them a quintic blend in `ρ = |m_i − m_j| / h̄` from 4 to 6 mean segment lengths.

use super::fmm::{evaluate, pairs_within, Node, Output, Points, Tree, TreeParams};
use super::kernel::{gauss_legendre_01, simd_level, SimdLevel};
use super::summation::{SumKind, Summation};
use crate::{Vec3, MU0};
use rayon::prelude::*;

/// Blend start and end, in mean segment lengths between midpoints.
const RHO0: f64 = 4.0;
const RHO1: f64 = 6.0;

/// The regularisation length `δ = a e^{−1/4}` (m) for a wire of radius `a` (m).
pub fn regularisation_length(wire_radius_m: f64) -> f64 {
    wire_radius_m * (-0.25f64).exp()
}

/// Quadrature rules on `[0, 1]`.
struct Rules {
    /// Plain Gauss-Legendre (points, weights).
    plain: Vec<(f64, f64)>,
    /// Graded towards `t = 0`: `t = u³`, weight `3u² w`.
    to0: Vec<(f64, f64)>,
    /// Graded towards `t = 1`.
    to1: Vec<(f64, f64)>,
}

impl Rules {
    fn new() -> Self {
        let (x, w) = gauss_legendre_01(4);
        let plain = x.iter().cloned().zip(w.iter().cloned()).collect();
        let (x, w) = gauss_legendre_01(8);
        let to0: Vec<(f64, f64)> = x
            .iter()
            .zip(&w)
            .map(|(&u, &w)| (u * u * u, 3.0 * u * u * w))
            .collect();
        let to1 = to0.iter().map(|&(t, w)| (1.0 - t, w)).collect();
        Rules { plain, to0, to1 }
    }
}

#[derive(Clone, Copy)]
struct Seg {
    a: Vec3,
    b: Vec3,
    e: Vec3,
    u: Vec3,
    h: f64,
    m: Vec3,
}

/// The regularised potential `F = ∫_0^h ds / √(|p − a − s û|² + δ²) = ln((S+h)/(S−h))`,
/// `S = R1 + R2`, and its gradients with respect to `p`, `a`, `b`.
#[inline]
fn potential(p: Vec3, s: &Seg, d2: f64) -> (f64, Vec3, Vec3, Vec3) {
    let r1 = p - s.a;
    let r2 = p - s.b;
    let n1 = (r1.norm_squared() + d2).sqrt();
    let n2 = (r2.norm_squared() + d2).sqrt();
    let sum = n1 + n2;
    let (sp, sm) = (sum + s.h, sum - s.h);
    let f = (sp / sm).ln();
    let den = sp * sm;
    let fs = -2.0 * s.h / den;
    let fh = 2.0 * sum / den;
    let g1 = r1 * (fs / n1);
    let g2 = r2 * (fs / n2);
    (f, g1 + g2, -g1 - s.u * fh, -g2 + s.u * fh)
}

/// `Q̃ = Σ w F(x_t + τ e_t; source)` with the gradient with respect to the target's nodes
/// (`target_grad`) or the source's nodes.
#[inline]
fn outer(target: &Seg, source: &Seg, rule: &[(f64, f64)], d2: f64) -> (f64, [Vec3; 4]) {
    let mut q = 0.0;
    let mut g = [Vec3::zeros(); 4];
    for &(t, w) in rule {
        let p = target.a + target.e * t;
        let (f, gp, ga, gb) = potential(p, source, d2);
        q += w * f;
        g[0] += gp * (w * (1.0 - t));
        g[1] += gp * (w * t);
        g[2] += ga * w;
        g[3] += gb * w;
    }
    (q, g)
}

/// The near-pair value `P_acc = ½ (e_i·û_j Q̃_ij + e_j·û_i Q̃_ji)` (symmetric in `i, j`) and its
/// gradient with respect to `x_i, x_{i+1}, x_j, x_{j+1}`; `adj`: +1 if `j = i + 1`, −1 if
/// `j = i − 1`, 0 otherwise.
fn near_pair(si: &Seg, sj: &Seg, adj: i32, rules: &Rules, d2: f64) -> (f64, [Vec3; 4]) {
    let (ri, rj) = match adj {
        1 => (&rules.to1, &rules.to0),
        -1 => (&rules.to0, &rules.to1),
        _ => (&rules.plain, &rules.plain),
    };
    let (qij, gij) = outer(si, sj, ri, d2);
    let (qji, gji) = outer(sj, si, rj, d2);
    let a1 = si.e.dot(&sj.u);
    let a2 = sj.e.dot(&si.u);
    let da1 = (si.e - sj.u * a1) / sj.h;
    let da2 = (sj.e - si.u * a2) / si.h;
    let p = 0.5 * (a1 * qij + a2 * qji);
    // through the target points, the sources and the prefactors
    let g = [
        (gij[0] * a1 - sj.u * qij + gji[2] * a2 - da2 * qji) * 0.5,
        (gij[1] * a1 + sj.u * qij + gji[3] * a2 + da2 * qji) * 0.5,
        (gij[2] * a1 - da1 * qij + gji[0] * a2 - si.u * qji) * 0.5,
        (gij[3] * a1 + da1 * qij + gji[1] * a2 + si.u * qji) * 0.5,
    ];
    (p, g)
}

/// The midpoint-rule value `e_i·e_j k` of a pair and its gradient (nodes as in [`near_pair`]).
fn mid_pair(si: &Seg, sj: &Seg, d2: f64) -> (f64, [Vec3; 4]) {
    let d = si.m - sj.m;
    let k = 1.0 / (d.norm_squared() + d2).sqrt();
    let a = si.e.dot(&sj.e);
    // d/dm_i k = −k³ d, dm/dx = ½
    let gk = d * (-0.5 * a * k * k * k);
    (
        a * k,
        [gk - sj.e * k, gk + sj.e * k, -gk - si.e * k, -gk + si.e * k],
    )
}

/// The correction `β (P_acc − P_mid)` of a near pair and its gradient (nodes as in
/// [`near_pair`]); `β(ρ)`, `ρ = |m_i − m_j| / h̄`, is 1 below `ρ0`, 0 above `ρ1`, and
/// `s³(10 − 15s + 6s²)`, `s = (ρ1 − ρ)/(ρ1 − ρ0)`, between.
fn pair_correction(si: &Seg, sj: &Seg, adj: i32, rules: &Rules, d2: f64) -> (f64, [Vec3; 4]) {
    let (pa, ga) = near_pair(si, sj, adj, rules, d2);
    let (pm, gm) = mid_pair(si, sj, d2);
    let diff = pa - pm;
    let mut g = [Vec3::zeros(); 4];
    for c in 0..4 {
        g[c] = ga[c] - gm[c];
    }
    let hbar = 0.5 * (si.h + sj.h);
    let d = si.m - sj.m;
    let dist = d.norm();
    let rho = dist / hbar;
    if rho <= RHO0 {
        return (diff, g);
    }
    let s = (RHO1 - rho) / (RHO1 - RHO0);
    let beta = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let dbeta = -30.0 * s * s * (1.0 - s) * (1.0 - s) / (RHO1 - RHO0);
    // ρ = D/h̄: dρ/dx_{i+1} = (d/D)/(2h̄) − ρ û_i/(2h̄), dρ/dx_i = (d/D)/(2h̄) + ρ û_i/(2h̄)
    let dd = d / (2.0 * dist * hbar);
    let dhi = si.u * (rho / (2.0 * hbar));
    let dhj = sj.u * (rho / (2.0 * hbar));
    let drho = [dd + dhi, dd - dhi, -dd + dhj, -dd - dhj];
    for c in 0..4 {
        g[c] = g[c] * beta + drho[c] * (diff * dbeta);
    }
    (beta * diff, g)
}

/// Build the segments of a closed polygon.
fn segments(x: &[Vec3]) -> Vec<Seg> {
    let n = x.len();
    (0..n)
        .map(|i| {
            let a = x[i];
            let b = x[(i + 1) % n];
            let e = b - a;
            let h = e.norm();
            Seg {
                a,
                b,
                e,
                u: e / h,
                h,
                m: (a + b) * 0.5,
            }
        })
        .collect()
}

/// `2 [h asinh(h/δ) − √(h²+δ²) + δ]` and its derivative `2 asinh(h/δ)`.
fn self_term(h: f64, delta: f64) -> (f64, f64) {
    let as_ = (h / delta).asinh();
    (
        2.0 * (h * as_ - (h * h + delta * delta).sqrt() + delta),
        2.0 * as_,
    )
}

/// Midpoints and edge vectors in structure-of-arrays layout (the far-field loop vectorises).
struct Soa {
    m: [Vec<f64>; 3],
    e: [Vec<f64>; 3],
}

impl Soa {
    fn new(segs: &[Seg]) -> Self {
        let col = |f: &dyn Fn(&Seg) -> f64| segs.iter().map(f).collect::<Vec<f64>>();
        Soa {
            m: [col(&|s| s.m.x), col(&|s| s.m.y), col(&|s| s.m.z)],
            e: [col(&|s| s.e.x), col(&|s| s.e.y), col(&|s| s.e.z)],
        }
    }
}

const LANES: usize = 4;

/// Midpoint-rule sums over segments `range` for target `si`: `Σ e_i·e_j k`, `Σ e_i·e_j k³ d`,
/// `Σ e_j k`, `k = (|d|² + δ²)^{−1/2}`, `d = m_i − m_j`.
fn far_sums(si: &Seg, soa: &Soa, range: std::ops::Range<usize>, d2: f64) -> (f64, Vec3, Vec3) {
    // the same operations in every build (IEEE square root and divide): bit-identical results
    #[cfg(target_arch = "x86_64")]
    match simd_level() {
        // SAFETY: the CPU has the features (run-time check)
        SimdLevel::Avx512 => return unsafe { far_sums_avx512(si, soa, range, d2) },
        SimdLevel::Avx2 => return unsafe { far_sums_avx2(si, soa, range, d2) },
        SimdLevel::Baseline => {}
    }
    far_sums_impl(si, soa, range, d2)
}

/// [`far_sums_impl`] with explicit AVX-512: eight pairs per step (the square roots and divides
/// on zmm), their terms added to the four-lane accumulators half after half, with every
/// product and sum rounded as in the generic loop (no FMA): the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn far_sums_avx512(
    si: &Seg,
    soa: &Soa,
    range: std::ops::Range<usize>,
    d2: f64,
) -> (f64, Vec3, Vec3) {
    use std::arch::x86_64::*;
    let r = range;
    let len = r.len();
    let full8 = len - len % 8;
    if full8 == 0 {
        return far_sums_impl(si, soa, r, d2);
    }
    let base = r.start;
    let (mx, my, mz) = (soa.m[0].as_ptr(), soa.m[1].as_ptr(), soa.m[2].as_ptr());
    let (ex, ey, ez) = (soa.e[0].as_ptr(), soa.e[1].as_ptr(), soa.e[2].as_ptr());
    let (pix, piy, piz) = (
        _mm512_set1_pd(si.m.x),
        _mm512_set1_pd(si.m.y),
        _mm512_set1_pd(si.m.z),
    );
    let (eix, eiy, eiz) = (
        _mm512_set1_pd(si.e.x),
        _mm512_set1_pd(si.e.y),
        _mm512_set1_pd(si.e.z),
    );
    let vd2 = _mm512_set1_pd(d2);
    let one = _mm512_set1_pd(1.0);
    let mut acc = [_mm256_setzero_pd(); 7];
    let mut c = 0;
    while c < full8 {
        let o = base + c;
        let dx = _mm512_sub_pd(pix, _mm512_loadu_pd(mx.add(o)));
        let dy = _mm512_sub_pd(piy, _mm512_loadu_pd(my.add(o)));
        let dz = _mm512_sub_pd(piz, _mm512_loadu_pd(mz.add(o)));
        let r2 = _mm512_add_pd(
            _mm512_add_pd(
                _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                _mm512_mul_pd(dz, dz),
            ),
            vd2,
        );
        let k = _mm512_div_pd(one, _mm512_sqrt_pd(r2));
        let (fx, fy, fz) = (
            _mm512_loadu_pd(ex.add(o)),
            _mm512_loadu_pd(ey.add(o)),
            _mm512_loadu_pd(ez.add(o)),
        );
        let dot = _mm512_add_pd(
            _mm512_add_pd(_mm512_mul_pd(eix, fx), _mm512_mul_pd(eiy, fy)),
            _mm512_mul_pd(eiz, fz),
        );
        let ak = _mm512_mul_pd(dot, k);
        let ak3 = _mm512_mul_pd(_mm512_mul_pd(ak, k), k);
        let t = [
            ak,
            _mm512_mul_pd(ak3, dx),
            _mm512_mul_pd(ak3, dy),
            _mm512_mul_pd(ak3, dz),
            _mm512_mul_pd(fx, k),
            _mm512_mul_pd(fy, k),
            _mm512_mul_pd(fz, k),
        ];
        for (a, t) in acc.iter_mut().zip(t) {
            *a = _mm256_add_pd(*a, _mm512_castpd512_pd256(t));
            *a = _mm256_add_pd(*a, _mm512_extractf64x4_pd::<1>(t));
        }
        c += 8;
    }
    let mut lanes = [[0.0f64; LANES]; 7];
    for (l, a) in lanes.iter_mut().zip(acc) {
        _mm256_storeu_pd(l.as_mut_ptr(), a);
    }
    far_sums_tail(si, soa, base + full8..r.end, d2, lanes)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn far_sums_avx2(
    si: &Seg,
    soa: &Soa,
    range: std::ops::Range<usize>,
    d2: f64,
) -> (f64, Vec3, Vec3) {
    far_sums_impl(si, soa, range, d2)
}

#[inline(always)]
fn far_sums_impl(si: &Seg, soa: &Soa, range: std::ops::Range<usize>, d2: f64) -> (f64, Vec3, Vec3) {
    far_sums_tail(si, soa, range, d2, [[0.0f64; LANES]; 7])
}

/// The generic loop from given accumulators (the AVX-512 path hands over its remainder).
#[inline(always)]
fn far_sums_tail(
    si: &Seg,
    soa: &Soa,
    range: std::ops::Range<usize>,
    d2: f64,
    mut acc: [[f64; LANES]; 7],
) -> (f64, Vec3, Vec3) {
    let r = range;
    let (mx, my, mz) = (
        &soa.m[0][r.clone()],
        &soa.m[1][r.clone()],
        &soa.m[2][r.clone()],
    );
    let (ex, ey, ez) = (&soa.e[0][r.clone()], &soa.e[1][r.clone()], &soa.e[2][r]);
    let (pix, piy, piz) = (si.m.x, si.m.y, si.m.z);
    let (eix, eiy, eiz) = (si.e.x, si.e.y, si.e.z);
    let len = mx.len();
    let full = len - len % LANES;
    for c in (0..full).step_by(LANES) {
        let (cx, cy, cz) = (&mx[c..c + LANES], &my[c..c + LANES], &mz[c..c + LANES]);
        let (fx, fy, fz) = (&ex[c..c + LANES], &ey[c..c + LANES], &ez[c..c + LANES]);
        let mut dx = [0.0; LANES];
        let mut dy = [0.0; LANES];
        let mut dz = [0.0; LANES];
        let mut k = [0.0; LANES];
        for l in 0..LANES {
            dx[l] = pix - cx[l];
            dy[l] = piy - cy[l];
            dz[l] = piz - cz[l];
            k[l] = 1.0 / (dx[l] * dx[l] + dy[l] * dy[l] + dz[l] * dz[l] + d2).sqrt();
        }
        for l in 0..LANES {
            let ak = (eix * fx[l] + eiy * fy[l] + eiz * fz[l]) * k[l];
            let ak3 = ak * k[l] * k[l];
            acc[0][l] += ak;
            acc[1][l] += ak3 * dx[l];
            acc[2][l] += ak3 * dy[l];
            acc[3][l] += ak3 * dz[l];
            acc[4][l] += fx[l] * k[l];
            acc[5][l] += fy[l] * k[l];
            acc[6][l] += fz[l] * k[l];
        }
    }
    for j in full..len {
        let (dx, dy, dz) = (pix - mx[j], piy - my[j], piz - mz[j]);
        let k = 1.0 / (dx * dx + dy * dy + dz * dz + d2).sqrt();
        let ak = (eix * ex[j] + eiy * ey[j] + eiz * ez[j]) * k;
        let ak3 = ak * k * k;
        let t = [
            ak,
            ak3 * dx,
            ak3 * dy,
            ak3 * dz,
            ex[j] * k,
            ey[j] * k,
            ez[j] * k,
        ];
        for r in 0..7 {
            acc[r][0] += t[r];
        }
    }
    let s = |r: usize| acc[r].iter().sum::<f64>();
    (
        s(0),
        Vec3::new(s(1), s(2), s(3)),
        Vec3::new(s(4), s(5), s(6)),
    )
}

/// For segment `i`: the self term plus the midpoint rule over every other segment, and
/// `∂/∂x_i`, `∂/∂x_{i+1}` of the whole double sum (off-diagonal pairs twice), without `μ0/4π`.
fn segment_terms(i: usize, segs: &[Seg], soa: &Soa, delta: f64) -> (f64, Vec3, Vec3) {
    let n = segs.len();
    let d2 = delta * delta;
    let si = &segs[i];
    let (s1, a1, k1) = far_sums(si, soa, 0..i, d2);
    let (s2, a2, k2) = far_sums(si, soa, i + 1..n, d2);
    let (ps, dps) = self_term(si.h, delta);
    let gk = (a1 + a2) * -0.5;
    let ek = k1 + k2;
    (
        ps + s1 + s2,
        -si.u * dps + (gk - ek) * 2.0,
        si.u * dps + (gk + ek) * 2.0,
    )
}

/// A near pair `(i, j)`, its correction and the gradient (nodes as in [`near_pair`]).
type Near = (usize, usize, f64, [Vec3; 4]);

/// The near pairs `(i, j)`, `i < j`, with `|m_i − m_j| < ρ1 h̄`, and their corrections, in
/// the order `(i, j)` (found by the segment tree: O(N log N), the same pairs as a full scan).
fn near_corrections(segs: &[Seg], tree: &Tree, rules: &Rules, d2: f64) -> Vec<Near> {
    let n = segs.len();
    // ball gap ≤ midpoint distance; the margin keeps the pruning conservative under rounding
    let reach = |a: &Node, b: &Node| RHO1 * 0.5 * (a.hmax + b.hmax) * (1.0 + 1e-9);
    let keep = |i: usize, j: usize| {
        let (si, sj) = (&segs[i], &segs[j]);
        let hbar = 0.5 * (si.h + sj.h);
        (si.m - sj.m).norm_squared() < (RHO1 * hbar) * (RHO1 * hbar)
    };
    let pairs = pairs_within(tree, &reach, &keep);
    pairs
        .par_iter()
        .map(|&(i, j)| {
            let adj = if j == i + 1 {
                1
            } else if (j + 1) % n == i {
                -1
            } else {
                0
            };
            let (p, g) = pair_correction(&segs[i], &segs[j], adj, rules, d2);
            (i, j, p, g)
        })
        .collect()
}

/// The former O(N²) scan for the near pairs (the reference of [`near_corrections`]).
#[cfg(test)]
fn near_corrections_scan(segs: &[Seg], rules: &Rules, d2: f64) -> Vec<Near> {
    let n = segs.len();
    let per: Vec<Vec<Near>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let si = &segs[i];
            let mut out = Vec::new();
            for (j, sj) in segs.iter().enumerate().skip(i + 1) {
                let hbar = 0.5 * (si.h + sj.h);
                if (si.m - sj.m).norm_squared() >= (RHO1 * hbar) * (RHO1 * hbar) {
                    continue;
                }
                let adj = if j == i + 1 {
                    1
                } else if (j + 1) % n == i {
                    -1
                } else {
                    0
                };
                let (p, g) = pair_correction(si, sj, adj, rules, d2);
                out.push((i, j, p, g));
            }
            out
        })
        .collect();
    per.into_iter().flatten().collect()
}

/// The segment tree of a polygon: bounding points the segment ends, lengths `h`.
fn segment_tree(segs: &[Seg], leaf: usize) -> Tree {
    let bound = |k: usize, f: &mut dyn FnMut(Vec3)| {
        f(segs[k].a);
        f(segs[k].b);
    };
    let h = |k: usize| segs[k].h;
    Tree::build(segs.len(), leaf, &bound, &h)
}

/// The discrete self-inductance `L_h` (H) of the closed polygon `x` (m) for wire radius
/// `wire_radius_m`, and its gradient `∂L_h/∂x_k` (H/m). Direct summation (as
/// [`inductance_gradient_with`] with [`Summation::Direct`]).
pub fn inductance_gradient(x: &[Vec3], wire_radius_m: f64) -> (f64, Vec<Vec3>) {
    inductance_gradient_with(x, wire_radius_m, &Summation::Direct)
}

/// [`inductance_gradient`] with a choice of summation for the far (midpoint-rule) pairs: the
/// tree evaluates `Φ_i = Σ_{j≠i} e_j K(m_i − m_j)` and `∇Φ_i` to the tolerance; the near pairs'
/// corrections are exact in every case.
pub fn inductance_gradient_with(
    x: &[Vec3],
    wire_radius_m: f64,
    sum: &Summation,
) -> (f64, Vec<Vec3>) {
    let n = x.len();
    let delta = regularisation_length(wire_radius_m);
    let segs = segments(x);
    let rules = Rules::new();
    let soa = Soa::new(&segs);
    let prm = sum.resolve(SumKind::Consistent, n, n);
    let tree = segment_tree(&segs, prm.map_or(32, |p| p.leaf));
    let per: Vec<(f64, Vec3, Vec3)> = match prm {
        None => (0..n)
            .into_par_iter()
            .map(|i| segment_terms(i, &segs, &soa, delta))
            .collect(),
        Some(prm) => tree_terms(&segs, &soa, &tree, delta, &prm),
    };
    let near = near_corrections(&segs, &tree, &rules, delta * delta);
    let c = MU0 / (4.0 * std::f64::consts::PI);
    let mut grad = vec![Vec3::zeros(); n];
    let mut total = 0.0;
    // summed in order: bit-for-bit reproducible (resume)
    for (i, (s, g0, g1)) in per.iter().enumerate() {
        total += s;
        grad[i] += g0 * c;
        grad[(i + 1) % n] += g1 * c;
    }
    // each near pair twice in the double sum
    for (i, j, p, g) in &near {
        total += 2.0 * p;
        grad[*i] += g[0] * (2.0 * c);
        grad[(i + 1) % n] += g[1] * (2.0 * c);
        grad[*j] += g[2] * (2.0 * c);
        grad[(j + 1) % n] += g[3] * (2.0 * c);
    }
    (c * total, grad)
}

/// [`segment_terms`] for every segment with the midpoint rule's far pairs from the tree.
fn tree_terms(
    segs: &[Seg],
    soa: &Soa,
    tree: &Tree,
    delta: f64,
    prm: &TreeParams,
) -> Vec<(f64, Vec3, Vec3)> {
    let n = segs.len();
    let d2 = delta * delta;
    let mids: Vec<Vec3> = segs.iter().map(|s| s.m).collect();
    let q: Vec<Vec3> = segs.iter().map(|s| s.e).collect();
    let off: Vec<usize> = (0..=n).collect();
    let src = Points {
        pts: &mids,
        q: &q,
        off: &off,
    };
    let (far, near) = evaluate(
        tree,
        tree,
        &src,
        &mids,
        &off,
        d2,
        prm,
        Output::Full,
        &|_, _| true,
    );
    let per_leaf: Vec<Vec<(f64, Vec3, Vec3)>> = near
        .par_iter()
        .map(|nl| {
            let tn = &tree.nodes[nl.target];
            (tn.lo..tn.hi)
                .map(|i| {
                    let si = &segs[i];
                    let (mut s, mut a, mut k) = (0.0, Vec3::zeros(), Vec3::zeros());
                    for r in &nl.ranges {
                        // the segment itself is not a far pair
                        for rr in [
                            r.start..i.clamp(r.start, r.end),
                            (i + 1).clamp(r.start, r.end)..r.end,
                        ] {
                            if rr.start < rr.end {
                                let (s1, a1, k1) = far_sums(si, soa, rr, d2);
                                s += s1;
                                a += a1;
                                k += k1;
                            }
                        }
                    }
                    let f = &far[12 * i..12 * i + 12];
                    let phi = Vec3::new(f[0], f[1], f[2]);
                    // a_c = Σ e_i·e_j k³ d_c = −Σ_d e_i,d ∂_c Φ_d
                    let e = si.e;
                    let ga = Vec3::new(
                        -(e.x * f[3] + e.y * f[4] + e.z * f[5]),
                        -(e.x * f[6] + e.y * f[7] + e.z * f[8]),
                        -(e.x * f[9] + e.y * f[10] + e.z * f[11]),
                    );
                    s += e.dot(&phi);
                    a += ga;
                    k += phi;
                    let (ps, dps) = self_term(si.h, delta);
                    let gk = a * -0.5;
                    (
                        ps + s,
                        -si.u * dps + (gk - k) * 2.0,
                        si.u * dps + (gk + k) * 2.0,
                    )
                })
                .collect()
        })
        .collect();
    // the leaves' near lists are in element order
    per_leaf.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(r: f64, n: usize) -> Vec<Vec3> {
        crate::geometry::folds::circle(r, n).unwrap()
    }

    #[test]
    fn ring_inductance_and_hoop_force_match_the_closed_forms() {
        for ra in [50.0, 250.0, 5000.0] {
            for n in [64usize, 256, 1024] {
                let a = 0.5 / ra;
                let (l, g) = inductance_gradient(&ring(0.5, n), a);
                let ex = crate::magnetics::exact::ring_self_inductance(0.5, a);
                // the inscribed polygon's perimeter is short by π²/(6N²) relative
                let tol = 1e-3 + 2.0 * (std::f64::consts::PI / n as f64).powi(2);
                assert!((l / ex - 1.0).abs() < tol, "R/a {ra} N {n}: {l} vs {ex}");
                // radial force total (I = 1) = ½ dL/dR
                let fr: f64 = g
                    .iter()
                    .zip(ring(0.5, n))
                    .map(|(g, r)| 0.5 * g.dot(&r.normalize()))
                    .sum();
                let t = fr / (2.0 * std::f64::consts::PI);
                let tx = crate::magnetics::exact::ring_hoop_tension(0.5, a, 1.0);
                assert!((t / tx - 1.0).abs() < tol, "R/a {ra} N {n}: T {t} vs {tx}");
            }
        }
    }

    #[test]
    fn dispatched_far_sums_give_the_generic_bits() {
        let x = ring(0.5, 203);
        let segs = segments(&x);
        let soa = Soa::new(&segs);
        for (i, si) in segs.iter().enumerate().step_by(7) {
            for r in [0..203, 0..i, i + 1..203, 5..13, 3..4, 17..42, 0..0] {
                let a = far_sums(si, &soa, r.clone(), 1.5e-6);
                let b = far_sums_impl(si, &soa, r.clone(), 1.5e-6);
                let bits = |v: (f64, Vec3, Vec3)| {
                    [v.0, v.1.x, v.1.y, v.1.z, v.2.x, v.2.y, v.2.z].map(f64::to_bits)
                };
                assert_eq!(bits(a), bits(b), "{i} {r:?}");
            }
        }
    }

    #[test]
    fn tree_finds_the_near_pairs_of_the_full_scan() {
        // a wavy 3-D curve with uneven spacing and a tight fold
        let mut x: Vec<Vec3> = (0..700)
            .map(|i| {
                let t = std::f64::consts::TAU * (i as f64 + 0.3 * (i as f64 * 0.37).sin()) / 700.0;
                Vec3::new(t.cos(), 0.3 * t.sin(), 0.1 * (4.0 * t).sin())
            })
            .collect();
        x.iter_mut().for_each(|p| p.y *= 0.05);
        let segs = segments(&x);
        let rules = Rules::new();
        let d2 = 1e-6;
        let a = near_corrections_scan(&segs, &rules, d2);
        for leaf in [1usize, 7, 32] {
            let b = near_corrections(&segs, &segment_tree(&segs, leaf), &rules, d2);
            assert_eq!(a.len(), b.len());
            for (p, q) in a.iter().zip(&b) {
                assert_eq!((p.0, p.1, p.2.to_bits()), (q.0, q.1, q.2.to_bits()));
            }
        }
    }

    #[test]
    fn near_rule_matches_a_fine_quadrature() {
        // two segments of a 24-gon around a corner and two facing strands of a fold
        let d = 0.004f64;
        let d2 = d * d;
        let rules = Rules::new();
        let brute = |si: &Seg, sj: &Seg| {
            let m = 4000;
            let mut acc = 0.0;
            for p in 0..m {
                let t = (p as f64 + 0.5) / m as f64;
                let pt = si.a + si.e * t;
                acc += potential(pt, sj, d2).0 / m as f64;
            }
            acc * si.e.dot(&sj.u)
        };
        let x = ring(0.5, 24);
        let s = segments(&x);
        let (p, _) = near_pair(&s[0], &s[1], 1, &rules, d2);
        let b = brute(&s[0], &s[1]);
        assert!((p / b - 1.0).abs() < 1e-4, "adjacent {p} vs {b}");
        let up = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 0.0, 0.0)];
        let dn = [Vec3::new(0.1, 0.0, 0.006), Vec3::new(0.0, 0.0, 0.006)];
        let s = segments(&[up[0], up[1], dn[0], dn[1]]);
        let (p, _) = near_pair(&s[0], &s[2], 0, &rules, d2);
        let b = brute(&s[0], &s[2]);
        assert!((p / b - 1.0).abs() < 1e-3, "facing {p} vs {b}");
    }
}
