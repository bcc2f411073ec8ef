//! The Biot-Savart building block: the exact field of a straight current segment.
//!
//! For a segment from `A` to `B` carrying current `I` (A → B), the field at `P` is
//!
//! `B(P) = μ0 I / 4π · (|r1| + |r2|) (r1 × r2) / (|r1| |r2| (|r1| |r2| + r1·r2))`,
//! `r1 = A − P`, `r2 = B − P`,
//!
//! the closed form of `μ0 I/4π ∫ dl × (P − r)/|P − r|³` (two square roots and one divide).
//! On the segment's own line the field is zero; the kernel returns zero there (not NaN). Beside
//! a long segment (`r1·r2 < 0`) the equal form `(|r1|+|r2|)(|r1||r2| − r1·r2) (r1 × r2) /
//! (|r1||r2| |r1 × r2|²)` is used, which does not cancel.
//!
//! Finite thickness: a wire of radius `a` with uniform current has, inside the conductor, the
//! field of the enclosed current, linear in the distance `ρ` from the axis. With
//! [`SegmentSoA::field_thick`] the filament field is multiplied by `min(1, ρ²/a²)`
//! (`ρ = |r1 × r2| / |B − A|`), exact for a long straight wire and continuous at `ρ = a`.

use crate::{Vec3, MU0};

/// Field of one straight segment at `p` per unit current, in T/A (multiply by `I`).
/// Includes the factor `μ0 / 4π`.
#[inline]
pub fn segment_field(a: Vec3, b: Vec3, p: Vec3) -> Vec3 {
    let r1 = a - p;
    let r2 = b - p;
    let n1 = r1.norm();
    let n2 = r2.norm();
    let c = r1.cross(&r2);
    let (n12, dot) = (n1 * n2, r1.dot(&r2));
    // stable form beside the segment, see `SegmentSoA::field_sum`
    let (num, den) = if dot < 0.0 {
        ((n1 + n2) * (n12 - dot), n12 * c.norm_squared())
    } else {
        (n1 + n2, n12 * (n12 + dot))
    };
    if den <= 1e-300 {
        return Vec3::zeros();
    }
    c * (MU0 / (4.0 * std::f64::consts::PI) * num / den)
}

/// The widest SIMD the running CPU offers to the kernels (detected once, at run time).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum SimdLevel {
    /// AVX-512F (8 f64 lanes), with AVX2 and FMA.
    Avx512,
    /// AVX2 and FMA (4 lanes).
    Avx2,
    /// Baseline x86-64 (SSE2, 2 lanes) or another architecture.
    Baseline,
}

/// The SIMD level the kernels dispatch to on this CPU; `HOOP_SIMD=avx2|baseline` caps it
/// (for comparisons).
pub fn simd_level() -> SimdLevel {
    static LEVEL: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| {
        let cap = std::env::var("HOOP_SIMD").unwrap_or_default();
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
            let avx512 = avx2
                && is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512vl");
            if avx512 && cap.is_empty() {
                return SimdLevel::Avx512;
            }
            if avx2 && cap != "baseline" {
                return SimdLevel::Avx2;
            }
        }
        let _ = cap;
        SimdLevel::Baseline
    })
}

/// Structure-of-arrays copy of a coil's segments, the layout the O(N²) sums vectorise over.
/// Segment `k` runs from `(x[k], y[k], z[k])` to `(x[k+1], y[k+1], z[k+1])`; the arrays hold
/// `N + 1` entries (node 0 repeated at the end).
#[derive(Debug, Clone)]
pub struct SegmentSoA {
    /// x of nodes 0..=N (m).
    pub x: Vec<f64>,
    /// y of nodes 0..=N (m).
    pub y: Vec<f64>,
    /// z of nodes 0..=N (m).
    pub z: Vec<f64>,
    /// `1 / (h_k² a²)` per segment, for the finite-thickness factor (1/m⁴); 0 for a filament.
    pub inv_h2a2: Vec<f64>,
}

