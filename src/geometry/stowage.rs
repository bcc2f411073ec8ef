//! Stowage of a coil larger than its launch fairing (seed §1.1.2): the fold of a coil of a
//! given deployed diameter that fits a cylindrical envelope (the fairing's usable diameter and
//! height) with every bend at or above the tape's minimum bend radius and every layer a gap
//! apart ([`crate::geometry::folds`]).
//!
//! Patterns:
//! - `flower`: [`folds::flower_fold`] in the fairing's cross-section (the `z = 0` plane of the
//!   coil frame is across the fairing axis): hairpin petals reaching the envelope radius less
//!   the wire radius; the fewest petals whose inner caps keep twice the gap's minimum radius
//!   (a crowded centre packs legs the gap apart over their whole length), unless given.
//! - `accordion`: [`folds::accordion_fold`] in a plane through the fairing axis (the coil
//!   frame's x along the axis, y across): the fewest layers whose legs fit the height, the
//!   stack across the diameter, unless given.
//!
//! Either way the result is checked: the wire inside the envelope, the tightest bend at least
//! `gap/2` (to resampling), non-adjacent wire at least `gap` apart.

use super::folds;
use super::{min_clearance, Polyline};
use crate::error::{HoopError, Result};
use crate::Vec3;
use std::f64::consts::PI;

/// A stowage pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Pattern {
    /// Hairpin petals in the fairing's cross-section.
    Flower,
    /// A planar zig-zag through the fairing axis.
    Accordion,
}

impl std::str::FromStr for Pattern {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "flower" => Ok(Pattern::Flower),
            "accordion" => Ok(Pattern::Accordion),
            _ => Err(format!(
                "unknown stowage pattern `{s}`: expected `flower` or `accordion`"
            )),
        }
    }
}

impl Pattern {
    /// `"flower"` or `"accordion"`.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::Flower => "flower",
            Pattern::Accordion => "accordion",
        }
    }

    /// What its count counts: `"petals"` or `"layers"`.
    pub fn counts(self) -> &'static str {
        match self {
            Pattern::Flower => "petals",
            Pattern::Accordion => "layers",
        }
    }

    /// The coil-frame axis along the fairing's axis: `"z"` (flower) or `"x"` (accordion).
    pub fn axis(self) -> &'static str {
        match self {
            Pattern::Flower => "z",
            Pattern::Accordion => "x",
        }
    }
}

/// The cylindrical envelope the stowed coil must fit (m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Envelope {
    /// Usable diameter (m).
    pub diameter_m: f64,
    /// Usable height (m).
    pub height_m: f64,
}

/// What to stow.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StowSpec {
    /// Deployed coil diameter (m): wire length `π D`.
    pub diameter_m: f64,
    /// The envelope.
    pub envelope: Envelope,
    /// Layer gap and tip bend diameter (m), the tape's minimum bend diameter by default.
    pub gap_m: f64,
    /// Radius of the winding bundle (m).
    pub wire_radius_m: f64,
    /// Nodes of the mesh.
    pub nodes: usize,
    /// Petals (flower) or layers (accordion); `None`: the fewest that fit.
    pub count: Option<usize>,
}

/// A stowed coil.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Stowed {
    /// The pattern.
    pub pattern: Pattern,
    /// Petals or layers.
    pub count: usize,
    /// Nodes in the coil frame (m).
    #[serde(skip)]
    pub nodes: Vec<Vec3>,
    /// Wire length (m).
    pub length_m: f64,
    /// Bounding box of the wire's centre line in the coil frame (m).
    pub extent_m: [f64; 3],
    /// Largest distance of the centre line from the fairing axis (m).
    pub radial_extent_m: f64,
    /// Extent along the fairing axis (m).
    pub axial_extent_m: f64,
    /// Tightest bend radius of the polyline (m), from the discrete curvature.
    pub min_bend_radius_m: f64,
    /// Smallest distance between non-adjacent parts (m).
    pub min_clearance_m: f64,
}

fn bad(key: &str, reason: impl Into<String>) -> HoopError {
    HoopError::param(key, reason)
}

