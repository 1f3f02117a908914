//! Item 6, two threads on one instance: a concurrent call is refused, no step is lost, and
//! freeing an instance during a call on it is safe.

use super::common::initialized;
use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::{callbacks, guid, LogSink};
use std::os::raw::{c_char, c_void};

/// A logger that holds the first `fmi2DoStep` call (at its trace line) until released, so that
/// another thread's call on the same instance is made while the first is inside the FMU.
struct Gate {
    first: std::sync::atomic::AtomicUsize,
    entered: std::sync::Mutex<Option<std::sync::mpsc::Sender<()>>>,
    release: std::sync::Mutex<Option<std::sync::mpsc::Receiver<()>>>,
    messages: std::sync::Mutex<Vec<(i32, String)>>,
}

unsafe extern "C" fn gate_logger(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    _cat: fmi2String,
    _fmt: fmi2String,
    msg: *const c_char,
) {
    use std::sync::atomic::Ordering;
    let g = &*(env as *const Gate);
    let m = std::ffi::CStr::from_ptr(msg).to_string_lossy().into_owned();
    g.messages.lock().unwrap().push((status, m.clone()));
    if m.starts_with("fmi2DoStep(") && g.first.fetch_add(1, Ordering::SeqCst) == 0 {
        if let Some(tx) = g.entered.lock().unwrap().take() {
            tx.send(()).unwrap();
        }
        let rx = g.release.lock().unwrap().take().unwrap();
        rx.recv_timeout(std::time::Duration::from_secs(20)).expect("second thread finished");
    }
}

/// An initialized CS instance logging through the gate, the gate, "entered" and "release".
fn gated_instance(
    sink: &LogSink,
) -> (Api, fmi2Component, Box<Gate>, std::sync::mpsc::Receiver<()>, std::sync::mpsc::Sender<()>) {
    use std::sync::mpsc;
    use std::sync::Mutex;
    let (tx_in, rx_in) = mpsc::channel();
    let (tx_out, rx_out) = mpsc::channel();
    let gate = Box::new(Gate {
        first: std::sync::atomic::AtomicUsize::new(0),
        entered: Mutex::new(Some(tx_in)),
        release: Mutex::new(Some(rx_out)),
        messages: Mutex::new(Vec::new()),
    });
    let mut cb = callbacks(sink);
    cb.component_environment = &*gate as *const Gate as *mut c_void;
    cb.logger = c3p_stress::harness::as_variadic_logger(gate_logger);
    let api = Api::linked();
    let g = guid();
    let c = unsafe { (api.instantiate)(c"gate".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 1) };
    assert!(!c.is_null());
    let cats = [c"logCalls".as_ptr()];
    unsafe {
        assert_eq!((api.set_debug_logging)(c, 1, 1, cats.as_ptr()), FMI2_OK);
        assert_eq!((api.enter_initialization_mode)(c), FMI2_OK);
        assert_eq!((api.exit_initialization_mode)(c), FMI2_OK);
    }
    (api, c, gate, rx_in, tx_out)
}

/// A gated instance with a first `fmi2DoStep(0, 0.25)` held inside the FMU by another thread;
/// `None` (skipped) where the harness has no logger.
struct HeldStep {
    api: Api,
    c: fmi2Component,
    gate: Box<Gate>,
    first: std::thread::JoinHandle<fmi2Status>,
    release: std::sync::mpsc::Sender<()>,
}

fn held_step(sink: &LogSink) -> Option<HeldStep> {
    if !c3p_stress::harness::LOGGER_INSTALLED {
        eprintln!("no logger on this platform: skipped");
        return None;
    }
    let (api, c, gate, rx_in, release) = gated_instance(sink);
    let handle = c as usize;
    let first = std::thread::spawn(move || unsafe { (api.do_step)(handle as fmi2Component, 0.0, 0.25, 1) });
    rx_in.recv_timeout(std::time::Duration::from_secs(20)).expect("first call entered the logger");
    Some(HeldStep { api, c, gate, first, release })
}

/// The second of two simultaneous calls is refused; made deterministic by a logger that holds
/// the first call (inside fmi2DoStep) until the second has returned.
#[test]
fn a_concurrent_call_on_one_instance_is_refused() {
    let sink = LogSink::new();
    let Some(HeldStep { api, c, gate, first, release }) = held_step(&sink) else { return };
    let second = unsafe { (api.do_step)(c, 0.0, 0.25, 1) };
    release.send(()).unwrap();
    let first = first.join().unwrap();
    assert_eq!(first, FMI2_OK);
    assert_eq!(second, FMI2_ERROR, "a call while another thread is in fmi2DoStep must be refused");
    let msgs = gate.messages.lock().unwrap().clone();
    assert!(
        msgs.iter().any(|(s, m)| *s == FMI2_ERROR && m.contains("fmi2DoStep") && m.contains("called concurrently")),
        "{msgs:?}"
    );
    let mut t = 0.0;
    unsafe {
        assert_eq!((api.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t), FMI2_OK);
        (api.free_instance)(c);
    }
    assert_eq!(t, 0.25, "exactly one step was taken");
}

/// The experiment: two threads stepping one instance lose no step (every OK step
/// advanced time; before: 40 000 OK steps, final time 23.5 s instead of 40 s).
#[test]
fn two_threads_stepping_one_instance_lose_no_step() {
    let api = Api::linked();
    let f = initialized(0, &[("v_0[1]", 0.1)]);
    let handle = f.c as usize;
    let h = 1.0 / 1024.0; // exact in binary, so the sum of the steps is exact
    let run = move || {
        let mut ok = 0u64;
        for _ in 0..20000 {
            let c = handle as fmi2Component;
            let mut t = 0.0;
            unsafe {
                if (api.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) == FMI2_OK
                    && (api.do_step)(c, t, h, 1) == FMI2_OK
                {
                    ok += 1;
                }
            }
        }
        ok
    };
    let (a, b) = (std::thread::spawn(run), std::thread::spawn(run));
    let ok = a.join().unwrap() + b.join().unwrap();
    let mut f = f;
    let (_, t) = f.last_successful_time();
    assert_eq!(t, ok as f64 * h, "{ok} OK steps of {h} but the time is {t}");
    assert!(ok > 0);
}

/// fmi2FreeInstance while another thread is inside a call on the instance: the handle is
/// refused at once, the running call finishes on live memory, and the instance is released by
/// the next registry change (no reference count is taken per call).
#[test]
fn freeing_an_instance_during_a_call_on_it_is_safe() {
    let sink = LogSink::new();
    let Some(HeldStep { api, c, gate, first, release }) = held_step(&sink) else { return };
    unsafe { (api.free_instance)(c) };
    assert!(c3p_fmu::fmi::registry::awaiting_release() >= 1, "kept alive for the running call");
    release.send(()).unwrap();
    assert_eq!(first.join().unwrap(), FMI2_OK, "the running call finishes normally");
    unsafe {
        assert_eq!((api.enter_initialization_mode)(c), FMI2_ERROR, "a freed handle is refused");
        // the next registry change releases it
        let g = guid();
        let cb = callbacks(&sink);
        let d = (api.instantiate)(c"next".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
        (api.free_instance)(d);
    }
    assert_eq!(c3p_fmu::fmi::registry::awaiting_release(), 0);
    drop(gate);
}
