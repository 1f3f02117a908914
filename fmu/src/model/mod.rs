//! The model behind the FMI layer, one facade for either generated model: `C3P.fmu` over the
//! no-slip model (`no_slip.rs`, the default) and `C3Pslip.fmu` over the slip model of
//! c3p-model.md §11 (`slip.rs`, feature `slip`). Both offer the same names — the state size
//! `NS`, `Params`, `Outputs` and their values by [`Field`](crate::variables::Field), the
//! derivative, the exact tangents (`Direction`, `Linearization`, `tangent`), one communication
//! step (`Integration`, `advance`) — so the instance, the C layers and the descriptions are
//! written once. A library holds one model: the C symbols (`fmi2DoStep`, ...) are the FMU's.

#[cfg(not(feature = "slip"))]
mod no_slip;
#[cfg(not(feature = "slip"))]
pub use no_slip::*;

#[cfg(feature = "slip")]
mod slip;
#[cfg(feature = "slip")]
pub use slip::*;

/// The solver error of both models' integrators.
pub use c3p_model::solver::{SolverError, Stats};
