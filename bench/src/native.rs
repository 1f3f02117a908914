//! Real-time factor of the fig9p scenario run natively through the FMU crate's Rust runtime.

use crate::util::Ctx;

pub struct NativeRun {
    pub rtf: f64,
    pub steps: u64,
}

/// Not wired yet: the runtime of `c3p-fmu` has no public entry point to call.
pub fn fig9p_rtf(ctx: &mut Ctx, _stop_time: f64, _runs: usize) -> Option<NativeRun> {
    ctx.note("native_rtf null: the c3p-fmu crate exposes no public Rust runtime API yet");
    None
}
