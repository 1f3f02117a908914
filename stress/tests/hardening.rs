//! Issue 12, "Hardening": one regression test (or two) per item, each of which fails against
//! the FMU of the commit before the fix. Expected values come from the contract
//! (`spec/fmu-interface.md`, "Behaviour on bad input" and "Robustness guarantees") and from the
//! declared `min`/`max` of modelDescription.xml, not from the code under test.
//!
//! Cases that crashed the host before (abort, segfault) run in a child process: the test runs
//! itself again with `C3P_HARDENING_CHILD=<test name>` and checks the child's exit and output.

use c3p_fmu::fmi2_types::*;
use c3p_loader::built_cdylib;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::{callbacks, guid, vr, vrs, Fmu, LogSink};
use std::os::raw::{c_char, c_void};
use std::process::Command;
use std::ptr::null_mut;

const CHILD: &str = "C3P_HARDENING_CHILD";

/// True in the child of `name`; otherwise runs the child and returns its output.
fn in_child(name: &str) -> Result<(), std::process::Output> {
    if std::env::var(CHILD).as_deref() == Ok(name) {
        return Ok(());
    }
    let out = Command::new(std::env::current_exe().unwrap())
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, name)
        .output()
        .expect("run the child test");
    Err(out)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn valgrind_available() -> bool {
    Command::new("valgrind").arg("--version").output().map(|o| o.status.success()).unwrap_or(false)
}

/// All Real outputs and locals (the values an importer reads).
fn output_vrs() -> Vec<u32> {
    use c3p_fmu::variables::{table, Causality, Type};
    table()
        .iter()
        .filter(|v| v.ty == Type::Real && matches!(v.causality, Causality::Output | Causality::Local))
        .map(|v| v.vr)
        .collect()
}

fn initialized(mode: i32, params: &[(&str, f64)]) -> Fmu {
    c3p_stress::scenarios::initialized(Api::linked(), "hardening", mode, params).unwrap()
}

/// Under OK, every output is finite (the contract's "Robustness guarantees").
fn assert_ok_means_finite(f: &mut Fmu, what: &str) -> fmi2Status {
    let (s, v) = f.get_reals(&output_vrs());
    if s == FMI2_OK {
        assert!(v.iter().all(|x| x.is_finite()), "{what}: fmi2GetReal returned OK with non-finite outputs {v:?}");
    } else {
        assert_eq!(s, FMI2_ERROR, "{what}");
    }
    s
}

// ---------------------------------------------------------------------------------------------
// 1. No leak per dlopen/dlclose

fn reload(args: &[&str], valgrind: bool) -> (String, String) {
    let exe = env!("CARGO_BIN_EXE_reload_cycles");
    let out = if valgrind {
        Command::new("valgrind").args(["--leak-check=full", exe]).args(args).output()
    } else {
        Command::new(exe).args(args).output()
    }
    .expect("run reload_cycles");
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "reload_cycles failed:\n{o}\n{e}");
    (o, e)
}

/// 500 load / instantiate / step / free / unload cycles: the resident set stays flat (before:
/// +50 KB per cycle, 22 MB over these 450 cycles).
#[test]
fn reloading_the_library_500_times_keeps_memory_flat() {
    let Some(lib) = built_cdylib() else {
        panic!("the cdylib libc3p_fmu.so is not built next to the test binary");
    };
    let (o, _) = reload(&["--cycles", "500", "--lib", &lib], false);
    let field =
        |k: &str| -> i64 { o.split(k).nth(1).and_then(|r| r.split_whitespace().next()).unwrap().parse().unwrap() };
    let (first, last) = (field("first="), field("last="));
    println!("{o}");
    assert!(last - first < 2048, "RSS grew by {} KB over 450 reloads: {o}", last - first);
}

