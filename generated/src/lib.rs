//! c3p-generated: the model emitted by modelgen (see `c3p.rs`).

mod c3p;
pub use c3p::*;
