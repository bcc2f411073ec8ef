//! HTS tape limits (SuperPower SCS4050, PHYSICS.md §5), shared by the geometry defaults and the
//! run diagnostics.

/// Minimum bend diameter of the tape at operating temperature (m).
pub const HTS_MIN_BEND_DIAMETER_M: f64 = 0.0254;
/// Hoop stress before irreversible degradation (Pa).
pub const HTS_STRESS_LIMIT_PA: f64 = 7.0e8;
