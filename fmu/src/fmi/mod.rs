//! What both FMI versions share: the function table ([`func`]: every FMI operation with its C
//! names, allowed phases and interface), one instance and its state machine ([`instance`]), the
//! registry of live instances and FMU states ([`registry`]), the FMU-state bytes
//! ([`state_bytes`]), the logger and its categories ([`logger`]), and the helpers of the C layers
//! ([`c_layer`], and the macros of `c_macros.rs` that write the functions both versions have).

#[macro_use]
mod c_macros;
pub mod c_layer;
pub mod func;
pub mod instance;
pub mod logger;
pub mod registry;
pub mod shown;
pub mod state_bytes;
