//! Registries of the handles the library gave out (issue 12 item 5): live instances and live FMU
//! states. A handle is an opaque number, never an address: the C layer looks it up here and
//! never reads through a pointer before it is known to be ours, so a freed, foreign or copied
//! stale handle is refused with fmi2Error instead of being dereferenced.
//!
//! * Every handle value carries an `id` from a generation counter that never repeats within one
//!   load of the library (its start is taken from the clock at the first handle, so a reload
//!   hands out other values too). A freed handle stays unknown for ever.
//! * FMU states live in a map in static data that releases its heap memory when it becomes
//!   empty, so nothing outlives the last fmi2FreeFMUstate (issue 12 item 1).
//! * Instances live in a fixed table of [`CAPACITY`] entries in static data (issue 23 item 4:
//!   the look-up is on the path of every call, ~19 ns and three atomic read-modify-writes with
//!   the old map under a mutex). An instance handle is `(id << 18) | (index << 4) | 8`: the
//!   entry `index` holds the `id` of the instance in it and the busy flag. The entries are never
//!   freed, so looking one up never touches freed memory; the instance itself is on the heap
//!   and is only reached by the thread that holds the entry's busy flag.
//! * One instance, one call at a time (item 6): the busy flag; a second, concurrent call is
//!   refused with fmi2Error ("called concurrently") instead of interleaving. A call costs one
//!   atomic read-modify-write (taking the flag) and a plain release store (clearing it).
//!
//! Why it is safe. The heap slot of an entry is created and dropped only by a thread that holds
//! both the registry's mutex and the entry's busy flag (`add_instance`, `remove_instance`, the
//! sweep of the graveyard), and a call reads the slot pointer only while it holds the busy
//! flag, after checking that the entry still holds its handle's id. fmi2FreeInstance clears the
//! id first (SeqCst), then tries to take the flag (SeqCst): if a call holds it, the entry goes
//! into the graveyard and its slot is dropped by a later registry change once the flag is free.
//! A call that takes the flag after that sees the cleared id (its CAS and its load of the id are
//! SeqCst, ordered after the free's store) and lets go without touching the slot.

use crate::fmi::instance::{Core, Instance};
use crate::fmi::logger::Echo;
use std::cell::UnsafeCell;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// How many instances can be alive at once (fmi2Instantiate returns NULL, with a log line,
/// beyond that).
pub const CAPACITY: usize = 1 << INDEX_BITS;
const INDEX_BITS: u32 = 14;
const TAG_BITS: u32 = 4;
const TAG: usize = 8;

/// What an fmi2Component stands for (on the heap; reached through its entry of the table).
pub struct Slot {
    /// Logger callback for the "called concurrently" message (the instance's own logger belongs
    /// to the thread that holds the instance).
    echo: Option<Arc<Echo>>,
    inner: UnsafeCell<Inner>,
}

pub struct Inner {
    /// Broken by a caught panic: only fmi2FreeInstance is allowed.
    pub fatal: bool,
    pub inst: Instance,
}

/// One entry of the static instance table.
struct Entry {
    /// The id of the instance in the entry; 0: none (free, or freed and awaiting release).
    id: AtomicU64,
    /// Held by the one thread in a call on the instance (or by the registry while it changes
    /// the entry).
    busy: AtomicBool,
    /// The instance; written only by a thread that holds `busy` and the registry's mutex.
    slot: AtomicPtr<Slot>,
}

#[allow(clippy::declare_interior_mutable_const)]
const EMPTY: Entry =
    Entry { id: AtomicU64::new(0), busy: AtomicBool::new(false), slot: AtomicPtr::new(std::ptr::null_mut()) };
static TABLE: [Entry; CAPACITY] = [EMPTY; CAPACITY];

// SAFETY: `inner` is only reached through `enter`, which hands it out to one thread at a time
// (the entry's busy flag); the importer's raw pointers in the logger are only used by that
// thread, or by `echo`, whose callback the importer gave us to call.
unsafe impl Send for Slot {}
unsafe impl Sync for Slot {}

/// Exclusive access to an instance for the duration of one call.
///
/// No reference count is taken per call: the slot stays alive while the entry's busy flag is
/// held (only a holder of the flag drops it, see the module docs). Clearing the flag is the
/// call's last access to the slot.
pub struct Entered {
    entry: &'static Entry,
    slot: *mut Slot,
}

impl Entered {
    pub fn inner(&mut self) -> &mut Inner {
        // SAFETY: the slot is alive while we hold the entry's busy flag (see the module docs),
        // and we hold it (taken in `enter`, cleared in drop).
        unsafe { &mut *(*self.slot).inner.get() }
    }
}

impl Drop for Entered {
    fn drop(&mut self) {
        self.entry.busy.store(false, Ordering::Release);
    }
}

