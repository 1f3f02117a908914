//! What the C layers of both FMI versions share: panics caught at every entry and kept out of
//! the host's stderr, the guard that looks a handle up in the [`registry`] (never dereferencing
//! it) and runs the safe [`Instance`] method, pointer-to-slice checks, and the FMU-state
//! functions on handles. `ffi.rs` (FMI 2.0) and `fmi3.rs` (FMI 3.0) only translate names,
//! types and status codes to these.

use crate::fmi::func::{Func, Status, Version};
use crate::fmi::instance::{Core, Instance};
use crate::fmi::registry;
use crate::fmi::state_bytes;
use std::any::Any;
use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};

fn panic_text(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".into()
    }
}

// ---------------------------------------------------------------------------------------------
// Panics: caught at every entry, reported in the FMU's log only (issue 12 item 8).
//
// A panic hook runs before unwinding starts, so without one the default hook prints "thread
// panicked at ..." to the host's stderr even though `catch_unwind` catches the panic. We install
// one chained hook, once per load: while the current thread is inside an FMU call (a
// thread-local depth counter) it only records the location for the log line; otherwise it
// calls the hook that was installed before (the default one, or the host's), so other code
// sees no change. Why this is safe across dlclose: a cdylib carries its own copy of std, so in
// C3P.so the hook is registered in the library's private std and is unloaded with it; it never
// touches the host's hook. Linked as an rlib into a Rust host, it is that host's std, but then
// the code is never unloaded. The hook is a plain function (no captured state, so no heap
// block that a dlclose would lose), the previous hook is kept in a static, and the
// thread-locals are `Cell`s of `Copy` data (no destructors registered with the thread).

type Hook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static>;

static PREVIOUS_HOOK: std::sync::Mutex<Option<Hook>> = std::sync::Mutex::new(None);

thread_local! {
    static IN_FMU_CALL: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
    /// Where the last caught panic happened: the file name (its last 64 bytes), line, column.
    static PANIC_AT: std::cell::Cell<Option<PanicAt>> = const { std::cell::Cell::new(None) };
}

#[derive(Clone, Copy)]
struct PanicAt {
    file: [u8; 64],
    len: usize,
    line: u32,
    col: u32,
}

impl PanicAt {
    fn new(l: &std::panic::Location<'_>) -> Self {
        let b = l.file().as_bytes();
        let tail = &b[b.len().saturating_sub(64)..];
        let mut file = [0u8; 64];
        file[..tail.len()].copy_from_slice(tail);
        Self { file, len: tail.len(), line: l.line(), col: l.column() }
    }
}

impl std::fmt::Display for PanicAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", String::from_utf8_lossy(&self.file[..self.len]), self.line, self.col)
    }
}

fn fmu_panic_hook(info: &std::panic::PanicHookInfo<'_>) {
    if IN_FMU_CALL.with(|d| d.get()) > 0 {
        PANIC_AT.with(|p| p.set(info.location().map(PanicAt::new)));
        return;
    }
    let prev = PREVIOUS_HOOK.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(h) = prev.as_ref() {
        h(info);
    }
}

fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        *PREVIOUS_HOOK.lock().unwrap_or_else(|e| e.into_inner()) = Some(prev);
        std::panic::set_hook(Box::new(fmu_panic_hook));
    });
}

/// `catch_unwind` with the panic kept out of the host's stderr; Err: the panic message with
/// its location.
#[inline]
pub fn catch_quietly<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install_panic_hook();
    // One thread-local look-up per call (in a shared library each costs a __tls_get_addr).
    // PANIC_AT needs no clearing here: it is only set during a panic, which is always caught
    // below, and taken there.
    let r = IN_FMU_CALL.with(|d| {
        d.set(d.get() + 1);
        let r = catch_unwind(AssertUnwindSafe(f));
        d.set(d.get().saturating_sub(1));
        r
    });
    r.map_err(|p| panic_message(&*p))
}

/// The message of a caught panic, with its location (out of line: not on any call's path).
#[cold]
#[inline(never)]
fn panic_message(p: &(dyn Any + Send)) -> String {
    let at = PANIC_AT.with(|p| p.take());
    match at {
        Some(at) => format!("{} at {at}", panic_text(p)),
        None => panic_text(p),
    }
}

/// Runs `f` on the instance behind the handle `c`, catching panics. A handle that is not a live
/// instance of this library is refused (Error, nothing logged: there is no logger to use), and
/// so is an instance of the other FMI version; a call while another thread is in a call on the
/// same instance is refused with Error and a log line; a broken (fatal) instance refuses all
/// calls but FreeInstance. Both versions' status codes are those of [`Status::to_c`].
///
/// Inlined into every C function, so that the path of an accepted call is the registry's
/// look-up, two compares, the panic guard and `f`; every refusal and the report of a panic (with
/// their messages) are out of line.
#[inline]
pub fn guard_in(version: Version, c: usize, func: Func, f: impl FnOnce(&mut Instance) -> Status) -> Status {
    let mut entered = match registry::enter(c) {
        Ok(e) => e,
        Err(r) => return refused(version, func, r),
    };
    let inner = entered.inner();
    if inner.inst.version != version || inner.fatal {
        return not_callable(version, func, inner);
    }
    match catch_quietly(|| f(&mut inner.inst)) {
        Ok(s) => s,
        Err(p) => broken(version, func, inner, p),
    }
    // `entered` is dropped here: the instance's busy flag is cleared after the last access
}