/// Fold a coil of `spec.diameter_m` into `spec.envelope` with `pattern`.
///
/// # Errors
/// [`HoopError::Parameter`] naming the input when a value is not positive and finite, or when
/// the envelope cannot hold the coil (with the reason: the petals or layers that would be
/// needed), or when the nodes are too few to follow the bends.
pub fn stow(pattern: Pattern, spec: &StowSpec) -> Result<Stowed> {
    for (key, v) in [
        ("diameter", spec.diameter_m),
        ("fairing-diameter", spec.envelope.diameter_m),
        ("fairing-height", spec.envelope.height_m),
        ("fold-gap", spec.gap_m),
        ("wire-radius", spec.wire_radius_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(
                key,
                format!("must be a positive finite length in m, got {v}"),
            ));
        }
    }
    let (g, a) = (spec.gap_m, spec.wire_radius_m);
    if g <= 2.0 * a {
        return Err(bad(
            "fold-gap",
            format!("{g} m leaves no room between layers of wire of radius {a} m (need > 2a)"),
        ));
    }
    let length = PI * spec.diameter_m;
    // resolving the bends: a cap of radius g/2 needs a few segments
    let h = length / spec.nodes as f64;
    if h > 0.5 * g {
        return Err(bad(
            "nodes",
            format!(
                "{} nodes give {h:.4} m segments on a {length:.3} m wire: the {g} m bends need \
                 segments of at most gap/2 = {:.4} m, at least {} nodes",
                spec.nodes,
                0.5 * g,
                (length / (0.5 * g)).ceil()
            ),
        ));
    }
    let env = spec.envelope;
    let (nodes, count) = match pattern {
        Pattern::Flower => {
            if env.height_m < 2.0 * a {
                return Err(bad(
                    "fairing-height",
                    format!("{} m is thinner than the wire (2a)", env.height_m),
                ));
            }
            let ro = 0.5 * env.diameter_m - a;
            let try_k = |k: usize| folds::flower_fold(length, ro, k, g, spec.nodes);
            match spec.count {
                Some(k) => (try_k(k)?, k),
                None => {
                    // the fewest petals with an inner radius of twice the minimum
                    let mut found = None;
                    let mut last_err = None;
                    for k in 3..=4096 {
                        let ri_min = folds::flower_min_inner_radius(k, g);
                        if ri_min + 4.0 * g > ro {
                            break;
                        }
                        match try_k(k) {
                            Ok(pts) => {
                                let ri = pts.iter().map(|p| p.norm()).fold(f64::INFINITY, f64::min);
                                if ri >= 2.0 * ri_min {
                                    found = Some((pts, k));
                                    break;
                                }
                            }
                            Err(e) => last_err = Some(e),
                        }
                    }
                    match found {
                        Some(f) => f,
                        None => {
                            return Err(bad(
                                "fairing-diameter",
                                format!(
                                    "a {} m coil ({length:.3} m of wire) does not fit a flower \
                                     within a {} m fairing at a {g} m gap{}",
                                    spec.diameter_m,
                                    env.diameter_m,
                                    last_err.map_or(String::new(), |e| format!(" ({e})"))
                                ),
                            ))
                        }
                    }
                }
            }
        }
        Pattern::Accordion => {
            let fits = |pts: &[Vec3]| {
                let (lo, hi) = bounds(pts);
                hi.x - lo.x + 2.0 * a <= env.height_m && hi.y - lo.y + 2.0 * a <= env.diameter_m
            };
            match spec.count {
                Some(m) => {
                    let pts = folds::accordion_fold(length, m, g, spec.nodes)?;
                    if !fits(&pts) {
                        let (lo, hi) = bounds(&pts);
                        return Err(bad(
                            "layers",
                            format!(
                                "{m} layers are {:.3} m long and {:.3} m wide: the {} m x {} m \
                                 (height x diameter) envelope cannot hold them",
                                hi.x - lo.x + 2.0 * a,
                                hi.y - lo.y + 2.0 * a,
                                env.height_m,
                                env.diameter_m
                            ),
                        ));
                    }
                    (pts, m)
                }
                None => {
                    // legs along the axis: the fewest layers whose legs fit the height
                    let mut found = None;
                    for m in 1..=100_000usize {
                        let leg = (length - PI * g * (2.0 * m as f64 - 1.0)) / (2.0 * m as f64);
                        if leg < 2.0 * g || 2.0 * g * m as f64 > env.diameter_m {
                            break;
                        }
                        if leg + 3.0 * g + 2.0 * a > env.height_m {
                            continue;
                        }
                        let pts = folds::accordion_fold(length, m, g, spec.nodes)?;
                        if fits(&pts) {
                            found = Some((pts, m));
                            break;
                        }
                    }
                    found.ok_or_else(|| {
                        bad(
                            "fairing-height",
                            format!(
                                "a {} m coil ({length:.3} m of wire) does not fit an accordion \
                                 in a {} m high, {} m wide fairing at a {g} m gap: its legs \
                                 along the height and its layers {:.4} m apart across the \
                                 diameter",
                                spec.diameter_m,
                                env.height_m,
                                env.diameter_m,
                                2.0 * g
                            ),
                        )
                    })?
                }
            }
        }
    };
    // centred on the fairing axis
    let (lo, hi) = bounds(&nodes);
    let mid = (lo + hi) * 0.5;
    let nodes = nodes.into_iter().map(|p| p - mid).collect();
    describe(pattern, count, nodes, spec)
}

