//! Linear algebra of the implicit steps: sparse symmetric saddle-point solves (faer) and the
//! cyclic tridiagonal solve.

pub mod anderson;
pub mod kkt;
pub mod tridiagonal;
