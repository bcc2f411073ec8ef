//! Closed polyline coils: arc length, tangents, curvature, inflection points, clearance.
//!
//! A coil is a closed loop of `N >= 3` nodes `r_0 .. r_{N-1}`; segment `i` runs from `r_i` to
//! `r_{i+1}` (indices mod N) and carries the current in that direction.

pub mod folds;
pub mod mesh;
pub mod rigid_motion;
pub mod spline;
pub mod stowage;

use crate::error::{HoopError, Result};
use crate::Vec3;

/// A closed polyline coil centre-line (metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    nodes: Vec<Vec3>,
}

/// An inflection point: a sign change of the signed curvature of a planar coil.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Inflection {
    /// Arc length from node 0 along the loop, m (linearly interpolated between nodes).
    pub s: f64,
    /// The node before the sign change.
    pub node: usize,
}

/// Discrete curvature of a coil at its nodes.
#[derive(Debug, Clone)]
pub struct Curvature {
    /// Curvature magnitude at each node, 1/m: that of the circle through the node and its two
    /// neighbours, `κ_i = 2 |e_{i-1} × e_i| / (|e_{i-1}| |e_i| |e_{i-1} + e_i|)`.
    pub kappa: Vec<f64>,
    /// Unit principal normal at each node (towards the centre of curvature); zero where κ = 0.
    pub normal: Vec<Vec3>,
    /// Signed curvature for a planar coil (positive when the loop turns counter-clockwise about
    /// the plane normal); `None` for a non-planar coil.
    pub signed: Option<Vec<f64>>,
    /// The plane normal used for the sign (unit), for a planar coil.
    pub plane_normal: Option<Vec3>,
}

impl Polyline {
    /// Build a coil from its nodes, checking: at least 3 nodes, all coordinates finite, and no
    /// two consecutive nodes (including last-first) coincident (closer than 1e-12 × perimeter).
    pub fn new(nodes: Vec<Vec3>) -> Result<Self> {
        Self::new_named(nodes, "coil")
    }

    /// As [`Polyline::new`], naming the coil in error messages.
    pub fn new_named(nodes: Vec<Vec3>, name: &str) -> Result<Self> {
        if nodes.len() < 3 {
            return Err(HoopError::geometry(
                name,
                format!("a coil needs at least 3 nodes, found {}", nodes.len()),
            ));
        }
        for (i, r) in nodes.iter().enumerate() {
            if !(r.x.is_finite() && r.y.is_finite() && r.z.is_finite()) {
                return Err(HoopError::geometry(
                    name,
                    format!(
                        "node {i} has a non-finite coordinate ({}, {}, {})",
                        r.x, r.y, r.z
                    ),
                ));
            }
        }
        let n = nodes.len();
        let perim: f64 = (0..n).map(|i| (nodes[(i + 1) % n] - nodes[i]).norm()).sum();
        for i in 0..n {
            let j = (i + 1) % n;
            if (nodes[j] - nodes[i]).norm() <= 1e-12 * perim.max(f64::MIN_POSITIVE) {
                return Err(HoopError::geometry(
                    name,
                    format!("nodes {i} and {j} coincide (consecutive nodes must be distinct)"),
                ));
            }
        }
        Ok(Polyline { nodes })
    }

    /// The nodes (m).
    pub fn nodes(&self) -> &[Vec3] {
        &self.nodes
    }

    /// The nodes (m), taking the coil apart.
    pub fn into_nodes(self) -> Vec<Vec3> {
        self.nodes
    }

    /// Number of nodes (= number of segments).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a coil has at least 3 nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Node `i` (index taken mod N).
    pub fn node(&self, i: usize) -> Vec3 {
        self.nodes[i % self.nodes.len()]
    }

    /// Segment vector `e_i = r_{i+1} - r_i` (m).
    pub fn edge(&self, i: usize) -> Vec3 {
        self.node(i + 1) - self.node(i)
    }

