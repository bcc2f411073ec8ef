//! Studies built on runs and kernels: trade sweeps ([`sweep`]), the seed's figures
//! ([`figures`]), the validation table ([`validate`]) and the force report of `hoop force`
//! ([`report`]).

pub mod figures;
pub mod modes;
pub mod report;
pub mod sweep;
pub mod validate;
