//! Registries of the handles the library gave out (issue 12 item 5): live instances and live FMU
//! states. A handle is an opaque number, never an address: the C layer looks it up here and
//! never reads through a pointer before it is known to be ours, so a freed, foreign or copied
//! stale handle is refused with fmi2Error instead of being dereferenced.
//!
//! * Handle values are `(id << 4) | 8` with `id` from a generation counter that never repeats
//!   within one load of the library (its start is taken from the clock at the first handle, so a
//!   reload hands out other values too). A freed handle stays unknown for ever.
//! * The maps live in static data and release their heap memory when they become empty, so
//!   nothing outlives the last fmi2FreeInstance / fmi2FreeFMUstate (issue 12 item 1).
//! * One instance, one call at a time (item 6): an atomic busy flag; a second, concurrent call
//!   is refused with fmi2Error ("called concurrently") instead of interleaving.

use crate::instance::{Core, Instance};
use crate::logger::Echo;
use std::cell::UnsafeCell;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// What an fmi2Component stands for.
pub struct Slot {
    busy: AtomicBool,
    /// Logger callback for the "called concurrently" message (the instance's own logger belongs
    /// to the thread that holds the instance).
    echo: Option<Echo>,
    inner: UnsafeCell<Inner>,
}

pub struct Inner {
    /// Broken by a caught panic: only fmi2FreeInstance is allowed.
    pub fatal: bool,
    pub inst: Instance,
}

// SAFETY: `inner` is only reached through `Slot::enter`, which hands it out to one thread at a
// time (the busy flag); the importer's raw pointers in the logger are only used by that thread,
// or by `echo`, whose callback the importer gave us to call.
unsafe impl Send for Slot {}
unsafe impl Sync for Slot {}

/// Exclusive access to an instance for the duration of one call.
///
/// No reference count is taken per call (two atomic operations fewer on every FMI call): the
/// slot stays alive because its `Arc` is in `INSTANCES`, or, if fmi2FreeInstance came while the
/// call was running, in the graveyard, which only drops slots whose busy flag is clear (looked
/// at under the registry's lock). Clearing the flag is the call's last access to the slot.
pub struct Entered {
    slot: *const Slot,
}

impl Entered {
    pub fn inner(&mut self) -> &mut Inner {
        // SAFETY: the slot is alive while we hold its busy flag (see the type's docs), and we
        // hold it (set in `enter`, cleared in drop).
        unsafe { &mut *(*self.slot).inner.get() }
    }
}

impl Drop for Entered {
    fn drop(&mut self) {
        // SAFETY: alive until this store (see the type's docs); nothing touches it after.
        unsafe { (*self.slot).busy.store(false, Ordering::Release) }
    }
}

/// Why a call cannot have the instance.
pub enum Refused {
    /// Not a live handle of this library (NULL, freed, foreign): nothing can be logged.
    Unknown,
    /// Another thread is in a call on this instance.
    Busy(Arc<Slot>),
}