    /// Segment lengths `|e_i|` (m).
    pub fn segment_lengths(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.edge(i).norm()).collect()
    }

    /// Perimeter (m).
    pub fn perimeter(&self) -> f64 {
        self.segment_lengths().iter().sum()
    }

    /// Arc length at each node, `s_0 = 0`, with `N + 1` entries (the last is the perimeter).
    pub fn arc_length(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(self.len() + 1);
        let mut acc = 0.0;
        s.push(0.0);
        for h in self.segment_lengths() {
            acc += h;
            s.push(acc);
        }
        s
    }

    /// Unit tangent of each segment.
    pub fn segment_tangents(&self) -> Vec<Vec3> {
        (0..self.len()).map(|i| self.edge(i).normalize()).collect()
    }

    /// Vector area `A = ½ ∮ r × dl` (m²); its direction is the right-hand normal of the current.
    pub fn area_vector(&self) -> Vec3 {
        let c = self.centroid();
        (0..self.len())
            .map(|i| (self.node(i) - c).cross(&(self.node(i + 1) - c)))
            .sum::<Vec3>()
            * 0.5
    }

    /// Length-weighted centroid of the wire (m).
    pub fn centroid(&self) -> Vec3 {
        let mut c = Vec3::zeros();
        let mut w = 0.0;
        for i in 0..self.len() {
            let h = self.edge(i).norm();
            c += (self.node(i) + self.node(i + 1)) * (0.5 * h);
            w += h;
        }
        c / w
    }

    /// The unit plane normal if the coil is planar to within `tol` × perimeter, else `None`.
    /// The normal is the direction of [`Polyline::area_vector`] (right-hand rule with the current).
    pub fn plane_normal(&self, tol: f64) -> Option<Vec3> {
        let a = self.area_vector();
        let n = if a.norm() > 0.0 {
            a.normalize()
        } else {
            return None;
        };
        let c = self.centroid();
        let p = self.perimeter();
        let flat = self.nodes.iter().all(|r| (r - c).dot(&n).abs() <= tol * p);
        flat.then_some(n)
    }

    /// Discrete curvature at the nodes (circumscribed circle of each node and its neighbours).
    pub fn curvature(&self) -> Curvature {
        let n = self.len();
        let plane = self.plane_normal(1e-9);
        let mut kappa = vec![0.0; n];
        let mut normal = vec![Vec3::zeros(); n];
        let mut signed = plane.map(|_| vec![0.0; n]);
        for i in 0..n {
            let e0 = self.edge(i + n - 1);
            let e1 = self.edge(i);
            let cr = e0.cross(&e1);
            let k = 2.0 * cr.norm() / (e0.norm() * e1.norm() * (e0 + e1).norm());
            kappa[i] = k;
            let dt = e1.normalize() - e0.normalize();
            if dt.norm() > 0.0 {
                normal[i] = dt.normalize();
            }
            if let (Some(s), Some(pn)) = (signed.as_mut(), plane) {
                s[i] = if cr.dot(&pn) >= 0.0 { k } else { -k };
            }
        }
        Curvature {
            kappa,
            normal,
            signed,
            plane_normal: plane,
        }
    }

    /// Inflection points of a planar coil: sign changes of the signed curvature between
    /// consecutive nodes, located by linear interpolation in arc length. Empty for non-planar coils.
    pub fn inflections(&self) -> Vec<Inflection> {
        let Some(k) = self.curvature().signed else {
            return Vec::new();
        };
        let s = self.arc_length();
        sign_changes(&k, &s)
    }

    /// Translate every node by `d` (m).
    pub fn translated(&self, d: Vec3) -> Polyline {
        Polyline {
            nodes: self.nodes.iter().map(|r| r + d).collect(),
        }
    }

    /// Rotate every node about the origin.
    pub fn rotated(&self, rot: &nalgebra::Rotation3<f64>) -> Polyline {
        Polyline {
            nodes: self.nodes.iter().map(|r| rot * r).collect(),
        }
    }
}

/// Zeros of a periodic nodal function `f` (values at nodes with arc lengths `s`, `s.len() = N+1`),
/// located by linear interpolation between nodes where `f` changes sign.
pub fn sign_changes(f: &[f64], s: &[f64]) -> Vec<Inflection> {
    let n = f.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (f[i], f[(i + 1) % n]);
        if (a < 0.0 && b >= 0.0) || (a >= 0.0 && b < 0.0) {
            if a == 0.0 && b >= 0.0 {
                continue;
            }
            let t = if a == b { 0.0 } else { a / (a - b) };
            out.push(Inflection {
                s: s[i] + t * (s[i + 1] - s[i]),
                node: i,
            });
        }
    }
    out
}

/// Shortest periodic distance between two arc-length positions on a loop of perimeter `p`.
pub fn periodic_distance(s1: f64, s2: f64, p: f64) -> f64 {
    let d = (s1 - s2).rem_euclid(p);
    d.min(p - d)
}