/// Under valgrind no block is lost across dlclose; the driver's deliberate 4096-byte leak is
/// the only one reported (so the check can fail). Before: about 47 KB lost per cycle.
#[test]
fn reloading_under_valgrind_loses_nothing_but_the_probe() {
    if !valgrind_available() {
        eprintln!("valgrind not installed: skipped");
        return;
    }
    let lib = built_cdylib().expect("cdylib");
    // Without debug info valgrind loads the library about twice as fast.
    let stripped = std::env::temp_dir().join(format!("c3p-reload-{}.so", std::process::id()));
    std::fs::copy(&lib, &stripped).unwrap();
    let _ = Command::new("strip").arg("--strip-debug").arg(&stripped).status();
    let (_, e) = reload(&["--cycles", "20", "--lib", stripped.to_str().unwrap(), "--leak-probe"], true);
    let _ = std::fs::remove_file(&stripped);
    let lost = e.lines().find_map(|l| l.split("definitely lost:").nth(1)).map(|r| r.trim().to_string());
    assert_eq!(lost.as_deref(), Some("4,096 bytes in 1 blocks"), "{e}");
    // the probe is the one error (a leak counts as one with --leak-check=full)
    assert!(e.contains("ERROR SUMMARY: 1 errors from 1 contexts"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// 2. min/max on every Real parameter, enforced by the binary; no non-finite output under OK

/// (name, min, max) of every Real parameter as modelDescription.xml declares it.
fn declared_ranges() -> Vec<(String, Option<f64>, Option<f64>)> {
    let xml = c3p_fmu::model_description_xml();
    let attr = |s: &str, a: &str| -> Option<String> {
        let k = format!(" {a}=\"");
        s.split(&k).nth(1).map(|r| r.split('"').next().unwrap().to_string())
    };
    let mut out = Vec::new();
    let mut lines = xml.lines();
    while let Some(l) = lines.next() {
        if l.contains("<ScalarVariable") && l.contains("causality=\"parameter\"") {
            let real = lines.next().unwrap();
            if real.contains("<Real") {
                let n = attr(l, "name").unwrap();
                out.push((
                    n,
                    attr(real, "min").map(|x| x.parse().unwrap()),
                    attr(real, "max").map(|x| x.parse().unwrap()),
                ));
            }
        }
    }
    out
}

#[test]
fn every_real_parameter_declares_min_and_max_and_the_binary_enforces_them() {
    let ranges = declared_ranges();
    assert!(ranges.len() >= 30, "{ranges:?}");
    for (name, min, max) in ranges {
        let (Some(min), Some(max)) = (min, max) else { panic!("parameter {name} has no min/max in the XML") };
        assert!(min < max, "{name}");
        // just outside: refused at fmi2ExitInitializationMode with a line naming the parameter
        let below = if min == 0.0 { -1e-9 } else { min - min.abs() * 1e-3 };
        let above = if max == f64::MAX { f64::INFINITY } else { max + max.abs() * 1e-3 };
        for bad in [below, above] {
            if !bad.is_finite() {
                continue; // non-finite values are refused when set (covered elsewhere)
            }
            let mut f = Fmu::new(Api::linked(), "range", false).unwrap();
            assert_eq!(f.set_real(&[vr(&name)], &[bad]), FMI2_OK, "{name} = {bad:e}");
            assert_eq!(f.enter_init(), FMI2_OK);
            assert_eq!(f.exit_init(), FMI2_ERROR, "{name} = {bad:e} outside [{min:e}, {max:e}] was accepted");
            let log = f.log.take();
            assert!(
                log.iter().any(|m| m.status == FMI2_ERROR && m.text.contains(&name)),
                "{name} = {bad:e}: no error naming it: {log:?}"
            );
        }
        // at the bounds: accepted or refused, but never OK with a non-finite output
        for good in [min, max] {
            let mut f = Fmu::new(Api::linked(), "range", false).unwrap();
            assert_eq!(f.set_real(&[vr(&name)], &[good]), FMI2_OK);
            assert_eq!(f.enter_init(), FMI2_OK);
            if f.exit_init() == FMI2_OK {
                assert_ok_means_finite(&mut f, &format!("{name} = {good:e} after initialization"));
                let s = f.do_step(0.0, 0.01);
                assert!(s == FMI2_OK || s == FMI2_DISCARD, "{name} = {good:e}: step {s}");
                assert_ok_means_finite(&mut f, &format!("{name} = {good:e} after a step"));
            }
        }
    }
}

/// The values of the issue: tiny r and d, huge h, v_0 and I_wx are refused at initialization.
#[test]
fn extreme_parameters_of_the_issue_are_refused() {
    for (name, x) in
        [("r", 1e-151), ("d", 1e-151), ("h", 1e151), ("v_0[1]", 1e300), ("I_wx", f64::MAX), ("M_p", 1e-300)]
    {
        let mut f = Fmu::new(Api::linked(), "extreme", false).unwrap();
        assert_eq!(f.set_real(&[vr(name)], &[x]), FMI2_OK);
        assert_eq!(f.enter_init(), FMI2_OK);
        assert_eq!(f.exit_init(), FMI2_ERROR, "{name} = {x:e} accepted");
        assert!(f.log.take().iter().any(|m| m.text.contains(name)));
    }
}

/// Finite inputs near f64::MAX: refused (and not taken) or finite; steps OK with finite
/// outputs, or Discard.
#[test]
fn huge_finite_inputs_never_give_non_finite_outputs_under_ok() {
    for (mode, input) in [(0, "tau[1]"), (0, "tau[2]"), (1, "a_ref[1]"), (1, "v_ref[2]"), (1, "a_ref[3]")] {
        for x in [f64::MAX, -1e300, 1e200] {
            let mut f = initialized(mode, &[]);
            let s = f.set_real(&[vr(input)], &[x]);
            let what = format!("mode {mode}, {input} = {x:e}");
            if s == FMI2_ERROR {
                let (_, back) = f.get_reals(&[vr(input)]);
                assert_eq!(back[0], 0.0, "{what}: refused but taken");
            } else {
                assert_eq!(s, FMI2_OK, "{what}");
            }
            assert_ok_means_finite(&mut f, &what);
            let st = f.do_step(0.0, 0.01);
            assert!(st == FMI2_OK || st == FMI2_DISCARD, "{what}: step {st}");
            assert_ok_means_finite(&mut f, &format!("{what}, after the step"));
        }
    }
}

/// fmi2GetReal of outputs before initialization with r = 0 or d = 0: finite or refused.
#[test]
fn outputs_before_initialization_are_finite_or_refused() {
    for (name, x) in [("r", 0.0), ("d", 0.0), ("h", 0.0), ("I_wx", 0.0)] {
        let mut f = Fmu::new(Api::linked(), "pre-init", false).unwrap();
        assert_eq!(f.set_real(&[vr("v_0[1]"), vr(name)], &[0.3, x]), FMI2_OK);
        assert_ok_means_finite(&mut f, &format!("{name} = {x} in Instantiated"));
        assert_eq!(f.enter_init(), FMI2_OK);
        assert_ok_means_finite(&mut f, &format!("{name} = {x} in InitializationMode"));
    }
}

// ---------------------------------------------------------------------------------------------
// 3. A step whose end overflows; compact floats in the log

#[test]
fn a_step_whose_end_overflows_is_refused_up_front() {
    let mut f = Fmu::new(Api::linked(), "overflow", false).unwrap();
    let t0 = 1.5e308;
    assert_eq!(f.setup(t0, None), FMI2_OK);
    assert_eq!(f.enter_init(), FMI2_OK);
    assert_eq!(f.exit_init(), FMI2_OK);
    let before = f.get_reals(&output_vrs()).1;
    assert_eq!(f.do_step(t0, 1e308), FMI2_ERROR, "t + h = inf must be refused");
    assert_eq!(f.last_successful_time(), (FMI2_OK, t0));
    assert_eq!(f.get_reals(&output_vrs()).1, before);
    let log = f.log.take();
    let m = log.iter().find(|m| m.status == FMI2_ERROR).expect("an error line");
    assert!(m.text.contains("fmi2DoStep") && m.text.len() < 400, "{}", m.text);
    // the instance goes on
    assert_eq!(assert_ok_means_finite(&mut f, "after the refused step"), FMI2_OK);
    // (no finite step can advance time here with max_step = 0.05: ulp(1.5e308) is 2e292)
    let st = f.do_step(t0, 1e293);
    assert!(st == FMI2_DISCARD || st == FMI2_OK, "{st}");
    assert_ok_means_finite(&mut f, "after the step");
}

#[test]
fn log_messages_print_floats_compactly() {
    let mut f = initialized(0, &[]);
    assert_eq!(f.do_step(1e300, 0.1), FMI2_ERROR);
    assert_eq!(f.do_step(0.0, -1e300), FMI2_ERROR);
    for m in f.log.take() {
        assert!(m.text.len() < 300, "{} characters: {}", m.text.len(), m.text);
        assert!(!m.text.contains("00000000000000000000"), "{}", m.text);
    }
}

// ---------------------------------------------------------------------------------------------
// 4. nvr near 2^32 with valid arrays

extern "C" {
    fn mmap(addr: *mut c_void, len: usize, prot: i32, flags: i32, fd: i32, off: i64) -> *mut c_void;
    fn munmap(addr: *mut c_void, len: usize) -> i32;
}

/// `n` zeroed elements of lazily mapped memory (pages appear only when touched).
unsafe fn huge<T>(n: usize) -> (*mut T, usize) {
    const PROT_RW: i32 = 3;
    const MAP_PRIVATE_ANON_NORESERVE: i32 = 0x02 | 0x20 | 0x4000;
    let len = n * std::mem::size_of::<T>();
    let p = mmap(null_mut(), len, PROT_RW, MAP_PRIVATE_ANON_NORESERVE, -1, 0);
    assert!(p as isize != -1, "mmap of {len} bytes failed");
    (p as *mut T, len)
}

#[test]
fn counts_near_2_pow_32_with_valid_arrays_do_not_take_the_host_down() {
    if let Err(out) = in_child("counts_near_2_pow_32_with_valid_arrays_do_not_take_the_host_down") {
        assert!(out.status.success(), "child died ({:?}):\n{}\n{}", out.status, text(&out.stdout), text(&out.stderr));
        assert!(text(&out.stdout).contains("child done"), "{}", text(&out.stdout));
        return;
    }
    let n: usize = (1 << 32) - 1;
    let api = Api::linked();
    let f = initialized(0, &[]);
    unsafe {
        let (vr0, lv) = huge::<u32>(n); // all value reference 0: "mode", an Integer
        let (bad, lb) = huge::<u32>(n);
        *bad = u32::MAX; // the first one unknown, the rest 0
        let (reals, lr) = huge::<f64>(n);
        let (ints, li) = huge::<i32>(n);
        let (ptrs, lp) = huge::<*const c_char>(n);
        for (what, s) in [
            ("fmi2SetReal (wrong type)", (api.set_real)(f.c, vr0, n, reals)),
            ("fmi2SetReal (unknown vr)", (api.set_real)(f.c, bad, n, reals)),
            ("fmi2GetReal (wrong type)", (api.get_real)(f.c, vr0, n, reals)),
            // (fmi2Get/SetInteger of n valid references would do O(n) legitimate work: the
            // contract only rules out allocation in proportion to n.)
            ("fmi2SetBoolean", (api.set_boolean)(f.c, vr0, n, ints)),
            ("fmi2GetBoolean", (api.get_boolean)(f.c, bad, n, ints)),
            ("fmi2GetString", (api.get_string)(f.c, vr0, n, ptrs as *mut fmi2String)),
            ("fmi2SetDebugLogging (NULL entries)", (api.set_debug_logging)(f.c, 1, n, ptrs)),
        ] {
            assert_eq!(s, FMI2_ERROR, "{what}");
        }
        let logged = f.log.total();
        assert!(logged < 200, "{logged} log lines for 8 calls");
        for (p, l) in [(vr0 as *mut c_void, lv), (bad as _, lb), (reals as _, lr), (ints as _, li), (ptrs as _, lp)] {
            munmap(p, l);
        }
    }
    let mut f = f;
    assert_eq!(f.do_step(0.0, 0.01), FMI2_OK, "the instance goes on");
    println!("child done");
}

// ---------------------------------------------------------------------------------------------
// 5. Stale and foreign handles

#[test]
fn freed_states_and_instances_are_refused_not_dereferenced() {
    if let Err(out) = in_child("freed_states_and_instances_are_refused_not_dereferenced") {
        assert!(out.status.success(), "child died ({:?}):\n{}\n{}", out.status, text(&out.stdout), text(&out.stderr));
        assert!(text(&out.stdout).contains("child done"));
        return;
    }
    let api = Api::linked();
    let mut f = initialized(0, &[("v_0[2]", 0.5)]);
    assert_eq!(f.do_step(0.0, 0.1), FMI2_OK);
    let mut st: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut st), FMI2_OK);
    let copy = st;
    assert_eq!(f.free_state(&mut st), FMI2_OK);
    assert!(st.is_null());
    assert_eq!(f.do_step(0.1, 0.1), FMI2_OK);
    // the stale copy: refused everywhere, and the instance is untouched
    assert_eq!(f.set_state(copy), FMI2_ERROR, "restore from a freed state");
    assert_eq!(f.last_successful_time(), (FMI2_OK, 0.2));
    let mut n = 0usize;
    assert_eq!(unsafe { (api.serialized_fmu_state_size)(f.c, copy, &mut n) }, FMI2_ERROR);
    let mut again = copy;
    assert_eq!(f.free_state(&mut again), FMI2_ERROR, "double free of a state");
    // a new state does not bring the old handle back to life
    let mut st2: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut st2), FMI2_OK);
    assert_ne!(st2, copy);
    assert_eq!(f.set_state(copy), FMI2_ERROR);
    assert_eq!(f.free_state(&mut st2), FMI2_OK);
    // a freed instance: its handle does not drive a new instance
    let old = Fmu::new(api, "old", false).unwrap();
    let old_c = old.c;
    drop(old); // fmi2FreeInstance
    let mut new = initialized(0, &[]);
    assert_eq!(unsafe { (api.do_step)(old_c, 0.0, 0.5, 1) }, FMI2_ERROR);
    assert_eq!(unsafe { (api.terminate)(old_c) }, FMI2_ERROR);
    unsafe { (api.free_instance)(old_c) }; // ignored, no crash
    assert_eq!(new.last_successful_time(), (FMI2_OK, 0.0));
    assert_eq!(new.do_step(0.0, 0.1), FMI2_OK);
    // pointers that were never ours, even unmapped ones
    for junk in [0x10usize, 0xdead_0000, usize::MAX - 7] {
        assert_eq!(unsafe { (api.do_step)(junk as fmi2Component, 0.0, 0.1, 1) }, FMI2_ERROR);
        assert_eq!(new.set_state(junk as fmi2FMUstate), FMI2_ERROR);
        unsafe { (api.free_instance)(junk as fmi2Component) };
    }
    println!("child done");
}

