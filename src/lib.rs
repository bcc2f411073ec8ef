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

/// Run `f` on a worker of rayon's global pool, or right here if this thread is one: a long
/// computation called from outside the pool (the binary's main thread) then runs its parallel
/// loops of a single chunk in place, instead of handing each to a worker and waiting for it
/// (the Expand step's O(N) loops at N ≤ 2048), and the calling worker takes its share of the
/// parallel ones. Results are the same either way (every parallel sum is reduced in a fixed
/// order). Not for work whose callbacks must run on the calling thread (Python runs signal
/// handlers, Ctrl-C's included, on its main thread only). Sets up the pool first
/// ([`init_pool`]).
pub fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        return f();
    }
    init_pool();
    rayon::scope(|_| f())
}

/// Set up rayon's global pool, unless something did before, with 8 MiB stacks for the work
/// [`on_pool`] moves there (a main thread's usual size; rayon's default is 2 MiB). Once per
/// process; later calls do nothing.
pub fn init_pool() {
    static POOL: std::sync::Once = std::sync::Once::new();
    POOL.call_once(|| {
        // an error means the pool exists already: it is used as it is
        let _ = rayon::ThreadPoolBuilder::new()
            .stack_size(8 << 20)
            .build_global();
    });
}

/// Vacuum permeability μ0 in H/m (T m / A).
pub const MU0: f64 = 4.0e-7 * std::f64::consts::PI;

/// 3-vector of f64 (metres, newtons, tesla, ... as documented at each use).
pub type Vec3 = nalgebra::Vector3<f64>;