/// Closest distance between segments `[p0,p1]` and `[q0,q1]` (m), with the parameters
/// `(u, v)` in [0,1] of the closest points.
pub fn segment_segment_distance(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3) -> (f64, f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (mut s, mut t);
    let c = d1.dot(&r);
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    s = if denom > 1e-300 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    let dist = (p0 + d1 * s - (q0 + d2 * t)).norm();
    (dist, s, t)
}

/// The closest approach between non-adjacent parts of one coil.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Clearance {
    /// Centre-line distance (m).
    pub distance_m: f64,
    /// The two segments.
    pub segments: (usize, usize),
}

/// The closest approach between two different closed loops.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LoopClearance {
    /// Centre-line distance (m), segment to segment.
    pub distance_m: f64,
    /// The two loops (indices into the list given).
    pub loops: (usize, usize),
    /// Their segments.
    pub segments: (usize, usize),
}

/// The smallest centre-line distance between different closed loops (m), segment to segment
/// (so two wires that cross between nodes are seen crossing), with the loops and segments that
/// realise it; `None` for fewer than two loops. Every segment pair of every loop pair: the
/// loops of rigid coils have tens of nodes.
pub fn loops_clearance(loops: &[&[Vec3]]) -> Option<LoopClearance> {
    let mut best: Option<LoopClearance> = None;
    for a in 0..loops.len() {
        for b in a + 1..loops.len() {
            let (la, lb) = (loops[a], loops[b]);
            for i in 0..la.len() {
                let (p0, p1) = (la[i], la[(i + 1) % la.len()]);
                for j in 0..lb.len() {
                    let (q0, q1) = (lb[j], lb[(j + 1) % lb.len()]);
                    let d = segment_segment_distance(p0, p1, q0, q1).0;
                    if best.is_none_or(|c| d < c.distance_m) {
                        best = Some(LoopClearance {
                            distance_m: d,
                            loops: (a, b),
                            segments: (i, j),
                        });
                    }
                }
            }
        }
    }
    best
}

/// A multiply-rotate hasher for the integer cell keys of [`near_pairs`] (std's SipHash was a
/// fifth of an Expand step).
#[derive(Default)]
struct Fx(u64);

impl std::hash::Hasher for Fx {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, w: u64) {
        self.0 = (self.0.rotate_left(5) ^ w).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_i64(&mut self, w: i64) {
        self.write_u64(w as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

type FxBuild = std::hash::BuildHasherDefault<Fx>;

/// Pairs of segments `(i, j)`, `i < j`, whose arc-length intervals are more than `arc_gap_m`
/// apart along the wire and whose midpoints share or neighbour a grid cell of size
/// `h_max + reach_m`: every pair closer than `reach_m` is among them. O(N) for a well-spread coil.
pub fn near_pairs(coil: &Polyline, arc_gap_m: f64, reach_m: f64) -> Vec<(usize, usize)> {
    use std::collections::HashMap;
    let n = coil.len();
    let s = coil.arc_length();
    let p = s[n];
    let hmax = coil.segment_lengths().iter().cloned().fold(0.0, f64::max);
    let cell = (hmax + reach_m).max(1e-12);
    let key = |r: Vec3| -> (i64, i64, i64) {
        (
            (r.x / cell).floor() as i64,
            (r.y / cell).floor() as i64,
            (r.z / cell).floor() as i64,
        )
    };
    let mids: Vec<Vec3> = (0..n)
        .map(|i| (coil.node(i) + coil.node(i + 1)) * 0.5)
        .collect();
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>, FxBuild> = HashMap::default();
    for (i, m) in mids.iter().enumerate() {
        grid.entry(key(*m)).or_default().push(i);
    }
    let mut out = Vec::new();
    for (i, m) in mids.iter().enumerate() {
        let (kx, ky, kz) = key(*m);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&(kx + dx, ky + dy, kz + dz)) else {
                        continue;
                    };
                    for &j in list {
                        if j <= i {
                            continue;
                        }
                        let gap1 = s[j] - s[i + 1];
                        let gap2 = p - s[j + 1] + s[i];
                        if gap1.min(gap2) > arc_gap_m {
                            out.push((i, j));
                        }
                    }
                }
            }
        }
    }
    // a fixed order: the grid's hash order must not change results from run to run
    out.sort_unstable();
    out
}