// ---------------------------------------------------------------------------------------------
// 6. Two threads on one instance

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
    // SAFETY: same ABI argument as harness::callbacks (x86-64 SysV).
    cb.logger = Some(unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                *const c_char,
            ),
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(gate_logger)
    });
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

/// The second of two simultaneous calls is refused; made deterministic by a logger that holds
/// the first call (inside fmi2DoStep) until the second has returned.
#[test]
fn a_concurrent_call_on_one_instance_is_refused() {
    if !c3p_stress::harness::LOGGER_INSTALLED {
        eprintln!("no logger on this platform: skipped");
        return;
    }
    let sink = LogSink::new();
    let (api, c, gate, rx_in, tx_out) = gated_instance(&sink);
    let handle = c as usize;
    let a = std::thread::spawn(move || unsafe { (api.do_step)(handle as fmi2Component, 0.0, 0.25, 1) });
    rx_in.recv_timeout(std::time::Duration::from_secs(20)).expect("first call entered the logger");
    let second = unsafe { (api.do_step)(c, 0.0, 0.25, 1) };
    tx_out.send(()).unwrap();
    let first = a.join().unwrap();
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

/// The issue's experiment: two threads stepping one instance lose no step (every OK step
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

// ---------------------------------------------------------------------------------------------
// 7. Wind-up in mode 1

fn run_mode1(params: &[(&str, f64)], v_ref: [f64; 3], steps: usize, dt: f64) -> (Fmu, Vec<String>) {
    let mut f = initialized(1, params);
    assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]"]), &v_ref), FMI2_OK);
    let mut warnings = Vec::new();
    for k in 0..steps {
        assert_eq!(f.do_step(k as f64 * dt, dt), FMI2_OK);
        warnings.extend(f.log.take().into_iter().filter(|m| m.status == FMI2_WARNING).map(|m| m.text));
    }
    (f, warnings)
}

