//! Segment sums by the tree code ([`super::fmm`]): the Biot-Savart field (`∇ × A`) or the vector
//! potential `A` of a coil's straight segments at target points, far pairs by expansions and
//! the rest by the caller's exact kernel.
//!
//! Sources: each segment `k` (nodes `k → k+1`) is represented by `⌊p/2⌋ + 1` Gauss-Legendre
//! points carrying `w_g e_k`, which gives its moments up to degree `p` exactly: the far field
//! is the multipole expansion of the exact segment field. With a near window (the self-force),
//! target element `j` must not see sources `j − wl ..= j + wr` (cyclic); a pair of nodes is far
//! only if no such pair lies in it and their balls are more than `min_gap_m` apart (the wire
//! radius, so that the finite-thickness factor is exactly 1 in every far pair).

use super::fmm::{cyclic_gap, evaluate, Bound, Node, Output, Points, Tree, TreeParams};
use super::kernel::gauss_legendre_01;
use crate::Vec3;
use rayon::prelude::*;
use std::ops::Range;

/// The self-interaction window of the target elements, which are the source's own pieces.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SelfWindow {
    /// Sources excluded before each target element.
    pub wl: usize,
    /// Sources excluded after each target element.
    pub wr: usize,
    /// Far pairs must have balls at least this far apart (m).
    pub min_gap_m: f64,
}

/// Split the cyclic index range `start .. start+len` (mod n) into at most two plain ranges.
fn cyclic_ranges(start: usize, len: usize, n: usize) -> [Range<usize>; 2] {
    let s = start % n;
    if s + len <= n {
        [s..s + len, 0..0]
    } else {
        [s..n, 0..(s + len - n)]
    }
}

/// Sum over the source segments of the closed loop `src` at the target points `tpts` (target
/// element `k` owns `tpts[toff[k]..toff[k+1]]`): the far part from the tree (`output` Curl:
/// `Σ ∫ dl × (x − y)/|x − y|³`, Potential: `Σ ∫ dl/|x − y|`, per unit current, without μ0/4π)
/// and the near part from `near(range, x)`, the caller's exact sum over source segments `range`.
/// `target_bound(k, f)`: points bounding target element `k` (for a separate target tree).
#[allow(clippy::too_many_arguments)]
pub(crate) fn segment_sum(
    src: &[Vec3],
    tpts: &[Vec3],
    toff: &[usize],
    target_bound: &Bound,
    window: Option<SelfWindow>,
    output: Output,
    prm: &TreeParams,
    near: &(dyn Fn(Range<usize>, Vec3) -> Vec3 + Sync),
) -> Vec<Vec3> {
    let n = src.len();
    let nt = toff.len() - 1;
    let ng = prm.order / 2 + 1;
    let (gx, gw) = gauss_legendre_01(ng);
    let mut pts = Vec::with_capacity(n * ng);
    let mut q = Vec::with_capacity(n * ng);
    for k in 0..n {
        let a = src[k];
        let e = src[(k + 1) % n] - a;
        for (&t, &w) in gx.iter().zip(&gw) {
            pts.push(a + e * t);
            q.push(e * w);
        }
    }
    let off: Vec<usize> = (0..=n).map(|k| k * ng).collect();
    let hlen = |k: usize| (src[(k + 1) % n] - src[k]).norm();
    let seg_bound = |k: usize, f: &mut dyn FnMut(Vec3)| {
        f(src[k]);
        f(src[(k + 1) % n]);
    };
    let st;
    let tt_own;
    let tt: &Tree = if window.is_some() {
        assert_eq!(
            nt, n,
            "a self window needs the source's own pieces as targets"
        );
        let both = |k: usize, f: &mut dyn FnMut(Vec3)| {
            seg_bound(k, f);
            target_bound(k, f);
        };
        st = Tree::build(n, prm.leaf, &both, &hlen);
        &st
    } else {
        st = Tree::build(n, prm.leaf, &seg_bound, &hlen);
        let h0 = |_: usize| 0.0;
        tt_own = Tree::build(nt, prm.leaf, target_bound, &h0);
        &tt_own
    };
    let extra = |t: &Node, s: &Node| match window {
        None => true,
        Some(w) => {
            cyclic_gap(t, s, n) > w.wl.max(w.wr)
                && (t.center - s.center).norm() - t.radius - s.radius > w.min_gap_m
        }
    };
    let source = Points {
        pts: &pts,
        q: &q,
        off: &off,
    };
    let (far, near_lists) = evaluate(tt, &st, &source, tpts, toff, 0.0, prm, output, &extra);
    drop(pts);
    drop(q);
    let per_leaf: Vec<Vec<Vec3>> = near_lists
        .par_iter()
        .map(|nl| {
            let tn = &tt.nodes[nl.target];
            let mut out = Vec::with_capacity(toff[tn.hi] - toff[tn.lo]);
            for j in tn.lo..tn.hi {
                // the source ranges this target element sums exactly
                let mut ranges: Vec<Range<usize>> = Vec::new();
                match window {
                    None => ranges.extend(nl.ranges.iter().cloned()),
                    Some(w) => {
                        let far_len = n - (w.wl + w.wr + 1);
                        let allowed = cyclic_ranges(j + w.wr + 1, far_len, n);
                        for r in &nl.ranges {
                            for a in &allowed {
                                let (lo, hi) = (r.start.max(a.start), r.end.min(a.end));
                                if lo < hi {
                                    ranges.push(lo..hi);
                                }
                            }
                        }
                        ranges.sort_by_key(|r| r.start);
                    }
                }
                for p in toff[j]..toff[j + 1] {
                    let mut b = Vec3::new(far[3 * p], far[3 * p + 1], far[3 * p + 2]);
                    for r in &ranges {
                        b += near(r.clone(), tpts[p]);
                    }
                    out.push(b);
                }
            }
            out
        })
        .collect();
    per_leaf.into_iter().flatten().collect()
}