impl Slot {
    /// Logs through the detached callback (used only for the concurrency refusal).
    pub fn echo(&self, status: crate::fmi2_types::Status, msg: &str) {
        if let Some(e) = &self.echo {
            e.status(status, msg);
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

static INSTANCES: Mutex<BTreeMap<usize, Arc<Slot>>> = Mutex::new(BTreeMap::new());
/// Instances freed while another thread was in a call on them; dropped once not busy.
static GRAVEYARD: Mutex<Vec<Arc<Slot>>> = Mutex::new(Vec::new());
static STATES: Mutex<BTreeMap<usize, Core>> = Mutex::new(BTreeMap::new());
static NEXT: AtomicUsize = AtomicUsize::new(0);

/// A new handle value, never handed out before in this load.
fn new_handle() -> usize {
    static START: OnceLock<usize> = OnceLock::new();
    let start = *START.get_or_init(|| {
        let ns = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
        (ns as usize) & 0x0000_0fff_ffff_ffff
    });
    let id = start.wrapping_add(NEXT.fetch_add(1, Ordering::Relaxed)) & 0x0fff_ffff_ffff_ffff;
    (id << 4) | 8
}

/// A map that became empty gives its heap memory back.
fn shrink<V>(m: &mut BTreeMap<usize, V>) {
    if m.is_empty() {
        *m = BTreeMap::new();
    }
}

/// Registers a new instance; returns its handle.
pub fn add_instance(inst: Instance) -> usize {
    let echo = inst.logger.echo();
    let slot =
        Arc::new(Slot { busy: AtomicBool::new(false), echo, inner: UnsafeCell::new(Inner { fatal: false, inst }) });
    let h = new_handle();
    lock(&INSTANCES).insert(h, slot);
    h
}

/// Takes the instance behind `h` for one call.
pub fn enter(h: usize) -> Result<Entered, Refused> {
    let map = lock(&INSTANCES);
    let slot = map.get(&h).ok_or(Refused::Unknown)?;
    if slot.busy.compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed).is_err() {
        return Err(Refused::Busy(slot.clone()));
    }
    Ok(Entered { slot: Arc::as_ptr(slot) })
}

/// Unregisters the instance behind `h` (false: not a live handle). The instance is dropped now,
/// or, if another thread is still in a call on it, when that call returns.
pub fn remove_instance(h: usize) -> bool {
    let mut m = lock(&INSTANCES);
    let slot = m.remove(&h);
    shrink(&mut m);
    let mut graves = lock(&GRAVEYARD);
    graves.retain(|s| s.busy.load(Ordering::Acquire));
    let found = slot.is_some();
    if let Some(s) = slot.filter(|s| s.busy.load(Ordering::Acquire)) {
        graves.push(s); // a call is still running on it: dropped by a later sweep
    }
    if graves.is_empty() {
        *graves = Vec::new();
    }
    drop(graves);
    drop(m);
    found
}

/// Instances freed during a call on them and not yet released (for tests).
pub fn awaiting_release() -> usize {
    lock(&GRAVEYARD).len()
}

/// Number of live instances (for tests).
pub fn live_instances() -> usize {
    lock(&INSTANCES).len()
}

/// Stores `core` under the state handle `h` if it is live, else under a new handle; returns the
/// handle.
pub fn store_state(h: usize, core: Core) -> usize {
    let mut m = lock(&STATES);
    if let Some(c) = m.get_mut(&h) {
        *c = core;
        return h;
    }
    let n = new_handle();
    m.insert(n, core);
    n
}

/// Overwrites a live state; false if `h` is not one.
pub fn replace_state(h: usize, core: Core) -> bool {
    match lock(&STATES).get_mut(&h) {
        Some(c) => {
            *c = core;
            true
        }
        None => false,
    }
}

/// A copy of the live state `h`.
pub fn state(h: usize) -> Option<Core> {
    lock(&STATES).get(&h).copied()
}

/// Frees the state `h`; false if it is not a live state (never handed out, or freed already).
pub fn free_state(h: usize) -> bool {
    let mut m = lock(&STATES);
    let found = m.remove(&h).is_some();
    shrink(&mut m);
    found
}

/// Number of live FMU states (for tests).
pub fn live_states() -> usize {
    lock(&STATES).len()
}

/// What the master never freed (FMU states it kept, instances it forgot) is released when the
/// library is unloaded (`dlclose`) or the process exits, so even a careless master leaks
/// nothing across a reload. An instance that another thread is still in a call on is left
/// alone (only possible at process exit).
extern "C" fn release_at_unload() {
    let _ = std::panic::catch_unwind(|| {
        drop(std::mem::take(&mut *lock(&STATES)));
        let mut instances: Vec<Arc<Slot>> = std::mem::take(&mut *lock(&INSTANCES)).into_values().collect();
        instances.extend(std::mem::take(&mut *lock(&GRAVEYARD)));
        for slot in instances {
            if slot.busy.load(Ordering::Acquire) {
                std::mem::forget(slot);
            }
        }
    });
}

#[cfg(target_os = "linux")]
#[used]
#[link_section = ".fini_array"]
static RELEASE_AT_UNLOAD: extern "C" fn() = release_at_unload;

#[cfg(not(target_os = "linux"))]
#[allow(dead_code)]
fn keep_release_at_unload() -> extern "C" fn() {
    release_at_unload
}