#[test]
fn a_singular_start_that_cannot_follow_warns_once_and_e_int_max_bounds_the_integrator() {
    // default start θs = 0, reference along X for 100 s: the platform cannot move
    let (mut f, warnings) = run_mode1(&[], [0.5, 0.0, 0.0], 2000, 0.05);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = &warnings[0];
    assert!(w.contains("singular") && w.contains("X") && w.contains("e_int_max"), "{w}");
    // default: no limit, the paper's law: e_int = ∫ 0.5 dt = 50 after 100 s
    let (_, e) = f.get_reals(&vrs(&["e_int[1]", "v[1]"]));
    assert!((e[0] - 50.0).abs() < 1e-6 && e[1] == 0.0, "{e:?}");
    // with e_int_max[1] = 0.2 m the integrator stops there
    let (mut g, warnings) = run_mode1(&[("e_int_max[1]", 0.2)], [0.5, 0.0, 0.0], 200, 0.05);
    assert_eq!(warnings.len(), 1);
    let (_, e) = g.get_reals(&vrs(&["e_int[1]"]));
    assert!(e[0] <= 0.2 && e[0] > 0.19, "{e:?}");
    // a new episode after leaving it (another reference that can be followed, then back)
    assert_eq!(g.set_real(&vrs(&["v_ref[1]", "v_ref[2]"]), &[0.0, 0.3]), FMI2_OK);
    let mut t = 200.0 * 0.05;
    for _ in 0..100 {
        assert_eq!(g.do_step(t, 0.05), FMI2_OK);
        t += 0.05;
    }
    assert!(g.log.take().iter().all(|m| m.status != FMI2_WARNING), "a followable reference warned");
}