/// Why a call cannot have the instance.
pub enum Refused {
    /// Not a live handle of this library (NULL, freed, foreign): nothing can be logged.
    Unknown,
    /// Another thread is in a call on this instance (its logger callback, if any).
    Busy(Option<Arc<Echo>>),
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Serialises the changes of the instance table; holds the entries of instances freed while
/// another thread was in a call on them (dropped once not busy).
static GRAVEYARD: Mutex<Vec<usize>> = Mutex::new(Vec::new());
static STATES: Mutex<BTreeMap<usize, Core>> = Mutex::new(BTreeMap::new());
static NEXT: AtomicUsize = AtomicUsize::new(0);

/// A new id (≥ 1, below 2^`bits`), never handed out before in this load.
fn new_id(bits: u32) -> usize {
    static START: OnceLock<usize> = OnceLock::new();
    let start = *START.get_or_init(|| {
        let ns = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
        (ns as usize) & 0x0000_00ff_ffff_ffff
    });
    let id = start.wrapping_add(NEXT.fetch_add(1, Ordering::Relaxed)) & ((1 << bits) - 1);
    id.max(1)
}

/// A new FMU-state handle value.
fn new_handle() -> usize {
    (new_id(usize::BITS - TAG_BITS) << TAG_BITS) | TAG
}

/// The entry index and id an instance handle names (None: not an instance handle's shape).
fn decode(h: usize) -> Option<(usize, u64)> {
    let id = (h >> (TAG_BITS + INDEX_BITS)) as u64;
    if h & ((1 << TAG_BITS) - 1) != TAG || id == 0 {
        return None;
    }
    Some(((h >> TAG_BITS) & (CAPACITY - 1), id))
}

/// A map that became empty gives its heap memory back.
fn shrink<V>(m: &mut BTreeMap<usize, V>) {
    if m.is_empty() {
        *m = BTreeMap::new();
    }
}

/// Drops the slots of the graveyard whose calls have returned (registry mutex held).
fn sweep(graves: &mut Vec<usize>) {
    graves.retain(|&i| {
        let e = &TABLE[i];
        if e.busy.compare_exchange(false, true, Ordering::SeqCst, Ordering::Relaxed).is_err() {
            return true; // a call is still running on it
        }
        let slot = e.slot.swap(std::ptr::null_mut(), Ordering::Relaxed);
        e.busy.store(false, Ordering::Release);
        // SAFETY: made by Box::into_raw in add_instance; unreachable now (id 0, slot NULL).
        drop(unsafe { Box::from_raw(slot) });
        false
    });
    if graves.is_empty() {
        *graves = Vec::new();
    }
}

/// Registers a new instance; returns its handle (0 if [`CAPACITY`] instances are alive).
pub fn add_instance(mut inst: Instance) -> usize {
    let mut graves = lock(&GRAVEYARD);
    sweep(&mut graves);
    let free = (0..CAPACITY).find(|&i| {
        let e = &TABLE[i];
        e.id.load(Ordering::SeqCst) == 0
            && !graves.contains(&i)
            // a stale handle's call may hold the flag for a moment: then take another entry
            && e.busy.compare_exchange(false, true, Ordering::SeqCst, Ordering::Relaxed).is_ok()
    });
    let Some(i) = free else {
        drop(graves);
        inst.logger.status(
            crate::fmi::func::Status::Error,
            &format!("{CAPACITY} instances of this FMU are alive in this process: no more can be instantiated"),
        );
        return 0;
    };
    let id = new_id(usize::BITS - TAG_BITS - INDEX_BITS);
    let echo = inst.logger.echo().map(Arc::new);
    let slot = Box::into_raw(Box::new(Slot { echo, inner: UnsafeCell::new(Inner { fatal: false, inst }) }));
    let e = &TABLE[i];
    e.slot.store(slot, Ordering::Relaxed);
    e.id.store(id as u64, Ordering::SeqCst);
    e.busy.store(false, Ordering::Release);
    (id << (TAG_BITS + INDEX_BITS)) | (i << TAG_BITS) | TAG
}

/// Takes the instance behind `h` for one call.
#[inline]
pub fn enter(h: usize) -> Result<Entered, Refused> {
    let (i, id) = decode(h).ok_or(Refused::Unknown)?;
    let entry = &TABLE[i];
    // Refused without touching the flag when the entry holds another instance (or none).
    if entry.id.load(Ordering::Relaxed) != id {
        return Err(Refused::Unknown);
    }
    if entry.busy.compare_exchange(false, true, Ordering::SeqCst, Ordering::Relaxed).is_err() {
        return Err(busy(entry, id));
    }
    if entry.id.load(Ordering::SeqCst) != id {
        entry.busy.store(false, Ordering::Release); // freed meanwhile
        return Err(Refused::Unknown);
    }
    Ok(Entered { entry, slot: entry.slot.load(Ordering::Relaxed) })
}

/// The refusal of a call on an entry whose flag another thread holds.
#[cold]
#[inline(never)]
fn busy(entry: &Entry, id: u64) -> Refused {
    let _graves = lock(&GRAVEYARD); // the slot cannot be dropped while we hold this
    if entry.id.load(Ordering::SeqCst) != id {
        return Refused::Unknown;
    }
    // SAFETY: the entry holds our id, so its slot is alive, and it is only dropped under the
    // mutex we hold; `echo` is never written after the slot was made.
    Refused::Busy(unsafe { (*entry.slot.load(Ordering::Relaxed)).echo.clone() })
}

/// Unregisters the instance behind `h` (false: not a live handle). The instance is dropped now,
/// or, if another thread is still in a call on it, by a later change of the registry once that
/// call has returned.
pub fn remove_instance(h: usize) -> bool {
    let Some((i, id)) = decode(h) else { return false };
    let mut graves = lock(&GRAVEYARD);
    let e = &TABLE[i];
    let found = e.id.compare_exchange(id, 0, Ordering::SeqCst, Ordering::Relaxed).is_ok();
    if found {
        graves.push(i); // dropped by the sweep now if no call is running on it
    }
    sweep(&mut graves);
    found
}

/// Instances freed during a call on them and not yet released (for tests).
pub fn awaiting_release() -> usize {
    lock(&GRAVEYARD).len()
}

/// Number of live instances (for tests).
pub fn live_instances() -> usize {
    let _graves = lock(&GRAVEYARD);
    TABLE.iter().filter(|e| e.id.load(Ordering::SeqCst) != 0).count()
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
        let mut graves = lock(&GRAVEYARD);
        for (i, e) in TABLE.iter().enumerate() {
            if e.id.swap(0, Ordering::SeqCst) != 0 {
                graves.push(i);
            }
        }
        sweep(&mut graves); // what is still busy is left alone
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