/// Minimum centre-line distance between parts of a coil that are more than `arc_gap_m` apart
/// along the wire (segments whose arc-length intervals are separated by more than that).
/// Returns `None` if no pair qualifies within `search_radius_m`.
pub fn min_clearance(coil: &Polyline, arc_gap_m: f64, search_radius_m: f64) -> Option<Clearance> {
    let mut best: Option<Clearance> = None;
    for (i, j) in near_pairs(coil, arc_gap_m, search_radius_m) {
        let (d, _, _) = segment_segment_distance(
            coil.node(i),
            coil.node(i + 1),
            coil.node(j),
            coil.node(j + 1),
        );
        if d <= search_radius_m && best.is_none_or(|b| d < b.distance_m) {
            best = Some(Clearance {
                distance_m: d,
                segments: (i, j),
            });
        }
    }
    best
}

/// The turning angle between unit tangents `a` and `b` (rad, in [0, π]), by `atan2` (accurate
/// near 0 and π).
pub fn turning_angle(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The unit normal of a closed loop of nodes `x` (m), the direction of its vector area
/// `Σ (x_i − c) × (x_{i+1} − c)` about the point `c`; `ẑ` for a loop that encloses no area.
pub fn area_normal(x: &[Vec3], c: Vec3) -> Vec3 {
    let n = x.len();
    let area: Vec3 = (0..n)
        .map(|i| (x[i] - c).cross(&(x[(i + 1) % n] - c)))
        .sum();
    if area.norm() > 0.0 {
        area.normalize()
    } else {
        Vec3::z()
    }
}

/// Radius of the best-fit circle of points in the plane normal to `n` (algebraic fit), m.
pub fn best_fit_radius(x: &[Vec3], n: Vec3) -> f64 {
    let c: Vec3 = x.iter().sum::<Vec3>() / x.len() as f64;
    let u = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = (u - n * n.dot(&u)).normalize();
    let e2 = n.cross(&e1);
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for p in x {
        let d = p - c;
        let (px, py) = (d.dot(&e1), d.dot(&e2));
        let row = nalgebra::Vector3::new(px, py, 1.0);
        let rhs = -(px * px + py * py);
        a += row * row.transpose();
        b += row * rhs;
    }
    match a.lu().solve(&b) {
        Some(s) => (0.25 * (s[0] * s[0] + s[1] * s[1]) - s[2]).max(0.0).sqrt(),
        None => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(n: usize, r: f64) -> Polyline {
        let nodes = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect();
        Polyline::new(nodes).unwrap()
    }

    #[test]
    fn circle_curvature_is_exact() {
        let c = circle(37, 0.5);
        let k = c.curvature();
        for (i, &ki) in k.kappa.iter().enumerate() {
            assert!((ki - 2.0).abs() < 1e-12, "node {i}: {ki}");
            assert!(k.signed.as_ref().unwrap()[i] > 0.0);
            // normal points to the centre
            assert!((k.normal[i] + c.node(i).normalize()).norm() < 1e-12);
        }
        assert!(c.inflections().is_empty());
    }

    #[test]
    fn rejects_bad_nodes() {
        let z = Vec3::zeros();
        assert!(Polyline::new(vec![z, Vec3::x()]).is_err());
        assert!(Polyline::new(vec![z, z, Vec3::x()]).is_err());
        assert!(Polyline::new(vec![z, Vec3::x(), Vec3::new(f64::NAN, 0.0, 0.0)]).is_err());
    }

    #[test]
    fn segment_distance_parallel_and_skew() {
        let (d, _, _) = segment_segment_distance(
            Vec3::zeros(),
            Vec3::x(),
            Vec3::new(0.0, 0.3, 0.0),
            Vec3::new(1.0, 0.3, 0.0),
        );
        assert!((d - 0.3).abs() < 1e-15);
        let (d, u, v) = segment_segment_distance(
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, -1.0, 0.2),
            Vec3::new(0.0, 1.0, 0.2),
        );
        assert!((d - 0.2).abs() < 1e-15 && (u - 0.5).abs() < 1e-15 && (v - 0.5).abs() < 1e-15);
    }

    #[test]
    fn ellipse_inflection_free_and_area() {
        let c = circle(400, 1.0);
        let a = c.area_vector();
        let exact = 0.5 * 400.0 * (2.0 * std::f64::consts::PI / 400.0).sin();
        assert!((a.z - exact).abs() < 1e-12);
    }
}