/// A handle the registry refused: unknown, or busy with another thread's call (logged).
#[cold]
#[inline(never)]
fn refused(version: Version, func: Func, r: registry::Refused) -> Status {
    if let registry::Refused::Busy(Some(e)) = r {
        let name = func.name(version);
        let _ = catch_quietly(|| {
            e.status(
                Status::Error,
                &format!("{name}: called concurrently: another thread is in a call on this instance; refused"),
            )
        });
    }
    Status::Error
}

/// The instance belongs to the other FMI version, or is broken by an earlier panic (logged; the
/// caller still holds the instance).
#[cold]
#[inline(never)]
fn not_callable(version: Version, func: Func, inner: &mut registry::Inner) -> Status {
    let name = func.name(version);
    if inner.inst.version != version {
        let other = inner.inst.version;
        let _ = catch_quietly(|| {
            inner.inst.logger.status(
                Status::Error,
                &format!("{name}: the instance was created by the {other:?} interface of this library; refused"),
            )
        });
        return Status::Error;
    }
    let free = Func::FreeInstance.name(version);
    let _ = catch_quietly(|| {
        inner.inst.logger.status(
            Status::Fatal,
            &format!("{name}: the instance is broken by an earlier fatal error; only {free} is allowed"),
        )
    });
    Status::Fatal
}

/// A panic was caught in `func`: the instance is broken from now on (logged).
#[cold]
#[inline(never)]
fn broken(version: Version, func: Func, inner: &mut registry::Inner, p: String) -> Status {
    inner.fatal = true;
    let name = func.name(version);
    let msg = format!("{name}: internal error (panic: {p}); the instance is broken");
    let _ = catch_quietly(|| inner.inst.logger.status(Status::Fatal, &msg));
    Status::Fatal
}

/// `n` elements at `p`; NULL is fine only for n = 0.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

#[cold]
#[inline(never)]
pub(crate) fn null_arg(inst: &mut Instance, func: &str, what: &str) -> Status {
    inst.logger.status(Status::Error, &format!("{func}: argument {what} is NULL"));
    Status::Error
}

pub(crate) unsafe fn c_str(p: *const std::os::raw::c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state on handles (`usize`: the C layers convert their pointer types).

/// Stores the instance's state in `*slot`, reusing the state it names if that is a live state
/// of ours (the old value of `*slot` is only looked up, never dereferenced).
pub(crate) fn get_state(inst: &mut Instance, slot: &mut usize) -> Status {
    let core = inst.get_state();
    *slot = registry::store_state(*slot, core);
    Status::Ok
}

/// The state behind a handle, if it is a live state of this library.
pub(crate) fn saved(s: usize) -> Option<Core> {
    registry::state(s)
}

fn bad_state(inst: &mut Instance, func: Func) -> Status {
    let f = inst.name(func);
    inst.logger.status(
        Status::Error,
        &format!("{f}: FMUstate is NULL or not a live state of this FMU (never handed out, or freed already)"),
    );
    Status::Error
}

pub(crate) fn set_state(inst: &mut Instance, s: usize) -> Status {
    match saved(s) {
        Some(core) => inst.set_state(&core),
        None => bad_state(inst, Func::SetFMUState),
    }
}

/// Frees `*slot` (NULL: nothing to do) and sets it to NULL.
pub(crate) fn free_state(inst: &mut Instance, slot: &mut usize) -> Status {
    if *slot == 0 {
        return Status::Ok;
    }
    if registry::free_state(*slot) {
        *slot = 0;
        Status::Ok
    } else {
        bad_state(inst, Func::FreeFMUState)
    }
}

pub(crate) fn serialized_size(inst: &mut Instance, s: usize, size: &mut usize) -> Status {
    match saved(s) {
        Some(_) => {
            *size = state_bytes::serialized_size();
            Status::Ok
        }
        None => bad_state(inst, Func::SerializedFMUStateSize),
    }
}

/// Writes the state's bytes into `out` (`size` bytes at `out`, checked for NULL only once the
/// size is known to suffice).
pub(crate) unsafe fn serialize(inst: &mut Instance, s: usize, out: *mut u8, size: usize) -> Status {
    let func = Func::SerializeFMUState;
    let Some(core) = saved(s) else {
        return bad_state(inst, func);
    };
    let f = inst.name(func);
    let bytes = state_bytes::serialize(&core);
    if size < bytes.len() {
        let size_fn = inst.name(Func::SerializedFMUStateSize);
        inst.logger.status(
            Status::Error,
            &format!("{f}: buffer of {size} bytes is too small ({} needed, see {size_fn})", bytes.len()),
        );
        return Status::Error;
    }
    let Some(out) = slice_mut(out, bytes.len()) else {
        return null_arg(inst, f, "serializedState");
    };
    out.copy_from_slice(&bytes);
    Status::Ok
}

/// A new state from bytes into `*slot` (reusing the live state it names); refused bytes change
/// nothing.
pub(crate) fn deserialize(inst: &mut Instance, bytes: &[u8], slot: &mut usize) -> Status {
    match state_bytes::deserialize(bytes) {
        Ok(core) => {
            *slot = registry::store_state(*slot, core);
            Status::Ok
        }
        Err(e) => {
            let f = inst.name(Func::DeserializeFMUState);
            inst.logger.status(Status::Error, &format!("{f}: {e}"));
            Status::Error
        }
    }
}