/// The default node count of a stowed coil of `diameter_m` at `gap_m`: the power of two (at
/// least 256) that gives segments of at most `gap/2`, what the bends need.
pub fn default_nodes(diameter_m: f64, gap_m: f64) -> usize {
    let need = (PI * diameter_m / (0.5 * gap_m)).ceil();
    if need.is_finite() && need < 1e8 {
        (need as usize).max(256).next_power_of_two()
    } else {
        256
    }
}

fn bounds(pts: &[Vec3]) -> (Vec3, Vec3) {
    pts.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

/// The checks and the figures of a stowed coil.
fn describe(pattern: Pattern, count: usize, nodes: Vec<Vec3>, spec: &StowSpec) -> Result<Stowed> {
    let g = spec.gap_m;
    let coil = Polyline::new(nodes)?;
    let kappa_max = coil.curvature().kappa.iter().cloned().fold(0.0, f64::max);
    let min_bend = 1.0 / kappa_max;
    let clearance = min_clearance(&coil, PI * g, 2.0 * g).map_or(f64::INFINITY, |c| c.distance_m);
    let (lo, hi) = bounds(coil.nodes());
    let (radial, axial) = match pattern {
        Pattern::Flower => (
            coil.nodes()
                .iter()
                .map(|p| p.xy().norm())
                .fold(0.0, f64::max),
            hi.z - lo.z,
        ),
        // centred on the axis, the plane through it
        Pattern::Accordion => (0.5 * (hi.y - lo.y), hi.x - lo.x),
    };
    // the checks the shape was built to pass: resampling cuts arcs by chords, so the bend
    // radius and the clearance hold to a few percent of the gap
    if min_bend < 0.5 * g * 0.9 {
        return Err(bad(
            "nodes",
            format!(
                "the resampled bends are tighter ({min_bend:.4} m) than the tape allows ({:.4} \
                 m): more nodes",
                0.5 * g
            ),
        ));
    }
    if clearance < 0.95 * g {
        return Err(bad(
            "nodes",
            format!(
                "non-adjacent wire is {clearance:.4} m apart, less than the {g} m gap: more nodes"
            ),
        ));
    }
    Ok(Stowed {
        pattern,
        count,
        length_m: super::folds::polyline_length(coil.nodes()),
        extent_m: (hi - lo).into(),
        radial_extent_m: radial,
        axial_extent_m: axial,
        min_bend_radius_m: min_bend,
        min_clearance_m: clearance,
        nodes: coil.nodes().to_vec(),
    })
}