impl SegmentSoA {
    /// Build from closed-loop nodes; `wire_radius_m = 0` gives the bare filament.
    pub fn new(nodes: &[Vec3], wire_radius_m: f64) -> Self {
        let n = nodes.len();
        let mut x = Vec::with_capacity(n + 1);
        let mut y = Vec::with_capacity(n + 1);
        let mut z = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let r = nodes[k % n];
            x.push(r.x);
            y.push(r.y);
            z.push(r.z);
        }
        let inv_h2a2 = (0..n)
            .map(|k| {
                let h2 = (nodes[(k + 1) % n] - nodes[k]).norm_squared();
                if wire_radius_m > 0.0 {
                    1.0 / (h2 * wire_radius_m * wire_radius_m)
                } else {
                    0.0
                }
            })
            .collect();
        SegmentSoA { x, y, z, inv_h2a2 }
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.inv_h2a2.len()
    }

    /// True when there are no segments.
    pub fn is_empty(&self) -> bool {
        self.inv_h2a2.is_empty()
    }

    /// Sum of the filament fields of segments `range` at `p`, per unit current, **without** the
    /// factor μ0/4π (T·4π/(μ0·A)). This is the hot loop, dispatched at run time
    /// ([`simd_level`]) to the same code compiled for AVX-512 (zmm), AVX2 (ymm) or baseline
    /// x86-64 (xmm): eight independent accumulators that LLVM vectorises, IEEE square roots
    /// and divide, so every build and every CPU gives the same bits.
    #[inline]
    pub fn field_sum(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.exact::<false>(range, p)
    }

    /// As [`SegmentSoA::field_sum`] with the finite-thickness factor `min(1, ρ²/a²)`.
    #[inline]
    pub fn field_thick(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.exact::<true>(range, p)
    }

    /// [`SegmentSoA::field_sum`] with the square roots and the divide replaced by the
    /// AVX-512 estimates `vrsqrt14pd`/`vrcp14pd` refined to full precision by one polynomial
    /// step (within 1e-14 of the exact form, tested). On this Zen 4 it is *slower* than the
    /// exact form (the FP pipes, not the divider, bound the loop; docs in the tree report), so
    /// the default kernel does not use it. Without AVX-512 it is the exact form.
    pub fn field_sum_rsqrt(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.rsqrt_dispatch::<false>(range, p)
    }

    /// [`SegmentSoA::field_thick`] by the estimate-and-refine kernel of
    /// [`SegmentSoA::field_sum_rsqrt`].
    pub fn field_thick_rsqrt(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.rsqrt_dispatch::<true>(range, p)
    }

    #[inline]
    fn rsqrt_dispatch<const THICK: bool>(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        #[cfg(target_arch = "x86_64")]
        if simd_level() == SimdLevel::Avx512 {
            // SAFETY: the CPU has AVX-512F (run-time check)
            return unsafe { self.sum_avx512::<THICK>(range, p) };
        }
        self.exact::<THICK>(range, p)
    }

    #[inline]
    fn exact<const THICK: bool>(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        #[cfg(target_arch = "x86_64")]
        match simd_level() {
            // SAFETY: the CPU has the features (run-time check)
            SimdLevel::Avx512 => return unsafe { self.exact_avx512::<THICK>(range, p) },
            SimdLevel::Avx2 => return unsafe { self.exact_avx2::<THICK>(range, p) },
            SimdLevel::Baseline => {}
        }
        self.sum_impl::<THICK>(range, p)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
    unsafe fn exact_avx512<const THICK: bool>(
        &self,
        range: std::ops::Range<usize>,
        p: Vec3,
    ) -> Vec3 {
        self.sum_impl::<THICK>(range, p)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn exact_avx2<const THICK: bool>(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.sum_impl::<THICK>(range, p)
    }

    /// The AVX-512 kernel: 8 segments per step, masked tail, `rsqrt14`/`rcp14` estimates with
    /// one polynomial refinement each (relative error ≈ 2^-56 before rounding).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
    unsafe fn sum_avx512<const THICK: bool>(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        use std::arch::x86_64::*;
        let (lo, hi) = (range.start, range.end);
        if lo >= hi {
            return Vec3::zeros();
        }
        let xs = self.x.as_ptr();
        let ys = self.y.as_ptr();
        let zs = self.z.as_ptr();
        let ws = self.inv_h2a2.as_ptr();
        let (px, py, pz) = (
            _mm512_set1_pd(p.x),
            _mm512_set1_pd(p.y),
            _mm512_set1_pd(p.z),
        );
        let one = _mm512_set1_pd(1.0);
        let tiny = _mm512_set1_pd(1e-300);
        let (c1, c2, c3) = (
            _mm512_set1_pd(0.5),
            _mm512_set1_pd(0.375),
            _mm512_set1_pd(0.3125),
        );
        // 1/√x to full precision: y0 (2^-14), e = 1 − x y0², y0 (1 + e/2 + 3e²/8 + 5e³/16)
        #[inline(always)]
        unsafe fn rsqrt(x: __m512d, one: __m512d, c: (__m512d, __m512d, __m512d)) -> __m512d {
            let y0 = _mm512_rsqrt14_pd(x);
            let e = _mm512_fnmadd_pd(_mm512_mul_pd(x, y0), y0, one);
            let poly = _mm512_fmadd_pd(_mm512_fmadd_pd(c.2, e, c.1), e, c.0);
            _mm512_fmadd_pd(_mm512_mul_pd(y0, e), poly, y0)
        }
        // 1/x: y0 (2^-14), e = 1 − x y0, y0 (1 + e + e² + e³)
        #[inline(always)]
        unsafe fn rcp(x: __m512d, one: __m512d) -> __m512d {
            let y0 = _mm512_rcp14_pd(x);
            let e = _mm512_fnmadd_pd(x, y0, one);
            let poly = _mm512_fmadd_pd(_mm512_fmadd_pd(e, e, e), e, e);
            _mm512_fmadd_pd(y0, poly, y0)
        }
        #[inline(always)]
        unsafe fn add3(a: __m512d, b: __m512d, c: __m512d) -> __m512d {
            _mm512_add_pd(_mm512_add_pd(a, b), c)
        }
        let mut ax = _mm512_setzero_pd();
        let mut ay = _mm512_setzero_pd();
        let mut az = _mm512_setzero_pd();
        let mut k = lo;
        while k < hi {
            let left = hi - k;
            let m: __mmask8 = if left >= 8 {
                0xff
            } else {
                ((1u32 << left) - 1) as u8
            };
            let xa = _mm512_maskz_loadu_pd(m, xs.add(k));
            let ya = _mm512_maskz_loadu_pd(m, ys.add(k));
            let za = _mm512_maskz_loadu_pd(m, zs.add(k));
            let xb = _mm512_maskz_loadu_pd(m, xs.add(k + 1));
            let yb = _mm512_maskz_loadu_pd(m, ys.add(k + 1));
            let zb = _mm512_maskz_loadu_pd(m, zs.add(k + 1));
            let (x1, y1, z1) = (
                _mm512_sub_pd(xa, px),
                _mm512_sub_pd(ya, py),
                _mm512_sub_pd(za, pz),
            );
            let (x2, y2, z2) = (
                _mm512_sub_pd(xb, px),
                _mm512_sub_pd(yb, py),
                _mm512_sub_pd(zb, pz),
            );
            // the products and sums rounded as in the exact form (the cross product and r1·r2
            // cancel): only the square roots and the divide differ
            let r1sq = add3(
                _mm512_mul_pd(x1, x1),
                _mm512_mul_pd(y1, y1),
                _mm512_mul_pd(z1, z1),
            );
            let r2sq = add3(
                _mm512_mul_pd(x2, x2),
                _mm512_mul_pd(y2, y2),
                _mm512_mul_pd(z2, z2),
            );
            let n1 = _mm512_mul_pd(r1sq, rsqrt(_mm512_max_pd(r1sq, tiny), one, (c1, c2, c3)));
            let n2 = _mm512_mul_pd(r2sq, rsqrt(_mm512_max_pd(r2sq, tiny), one, (c1, c2, c3)));
            let cx = _mm512_sub_pd(_mm512_mul_pd(y1, z2), _mm512_mul_pd(z1, y2));
            let cy = _mm512_sub_pd(_mm512_mul_pd(z1, x2), _mm512_mul_pd(x1, z2));
            let cz = _mm512_sub_pd(_mm512_mul_pd(x1, y2), _mm512_mul_pd(y1, x2));
            let n12 = _mm512_mul_pd(n1, n2);
            let dot = add3(
                _mm512_mul_pd(x1, x2),
                _mm512_mul_pd(y1, y2),
                _mm512_mul_pd(z1, z2),
            );
            let c2s = add3(
                _mm512_mul_pd(cx, cx),
                _mm512_mul_pd(cy, cy),
                _mm512_mul_pd(cz, cz),
            );
            let beside = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(dot, _mm512_setzero_pd());
            let s12 = _mm512_add_pd(n1, n2);
            let num =
                _mm512_mask_blend_pd(beside, s12, _mm512_mul_pd(s12, _mm512_sub_pd(n12, dot)));
            let den = _mm512_mask_blend_pd(
                beside,
                _mm512_mul_pd(n12, _mm512_add_pd(n12, dot)),
                _mm512_mul_pd(n12, c2s),
            );
            let mut f = _mm512_mul_pd(num, rcp(_mm512_max_pd(den, tiny), one));
            if THICK {
                let w = _mm512_maskz_loadu_pd(m, ws.add(k));
                let lam_h2 = _mm512_sub_pd(r1sq, dot);
                let h2 = _mm512_sub_pd(
                    _mm512_add_pd(r1sq, r2sq),
                    _mm512_mul_pd(_mm512_set1_pd(2.0), dot),
                );
                let ia2 = _mm512_mul_pd(w, h2);
                let before = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(lam_h2, _mm512_setzero_pd());
                let after = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(lam_h2, h2);
                let mut d2a2 = _mm512_mul_pd(c2s, w);
                d2a2 = _mm512_mask_blend_pd(after, d2a2, _mm512_mul_pd(r2sq, ia2));
                d2a2 = _mm512_mask_blend_pd(before, d2a2, _mm512_mul_pd(r1sq, ia2));
                f = _mm512_mul_pd(f, _mm512_min_pd(d2a2, one));
            }
            let f = _mm512_maskz_mov_pd(m, f);
            ax = _mm512_fmadd_pd(cx, f, ax);
            ay = _mm512_fmadd_pd(cy, f, ay);
            az = _mm512_fmadd_pd(cz, f, az);
            k += 8;
        }
        Vec3::new(
            _mm512_reduce_add_pd(ax),
            _mm512_reduce_add_pd(ay),
            _mm512_reduce_add_pd(az),
        )
    }

    #[inline(always)]
    fn sum_impl<const THICK: bool>(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        let (lo, hi) = (range.start, range.end);
        if lo >= hi {
            return Vec3::zeros();
        }
        let xa = &self.x[lo..hi];
        let ya = &self.y[lo..hi];
        let za = &self.z[lo..hi];
        let xb = &self.x[lo + 1..hi + 1];
        let yb = &self.y[lo + 1..hi + 1];
        let zb = &self.z[lo + 1..hi + 1];
        let w = &self.inv_h2a2[lo..hi];
        let (px, py, pz) = (p.x, p.y, p.z);
        // one pair: the field contribution (without μ0/4π) of segment k
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn pair<const THICK: bool>(
            xa: f64,
            ya: f64,
            za: f64,
            xb: f64,
            yb: f64,
            zb: f64,
            w: f64,
            px: f64,
            py: f64,
            pz: f64,
        ) -> (f64, f64, f64) {
            let (x1, y1, z1) = (xa - px, ya - py, za - pz);
            let (x2, y2, z2) = (xb - px, yb - py, zb - pz);
            let r1sq = x1 * x1 + y1 * y1 + z1 * z1;
            let r2sq = x2 * x2 + y2 * y2 + z2 * z2;
            let n1 = r1sq.sqrt();
            let n2 = r2sq.sqrt();
            let cx = y1 * z2 - z1 * y2;
            let cy = z1 * x2 - x1 * z2;
            let cz = x1 * y2 - y1 * x2;
            let n12 = n1 * n2;
            let dot = x1 * x2 + y1 * y2 + z1 * z2;
            let c2 = cx * cx + cy * cy + cz * cz;
            // |r1||r2| + r1·r2 cancels when P lies beside a long segment (r1·r2 < 0); there use
            // the equal form |r1 × r2|² / (|r1||r2| − r1·r2). One divide either way.
            let beside = dot < 0.0;
            let num = if beside {
                (n1 + n2) * (n12 - dot)
            } else {
                n1 + n2
            };
            let den = if beside { n12 * c2 } else { n12 * (n12 + dot) };
            let mut f = num / den.max(1e-300);
            if THICK {
                // squared distance from p to the segment over a²: perpendicular where p
                // projects inside, to the nearer end otherwise (w = 1/(h² a²))
                let lam_h2 = r1sq - dot; // λ h², λ the projection parameter of p
                let h2 = r1sq + r2sq - 2.0 * dot;
                let ia2 = w * h2;
                let d2a2 = if lam_h2 < 0.0 {
                    r1sq * ia2
                } else if lam_h2 > h2 {
                    r2sq * ia2
                } else {
                    c2 * w
                };
                f *= d2a2.min(1.0);
            }
            (cx * f, cy * f, cz * f)
        }
        // LANES independent accumulators: floating-point sums are not reassociated by the
        // compiler, so a single accumulator would serialise the loop; lanes let it vectorise
        const LANES: usize = 8;
        let len = xa.len();
        let chunks = len / LANES;
        let mut ax = [0.0f64; LANES];
        let mut ay = [0.0f64; LANES];
        let mut az = [0.0f64; LANES];
        for c in 0..chunks {
            let o = c * LANES;
            let (xa8, ya8, za8) = (&xa[o..o + LANES], &ya[o..o + LANES], &za[o..o + LANES]);
            let (xb8, yb8, zb8) = (&xb[o..o + LANES], &yb[o..o + LANES], &zb[o..o + LANES]);
            let w8 = &w[o..o + LANES];
            for l in 0..LANES {
                let (dx, dy, dz) = pair::<THICK>(
                    xa8[l], ya8[l], za8[l], xb8[l], yb8[l], zb8[l], w8[l], px, py, pz,
                );
                ax[l] += dx;
                ay[l] += dy;
                az[l] += dz;
            }
        }
        let (mut bx, mut by, mut bz) = (0.0, 0.0, 0.0);
        for k in chunks * LANES..len {
            let (dx, dy, dz) =
                pair::<THICK>(xa[k], ya[k], za[k], xb[k], yb[k], zb[k], w[k], px, py, pz);
            bx += dx;
            by += dy;
            bz += dz;
        }
        for l in 0..LANES {
            bx += ax[l];
            by += ay[l];
            bz += az[l];
        }
        Vec3::new(bx, by, bz)
    }
}

/// Gauss-Legendre nodes and weights on [0, 1] (weights sum to 1), by Newton iteration on the
/// Legendre polynomial; exact for polynomials of degree `2 order − 1`.
pub fn gauss_legendre_01(order: usize) -> (Vec<f64>, Vec<f64>) {
    let n = order.max(1);
    let mut xs = vec![0.0; n];
    let mut ws = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        xs[n - 1 - i] = 0.5 * (1.0 + x);
        ws[n - 1 - i] = 1.0 / ((1.0 - x * x) * dp * dp);
    }
    (xs, ws)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_matches_infinite_wire_and_quadrature() {
        // long segment: B = μ0 I / (2π d) at distance d from its middle
        let d = 0.1;
        let b = segment_field(
            Vec3::new(-1e4, 0.0, 0.0),
            Vec3::new(1e4, 0.0, 0.0),
            Vec3::new(0.0, d, 0.0),
        );
        assert!((b.z - MU0 / (2.0 * std::f64::consts::PI * d)).abs() < 1e-9 * b.z.abs());
        // brute-force midpoint sum of the Biot-Savart integral
        let (a, bb, p) = (
            Vec3::new(0.1, -0.2, 0.3),
            Vec3::new(0.5, 0.4, -0.1),
            Vec3::new(0.3, 0.3, 0.4),
        );
        let m = 200_000;
        let mut s = Vec3::zeros();
        let dl = (bb - a) / m as f64;
        for k in 0..m {
            let r = a + dl * (k as f64 + 0.5);
            let d = p - r;
            s += dl.cross(&d) / d.norm().powi(3);
        }
        s *= MU0 / (4.0 * std::f64::consts::PI);
        assert!((segment_field(a, bb, p) - s).norm() < 1e-8 * s.norm());
        let soa = SegmentSoA::new(&[a, bb, Vec3::new(9.0, 9.0, 9.0)], 0.0);
        let f = soa.field_sum(0..1, p) * (MU0 / (4.0 * std::f64::consts::PI));
        assert!((f - s).norm() < 1e-8 * s.norm());
    }

    #[test]
    fn rsqrt_kernel_is_within_1e14_of_the_exact_form() {
        // a wavy 3-D coil, targets on, beside and far from it, thin and thick
        let n = 1003;
        let nodes: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                Vec3::new(t.cos(), 0.8 * t.sin(), 0.2 * (3.0 * t).sin())
            })
            .collect();
        for a in [0.0, 2e-3] {
            let soa = SegmentSoA::new(&nodes, a);
            for k in 0..200 {
                let p = nodes[k * 5] * (1.0 + 1e-3 * (k as f64 - 100.0) / 100.0)
                    + Vec3::new(0.0, 0.0, 1e-4 * (k % 7) as f64);
                for r in [0..n, 3..n - 5, 17..29, 0..1] {
                    let (f, e) = if a > 0.0 {
                        (
                            soa.field_thick_rsqrt(r.clone(), p),
                            soa.field_thick(r.clone(), p),
                        )
                    } else {
                        (
                            soa.field_sum_rsqrt(r.clone(), p),
                            soa.field_sum(r.clone(), p),
                        )
                    };
                    assert!(
                        (f - e).norm() <= 1e-14 * e.norm() + 1e-300,
                        "{k} {r:?}: {f:?} vs {e:?}"
                    );
                }
            }
            // at a node (r1 = 0) the kernel returns finite values
            assert!(soa
                .field_sum_rsqrt(0..n, nodes[10])
                .iter()
                .all(|v| v.is_finite()));
        }
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        for order in 1..12 {
            let (x, w) = gauss_legendre_01(order);
            for deg in 0..(2 * order) {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                assert!(
                    (q - 1.0 / (deg as f64 + 1.0)).abs() < 1e-13,
                    "{order} {deg}"
                );
            }
        }
    }

    #[test]
    fn thick_wire_field_is_linear_inside() {
        let a = 0.01;
        let soa = SegmentSoA::new(
            &[
                Vec3::new(-50.0, 0.0, 0.0),
                Vec3::new(50.0, 0.0, 0.0),
                Vec3::new(0.0, 100.0, 0.0),
            ],
            a,
        );
        let inside = soa.field_thick(0..1, Vec3::new(0.0, 0.5 * a, 0.0)).norm();
        let edge = soa.field_thick(0..1, Vec3::new(0.0, a, 0.0)).norm();
        assert!((inside / edge - 0.5).abs() < 1e-6);
        let out = soa.field_thick(0..1, Vec3::new(0.0, 2.0 * a, 0.0)).norm();
        assert!((out / edge - 0.5).abs() < 1e-6);
    }
}
