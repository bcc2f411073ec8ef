//! Systems of coils: the flexible coil ([`flexible`]), rigid coils ([`body`]) with their
//! attachments ([`attachments`]) as a system ([`rigid`]) and the magnetic coupling of a flexible coil with rigid ones ([`coupling`]).
//! The coils' currents in time, prescribed or controlled, are in [`drive`].
//! A model here is constant during a run; its state evolves by [`crate::integrate`].

pub mod attachments;
pub mod body;
pub mod coupling;
pub mod drive;
pub mod flexible;
pub mod rigid;
