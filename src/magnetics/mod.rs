//! Magnetic kernels: pure functions over node arrays.
//!
//! - [`kernel`]: exact field of a straight current segment (the Biot-Savart building block).
//! - [`mutual`]: field of coils at points; force and torque of one coil on another.
//! - [`self_force`]: self-force of one coil with the physical cutoff (or legacy neighbour exclusion).
//! - [`consistent`]: the energy-consistent self-force, the exact gradient of a discrete inductance.
//! - [`dipole`]: point-dipole force and torque (seed §3.4.1, §3.4.5).
//! - [`exact`]: closed-form references (elliptic integrals, on-axis field, hoop tension).
//! - [`laws`]: the choices a scenario makes: force law between coils, self-force model,
//!   current law.
//! - [`summation`]: direct or tree summation of the O(N²) sums ([`fmm`]: the tree code).

pub mod consistent;
pub mod dipole;
pub mod exact;
pub mod fmm;
pub mod kernel;
pub mod laws;
pub mod mutual;
pub mod self_force;
pub mod summation;
pub(crate) mod tree_sums;
