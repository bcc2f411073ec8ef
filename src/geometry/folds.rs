//! Stowed-fold coil geometries: the shapes a flexible coil is packed into before it is
//! energised and deploys.
//!
//! Every generator returns a closed loop of nodes (the first node is *not* repeated at the end;
//! the last node connects back to the first) in metres. Each shape is first built as a dense
//! polyline (about 64 points per output node) from its exact construction, then resampled by
//! [`resample_equal_chords`] so that all output segments have (nearly) the same length, and
//! finally sized so that the *polyline* perimeter — the wire length the solver sees — equals
//! `length_m` to rounding.
//!
//! Shapes with a `gap_m` keep every pair of wire points that are not neighbours along the wire
//! (more than about `2 gap_m` apart in arc length) at least `gap_m` apart, as long as the node
//! spacing `length_m / nodes` is not much coarser than `gap_m` (a polyline cannot follow bends
//! much tighter than its segments). The size (radius, leg length) is fitted with the gap held
//! fixed, so the gap is kept to rounding.
//!
//! Planar shapes lie in `z = 0` and run counter-clockwise seen from `+z`. The standard set of
//! [`library`] shapes describes a coil of 1 m deployed diameter (wire length π m) folded by
//! default with a gap of the tape's minimum bend diameter, 25.4 mm ([`DEFAULT_FOLD_GAP_M`]).

use std::f64::consts::PI;

use crate::error::{HoopError, Result};
use crate::Vec3;

/// Wire length of the standard library coil: a loop of 1 m deployed diameter, π m.
pub const LIBRARY_LENGTH_M: f64 = PI;
/// Default gap between neighbouring wire runs of a fold (m), which is also the bend diameter at
/// the tips of the half fold and the accordion: the HTS tape's minimum bend diameter, 25.4 mm
/// ([`crate::hts::HTS_MIN_BEND_DIAMETER_M`]).
pub const DEFAULT_FOLD_GAP_M: f64 = crate::hts::HTS_MIN_BEND_DIAMETER_M;
/// Waist parameter of the library peanut (see [`peanut`]).
pub const DEFAULT_WAIST: f64 = 0.35;
/// Number of turns of the library pop-up tent (see [`pop_up_tent`]).
pub const DEFAULT_TENT_LOOPS: usize = 3;
/// Default number of nodes per library mesh (`hoop mesh`).
pub const DEFAULT_NODES: usize = 256;

/// Dense points per output node used to describe a shape before resampling.
const DENSE_PER_NODE: usize = 64;
/// Upper bound on dense points, to keep memory bounded for huge node counts.
const DENSE_MAX: usize = 4_000_000;

// ---------------------------------------------------------------------------------------------
// Parameter checks
// ---------------------------------------------------------------------------------------------

fn check_nodes(nodes: usize) -> Result<()> {
    if nodes < 3 {
        return Err(HoopError::param(
            "nodes",
            format!("a closed coil needs at least 3 nodes, got {nodes}"),
        ));
    }
    Ok(())
}

