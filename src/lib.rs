//! # hoop
//!
//! Electromagnetic deployment of current-carrying coils in space, after the NIAC Phase I report
//! (the "seed"). A coil is a closed loop of nodes joined by straight current segments.
//! Forces come from the Biot-Savart law (seed §3.1.1):
//!
//! `F = I ∮ dl × B`,  `B(r) = μ0 I / 4π ∮ dl' × (r − r') / |r − r'|³`.
//!
//! The self-force of one coil (seed §3.4.6) diverges for an ideal filament; hoop excludes the arc
//! `|s − s'| < l` around each point with the cutoff length `l = (a/2) e^{3/4}` tied to the
//! winding-bundle radius `a`, which reproduces the hoop tension of a ring
//! `T = μ0 I² / 4π (ln(8R/a) − 3/4)` (see `docs/theory.md`).
//!
//! Modules:
//! - [`geometry`]: closed polyline coils, arc length, tangents, curvature, inflections, folds, mesh files.
//! - [`magnetics`]: pure kernels (segment field, mutual and self force), dipole model, exact references.
//! - [`scenario`]: the TOML scenario contract shared by every mode.
//! - [`report`]: the force summary behind `hoop force`, and [`validate`]: the validation table.
#![warn(missing_docs)]

pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod geometry;
pub mod hts;
pub mod integrate;
pub mod limits;
pub mod linalg;
pub mod magnetics;
pub mod mechanics;
pub mod run;
pub mod scenario;
pub mod studies;
pub mod system;

pub use error::{HoopError, Result};

/// Vacuum permeability μ0 in H/m (T m / A).
pub const MU0: f64 = 4.0e-7 * std::f64::consts::PI;

/// 3-vector of f64 (metres, newtons, tesla, ... as documented at each use).
pub type Vec3 = nalgebra::Vector3<f64>;