/// The paper's near-singular scenario (fig9p) is followed and does not warn.
#[test]
fn a_followable_near_singular_start_does_not_warn() {
    let (mut f, warnings) = run_mode1(&c3p_stress::scenarios::fig9p_params(), [0.5, 0.5, 0.0], 200, 0.05);
    assert!(warnings.is_empty(), "{warnings:?}");
    let (_, v) = f.get_reals(&vrs(&["v[1]", "v[2]"]));
    assert!((v[0] - 0.5).abs() < 1e-2 && (v[1] - 0.5).abs() < 1e-2, "{v:?}");
}

// ---------------------------------------------------------------------------------------------
// 8. A caught panic stays in the FMU's log

#[test]
fn a_caught_panic_goes_to_the_fmu_log_not_to_stderr() {
    if let Err(out) = in_child("a_caught_panic_goes_to_the_fmu_log_not_to_stderr") {
        let (o, e) = (text(&out.stdout), text(&out.stderr));
        assert!(out.status.success(), "child failed:\n{o}\n{e}");
        assert!(o.contains("FMU log: fmi2GetVersion: internal error (panic: boom-in-the-fmu at "), "{o}");
        assert!(!e.contains("boom-in-the-fmu"), "the caught panic reached the host's stderr:\n{e}");
        // other code's panics still go through the host's hook
        assert!(e.contains("a host panic"), "the host's own panic was not printed:\n{e}");
        return;
    }
    let mut f = initialized(0, &[]);
    let st = c3p_fmu::ffi::guard(f.c, c3p_fmu::func::Func::GetVersion, |_| panic!("boom-in-the-fmu"));
    assert_eq!(st, FMI2_FATAL);
    for m in f.log.take() {
        println!("FMU log: {}", m.text);
    }
    assert_eq!(f.do_step(0.0, 0.1), FMI2_FATAL);
    let r = std::panic::catch_unwind(|| panic!("a host panic"));
    assert!(r.is_err());
    println!("child done");
}