fn check_positive(key: &str, value: f64) -> Result<()> {
    if !(value.is_finite() && value > 0.0) {
        return Err(HoopError::param(
            key,
            format!("must be a positive, finite length in metres, got {value}"),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Polyline utilities
// ---------------------------------------------------------------------------------------------

/// Perimeter of the closed polyline through `points` (including the closing segment from the
/// last point back to the first), in the points' unit. Zero for fewer than two points.
pub fn polyline_length(points: &[Vec3]) -> f64 {
    if points.len() < 2 {
        return 0.0;
    }
    let open: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    open + (points[0] - points[points.len() - 1]).norm()
}

/// Scales the closed polyline `points` about the centroid of its points so that its perimeter
/// ([`polyline_length`]) becomes `length_m`. Leaves the points unchanged when the current
/// perimeter is zero or not finite, or when `length_m` is not a positive finite number.
pub fn scale_to_length(points: &mut [Vec3], length_m: f64) {
    let perimeter = polyline_length(points);
    if !(perimeter.is_finite() && perimeter > 0.0 && length_m.is_finite() && length_m > 0.0) {
        return;
    }
    let centroid = points.iter().fold(Vec3::zeros(), |acc, p| acc + p) / points.len() as f64;
    let factor = length_m / perimeter;
    for p in points.iter_mut() {
        *p = centroid + (*p - centroid) * factor;
    }
}

/// Resamples the closed polyline `points` (typically a densely sampled curve) to `nodes`
/// points equally spaced in arc length along it, by linear interpolation. The first output
/// point is `points[0]`.
///
/// Returns an empty vector for `nodes == 0` or empty input, and `nodes` copies of the first
/// point when the input has zero (or non-finite) perimeter.
///
/// Equal *arc* spacing gives equal segment lengths only where the curve is much flatter than
/// the spacing; generators use [`resample_equal_chords`], which equalises the segments
/// themselves.
pub fn resample_uniform(points: &[Vec3], nodes: usize) -> Vec<Vec3> {
    if nodes == 0 || points.is_empty() {
        return Vec::new();
    }
    let total = polyline_length(points);
    if !(total.is_finite() && total > 0.0) {
        return vec![points[0]; nodes];
    }
    let count = points.len();
    let mut out = Vec::with_capacity(nodes);
    let mut seg = 0usize; // current segment: points[seg] -> points[seg + 1 (mod count)]
    let mut seg_start = 0.0; // arc length at points[seg]
    for k in 0..nodes {
        let target = total * k as f64 / nodes as f64;
        loop {
            let a = points[seg];
            let b = points[(seg + 1) % count];
            let len = (b - a).norm();
            if target <= seg_start + len || seg + 1 >= count {
                let t = if len > 0.0 {
                    ((target - seg_start) / len).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                out.push(a + (b - a) * t);
                break;
            }
            seg_start += len;
            seg += 1;
        }
    }
    out
}

/// A closed dense polyline with its cumulative arc length.
struct Dense {
    pts: Vec<Vec3>,
    /// `cum[j]` = arc length at vertex `j`; `cum[pts.len()]` = total perimeter.
    cum: Vec<f64>,
}

/// A point on a [`Dense`] curve: on segment `seg` (vertex `seg` to `seg + 1`) at arc `s`.
#[derive(Clone, Copy)]
struct Pos {
    seg: usize,
    s: f64,
    p: Vec3,
}

impl Dense {
    fn new(pts: Vec<Vec3>) -> Self {
        let mut cum = Vec::with_capacity(pts.len() + 1);
        let mut acc = 0.0;
        cum.push(0.0);
        for j in 0..pts.len() {
            acc += (pts[(j + 1) % pts.len()] - pts[j]).norm();
            cum.push(acc);
        }
        Dense { pts, cum }
    }

    /// Vertex `j` for `j` in `0..=len` (vertex `len` is vertex 0 again, at arc `total`).
    fn vertex(&self, j: usize) -> Vec3 {
        self.pts[j % self.pts.len()]
    }

    fn at_vertex(&self, j: usize) -> Pos {
        Pos {
            seg: j,
            s: self.cum[j],
            p: self.vertex(j),
        }
    }

    /// The first point after `from`, going forward but not beyond vertex `end`, whose
    /// straight-line distance from `from` is `chord`.
    fn next_at_chord(&self, from: Pos, chord: f64, end: usize) -> Option<Pos> {
        let mut prev = from.p;
        let mut prev_s = from.s;
        let mut j = from.seg + 1;
        while j <= end {
            let v = self.vertex(j);
            let sv = self.cum[j];
            if (v - from.p).norm() >= chord {
                // |a + t e| = chord on the segment prev -> v, with |a| < chord <= |a + e|.
                let a = prev - from.p;
                let e = v - prev;
                let qa = e.dot(&e);
                let qb = a.dot(&e);
                let qc = a.dot(&a) - chord * chord;
                let disc = (qb * qb - qa * qc).max(0.0).sqrt();
                let t = if qa <= 0.0 {
                    1.0
                } else if qb >= 0.0 {
                    -qc / (qb + disc)
                } else {
                    (disc - qb) / qa
                };
                let t = if t.is_finite() {
                    t.clamp(0.0, 1.0)
                } else {
                    1.0
                };
                return Some(Pos {
                    seg: j - 1,
                    s: prev_s + t * (sv - prev_s),
                    p: prev + e * t,
                });
            }
            prev = v;
            prev_s = sv;
            j += 1;
        }
        None
    }

    /// Arc length reached after `steps` chords from `start` (infinite if the walk passes
    /// vertex `end`).
    fn reach(&self, start: Pos, chord: f64, steps: usize, end: usize) -> f64 {
        let mut cur = start;
        for _ in 0..steps {
            match self.next_at_chord(cur, chord, end) {
                Some(next) => cur = next,
                None => return f64::INFINITY,
            }
        }
        cur.s
    }

    /// Equal chords from vertex `start` to vertex `end` (`end <= len`) in `segments` segments:
    /// the chord and the `segments` nodes from `start` on (the node at `end` is not included).
    fn piece(&self, start: usize, end: usize, segments: usize) -> Option<(f64, Vec<Pos>)> {
        let from = self.at_vertex(start);
        let target = self.cum[end];
        let remaining = target - from.s;
        if segments == 0 || remaining.is_nan() || remaining <= 0.0 {
            return None;
        }
        // A chord never exceeds its arc, so the walk with `hi` cannot arrive before `end`.
        let mut hi = remaining / segments as f64 * (1.0 + 1e-9);
        let mut lo = 0.5 * hi;
        let mut tries = 0;
        while self.reach(from, lo, segments, end) >= target {
            lo *= 0.5;
            tries += 1;
            if tries > 40 {
                return None;
            }
        }
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.reach(from, mid, segments, end) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut nodes = Vec::with_capacity(segments);
        nodes.push(from);
        let mut cur = from;
        for _ in 1..segments {
            cur = self.next_at_chord(cur, lo, end)?;
            nodes.push(cur);
        }
        Some((lo, nodes))
    }
}

/// Splits `n` segments among pieces of the given lengths, at least one each, minimising the
/// largest length per segment (highest-averages apportionment).
fn apportion(lengths: &[f64], n: usize) -> Vec<usize> {
    let mut k = vec![1usize; lengths.len()];
    for _ in lengths.len()..n {
        let mut best = 0;
        for j in 1..lengths.len() {
            if lengths[j] / k[j] as f64 > lengths[best] / k[best] as f64 {
                best = j;
            }
        }
        k[best] += 1;
    }
    k
}

/// Equal-chord resampling with the bends tighter than the node spacing pinned: see
/// [`resample_equal_chords`]. `allocation` (segments per piece, from an earlier call on a
/// similar curve) is reused when it fits, so that a family of curves is resampled
/// continuously. Returns the nodes and the allocation used, or `None` if no chain is found.
fn anchored_chords(
    points: &[Vec3],
    nodes: usize,
    allocation: Option<&[usize]>,
) -> Option<(Vec<Vec3>, Vec<usize>)> {
    let count = points.len();
    if count < 3 || nodes < 3 {
        return None;
    }
    let total = polyline_length(points);
    if !(total.is_finite() && total > 0.0) {
        return None;
    }
    let h0 = total / nodes as f64;

    // Vertices where the curve bends with a radius below 2/3 of the node spacing: a chord of
    // the spacing can span such a bend entirely, so a walk of equal chords is not continuous
    // there.
    let tight: Vec<bool> = (0..count)
        .map(|i| {
            let e1 = points[i] - points[(i + count - 1) % count];
            let e2 = points[(i + 1) % count] - points[i];
            let angle = e1.cross(&e2).norm().atan2(e1.dot(&e2));
            let len = 0.5 * (e1.norm() + e2.norm());
            len > 0.0 && angle * h0 > 1.5 * len
        })
        .collect();

    // One anchor in the middle of every run of tight vertices (the apex of the bend).
    let mut anchors = Vec::new();
    if let Some(q) = tight.iter().position(|&t| !t) {
        let mut run: Vec<usize> = Vec::new();
        for step in 1..=count {
            let i = (q + step) % count;
            if tight[i] {
                run.push(i);
            } else if !run.is_empty() {
                anchors.push(run[run.len() / 2]);
                run.clear();
            }
        }
        anchors.sort_unstable();
    }
    if anchors.is_empty() {
        anchors.push(0);
    }
    if anchors.len() > nodes {
        return None;
    }
    let first = anchors[0];
    let mut rotated = Vec::with_capacity(count);
    rotated.extend_from_slice(&points[first..]);
    rotated.extend_from_slice(&points[..first]);
    let dense = Dense::new(rotated);
    let starts: Vec<usize> = anchors.iter().map(|a| a - first).collect();
    let ends: Vec<usize> = starts[1..].iter().copied().chain([count]).collect();
    let lengths: Vec<f64> = starts
        .iter()
        .zip(&ends)
        .map(|(&s, &e)| dense.cum[e] - dense.cum[s])
        .collect();

    let solve = |k: &[usize]| -> Option<(Vec<f64>, Vec<Vec3>)> {
        let mut chords = Vec::with_capacity(k.len());
        let mut out = Vec::with_capacity(nodes);
        for ((&s, &e), &segments) in starts.iter().zip(&ends).zip(k) {
            let (chord, piece) = dense.piece(s, e, segments)?;
            chords.push(chord);
            out.extend(piece.iter().map(|q| q.p));
        }
        Some((chords, out))
    };

    let given = allocation.filter(|k| {
        k.len() == lengths.len() && k.iter().all(|&x| x >= 1) && k.iter().sum::<usize>() == nodes
    });
    if let Some(k) = given {
        return solve(k).map(|(_, out)| (out, k.to_vec()));
    }
    // Apportion by arc length, then once more by the resulting chord lengths (a piece that
    // ends in tight bends loses some length to the chords across them).
    let k1 = apportion(&lengths, nodes);
    let (chords, out1) = solve(&k1)?;
    let effective: Vec<f64> = chords.iter().zip(&k1).map(|(c, &k)| c * k as f64).collect();
    let k2 = apportion(&effective, nodes);
    if k2 == k1 {
        return Some((out1, k1));
    }
    match solve(&k2) {
        Some((_, out2)) => Some((out2, k2)),
        None => Some((out1, k1)),
    }
}

/// Resamples the closed polyline `points` (typically a densely sampled curve) to `nodes`
/// points on it such that all `nodes` segments of the result have (nearly) the same length.
///
/// Nodes are placed by walking equal chords: each node is the first point ahead on the curve
/// at the chord distance from the previous one. Where the curve bends with a radius below
/// about 2/3 of the node spacing (a U-turn narrower than a segment, which a single chord can
/// span entirely), a node is pinned at the apex of the bend; the loop is thus cut into pieces
/// between apexes, each piece gets a whole number of segments in proportion to its length and
/// its own equal chord (found by bisection so that the walk lands exactly on the next apex).
/// Chords differ between pieces only by the rounding of the segment counts; on a curve
/// without tight bends all chords are equal and the first output point is `points[0]`,
/// otherwise it is the apex of a bend.
///
/// Falls back to [`resample_uniform`] for degenerate input (fewer than 3 points or nodes, zero
/// perimeter, more tight bends than nodes).
pub fn resample_equal_chords(points: &[Vec3], nodes: usize) -> Vec<Vec3> {
    match anchored_chords(points, nodes, None) {
        Some((out, _)) if out.len() == nodes => out,
        _ => resample_uniform(points, nodes),
    }
}

/// Sizes a shape that keeps a fixed gap: `build(size)` gives the dense curve for a size
/// parameter whose change by `d` changes the wire length by about `dlength_dsize * d`. The
/// size is adjusted until the resampled polyline's perimeter is `length_m` (the segment
/// allocation of the first resampling is kept, so the perimeter varies continuously with the
/// size); a final scaling by a factor within rounding of 1 makes the perimeter exact.
fn fit_to_length(
    length_m: f64,
    nodes: usize,
    size0: f64,
    dlength_dsize: f64,
    build: impl Fn(f64) -> Vec<Vec3>,
) -> Vec<Vec3> {
    let resample = |dense: &[Vec3], allocation: Option<&[usize]>| match anchored_chords(
        dense, nodes, allocation,
    ) {
        Some((out, k)) if out.len() == nodes => (out, k),
        _ => (resample_uniform(dense, nodes), Vec::new()),
    };
    let (mut pts, allocation) = resample(&build(size0), None);
    let mut size = size0;
    for _ in 0..30 {
        let deficit = length_m - polyline_length(&pts);
        if deficit.abs() <= 1e-14 * length_m {
            break;
        }
        let next = size + deficit / dlength_dsize;
        if !(next.is_finite() && next > 0.0) {
            break;
        }
        size = next;
        pts = resample(&build(size), Some(&allocation)).0;
    }
    scale_to_length(&mut pts, length_m);
    pts
}

/// Dense spacing for a shape of `length_m` resampled to `nodes`, fine enough for bends of
/// radius `min_radius`.
fn dense_spacing(length_m: f64, nodes: usize, min_radius: f64) -> f64 {
    let per_node = length_m / (DENSE_PER_NODE * nodes) as f64;
    let floor = length_m / DENSE_MAX as f64;
    per_node.min(min_radius / 8.0).max(floor)
}

/// Appends samples `f(t)` for `t = i / count`, `i = 0..count` (the end `t = 1` is left to the
/// next piece), with `count` chosen from the piece length and spacing.
fn push_piece(
    out: &mut Vec<Vec3>,
    len: f64,
    spacing: f64,
    min_count: usize,
    f: impl Fn(f64) -> Vec3,
) {
    let count = ((len / spacing).ceil() as usize).clamp(min_count.max(1), DENSE_MAX);
    for i in 0..count {
        out.push(f(i as f64 / count as f64));
    }
}

/// Signed area of the xy-projection (positive = counter-clockwise seen from +z).
fn signed_area_xy(points: &[Vec3]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let a = points[i];
            let b = points[(i + 1) % n];
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5
}

/// Densely samples the polar curve `r(phi)` (counter-clockwise, starting at `phi = 0`),
/// resamples it with equal chords and scales it to `length_m`.
fn polar_shape(length_m: f64, nodes: usize, r: impl Fn(f64) -> f64) -> Vec<Vec3> {
    let count = (DENSE_PER_NODE * nodes).clamp(4096, DENSE_MAX);
    let dense: Vec<Vec3> = (0..count)
        .map(|i| {
            let phi = 2.0 * PI * i as f64 / count as f64;
            let rho = r(phi);
            Vec3::new(rho * phi.cos(), rho * phi.sin(), 0.0)
        })
        .collect();
    let mut pts = resample_equal_chords(&dense, nodes);
    scale_to_length(&mut pts, length_m);
    pts
}

// ---------------------------------------------------------------------------------------------
// Generators
// ---------------------------------------------------------------------------------------------

/// A circle of radius `radius_m` in `z = 0` centred on the origin: `nodes` nodes at equal
/// angles, the first at `(radius_m, 0, 0)`, counter-clockwise seen from +z. (The polyline
/// perimeter is `2 nodes radius_m sin(π / nodes)`, slightly less than `2π radius_m`.)
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3` or `radius_m` is not positive and finite.
pub fn circle(radius_m: f64, nodes: usize) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("radius_m", radius_m)?;
    Ok((0..nodes)
        .map(|k| {
            let phi = 2.0 * PI * k as f64 / nodes as f64;
            Vec3::new(radius_m * phi.cos(), radius_m * phi.sin(), 0.0)
        })
        .collect())
}

/// The circle folded in half about a diameter (the y axis): two semicircles of radius `R`
/// stacked on top of each other, `gap_m` apart in z, joined at the two ends of the fold line
/// by half-circle bends of diameter `gap_m` in the x-z plane. 3-D (not planar), as a folded
/// circle is.
///
/// ```text
///   seen from +z: both halves project onto the      seen from +y: the bend at y = +R
///   semicircle x >= 0; the fold line is the y axis
///        y                                           z
///        ^ bend at y = +R                            ^    .-------------  upper half, z = +gap/2
///        |--._                                       |   (   bend of diameter gap (x-z plane)
///        |    '.                                     |    '-------------  lower half, z = -gap/2
///        |      \                                    +---------------------> x
///        |       |  R
///        +-------+----> x
///        |       |
///        |      /
///        |    .'
///        |--'
///          bend at y = -R
/// ```
///
/// Construction (size `R = (length_m - π gap_m) / 2π` before the polyline fit): the upper
/// semicircle `(R cos θ, R sin θ, +gap/2)`, θ from -π/2 to π/2 (counter-clockwise seen from
/// +z), the bend `(-gap/2 sin a, R, gap/2 cos a)` for a in [0, π], the lower semicircle back
/// at `z = -gap/2` (clockwise seen from +z, as the folded-over half of a circle is), and the
/// bend at `y = -R`. The two halves are exactly `gap_m` apart everywhere; the wire never comes
/// closer to itself than `gap_m`. The first node is at the apex of a bend (for node spacings
/// larger than about `0.75 gap_m`).
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3`, `length_m` or `gap_m` is not positive and finite,
/// or `gap_m` is too large for `length_m` (`R < 2 gap_m`).
pub fn half_fold(length_m: f64, gap_m: f64, nodes: usize) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("length_m", length_m)?;
    check_positive("gap_m", gap_m)?;
    let r0 = (length_m - PI * gap_m) / (2.0 * PI);
    if r0 < 2.0 * gap_m {
        return Err(HoopError::param(
            "gap_m",
            format!(
                "gap {gap_m} m is too large for a {length_m} m coil folded in half: the \
                 semicircles would have radius {r0:.4} m, at least 2 gaps are needed"
            ),
        ));
    }
    let hg = 0.5 * gap_m;
    let spacing = dense_spacing(length_m, nodes, hg);
    let build = |r: f64| {
        let mut pts = Vec::new();
        push_piece(&mut pts, PI * r, spacing, 16, |t| {
            let th = -0.5 * PI + PI * t;
            Vec3::new(r * th.cos(), r * th.sin(), hg)
        });
        push_piece(&mut pts, PI * hg, spacing, 16, |t| {
            let a = PI * t;
            Vec3::new(-hg * a.sin(), r, hg * a.cos())
        });
        push_piece(&mut pts, PI * r, spacing, 16, |t| {
            let th = 0.5 * PI - PI * t;
            Vec3::new(r * th.cos(), r * th.sin(), -hg)
        });
        push_piece(&mut pts, PI * hg, spacing, 16, |t| {
            let a = PI * t;
            Vec3::new(-hg * a.sin(), -r, -hg * a.cos())
        });
        pts
    };
    Ok(fit_to_length(length_m, nodes, r0, 2.0 * PI, build))
}

/// The loop flattened into a narrow racetrack (a "ribbon" of two parallel strands `gap_m`
/// apart) and the ribbon zig-zag folded into `layers` straight legs stacked in the plane
/// `z = 0`.
///
/// Construction: the ribbon's centre line is a meander of `layers` legs of length `ℓ` along
/// x, leg `k` at `y = 2 gap k`, alternately running +x and -x, consecutive legs joined by
/// half-circle turns of centre-line radius `gap`. The wire follows the centre line offset by
/// `gap/2` on one side, goes round an end cap (half circle of diameter `gap`) at the far end,
/// comes back offset `gap/2` on the other side, and closes with a second end cap at the start.
/// At each turn the inner strand bends with radius `gap/2` and the outer strand with radius
/// `3 gap/2`. The two strands of a leg are `gap` apart and the facing strands of neighbouring
/// legs are also `gap` apart, so no two non-adjacent parts of the wire are closer than
/// `gap_m`. Wire length `2 layers ℓ + π gap (2 layers - 1)` fixes `ℓ`. Sketch for
/// `layers = 3` (not to scale; the strands are `gap` apart vertically):
///
/// ```text
///       .--------------------------------------.      leg 2, upper strand
///      /  .------------------------------------'      leg 2, lower strand  (end cap at right)
///     |  (                                            inner turn, radius gap/2
///     |   '--------------------------------------.    leg 1, upper strand
///      \  .------------------------------------.  \   leg 1, lower strand
///       '-'                                     )  |  inner turn (right), outer turn radius 3gap/2
///         .-------------------------------------'  |  leg 0, upper strand
///        (                                        /   start cap
///         '--------------------------------------'    leg 0, lower strand
/// ```
///
/// Any `layers >= 1` works (1 is the plain racetrack); the loop runs counter-clockwise seen
/// from +z. The first node is at the apex of a tight bend (for node spacings larger than
/// about `0.75 gap_m`).
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3`, `layers < 1`, `length_m` or `gap_m` is not
/// positive and finite, or the gap is too large for the length (legs shorter than 2 gaps).
pub fn accordion_fold(length_m: f64, layers: usize, gap_m: f64, nodes: usize) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("length_m", length_m)?;
    check_positive("gap_m", gap_m)?;
    if layers < 1 {
        return Err(HoopError::param("layers", "need at least 1 layer, got 0"));
    }
    let m = layers as f64;
    let leg0 = (length_m - PI * gap_m * (2.0 * m - 1.0)) / (2.0 * m);
    if leg0 < 2.0 * gap_m {
        return Err(HoopError::param(
            "gap_m",
            format!(
                "gap {gap_m} m is too large for a {length_m} m coil in {layers} accordion \
                 layers: each leg would be {leg0:.4} m long, at least 2 gaps are needed"
            ),
        ));
    }
    let g = gap_m;
    let hg = 0.5 * g;
    let spacing = dense_spacing(length_m, nodes, hg);
    let build = |leg: f64| {
        // Centre line samples: (point, unit normal to the left of the direction of travel).
        let mut centre: Vec<(Vec3, Vec3)> = Vec::new();
        let mut push = |len: f64, min: usize, f: &dyn Fn(f64) -> (Vec3, Vec3)| {
            let count = ((len / spacing).ceil() as usize).clamp(min.max(1), DENSE_MAX);
            for i in 0..count {
                centre.push(f(i as f64 / count as f64));
            }
        };
        for k in 0..layers {
            let y = 2.0 * g * k as f64;
            let (x0, dir) = if k.is_multiple_of(2) {
                (0.0, 1.0)
            } else {
                (leg, -1.0)
            };
            push(leg, 4, &|t| {
                (
                    Vec3::new(x0 + dir * leg * t, y, 0.0),
                    Vec3::new(0.0, dir, 0.0),
                )
            });
            if k + 1 < layers {
                let yc = y + g;
                if k.is_multiple_of(2) {
                    // Counter-clockwise turn about (leg, yc): the left side is the inner side.
                    push(1.5 * PI * g, 16, &|t| {
                        let phi = -0.5 * PI + PI * t;
                        let u = Vec3::new(phi.cos(), phi.sin(), 0.0);
                        (Vec3::new(leg, yc, 0.0) + u * g, -u)
                    });
                } else {
                    // Clockwise turn about (0, yc): the left side is the outer side.
                    push(1.5 * PI * g, 16, &|t| {
                        let phi = 1.5 * PI - PI * t;
                        let u = Vec3::new(phi.cos(), phi.sin(), 0.0);
                        (Vec3::new(0.0, yc, 0.0) + u * g, u)
                    });
                }
            }
        }
        let last = layers - 1;
        let (x_end, dir_end) = if last.is_multiple_of(2) {
            (leg, 1.0)
        } else {
            (0.0, -1.0)
        };
        centre.push((
            Vec3::new(x_end, 2.0 * g * last as f64, 0.0),
            Vec3::new(0.0, dir_end, 0.0),
        ));

        let cap_count = ((PI * hg / spacing).ceil() as usize).clamp(16, DENSE_MAX);
        let mut pts: Vec<Vec3> = centre.iter().map(|(c, n)| c - n * hg).collect();
        // End cap: round the far end from the right strand to the left strand.
        let (c_end, n_end) = centre[centre.len() - 1];
        let t_end = Vec3::new(dir_end, 0.0, 0.0);
        for i in 1..cap_count {
            let a = PI * i as f64 / cap_count as f64;
            pts.push(c_end + (t_end * a.sin() - n_end * a.cos()) * hg);
        }
        pts.extend(centre.iter().rev().map(|(c, n)| c + n * hg));
        // Start cap: round the start from the left strand back to the right strand.
        let (c0, n0) = centre[0];
        let t0 = Vec3::new(1.0, 0.0, 0.0);
        for i in 1..cap_count {
            let a = PI * i as f64 / cap_count as f64;
            pts.push(c0 + (n0 * a.cos() - t0 * a.sin()) * hg);
        }
        if signed_area_xy(&pts) < 0.0 {
            pts.reverse();
        }
        pts
    };
    Ok(fit_to_length(length_m, nodes, leg0, 2.0 * m, build))
}

/// The planar "flower" of a large coil stowed in a fairing: `petals` hairpin petals around
/// the origin in `z = 0`, a serpentine belt over `2 petals` circles of radius `gap/2` (the
/// tape's minimum bend radius for the default gap): outer caps centred at radius
/// `outer_radius − gap/2` on the angles `2πj/petals` (turned counter-clockwise) and inner
/// caps at radius `r_i + gap/2` half-way between them (turned clockwise), joined by their
/// crossing tangents. `outer_radius_m` is the wire's largest distance from the origin; the
/// inner radius `r_i` is fitted to the wire length (each petal's legs add about
/// `2 (outer − r_i)`). Non-adjacent wire is at least `gap` apart: within a petal the legs
/// part from the cap's diameter `gap`, and consecutive inner caps are `gap` apart when
/// `r_i ≥ gap / sin(π/petals) − gap/2` (checked).
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3`, `petals < 3`, a length is not positive and
/// finite, or the wire is too long for the petals in `outer_radius_m` (inner caps closer than
/// the gap) or too short (petals of no length).
pub fn flower_fold(
    length_m: f64,
    outer_radius_m: f64,
    petals: usize,
    gap_m: f64,
    nodes: usize,
) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("length_m", length_m)?;
    check_positive("outer_radius_m", outer_radius_m)?;
    check_positive("gap_m", gap_m)?;
    if petals < 3 {
        return Err(HoopError::param(
            "petals",
            format!("a flower needs at least 3 petals, got {petals}"),
        ));
    }
    let k = petals as f64;
    let rho = 0.5 * gap_m;
    let ri_min = flower_min_inner_radius(petals, gap_m);
    let spacing = dense_spacing(length_m, nodes, rho);
    let build = |ri: f64| flower_dense(outer_radius_m, ri, petals, rho, spacing);
    let ri_max = outer_radius_m - 4.0 * gap_m;
    if ri_max <= ri_min {
        return Err(HoopError::param(
            "outer_radius_m",
            format!(
                "{petals} petals of bend radius {rho} m need an outer radius above {:.4} m,                  got {outer_radius_m} m",
                ri_min + 4.0 * gap_m
            ),
        ));
    }
    let (l_long, l_short) = (
        polyline_length(&build(ri_min)),
        polyline_length(&build(ri_max)),
    );
    if length_m > l_long {
        return Err(HoopError::param(
            "length_m",
            format!(
                "a {length_m} m wire does not fit {petals} petals within radius {outer_radius_m}                  m (at most {l_long:.3} m with the inner caps {gap_m} m apart): more petals or                  a larger envelope"
            ),
        ));
    }
    if length_m < l_short {
        return Err(HoopError::param(
            "length_m",
            format!(
                "a {length_m} m wire is too short for {petals} petals reaching radius                  {outer_radius_m} m (at least {l_short:.3} m): fewer petals"
            ),
        ));
    }
    // the inner radius by bisection on the dense length (decreasing in r_i), then the
    // resampled polyline's perimeter fitted exactly
    let (mut lo, mut hi) = (ri_min, ri_max);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if polyline_length(&build(mid)) > length_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let ri = 0.5 * (lo + hi);
    let leg = outer_radius_m - ri;
    Ok(fit_to_length(length_m, nodes, leg, 2.0 * k, |leg| {
        build(outer_radius_m - leg)
    }))
}

/// The smallest inner wire radius (m) of a [`flower_fold`] of `petals` at `gap_m`: consecutive
/// inner caps (radius `gap/2`) `gap` apart, `r_i = gap / sin(π/petals) − gap/2`.
pub fn flower_min_inner_radius(petals: usize, gap_m: f64) -> f64 {
    gap_m / (PI / petals as f64).sin() - 0.5 * gap_m
}

/// The dense flower of [`flower_fold`]: inner wire radius `ri`, caps of radius `rho`.
fn flower_dense(ro: f64, ri: f64, petals: usize, rho: f64, spacing: f64) -> Vec<Vec3> {
    let k = petals as f64;
    let u = |a: f64| Vec3::new(a.cos(), a.sin(), 0.0);
    let rot90 = |v: Vec3| Vec3::new(-v.y, v.x, 0.0);
    // circles in order: outer cap j (CCW), inner cap j (CW), outer cap j+1, ...
    let centres: Vec<(Vec3, bool)> = (0..petals)
        .flat_map(|j| {
            let a = 2.0 * PI * j as f64 / k;
            [
                (u(a) * (ro - rho), true),
                (u(a + PI / k) * (ri + rho), false),
            ]
        })
        .collect();
    let m = centres.len();
    // the crossing tangent from circle i to circle i+1: (point leaving i, point reaching i+1)
    let tangents: Vec<(Vec3, Vec3)> = (0..m)
        .map(|i| {
            let ((a, ccw), (b, _)) = (centres[i], centres[(i + 1) % m]);
            let d = (b - a).norm();
            let e = (b - a) / d;
            let beta = (2.0 * rho / d).clamp(-1.0, 1.0).asin() * if ccw { 1.0 } else { -1.0 };
            let t = e * beta.cos() + rot90(e) * beta.sin();
            let n = rot90(t);
            if ccw {
                (a - n * rho, b + n * rho)
            } else {
                (a + n * rho, b - n * rho)
            }
        })
        .collect();
    let mut pts = Vec::new();
    for i in 0..m {
        let (c, ccw) = centres[i];
        // arc on circle i from the incoming tangent's end to the outgoing tangent's start
        let p_in = tangents[(i + m - 1) % m].1;
        let p_out = tangents[i].0;
        let (a0, a1) = (
            (p_in - c).y.atan2((p_in - c).x),
            (p_out - c).y.atan2((p_out - c).x),
        );
        let sweep = if ccw {
            (a1 - a0).rem_euclid(2.0 * PI)
        } else {
            -(a0 - a1).rem_euclid(2.0 * PI)
        };
        let count = ((sweep.abs() * rho / spacing).ceil() as usize).clamp(8, DENSE_MAX);
        for s in 0..count {
            pts.push(c + u(a0 + sweep * s as f64 / count as f64) * rho);
        }
        // the straight leg to the next circle
        let (q0, q1) = tangents[i];
        let count = (((q1 - q0).norm() / spacing).ceil() as usize).clamp(2, DENSE_MAX);
        for s in 0..count {
            pts.push(q0 + (q1 - q0) * (s as f64 / count as f64));
        }
    }
    pts
}

/// A smooth planar peanut, mirror-symmetric about both the x and y axes: the polar curve
/// `r(φ) = r0 (1 + waist cos 2φ)` in `z = 0`, counter-clockwise, first node on the +x axis,
/// scaled so that the perimeter is `length_m`.
///
/// The signed curvature is proportional to `r² + 2 r'² - r r''`, which at the waist
/// (`φ = ±π/2`) equals `r0² (1 - waist)(1 - 5 waist)`: for `waist > 0.2` the curve is concave
/// there and has 4 inflection points; for `waist <= 0.2` it is convex (an oval). The library
/// uses `waist = 0.35` ([`DEFAULT_WAIST`]).
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3`, `length_m` is not positive and finite, or `waist`
/// is not in `[0, 1)`.
pub fn peanut(length_m: f64, nodes: usize, waist: f64) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("length_m", length_m)?;
    if !(0.0..1.0).contains(&waist) {
        return Err(HoopError::param(
            "waist",
            format!("must be in [0, 1) (0.2 to 0.6 gives a peanut), got {waist}"),
        ));
    }
    Ok(polar_shape(length_m, nodes, |phi| {
        1.0 + waist * (2.0 * phi).cos()
    }))
}

/// A smooth planar closed curve with no mirror symmetry and several inflection points: the
/// polar curve `r(φ) = r0 (1 + 0.3 cos 2φ + 0.12 cos(3φ + 0.7) + 0.05 sin φ)` in `z = 0`,
/// counter-clockwise, first node on the +x axis, scaled so that the perimeter is `length_m`.
/// The odd harmonics break both mirror symmetries of the `cos 2φ` peanut; the curve is
/// concave on two stretches (4 inflection points).
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3` or `length_m` is not positive and finite.
pub fn asymmetric(length_m: f64, nodes: usize) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("length_m", length_m)?;
    Ok(polar_shape(length_m, nodes, |phi| {
        1.0 + 0.3 * (2.0 * phi).cos() + 0.12 * (3.0 * phi + 0.7).cos() + 0.05 * phi.sin()
    }))
}

/// Smooth step 0 → 1 on `u` in [0, 1] (zero slope at both ends).
fn smooth_step(u: f64) -> f64 {
    if u <= 0.0 {
        0.0
    } else if u >= 1.0 {
        1.0
    } else {
        0.5 * (1.0 - (PI * u).cos())
    }
}

/// Angular width of each step of the pop-up tent's transition sector (at most; see
/// [`pop_up_tent`]).
const TENT_STEP: f64 = PI / 9.0;

/// The wire wound as `loops` coaxial turns of radius `r` stacked along z, `gap_m` apart, one
/// continuous closed wire with the current in the same (counter-clockwise seen from +z) sense
/// in every turn.
///
/// Construction, by the azimuth φ that advances monotonically through `loops` full turns: turn
/// `k` lies flat at `z = k gap`, radius `r`, except in a transition sector at the end of each
/// revolution made of `loops + 1` steps of width `w = min(20°, 300° / (loops + 1))` (80° for
/// 3 loops):
///
/// 1. first step: the top turn moves radially out to `r + gap` at its own level; it is now
///    the return lead;
/// 2. next `loops - 1` steps, one each: the lower turns climb by one `gap` (smooth step) to the
///    level of the next turn, top-most first, so that a climbing turn always has the turn above
///    it already one level up and the turn below it still one level down; meanwhile the lead
///    descends on the outside, at radius `r + gap`, from `(loops - 1) gap` to `z = 0`;
/// 3. last step: the lead moves radially back in to `r` at `z = 0`, where the bottom turn
///    starts.
///
/// ```text
///   side view of the sector for 3 loops, azimuth increasing to the right
///             | out | climb 1 | climb 0 | in |
///   z = 2 gap ==top==.                              top turn, then the lead at r + gap
///                     '-._ lead (outside) _
///   z =   gap ==turn 1=====/                '-._
///   z =     0 ==turn 0=============/          '--== back in at r, z = 0: turn 0 starts
/// ```
///
/// Any two points of different turns differ by at least `gap` in z, except the lead during
/// its descent, which is `gap` further out; so non-adjacent wire is never closer than
/// `gap_m`. The xy-projection winds `loops` times. Radius `r ≈ length_m / (2π loops)` is
/// fitted to the wire length. The library uses 3 loops ([`DEFAULT_TENT_LOOPS`]).
///
/// # Errors
/// [`HoopError::Parameter`] if `nodes < 3`, `loops < 1`, `length_m` or `gap_m` is not positive
/// and finite, or the gap is too large for the turn radius (`r < 6 gap_m`).
pub fn pop_up_tent(length_m: f64, loops: usize, gap_m: f64, nodes: usize) -> Result<Vec<Vec3>> {
    check_nodes(nodes)?;
    check_positive("length_m", length_m)?;
    check_positive("gap_m", gap_m)?;
    if loops < 1 {
        return Err(HoopError::param("loops", "need at least 1 loop, got 0"));
    }
    let turns = loops as f64;
    let r0 = length_m / (2.0 * PI * turns);
    if r0 < 6.0 * gap_m {
        return Err(HoopError::param(
            "gap_m",
            format!(
                "gap {gap_m} m is too large for a {length_m} m coil in {loops} loops: the loop \
                 radius would be {r0:.4} m, at least 6 gaps are needed"
            ),
        ));
    }
    let g = gap_m;
    let spacing = dense_spacing(length_m, nodes, g);
    let w = TENT_STEP.min(5.0 * PI / 3.0 / (turns + 1.0));
    let a0 = 2.0 * PI - (turns + 1.0) * w;
    let build = |r: f64| {
        let total_angle = 2.0 * PI * turns;
        let count = ((length_m / spacing).ceil() as usize).clamp(256 * loops, DENSE_MAX);
        (0..count)
            .map(|i| {
                let psi = total_angle * i as f64 / count as f64;
                let k = ((psi / (2.0 * PI)).floor() as usize).min(loops - 1);
                let th = psi - 2.0 * PI * k as f64;
                let (rho, z) = if k + 1 < loops {
                    // Turn k climbs in step 1 + (loops - 2 - k) of the sector.
                    let start = a0 + w * (loops - 1 - k) as f64;
                    (r, g * (k as f64 + smooth_step((th - start) / w)))
                } else {
                    let out = smooth_step((th - a0) / w) - smooth_step((th - a0 - turns * w) / w);
                    let down = if loops > 1 {
                        1.0 - smooth_step((th - a0 - w) / ((turns - 1.0) * w))
                    } else {
                        0.0
                    };
                    (r + g * out, g * (turns - 1.0) * down)
                };
                Vec3::new(rho * th.cos(), rho * th.sin(), z)
            })
            .collect::<Vec<_>>()
    };
    Ok(fit_to_length(length_m, nodes, r0, 2.0 * PI * turns, build))
}

/// The standard fold library for a coil of 1 m deployed diameter (wire length π m, see
/// [`LIBRARY_LENGTH_M`]) folded with gap `gap_m` (m; [`DEFAULT_FOLD_GAP_M`] by default), each
/// shape with `nodes` nodes: `(file stem, one-line description, nodes)` for "circle",
/// "half_fold", "accordion3", "accordion5", "peanut", "asymmetric" and "pop_up_tent".
/// `hoop mesh` writes them as `meshes/<stem>.txt`. Node counts below 3 are raised to 3 (the
/// minimum closed loop); the gaps are only kept for node spacings (π m / `nodes`) not much
/// coarser than `gap_m`.
///
/// # Errors
/// [`HoopError::Parameter`] (key `gap_m`) if `gap_m` is not positive and finite or too large for
/// one of the folds (the pop-up tent's limit, π m / 36π ≈ 27.8 mm, is the tightest).
pub fn library(nodes: usize, gap_m: f64) -> Result<Vec<(&'static str, String, Vec<Vec3>)>> {
    let n = nodes.max(3);
    let l = LIBRARY_LENGTH_M;
    let g = gap_m;
    let circle_radius = l / (2.0 * n as f64 * (PI / n as f64).sin());
    let entries: [(&'static str, String, Result<Vec<Vec3>>); 7] = [
        (
            "circle",
            format!(
                "deployed circle, diameter 1 m, wire length pi m ({n} nodes, perimeter exactly pi m)"
            ),
            circle(circle_radius, n),
        ),
        (
            "half_fold",
            format!("circle folded in half over a diameter: two semicircles {g} m apart in z, joined by bends of diameter {g} m"),
            half_fold(l, g, n),
        ),
        (
            "accordion3",
            format!("racetrack ribbon of width {g} m zig-zag folded into 3 layers in the plane, strands {g} m apart"),
            accordion_fold(l, 3, g, n),
        ),
        (
            "accordion5",
            format!("racetrack ribbon of width {g} m zig-zag folded into 5 layers in the plane, strands {g} m apart"),
            accordion_fold(l, 5, g, n),
        ),
        (
            "peanut",
            format!("planar peanut r = r0 (1 + {DEFAULT_WAIST} cos 2phi): mirror-symmetric, 4 inflection points"),
            peanut(l, n, DEFAULT_WAIST),
        ),
        (
            "asymmetric",
            "planar r = r0 (1 + 0.3 cos 2phi + 0.12 cos(3phi + 0.7) + 0.05 sin phi): no symmetry, inflection points".to_string(),
            asymmetric(l, n),
        ),
        (
            "pop_up_tent",
            format!("{DEFAULT_TENT_LOOPS} coaxial turns {g} m apart in z, same current sense, closed by an outside return lead"),
            pop_up_tent(l, DEFAULT_TENT_LOOPS, g, n),
        ),
    ];
    entries
        .into_iter()
        .map(|(name, desc, shape)| shape.map(|pts| (name, desc, pts)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: usize = 256;

    fn segment_lengths(p: &[Vec3]) -> Vec<f64> {
        (0..p.len())
            .map(|i| (p[(i + 1) % p.len()] - p[i]).norm())
            .collect()
    }

    /// Smallest distance between nodes more than `min_arc` apart along the polyline.
    fn min_nonadjacent_distance(p: &[Vec3], min_arc: f64) -> f64 {
        let seg = segment_lengths(p);
        let total: f64 = seg.iter().sum();
        let mut cum = vec![0.0];
        for s in &seg {
            cum.push(cum[cum.len() - 1] + s);
        }
        let mut best = f64::INFINITY;
        for i in 0..p.len() {
            for j in (i + 1)..p.len() {
                let d_arc = (cum[j] - cum[i]).min(total - (cum[j] - cum[i]));
                if d_arc > min_arc {
                    best = best.min((p[i] - p[j]).norm());
                }
            }
        }
        best
    }

    /// Number of sign changes of the signed (about +z) turning around the closed polyline.
    fn curvature_sign_changes(p: &[Vec3]) -> usize {
        let n = p.len();
        let signs: Vec<f64> = (0..n)
            .map(|i| {
                let e1 = p[i] - p[(i + n - 1) % n];
                let e2 = p[(i + 1) % n] - p[i];
                e1.cross(&e2).z
            })
            .filter(|c| *c != 0.0)
            .map(f64::signum)
            .collect();
        (0..signs.len())
            .filter(|&i| signs[i] != signs[(i + 1) % signs.len()])
            .count()
    }

    fn point_segment_distance(q: Vec3, a: Vec3, b: Vec3) -> f64 {
        let e = b - a;
        let t = ((q - a).dot(&e) / e.dot(&e)).clamp(0.0, 1.0);
        (a + e * t - q).norm()
    }

    /// Largest distance from a node mirrored about the line through `c` at angle `alpha`
    /// (in the xy-plane) to the polyline.
    fn mirror_deviation(p: &[Vec3], c: Vec3, alpha: f64) -> f64 {
        let u = Vec3::new(alpha.cos(), alpha.sin(), 0.0);
        p.iter()
            .map(|q| {
                let d = q - c;
                let m = c + u * (2.0 * d.dot(&u)) - d;
                (0..p.len())
                    .map(|i| point_segment_distance(m, p[i], p[(i + 1) % p.len()]))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    fn centroid(p: &[Vec3]) -> Vec3 {
        p.iter().fold(Vec3::zeros(), |a, q| a + q) / p.len() as f64
    }

    /// Total signed turning of the xy-projection, in turns.
    fn xy_turns(p: &[Vec3]) -> f64 {
        let n = p.len();
        let turning: f64 = (0..n)
            .map(|i| {
                let a = p[(i + n - 1) % n];
                let b = p[i];
                let c = p[(i + 1) % n];
                let e1 = Vec3::new(b.x - a.x, b.y - a.y, 0.0);
                let e2 = Vec3::new(c.x - b.x, c.y - b.y, 0.0);
                e1.cross(&e2).z.atan2(e1.dot(&e2))
            })
            .sum();
        turning / (2.0 * PI)
    }

    #[test]
    fn library_has_seven_shapes_with_the_right_length_spacing_and_gap() {
        let lib = library(N, DEFAULT_FOLD_GAP_M).unwrap();
        let names: Vec<&str> = lib.iter().map(|(n, _, _)| *n).collect();
        assert_eq!(
            names,
            [
                "circle",
                "half_fold",
                "accordion3",
                "accordion5",
                "peanut",
                "asymmetric",
                "pop_up_tent"
            ]
        );
        for (name, desc, p) in &lib {
            assert!(!desc.is_empty());
            assert_eq!(p.len(), N, "{name}");
            assert!(p.iter().all(|q| q.iter().all(|c| c.is_finite())), "{name}");
            let len = polyline_length(p);
            assert!((len - PI).abs() <= 1e-3 * PI, "{name}: length {len}");
            assert!((len - PI).abs() <= 1e-9 * PI, "{name}: length {len} (fit)");
            let seg = segment_lengths(p);
            let max = seg.iter().cloned().fold(0.0, f64::max);
            let min = seg.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(max / min < 1.05, "{name}: segment ratio {}", max / min);
            let d = min_nonadjacent_distance(p, 2.0 * DEFAULT_FOLD_GAP_M);
            assert!(d >= 0.99 * DEFAULT_FOLD_GAP_M, "{name}: min distance {d}");
            // First node not repeated at the end.
            assert!((p[0] - p[N - 1]).norm() > 0.5 * min, "{name}");
        }
    }

    #[test]
    fn spacing_and_gap_hold_for_other_node_counts() {
        for n in [200, 300, 512, 1000] {
            for (name, _, p) in library(n, DEFAULT_FOLD_GAP_M).unwrap() {
                let seg = segment_lengths(&p);
                let max = seg.iter().cloned().fold(0.0, f64::max);
                let min = seg.iter().cloned().fold(f64::INFINITY, f64::min);
                assert!(max / min < 1.05, "{name} n={n}: ratio {}", max / min);
                assert!((polyline_length(&p) - PI).abs() < 1e-9, "{name} n={n}");
                let d = min_nonadjacent_distance(&p, 2.0 * DEFAULT_FOLD_GAP_M);
                assert!(
                    d >= 0.99 * DEFAULT_FOLD_GAP_M,
                    "{name} n={n}: min distance {d}"
                );
            }
        }
    }

    #[test]
    fn planar_shapes_are_planar_and_counter_clockwise() {
        for (name, _, p) in library(N, DEFAULT_FOLD_GAP_M).unwrap() {
            if matches!(name, "half_fold" | "pop_up_tent") {
                continue;
            }
            assert!(p.iter().all(|q| q.z == 0.0), "{name}");
            assert!(signed_area_xy(&p) > 0.0, "{name}");
        }
    }

    #[test]
    fn circle_is_exact() {
        let p = circle(0.5, 8).unwrap();
        assert_eq!(p.len(), 8);
        assert!((p[0] - Vec3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
        assert!((p[2] - Vec3::new(0.0, 0.5, 0.0)).norm() < 1e-15);
        assert!(p.iter().all(|q| (q.norm() - 0.5).abs() < 1e-15));
    }

    #[test]
    fn half_fold_halves_are_stacked_one_gap_apart() {
        let g = 0.01;
        let p = half_fold(PI, g, N).unwrap();
        let zmax = p.iter().map(|q| q.z).fold(f64::MIN, f64::max);
        let zmin = p.iter().map(|q| q.z).fold(f64::MAX, f64::min);
        assert!((zmax - zmin - g).abs() < 1e-6, "{zmax} {zmin}");
        // Most nodes lie on one of the two levels, about half on each.
        let top = p.iter().filter(|q| (q.z - zmax).abs() < 1e-9).count();
        let bottom = p.iter().filter(|q| (q.z - zmin).abs() < 1e-9).count();
        assert!(
            top > 100 && bottom > 100 && top + bottom > N - 8,
            "{top} {bottom}"
        );
        // Folded about the y axis: a semicircle of radius ~ (pi - pi g) / 2 pi.
        let r = (PI - PI * g) / (2.0 * PI);
        let ymax = p.iter().map(|q| q.y).fold(f64::MIN, f64::max);
        assert!((ymax - r).abs() < 5e-3 * r, "{ymax} vs {r}");
        assert!(p.iter().all(|q| q.x >= -0.5 * g - 1e-9));
    }

    #[test]
    fn accordion_has_the_requested_layers_and_works_for_any_count() {
        let g = 0.01;
        for layers in 1..=7 {
            let p = accordion_fold(PI, layers, g, N).unwrap();
            assert!((polyline_length(&p) - PI).abs() < 1e-9);
            let d = min_nonadjacent_distance(&p, 2.0 * g);
            assert!(d >= 0.99 * g, "layers={layers}: {d}");
            let ymax = p.iter().map(|q| q.y).fold(f64::MIN, f64::max);
            let ymin = p.iter().map(|q| q.y).fold(f64::MAX, f64::min);
            // Ribbon width g, ribbon centres 2g apart: total height (2 layers - 1) g.
            let h = (2.0 * layers as f64 - 1.0) * g;
            assert!(
                (ymax - ymin - h).abs() < 0.02 * h + 1e-4,
                "layers={layers}: {}",
                ymax - ymin
            );
            let seg = segment_lengths(&p);
            let max = seg.iter().cloned().fold(0.0, f64::max);
            let min = seg.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(max / min < 1.05, "layers={layers}: {}", max / min);
        }
    }

    #[test]
    fn peanut_has_four_inflections_and_both_mirror_symmetries() {
        let p = peanut(PI, N, DEFAULT_WAIST).unwrap();
        assert_eq!(curvature_sign_changes(&p), 4);
        let c = centroid(&p);
        assert!(c.norm() < 1e-6, "{c}");
        let dx = mirror_deviation(&p, c, 0.0);
        let dy = mirror_deviation(&p, c, 0.5 * PI);
        assert!(dx < 1e-4 && dy < 1e-4, "{dx} {dy}");
        // An oval (waist <= 0.2) has no inflections.
        assert_eq!(curvature_sign_changes(&peanut(PI, N, 0.15).unwrap()), 0);
    }

    #[test]
    fn asymmetric_has_inflections_and_no_mirror_axis() {
        let p = asymmetric(PI, N).unwrap();
        let changes = curvature_sign_changes(&p);
        assert!(changes >= 2, "{changes}");
        let c = centroid(&p);
        let best = (0..360)
            .map(|k| mirror_deviation(&p, c, PI * k as f64 / 360.0))
            .fold(f64::INFINITY, f64::min);
        assert!(best > 5e-3, "best mirror deviation {best}");
    }

    #[test]
    fn pop_up_tent_winds_loops_times_and_stacks_turns() {
        let g = 0.01;
        for loops in [1, 2, 3, 4] {
            let p = pop_up_tent(PI, loops, g, N).unwrap();
            let turns = xy_turns(&p);
            assert!(
                (turns - loops as f64).abs() < 0.01,
                "loops={loops}: {turns}"
            );
            let zmax = p.iter().map(|q| q.z).fold(f64::MIN, f64::max);
            assert!(
                (zmax - (loops as f64 - 1.0) * g).abs() < 1e-9 + 1e-6 * zmax,
                "{zmax}"
            );
            let d = min_nonadjacent_distance(&p, 2.0 * g);
            assert!(d >= 0.99 * g, "loops={loops}: {d}");
        }
        // Library default.
        let p = pop_up_tent(PI, DEFAULT_TENT_LOOPS, g, N).unwrap();
        assert!((xy_turns(&p) - 3.0).abs() < 0.01);
    }

    #[test]
    fn resampling_helpers() {
        let dense = circle(1.0, 10_000).unwrap();
        let p = resample_uniform(&dense, 100);
        assert_eq!(p.len(), 100);
        assert_eq!(p[0], dense[0]);
        let seg = segment_lengths(&p);
        let max = seg.iter().cloned().fold(0.0, f64::max);
        let min = seg.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(max / min < 1.0 + 1e-6);
        let q = resample_equal_chords(&dense, 100);
        assert_eq!(q.len(), 100);
        let seg = segment_lengths(&q);
        let max = seg.iter().cloned().fold(0.0, f64::max);
        let min = seg.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(max / min < 1.0 + 1e-6, "{}", max / min);
        let mut s = q.clone();
        scale_to_length(&mut s, 2.0);
        assert!((polyline_length(&s) - 2.0).abs() < 1e-12);
        assert!(resample_uniform(&[], 5).is_empty());
        assert_eq!(resample_uniform(&[Vec3::zeros(); 4], 3).len(), 3);
        assert_eq!(polyline_length(&[Vec3::zeros()]), 0.0);
        // A unit square: perimeter 4.
        let sq = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        assert!((polyline_length(&sq) - 4.0).abs() < 1e-15);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        use crate::error::HoopError;
        let key = |r: Result<Vec<Vec3>>| match r {
            Err(HoopError::Parameter { key, .. }) => key,
            other => panic!("expected a parameter error, got {other:?}"),
        };
        assert_eq!(key(circle(1.0, 2)), "nodes");
        assert_eq!(key(circle(-1.0, 8)), "radius_m");
        assert_eq!(key(circle(f64::NAN, 8)), "radius_m");
        assert_eq!(key(half_fold(PI, 0.01, 0)), "nodes");
        assert_eq!(key(half_fold(0.0, 0.01, 64)), "length_m");
        assert_eq!(key(half_fold(PI, -0.01, 64)), "gap_m");
        assert_eq!(key(half_fold(PI, 0.5, 64)), "gap_m");
        assert_eq!(key(accordion_fold(PI, 0, 0.01, 64)), "layers");
        assert_eq!(key(accordion_fold(PI, 3, 0.2, 64)), "gap_m");
        assert_eq!(key(accordion_fold(f64::INFINITY, 3, 0.01, 64)), "length_m");
        assert_eq!(key(peanut(PI, 64, 1.0)), "waist");
        assert_eq!(key(peanut(PI, 64, -0.1)), "waist");
        assert_eq!(key(peanut(PI, 1, 0.3)), "nodes");
        assert_eq!(key(asymmetric(-1.0, 64)), "length_m");
        assert_eq!(key(pop_up_tent(PI, 0, 0.01, 64)), "loops");
        assert_eq!(key(pop_up_tent(PI, 3, 0.05, 64)), "gap_m");
        let err = accordion_fold(PI, 3, 0.2, 64).unwrap_err().to_string();
        assert!(err.contains("too large"), "{err}");
        // the library reports a gap too large for any of its folds (the pop-up tent's limit is
        // π m / 36π = 27.8 mm)
        assert!(
            matches!(library(64, 0.03), Err(HoopError::Parameter { key, .. }) if key == "gap_m")
        );
        assert!(
            matches!(library(64, 0.0), Err(HoopError::Parameter { key, .. }) if key == "gap_m")
        );
        assert!(library(64, 0.027).is_ok());
    }

    #[test]
    fn coarse_and_tiny_node_counts_do_not_panic() {
        for n in [3, 4, 7, 16, 50] {
            let lib = library(n, DEFAULT_FOLD_GAP_M).unwrap();
            assert_eq!(lib.len(), 7);
            for (name, _, p) in lib {
                assert_eq!(p.len(), n, "{name}");
                assert!(p.iter().all(|q| q.iter().all(|c| c.is_finite())), "{name}");
            }
        }
        assert_eq!(library(0, DEFAULT_FOLD_GAP_M).unwrap()[0].2.len(), 3);
    }
}
