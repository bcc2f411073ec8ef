//! Time stepping, one integrator for every system (docs/expand.md, docs/rigid.md): half kicks
//! by the flexible coil's magnetic forces (explicit) around an implicit midpoint stage of
//! everything else, under one step-size controller and event locator.
//! - [`controller`]: the adaptive step-size control and event location all systems share;
//! - [`flexible`]: the flexible coil's step (and a mixed system's, with the rigid stage beside);
//! - [`rigid`]: the rigid coils' implicit stage, kicks and error estimate, and a rigid-only step;
//! - [`events`]: the tethers' slack/taut events.

pub mod controller;
pub mod events;
pub mod flexible;
pub mod rigid;
