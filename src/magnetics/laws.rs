//! The physical laws a scenario chooses among: the force between coils, the flexible coil's
//! self-force discretisation and the current law during the motion (PHYSICS.md §1-2, §4).

use serde::{Deserialize, Serialize};

/// The force model between coils.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ForceLaw {
    /// Exact Biot-Savart on the node loops (default).
    #[default]
    BiotSavart,
    /// Point dipoles (seed §3.4.1), rigid coils only: Schweighart's force and the couple
    /// `m × B`, so the moment about a hinge includes the couple (PHYSICS.md §4).
    Dipole,
    /// The seed's dipole form (§3.4.5): the dipole force and its moment `r × F` only, no couple.
    DipoleSeed,
}

/// How the flexible coil's self-force and self-inductance are discretised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SelfForceModel {
    /// The exact gradient of the regularised polygon inductance
    /// ([`crate::magnetics::consistent`]): `½ L I²` and the force's work balance exactly.
    #[default]
    Consistent,
    /// Biot-Savart on the spline with the cutoff arc ([`crate::magnetics::self_force`]) and the
    /// Neumann inductance with its own cutoff: the same physics as `hoop force`, but the force
    /// is not the exact gradient of the inductance (an energy imbalance of a few per cent at
    /// 128-256 nodes).
    Spline,
}

/// Which current is held during the motion (PHYSICS.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CurrentMode {
    /// A supply holds the current: energy `KE + U − ½ L I²` is conserved (with supply work).
    #[default]
    Constant,
    /// A closed superconducting loop: the flux `Φ = L I` is conserved, `I = Φ / L`.
    Persistent,
}