/// fmi2FreeInstance while another thread is inside a call on the instance: the handle is
/// refused at once, the running call finishes on live memory, and the instance is released by
/// the next registry change (no reference count is taken per call).
#[test]
fn freeing_an_instance_during_a_call_on_it_is_safe() {
    if !c3p_stress::harness::LOGGER_INSTALLED {
        eprintln!("no logger on this platform: skipped");
        return;
    }
    let sink = LogSink::new();
    let (api, c, gate, rx_in, tx_out) = gated_instance(&sink);
    let handle = c as usize;
    let a = std::thread::spawn(move || unsafe { (api.do_step)(handle as fmi2Component, 0.0, 0.25, 1) });
    rx_in.recv_timeout(std::time::Duration::from_secs(20)).expect("first call entered the logger");
    unsafe { (api.free_instance)(c) };
    assert!(c3p_fmu::registry::awaiting_release() >= 1, "kept alive for the running call");
    tx_out.send(()).unwrap();
    assert_eq!(a.join().unwrap(), FMI2_OK, "the running call finishes normally");
    unsafe {
        assert_eq!((api.enter_initialization_mode)(c), FMI2_ERROR, "a freed handle is refused");
        // the next registry change releases it
        let g = guid();
        let cb = callbacks(&sink);
        let d = (api.instantiate)(c"next".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
        (api.free_instance)(d);
    }
    assert_eq!(c3p_fmu::registry::awaiting_release(), 0);
    drop(gate);
}
