//! The seeded random driver of the C API (issue 7, part 1).
//!
//! It calls the 34 fmi2 functions in random order with random arguments (unknown value
//! references, wrong types, NaN and ±inf, calls in the wrong state, communication points out of
//! order, bad sizes, NULL where the functions take pointers, corrupted and crafted serialized
//! states) on up to [`MAX_INSTANCES`] instances at once, and checks every result against a
//! shadow model of what FMI 2.0 and `spec/fmu-interface.md` require:
//!
//! * the status is the expected one (a call in the wrong state or with a bad argument is
//!   `fmi2Error`, never OK; `fmi2Fatal` never happens; only `fmi2DoStep` may discard);
//! * every `fmi2Error` of an instance comes with an Error log line naming the function (unless
//!   the master switched that category off), and the format handed to the logger is "%s";
//! * values read back are those set (parameters, inputs, integers), bit for bit;
//! * after an OK `fmi2DoStep` time advanced exactly (`fmi2LastSuccessfulTime` = t + h in
//!   floating point), every output is finite, and the outputs are consistent with each other
//!   (θ̇s = J_ins ṗ, θ̇x = J_inx ṗ, power = τ·θ̇x, T(q, ṗ), v_body, det J_inx; see
//!   [`crate::check`]); after a Discard the time is in [t, t + h) and the outputs are finite.
//!
//! A panic escaping an `extern "C"` function aborts the process, so "no crash, no panic
//! escapes" is checked by the run finishing at all. Findings are collected (deduplicated by
//! kind) rather than aborting, and the instance concerned is replaced, so one bug does not
//! mask the others.

use c3p_loader::fmi2::{Api, FUNCTION_NAMES};
use c3p_testkit::Rng;
use crate::check::{residuals, snapshot_of};
use crate::harness::{callbacks, guid, status_name, LogSink, Message};
use c3p_fmu::fmi2_types::*;
use c3p_fmu::variables::{table, Causality, Type};
use c3p_generated::Params;
use crc32fast::hash as crc32;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::ptr::{null, null_mut};

pub const MAX_INSTANCES: usize = 3;
const MAX_STATES: usize = 6;
const MAX_BYTES: usize = 3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ph {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
}

/// The part of the shadow that is FMU state (saved and restored with it).
#[derive(Clone, Debug)]
struct Core {
    phase: Ph,
    t: f64,
    start: f64,
    stop: Option<f64>,
    /// Real parameters and inputs, by value reference (NaN elsewhere).
    reals: Vec<f64>,
    /// Integer parameters, by value reference.
    ints: Vec<i32>,
    /// Restored from a crafted (re-checksummed) serialized state: only "no crash" is checked.
    tainted: bool,
}

fn default_core() -> Core {
    let n = table().len();
    let mut reals = vec![f64::NAN; n];
    let mut ints = vec![0; n];
    for v in table() {
        match (v.ty, v.causality) {
            (Type::Real, Causality::Parameter | Causality::Input) => reals[v.vr as usize] = v.start.unwrap_or(0.0),
            (Type::Integer, _) => ints[v.vr as usize] = v.start.unwrap_or(0.0) as i32,
            _ => {}
        }
    }
    Core { phase: Ph::Instantiated, t: 0.0, start: 0.0, stop: None, reals, ints, tainted: false }
}

fn name_of(vr: u32) -> &'static str {
    &table()[vr as usize].name
}

/// The contract's validity rules (checked at fmi2ExitInitializationMode), written out here
/// independently of the FMU's own `validate`, plus the `min`/`max` the XML declares (the
/// contract: they match what the binary accepts).
fn params_valid(c: &Core) -> bool {
    table().iter().filter(|v| v.ty == Type::Real && v.causality == Causality::Parameter).all(|v| {
        let x = c.reals[v.vr as usize];
        let in_xml_range = v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
        in_xml_range && match v.name.as_str() {
            "h" | "d" | "r" | "M_p" | "I_p" | "m_w" | "I_wx" | "I_wz" | "m_l" | "I_l" | "rel_tol" | "abs_tol"
            | "max_step" => x > 0.0,
            "e_l" => (0.0..=1.0).contains(&x),
            "K_p" | "K_i" | "lambda2" => x >= 0.0,
            _ => x.is_finite(),
        }
    })
}

fn phys(c: &Core) -> Params {
    let g = |n: &str| c.reals[crate::harness::vr(n) as usize];
    Params {
        h: g("h"),
        d: g("d"),
        r: g("r"),
        m_p: g("M_p"),
        i_p: g("I_p"),
        m_w: g("m_w"),
        i_wx: g("I_wx"),
        i_wz: g("I_wz"),
        m_l: g("m_l"),
        i_l: g("I_l"),
        e_l: g("e_l"),
    }
}

fn mode_of(c: &Core) -> i32 {
    c.ints[crate::harness::vr("mode") as usize]
}

struct Slot {
    c: fmi2Component,
    log: Box<LogSink>,
    _cb: Box<fmi2CallbackFunctions>,
    core: Core,
    /// Status categories (warning, discard, error, fatal) passed to the logger.
    status_log_on: [bool; 4],
}

struct SavedState {
    ptr: fmi2FMUstate,
    core: Core,
}

/// One finding: a kind (deduplicated) with its first occurrence.
#[derive(Clone, Debug)]
pub struct Finding {
    pub kind: String,
    pub first_call: u64,
    pub detail: String,
    pub count: u64,
}

/// What a run did and found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub seed: u64,
    pub origin: String,
    pub calls: u64,
    /// Calls per function (including the checking calls the driver makes after a step).
    pub per_function: BTreeMap<&'static str, u64>,
    /// (function, status) → count.
    pub statuses: BTreeMap<(&'static str, &'static str), u64>,
    pub findings: BTreeMap<String, Finding>,
    pub steps_ok: u64,
    pub steps_discard: u64,
    pub simulated_time: f64,
    pub instances: u64,
    pub states_created: u64,
    pub states_freed: u64,
    pub log_messages: u64,
    pub steps_past_stop_time_accepted: u64,
    pub crafted_states_accepted: u64,
    /// Largest relative output-consistency residual seen after an OK step.
    pub max_residual: f64,
}

impl Report {
    pub fn status_count(&self, status: &str) -> u64 {
        self.statuses.iter().filter(|((_, s), _)| *s == status).map(|(_, n)| n).sum()
    }

    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(o, "fuzz summary: seed {}, functions from {}", self.seed, self.origin);
        let _ = writeln!(
            o,
            "  {} calls; statuses: OK {}, Warning {}, Discard {}, Error {}, Fatal {}, Pending {}",
            self.calls,
            self.status_count("OK"),
            self.status_count("Warning"),
            self.status_count("Discard"),
            self.status_count("Error"),
            self.status_count("Fatal"),
            self.status_count("Pending")
        );
        let _ = writeln!(
            o,
            "  {} instances, {} FMU states created / {} freed, {} log messages",
            self.instances, self.states_created, self.states_freed, self.log_messages
        );
        let _ = writeln!(
            o,
            "  doStep: {} OK, {} Discard, {:.3} s simulated; max output residual {:.2e}",
            self.steps_ok, self.steps_discard, self.simulated_time, self.max_residual
        );
        let _ = writeln!(
            o,
            "  observations: {} steps past stopTime accepted, {} crafted (re-checksummed) states accepted",
            self.steps_past_stop_time_accepted, self.crafted_states_accepted
        );
        let _ = writeln!(o, "  calls per function (status counts):");
        for f in FUNCTION_NAMES {
            let n = self.per_function.get(f).copied().unwrap_or(0);
            let st: Vec<String> =
                self.statuses.iter().filter(|((g, _), _)| g == f).map(|((_, s), k)| format!("{s} {k}")).collect();
            let _ = writeln!(o, "    {f:<30} {n:>9}  {}", st.join(", "));
        }
        if self.findings.is_empty() {
            let _ = writeln!(o, "  findings: none");
        } else {
            let _ = writeln!(o, "  findings ({} kinds):", self.findings.len());
            for f in self.findings.values() {
                let _ = writeln!(o, "    [{}x, first at call {}] {}: {}", f.count, f.first_call, f.kind, f.detail);
            }
        }
        o
    }
}

/// What a call may return.
#[derive(Clone, Copy, Debug)]
enum Expect {
    Is(fmi2Status),
    /// OK or Discard (a step the solver may or may not complete).
    Step,
    /// Either (the FMU may be lenient here, e.g. a getter in the Instantiated state).
    Either(fmi2Status, fmi2Status),
    /// Anything but Fatal (tainted instance).
    NotFatal,
}

impl Expect {
    fn admits(self, s: fmi2Status) -> bool {
        match self {
            Expect::Is(x) => s == x,
            Expect::Step => s == FMI2_OK || s == FMI2_DISCARD,
            Expect::Either(a, b) => s == a || s == b,
            Expect::NotFatal => (FMI2_OK..=FMI2_ERROR).contains(&s),
        }
    }
}

fn err_if(bad: bool) -> Expect {
    Expect::Is(if bad { FMI2_ERROR } else { FMI2_OK })
}

const CATEGORIES: &[&str] = &[
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
    "logEvents",
    "logCalls",
    "logSolver",
    "logAll",
];

pub struct Fuzzer {
    api: Api,
    rng: Rng,
    slots: Vec<Slot>,
    states: Vec<SavedState>,
    bytes: Vec<(Vec<u8>, Core)>,
    pub report: Report,
    real_vrs: Vec<u32>,
    int_vrs: Vec<u32>,
    n_vars: u32,
    guid: CString,
    trace: bool,
}

impl Fuzzer {
    pub fn new(api: Api, seed: u64) -> Fuzzer {
        let real_vrs = table().iter().filter(|v| v.ty == Type::Real).map(|v| v.vr).collect();
        let int_vrs = table().iter().filter(|v| v.ty == Type::Integer).map(|v| v.vr).collect();
        Fuzzer {
            api,
            rng: Rng::new(seed),
            slots: Vec::new(),
            states: Vec::new(),
            bytes: Vec::new(),
            report: Report { seed, origin: api.origin.to_string(), ..Report::default() },
            real_vrs,
            int_vrs,
            n_vars: table().len() as u32,
            guid: guid(),
            trace: std::env::var_os("STRESS_TRACE").is_some(),
        }
    }

    fn count(&mut self, f: &'static str, s: Option<fmi2Status>) {
        self.report.calls += 1;
        *self.report.per_function.entry(f).or_default() += 1;
        if let Some(s) = s {
            *self.report.statuses.entry((f, status_name(s))).or_default() += 1;
        }
    }

    fn finding(&mut self, kind: &str, detail: String) {
        let call = self.report.calls;
        let e = self.report.findings.entry(kind.to_string()).or_insert(Finding {
            kind: kind.to_string(),
            first_call: call,
            detail,
            count: 0,
        });
        e.count += 1;
    }

    /// Runs `n` random calls, then frees everything.
    pub fn run(&mut self, n: u64, mut progress: impl FnMut(&Report)) {
        let every = (n / 20).max(1);
        for i in 0..n {
            self.one_call();
            if (i + 1) % every == 0 {
                progress(&self.report);
            }
        }
        self.cleanup();
    }

    fn cleanup(&mut self) {
        if !self.states.is_empty() && self.slots.is_empty() {
            self.instantiate_valid();
        }
        while let Some(mut s) = self.states.pop() {
            let c = self.slots[0].c;
            let st = unsafe { (self.api.free_fmu_state)(c, &mut s.ptr) };
            self.count("fmi2FreeFMUstate", Some(st));
            if st == FMI2_OK {
                self.report.states_freed += 1;
            } else {
                self.finding("FreeFMUstate of a live state failed", format!("status {st}"));
            }
        }
        while let Some(s) = self.slots.pop() {
            self.report.log_messages += s.log.total();
            if s.log.bad_format() > 0 {
                self.finding(
                    "logger format",
                    format!("{} messages passed with a format other than \"%s\"", s.log.bad_format()),
                );
            }
            unsafe { (self.api.free_instance)(s.c) };
            self.count("fmi2FreeInstance", None);
        }
    }

    fn instantiate_valid(&mut self) -> bool {
        let log = LogSink::new();
        let cb = Box::new(callbacks(&log));
        let name = CString::new(format!("stress%s%n{}", self.report.instances)).unwrap();
        let logging = self.rng.chance(0.2) as i32;
        let c = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                self.guid.as_ptr(),
                null(),
                &*cb,
                FMI2_FALSE,
                logging,
            )
        };
        self.count("fmi2Instantiate", None);
        if c.is_null() {
            self.finding("valid fmi2Instantiate returned NULL", String::new());
            return false;
        }
        self.report.instances += 1;
        self.slots.push(Slot { c, log, _cb: cb, core: default_core(), status_log_on: [true; 4] });
        true
    }

    /// Replaces the instance in slot `i` by a fresh one (after a finding, so the shadow and the
    /// instance agree again).
    fn replace(&mut self, i: usize) {
        let s = self.slots.swap_remove(i);
        self.report.log_messages += s.log.total();
        unsafe { (self.api.free_instance)(s.c) };
        self.count("fmi2FreeInstance", None);
        self.instantiate_valid();
    }

    /// Drives a fresh instance to StepComplete with random (valid) parameters, so deep states
    /// are reached often.
    fn drive_to_step_complete(&mut self, i: usize) {
        let c = self.slots[i].c;
        if self.slots[i].core.phase == Ph::StepComplete {
            return;
        }
        let r = unsafe { (self.api.reset)(c) };
        self.count("fmi2Reset", Some(r));
        self.slots[i].core = default_core();
        let start = *self.rng.pick(&[0.0, 0.0, 2.5, -1.0, 1e4]);
        let r = unsafe { (self.api.setup_experiment)(c, FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0) };
        self.count("fmi2SetupExperiment", Some(r));
        self.slots[i].core.start = start;
        self.slots[i].core.t = start;
        let mode = self.rng.below(2) as i32;
        let vm = crate::harness::vr("mode");
        let r = unsafe { (self.api.set_integer)(c, &vm, 1, &mode) };
        self.count("fmi2SetInteger", Some(r));
        self.slots[i].core.ints[vm as usize] = mode;
        // a few valid parameters
        for _ in 0..self.rng.below(4) {
            let vr = *self.rng.pick(&self.real_vrs.clone());
            let v = &table()[vr as usize];
            if v.causality != Causality::Parameter {
                continue;
            }
            let x = self.value_for(vr, false);
            let mut probe = self.slots[i].core.clone();
            probe.reals[vr as usize] = x;
            if !params_valid(&probe) {
                continue;
            }
            let r = unsafe { (self.api.set_real)(c, &vr, 1, &x) };
            self.count("fmi2SetReal", Some(r));
            self.slots[i].core.reals[vr as usize] = x;
        }
        let r1 = unsafe { (self.api.enter_initialization_mode)(c) };
        self.count("fmi2EnterInitializationMode", Some(r1));
        let r2 = unsafe { (self.api.exit_initialization_mode)(c) };
        self.count("fmi2ExitInitializationMode", Some(r2));
        if r1 != FMI2_OK || r2 != FMI2_OK {
            self.finding("valid initialization refused", format!("enter {r1}, exit {r2}"));
            self.replace(i);
            return;
        }
        self.slots[i].log.take();
        self.slots[i].core.phase = Ph::StepComplete;
    }

    /// A value for a Real variable: mostly sensible, sometimes invalid or non-finite.
    fn value_for(&mut self, vr: u32, hostile: bool) -> f64 {
        let v = &table()[vr as usize];
        if hostile && self.rng.chance(0.12) {
            return *self.rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN]);
        }
        let start = v.start.unwrap_or(0.0);
        let (u1, u2, u3) = (self.rng.range(-7.0, 7.0), self.rng.range(-1.0, 1.0), self.rng.range(-10.0, 10.0));
        let r = &mut self.rng;
        match v.name.as_str() {
            "h" | "d" | "r" | "M_p" | "I_p" | "m_w" | "I_wx" | "I_wz" | "m_l" | "I_l" => {
                if hostile && r.chance(0.15) {
                    *r.pick(&[0.0, -start, -0.0])
                } else {
                    start * *r.pick(&[1.0, 0.5, 2.0, 0.8, 1.25])
                }
            }
            "e_l" => {
                *r.pick(&[0.5, 0.0, 1.0, 0.25, if hostile { 1.5 } else { 0.75 }, if hostile { -0.1 } else { 0.1 }])
            }
            "rel_tol" => *r.pick(&[1e-8, 1e-6, 1e-4, 1e-10, if hostile { 0.0 } else { 1e-7 }]),
            "abs_tol" => *r.pick(&[1e-10, 1e-8, 1e-6, if hostile { -1e-10 } else { 1e-9 }]),
            "max_step" => *r.pick(&[0.05, 0.01, 1e-3, 0.2, if hostile { 0.0 } else { 0.02 }]),
            "K_p" | "K_i" => *r.pick(&[4.0, 0.0, 1.0, 10.0, if hostile { -1.0 } else { 2.0 }]),
            "lambda2" => *r.pick(&[1e-2, 0.0, 1e-4, 0.1, if hostile { -1e-2 } else { 1e-3 }]),
            n if n.starts_with("theta") => *r.pick(&[0.0, 0.75 * PI, -PI / 3.0, PI, 1e3, u1]),
            n if n.starts_with("v_0") => u2 * *r.pick(&[0.0, 0.5, 2.0]),
            "X_0" | "Y_0" | "phi_0" => *r.pick(&[0.0, u3, 1e6]),
            n if n.starts_with("tau") => *r.pick(&[0.0, u2, u3, if hostile { 1e6 } else { 0.1 }]),
            n if n.starts_with("v_ref") => *r.pick(&[0.0, 0.5, -0.5, 2.0 * u2]),
            n if n.starts_with("a_ref") => *r.pick(&[0.0, 0.3, u2]),
            n if n.starts_with("e_int_max") => *r.pick(&[start, 1.0, 0.0, 0.05, if hostile { -1.0 } else { 10.0 }]),
            _ => 100.0 * u3, // outputs and constants: the set must be refused anyway
        }
    }

    /// A value reference: mostly of the wanted type, sometimes of the other type or unknown.
    fn pick_vr(&mut self, real: bool) -> u32 {
        let u = self.rng.unit();
        if u < 0.06 {
            let far = self.n_vars + 1 + self.rng.below(1000) as u32;
            *self.rng.pick(&[self.n_vars, far, u32::MAX, u32::MAX - 1])
        } else if u < 0.12 {
            if real {
                *self.rng.pick(&self.int_vrs)
            } else {
                *self.rng.pick(&self.real_vrs)
            }
        } else if real {
            *self.rng.pick(&self.real_vrs)
        } else {
            *self.rng.pick(&self.int_vrs)
        }
    }

    fn n_values(&mut self) -> usize {
        *self.rng.pick(&[0, 1, 1, 1, 2, 3, 5, 12])
    }

    /// Takes the slot's log messages and checks them against the status of the call.
    fn check_log(&mut self, i: usize, f: &'static str, status: fmi2Status) {
        let msgs: Vec<Message> = self.slots[i].log.take();
        if !crate::harness::LOGGER_INSTALLED {
            return;
        }
        let on = self.slots[i].status_log_on[2];
        if status == FMI2_ERROR && on {
            let named = msgs.iter().any(|m| m.status == FMI2_ERROR && m.text.contains(f));
            if !named {
                let texts: Vec<&str> = msgs.iter().map(|m| m.text.as_str()).collect();
                self.finding(
                    &format!("{f}: fmi2Error without an Error log line naming the function"),
                    format!("{texts:?}"),
                );
            }
        }
        if status == FMI2_OK {
            if let Some(m) = msgs.iter().find(|m| m.status >= FMI2_DISCARD) {
                self.finding(&format!("{f}: OK status but a {} message", status_name(m.status)), m.text.clone());
            }
        }
        if status == FMI2_DISCARD && self.slots[i].status_log_on[1] && !msgs.iter().any(|m| m.status == FMI2_DISCARD) {
            self.finding(&format!("{f}: fmi2Discard without a Discard log line"), String::new());
        }
    }

    /// Compares a status with the expectation; false (and a finding) on a mismatch.
    fn expect(&mut self, f: &'static str, got: fmi2Status, want: Expect, what: &str) -> bool {
        if got == FMI2_FATAL {
            self.finding(&format!("{f}: fmi2Fatal"), what.to_string());
            return false;
        }
        if !want.admits(got) {
            self.finding(&format!("{f}: status {} where {:?} was expected", status_name(got), want), what.to_string());
            return false;
        }
        true
    }

    fn one_call(&mut self) {
        if self.slots.is_empty() {
            self.instantiate_valid();
            return;
        }
        let i = self.rng.below(self.slots.len());
        // Now and then start from a clean, initialized instance.
        if self.rng.chance(0.01) {
            self.drive_to_step_complete(i);
            return;
        }
        let in_step = self.slots[i].core.phase == Ph::StepComplete;
        // Weighted choice of the function (doStep and value access dominate once stepping).
        let table_w: &[(usize, u32)] = &[
            (0, 1),
            (1, 1),
            (2, 3),
            (3, 3),
            (4, 1),
            (5, 4),
            (6, 5),
            (7, 5),
            (8, 2),
            (9, 2),
            (10, 10),
            (11, 3),
            (12, 1),
            (13, 1),
            (14, 10),
            (15, 4),
            (16, 1),
            (17, 1),
            (18, 4),
            (19, 4),
            (20, 3),
            (21, 2),
            (22, 3),
            (23, 3),
            (24, 1),
            (25, 1),
            (26, 1),
            (27, if in_step { 40 } else { 6 }),
            (28, 1),
            (29, 1),
            (30, 3),
            (31, 1),
            (32, 2),
            (33, 1),
        ];
        let total: u32 = table_w.iter().map(|x| x.1).sum();
        let mut k = self.rng.below(total as usize) as u32;
        let mut which = 0;
        for &(f, w) in table_w {
            if k < w {
                which = f;
                break;
            }
            k -= w;
        }
        let null_component = self.rng.chance(0.02);
        let c = if null_component { null_mut() } else { self.slots[i].c };
        let f: &'static str = FUNCTION_NAMES[which];
        if null_component && !matches!(which, 0 | 1 | 3 | 4) {
            let s = self.call_on(which, c, i, true);
            self.count(f, Some(s));
            self.expect(f, s, Expect::Is(FMI2_ERROR), "NULL component");
            return;
        }
        match which {
            0 => {
                let p = unsafe { (self.api.get_types_platform)() };
                self.count(f, None);
                if p.is_null() || unsafe { CStr::from_ptr(p) }.to_bytes() != b"default" {
                    self.finding("fmi2GetTypesPlatform", "not \"default\"".into());
                }
            }
            1 => {
                let p = unsafe { (self.api.get_version)() };
                self.count(f, None);
                if p.is_null() || unsafe { CStr::from_ptr(p) }.to_bytes() != b"2.0" {
                    self.finding("fmi2GetVersion", "not \"2.0\"".into());
                }
            }
            3 => self.fuzz_instantiate(),
            4 => {
                if null_component {
                    unsafe { (self.api.free_instance)(null_mut()) };
                    self.count(f, None);
                } else {
                    let s = self.slots.swap_remove(i);
                    self.report.log_messages += s.log.total();
                    if s.log.bad_format() > 0 {
                        self.finding(
                            "logger format",
                            format!("{} messages with a format other than \"%s\"", s.log.bad_format()),
                        );
                    }
                    unsafe { (self.api.free_instance)(s.c) };
                    self.count(f, None);
                }
            }
            _ => {
                let s = self.call_on(which, c, i, false);
                let _ = s;
            }
        }
    }

    /// fmi2Instantiate with random arguments.
    fn fuzz_instantiate(&mut self) {
        const F: &str = "fmi2Instantiate";
        if self.slots.len() >= MAX_INSTANCES {
            let j = self.rng.below(self.slots.len());
            let s = self.slots.swap_remove(j);
            self.report.log_messages += s.log.total();
            unsafe { (self.api.free_instance)(s.c) };
            self.count("fmi2FreeInstance", None);
        }
        let variant = self.rng.below(10);
        if variant >= 4 {
            self.instantiate_valid();
            return;
        }
        let log = LogSink::new();
        let cb = Box::new(callbacks(&log));
        let name = CString::new("stress-bad").unwrap();
        let bad_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let (n, ty, g, fns): (*const c_char, i32, *const c_char, *const fmi2CallbackFunctions) = match variant {
            0 => (null(), FMI2_CO_SIMULATION, self.guid.as_ptr(), &*cb),
            1 => (name.as_ptr(), *self.rng.pick(&[2, -1, 77]), self.guid.as_ptr(), &*cb),
            2 => (name.as_ptr(), FMI2_CO_SIMULATION, *self.rng.pick(&[bad_guid.as_ptr(), null(), c"".as_ptr()]), &*cb),
            _ => (name.as_ptr(), FMI2_CO_SIMULATION, self.guid.as_ptr(), null()),
        };
        let c = unsafe { (self.api.instantiate)(n, ty, g, c"".as_ptr(), fns, FMI2_FALSE, FMI2_FALSE) };
        self.count(F, None);
        if !c.is_null() {
            self.finding("fmi2Instantiate accepted bad arguments", format!("variant {variant}"));
            unsafe { (self.api.free_instance)(c) };
            self.count("fmi2FreeInstance", None);
        } else if variant != 3 && crate::harness::LOGGER_INSTALLED && log.by_status()[FMI2_ERROR as usize] == 0 {
            self.finding("fmi2Instantiate refused without an Error log line", format!("variant {variant}"));
        }
    }

    /// Calls function `which` on component `c` (slot `i`) with random arguments, checks the
    /// result and updates the shadow. With `null_only` the arguments do not matter (the caller
    /// checks for fmi2Error) and the shadow is not touched.
    fn call_on(&mut self, which: usize, c: fmi2Component, i: usize, null_only: bool) -> fmi2Status {
        let f: &'static str = FUNCTION_NAMES[which];
        let api = self.api;
        if null_only {
            let mut d = [0.0f64; 4];
            let mut n = [0i32; 4];
            let vr = [0u32; 1];
            let mut st: fmi2FMUstate = null_mut();
            let mut sz = 0usize;
            return unsafe {
                match which {
                    2 => (api.set_debug_logging)(c, FMI2_TRUE, 0, null()),
                    5 => (api.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                    6 => (api.enter_initialization_mode)(c),
                    7 => (api.exit_initialization_mode)(c),
                    8 => (api.terminate)(c),
                    9 => (api.reset)(c),
                    10 => (api.get_real)(c, vr.as_ptr(), 1, d.as_mut_ptr()),
                    11 => (api.get_integer)(c, vr.as_ptr(), 1, n.as_mut_ptr()),
                    12 => (api.get_boolean)(c, vr.as_ptr(), 1, n.as_mut_ptr()),
                    13 => (api.get_string)(c, vr.as_ptr(), 0, null_mut()),
                    14 => (api.set_real)(c, vr.as_ptr(), 1, d.as_ptr()),
                    15 => (api.set_integer)(c, vr.as_ptr(), 1, n.as_ptr()),
                    16 => (api.set_boolean)(c, vr.as_ptr(), 1, n.as_ptr()),
                    17 => (api.set_string)(c, vr.as_ptr(), 0, null()),
                    18 => (api.get_fmu_state)(c, &mut st),
                    19 => (api.set_fmu_state)(c, null_mut()),
                    20 => (api.free_fmu_state)(c, &mut st),
                    21 => (api.serialized_fmu_state_size)(c, null_mut(), &mut sz),
                    22 => (api.serialize_fmu_state)(c, null_mut(), null_mut(), 0),
                    23 => (api.de_serialize_fmu_state)(c, null(), 0, &mut st),
                    24 => (api.get_directional_derivative)(c, null(), 0, null(), 0, null(), null_mut()),
                    25 => (api.set_real_input_derivatives)(c, null(), 0, null(), null()),
                    26 => (api.get_real_output_derivatives)(c, null(), 0, null(), null_mut()),
                    27 => (api.do_step)(c, 0.0, 0.1, FMI2_FALSE),
                    28 => (api.cancel_step)(c),
                    29 => (api.get_status)(c, FMI2_DO_STEP_STATUS, &mut n[0]),
                    30 => (api.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, d.as_mut_ptr()),
                    31 => (api.get_integer_status)(c, FMI2_DO_STEP_STATUS, &mut n[0]),
                    32 => (api.get_boolean_status)(c, FMI2_TERMINATED, &mut n[0]),
                    33 => {
                        let mut s: fmi2String = null();
                        (api.get_string_status)(c, FMI2_PENDING_STATUS, &mut s)
                    }
                    _ => FMI2_ERROR,
                }
            };
        }
        let core = self.slots[i].core.clone();
        let ph = core.phase;
        let tainted = core.tainted;
        let (status, want, what): (fmi2Status, Expect, String) = match which {
            2 => {
                let on = self.rng.chance(0.5);
                let n = *self.rng.pick(&[0usize, 1, 2, 3]);
                let mut names: Vec<CString> = Vec::new();
                let mut unknown = false;
                for _ in 0..n {
                    if self.rng.chance(0.1) {
                        names.push(CString::new(*self.rng.pick(&["nope", "%s%s%n", "LOGALL", ""])).unwrap());
                        unknown = true;
                    } else {
                        names.push(CString::new(*self.rng.pick(CATEGORIES)).unwrap());
                    }
                }
                let ptrs: Vec<*const c_char> = names.iter().map(|s| s.as_ptr()).collect();
                let null_arr = n > 0 && self.rng.chance(0.05);
                let s = unsafe {
                    (api.set_debug_logging)(c, on as i32, n, if null_arr || n == 0 { null() } else { ptrs.as_ptr() })
                };
                let bad = null_arr || unknown;
                if s == FMI2_OK && !bad {
                    let sl = &mut self.slots[i];
                    if n == 0 {
                        sl.status_log_on = [true; 4];
                    } else {
                        for nm in &names {
                            if let Some(k) = CATEGORIES[..4].iter().position(|x| x.as_bytes() == nm.as_bytes()) {
                                sl.status_log_on[k] = on;
                            }
                        }
                    }
                }
                (s, err_if(bad), format!("on {on}, {names:?}, NULL array {null_arr}"))
            }
            5 => {
                let start = *self.rng.pick(&[0.0, 0.0, 1.5, -3.0, 1e6, 1e9, f64::NAN, f64::INFINITY]);
                let stop_def = self.rng.chance(0.3);
                let stop = *self.rng.pick(&[start + 10.0, start + 0.2, start - 1.0, f64::NAN, f64::INFINITY, start]);
                let tol_def = self.rng.chance(0.3);
                let tol = *self.rng.pick(&[1e-6, -1.0, f64::NAN]);
                let s = unsafe { (api.setup_experiment)(c, tol_def as i32, tol, start, stop_def as i32, stop) };
                let bad =
                    ph != Ph::Instantiated || !start.is_finite() || (stop_def && !(stop.is_finite() && stop >= start));
                if s == FMI2_OK && !bad {
                    let sc = &mut self.slots[i].core;
                    sc.start = start;
                    sc.t = start;
                    sc.stop = stop_def.then_some(stop);
                }
                (s, err_if(bad), format!("phase {ph:?}, start {start}, stop {stop_def} {stop}"))
            }
            6 => {
                let s = unsafe { (api.enter_initialization_mode)(c) };
                let bad = ph != Ph::Instantiated;
                if s == FMI2_OK && !bad {
                    let sc = &mut self.slots[i].core;
                    sc.phase = Ph::Init;
                    sc.t = sc.start;
                }
                (s, err_if(bad), format!("phase {ph:?}"))
            }
            7 => {
                let s = unsafe { (api.exit_initialization_mode)(c) };
                let bad = ph != Ph::Init || !params_valid(&core);
                if s == FMI2_OK && !bad {
                    let sc = &mut self.slots[i].core;
                    sc.phase = Ph::StepComplete;
                    sc.t = sc.start;
                }
                (s, err_if(bad), format!("phase {ph:?}, params valid {}", params_valid(&core)))
            }
            8 => {
                let s = unsafe { (api.terminate)(c) };
                let bad = ph != Ph::StepComplete;
                if s == FMI2_OK && !bad {
                    self.slots[i].core.phase = Ph::Terminated;
                }
                (s, err_if(bad), format!("phase {ph:?}"))
            }
            9 => {
                let s = unsafe { (api.reset)(c) };
                if s == FMI2_OK {
                    self.slots[i].core = default_core();
                }
                (s, Expect::Is(FMI2_OK), String::new())
            }
            10 | 11 => self.fuzz_get(which, c, i, &core),
            12 | 13 | 16 | 17 => {
                let n = *self.rng.pick(&[0usize, 0, 1, 2]);
                let vrs: Vec<u32> = (0..n)
                    .map(|_| {
                        let real = self.rng.chance(0.5);
                        self.pick_vr(real)
                    })
                    .collect();
                let null_ptr = n > 0 && self.rng.chance(0.1);
                let vp = if null_ptr { null() } else { vrs.as_ptr() };
                let mut ints = vec![0i32; n];
                let mut strs: Vec<fmi2String> = vec![null(); n];
                let cs = CString::new("%s%n").unwrap();
                let in_strs: Vec<fmi2String> = vec![cs.as_ptr(); n];
                let s = unsafe {
                    match which {
                        12 => (api.get_boolean)(c, vp, n, ints.as_mut_ptr()),
                        13 => (api.get_string)(c, vp, n, strs.as_mut_ptr()),
                        16 => (api.set_boolean)(c, vp, n, ints.as_ptr()),
                        _ => (api.set_string)(c, vp, n, in_strs.as_ptr()),
                    }
                };
                let setter = which >= 16;
                let want = if n > 0 {
                    Expect::Is(FMI2_ERROR)
                } else if setter {
                    err_if(ph == Ph::Terminated)
                } else if ph == Ph::Instantiated {
                    Expect::Either(FMI2_OK, FMI2_ERROR)
                } else {
                    Expect::Is(FMI2_OK)
                };
                (s, want, format!("phase {ph:?}, n {n}, vrs {vrs:?}, NULL vr {null_ptr}"))
            }
            14 => self.fuzz_set_real(c, i, &core),
            15 => self.fuzz_set_integer(c, i, &core),
            18 => {
                // new state, reuse of a state, or a NULL argument
                let u = self.rng.unit();
                if u < 0.05 {
                    let s = unsafe { (api.get_fmu_state)(c, null_mut()) };
                    (s, Expect::Is(FMI2_ERROR), "NULL FMUstate argument".into())
                } else if u < 0.4 && !self.states.is_empty() {
                    let k = self.rng.below(self.states.len());
                    let old = self.states[k].ptr;
                    let s = unsafe { (api.get_fmu_state)(c, &mut self.states[k].ptr) };
                    if self.states[k].ptr != old {
                        self.finding("fmi2GetFMUstate reallocated a reused state", String::new());
                        self.report.states_created += 1;
                    }
                    if s == FMI2_OK {
                        self.states[k].core = core.clone();
                    }
                    (s, Expect::Is(FMI2_OK), "reuse".into())
                } else {
                    let mut p: fmi2FMUstate = null_mut();
                    let s = unsafe { (api.get_fmu_state)(c, &mut p) };
                    if !p.is_null() {
                        self.report.states_created += 1;
                        self.push_state(p, core.clone());
                    }
                    (s, Expect::Is(FMI2_OK), "new".into())
                }
            }
            19 => {
                if self.states.is_empty() || self.rng.chance(0.05) {
                    let s = unsafe { (api.set_fmu_state)(c, null_mut()) };
                    (s, Expect::Is(FMI2_ERROR), "NULL state".into())
                } else {
                    let k = self.rng.below(self.states.len());
                    let s = unsafe { (api.set_fmu_state)(c, self.states[k].ptr) };
                    if s == FMI2_OK {
                        self.slots[i].core = self.states[k].core.clone();
                    }
                    (s, Expect::Is(FMI2_OK), format!("state saved in phase {:?}", self.states[k].core.phase))
                }
            }
            20 => {
                let u = self.rng.unit();
                if u < 0.05 {
                    let s = unsafe { (api.free_fmu_state)(c, null_mut()) };
                    (s, Expect::Is(FMI2_ERROR), "NULL argument".into())
                } else if u < 0.15 || self.states.is_empty() {
                    let mut p: fmi2FMUstate = null_mut();
                    let s = unsafe { (api.free_fmu_state)(c, &mut p) };
                    (s, Expect::Is(FMI2_OK), "pointer to NULL".into())
                } else {
                    let k = self.rng.below(self.states.len());
                    let mut st = self.states.swap_remove(k);
                    let s = unsafe { (api.free_fmu_state)(c, &mut st.ptr) };
                    if s == FMI2_OK {
                        self.report.states_freed += 1;
                        if !st.ptr.is_null() {
                            self.finding("fmi2FreeFMUstate did not set the state to NULL", String::new());
                        }
                    } else {
                        self.states.push(st); // still ours to free
                    }
                    (s, Expect::Is(FMI2_OK), "live state".into())
                }
            }
            21 => {
                let use_null = self.states.is_empty() || self.rng.chance(0.05);
                let null_size = self.rng.chance(0.05);
                let st = if use_null { null_mut() } else { self.states[self.rng.below(self.states.len())].ptr };
                let mut n = 0usize;
                let s = unsafe { (api.serialized_fmu_state_size)(c, st, if null_size { null_mut() } else { &mut n }) };
                if s == FMI2_OK && !(64..1 << 20).contains(&n) {
                    self.finding("fmi2SerializedFMUstateSize: implausible size", format!("{n}"));
                }
                (s, err_if(use_null || null_size), format!("NULL state {use_null}, NULL size {null_size}"))
            }
            22 => self.fuzz_serialize(c),
            23 => self.fuzz_deserialize(c),
            24 => self.fuzz_directional_derivative(c, &core),
            25 => {
                let vr = [crate::harness::vr("tau[1]")];
                let order = [1i32];
                let v = [1.0f64];
                let s = unsafe { (api.set_real_input_derivatives)(c, vr.as_ptr(), 1, order.as_ptr(), v.as_ptr()) };
                (s, Expect::Is(FMI2_ERROR), String::new())
            }
            26 => {
                let vr = [crate::harness::vr("X")];
                let order = [1i32];
                let mut v = [0.0f64];
                let s = unsafe { (api.get_real_output_derivatives)(c, vr.as_ptr(), 1, order.as_ptr(), v.as_mut_ptr()) };
                (s, Expect::Is(FMI2_ERROR), String::new())
            }
            27 => self.fuzz_do_step(c, i, &core),
            28 => {
                let s = unsafe { (api.cancel_step)(c) };
                (s, Expect::Is(FMI2_ERROR), String::new())
            }
            29..=33 => {
                let kind = *self.rng.pick(&[
                    FMI2_DO_STEP_STATUS,
                    FMI2_PENDING_STATUS,
                    FMI2_LAST_SUCCESSFUL_TIME,
                    FMI2_TERMINATED,
                    9,
                    -1,
                ]);
                let null_v = self.rng.chance(0.05);
                let mut sv = 0i32;
                let mut rv = f64::NAN;
                let mut strv: fmi2String = null();
                let s = unsafe {
                    match which {
                        29 => (api.get_status)(c, kind, if null_v { null_mut() } else { &mut sv }),
                        30 => (api.get_real_status)(c, kind, if null_v { null_mut() } else { &mut rv }),
                        31 => (api.get_integer_status)(c, kind, if null_v { null_mut() } else { &mut sv }),
                        32 => (api.get_boolean_status)(c, kind, if null_v { null_mut() } else { &mut sv }),
                        _ => (api.get_string_status)(c, kind, if null_v { null_mut() } else { &mut strv }),
                    }
                };
                let readable = matches!(ph, Ph::StepComplete | Ph::Terminated);
                let want = match which {
                    30 => err_if(null_v || !readable || kind != FMI2_LAST_SUCCESSFUL_TIME),
                    32 => err_if(null_v || !readable || kind != FMI2_TERMINATED),
                    _ => Expect::Is(FMI2_ERROR),
                };
                if s == FMI2_OK && !tainted {
                    if which == 30 && rv.to_bits() != core.t.to_bits() {
                        self.finding(
                            "fmi2GetRealStatus(fmi2LastSuccessfulTime) is not the FMU time",
                            format!("{rv} vs {}", core.t),
                        );
                    }
                    if which == 32 && sv != FMI2_FALSE {
                        self.finding("fmi2GetBooleanStatus(fmi2Terminated) is true", String::new());
                    }
                }
                (s, want, format!("phase {ph:?}, kind {kind}, NULL value {null_v}"))
            }
            _ => unreachable!("function {which}"),
        };
        self.count(f, Some(status));
        if self.trace {
            eprintln!("#{} slot {i} {f} -> {} [{what}]", self.report.calls, status_name(status));
        }
        let want = if tainted { Expect::NotFatal } else { want };
        let ok = self.expect(f, status, want, &what);
        if i < self.slots.len() && self.slots[i].c == c {
            self.check_log(i, f, status);
            if !ok {
                self.replace(i);
            }
        }
        status
    }

    fn push_state(&mut self, p: fmi2FMUstate, core: Core) {
        if self.states.len() >= MAX_STATES {
            // free the oldest through any instance
            let mut old = self.states.remove(0);
            let c = self.slots[0].c;
            let s = unsafe { (self.api.free_fmu_state)(c, &mut old.ptr) };
            self.count("fmi2FreeFMUstate", Some(s));
            if s == FMI2_OK {
                self.report.states_freed += 1;
            }
        }
        self.states.push(SavedState { ptr: p, core });
    }

    /// fmi2GetDirectionalDerivative of a Co-Simulation instance: unknowns must be outputs,
    /// knowns inputs; a valid call after initialization gives finite values.
    fn fuzz_directional_derivative(&mut self, c: fmi2Component, core: &Core) -> (fmi2Status, Expect, String) {
        let nu = self.rng.below(4);
        let nk = self.rng.below(4);
        let unknowns: Vec<u32> = (0..nu).map(|_| self.pick_vr(true)).collect();
        let knowns: Vec<u32> = (0..nk).map(|_| self.pick_vr(true)).collect();
        let seeds: Vec<f64> = (0..nk).map(|_| if self.rng.chance(0.05) { f64::NAN } else { self.rng.range(-2.0, 2.0) }).collect();
        let mut out = vec![f64::NAN; nu];
        let null_out = nu > 0 && self.rng.chance(0.03);
        let s = unsafe {
            (self.api.get_directional_derivative)(
                c,
                unknowns.as_ptr(),
                nu,
                knowns.as_ptr(),
                nk,
                seeds.as_ptr(),
                if null_out { std::ptr::null_mut() } else { out.as_mut_ptr() },
            )
        };
        let is = |v: u32, cause: Causality| v < self.n_vars && table()[v as usize].causality == cause && table()[v as usize].ty == Type::Real;
        let valid = unknowns.iter().all(|&v| is(v, Causality::Output))
            && knowns.iter().all(|&v| is(v, Causality::Input))
            && seeds.iter().all(|x| x.is_finite())
            && !null_out;
        let want = match core.phase {
            _ if !valid => Expect::Is(FMI2_ERROR),
            Ph::Instantiated => Expect::Is(FMI2_ERROR),
            // Singular states with lambda2 = 0 may have no finite derivative: then Error.
            _ if !core.tainted => Expect::Either(FMI2_OK, FMI2_ERROR),
            _ => Expect::NotFatal,
        };
        if s == FMI2_OK && out.iter().any(|x| !x.is_finite()) {
            self.finding("fmi2GetDirectionalDerivative: OK with a non-finite value", format!("{unknowns:?} / {knowns:?}"));
        }
        (s, want, format!("unknowns {unknowns:?}, knowns {knowns:?}"))
    }

    fn fuzz_get(&mut self, which: usize, c: fmi2Component, _i: usize, core: &Core) -> (fmi2Status, Expect, String) {
        let real = which == 10;
        let n = self.n_values();
        let vrs: Vec<u32> = (0..n).map(|_| self.pick_vr(real)).collect();
        let null_vr = n > 0 && self.rng.chance(0.03);
        let null_val = n > 0 && self.rng.chance(0.03);
        let mut dv = vec![f64::NAN; n];
        let mut iv = vec![i32::MIN; n];
        let vp = if null_vr { null() } else { vrs.as_ptr() };
        let s = unsafe {
            if real {
                (self.api.get_real)(c, vp, n, if null_val { null_mut() } else { dv.as_mut_ptr() })
            } else {
                (self.api.get_integer)(c, vp, n, if null_val { null_mut() } else { iv.as_mut_ptr() })
            }
        };
        let want_ty = if real { Type::Real } else { Type::Integer };
        let all_known = vrs.iter().all(|&v| v < self.n_vars && table()[v as usize].ty == want_ty);
        let want = if null_vr || null_val || !all_known {
            Expect::Is(FMI2_ERROR)
        } else if core.phase == Ph::Instantiated {
            Expect::Either(FMI2_OK, FMI2_ERROR)
        } else {
            Expect::Is(FMI2_OK)
        };
        if s == FMI2_OK && !core.tainted {
            for (k, &v) in vrs.iter().enumerate() {
                let var = &table()[v as usize];
                if real {
                    if matches!(var.causality, Causality::Parameter | Causality::Input)
                        && dv[k].to_bits() != core.reals[v as usize].to_bits()
                    {
                        self.finding(
                            "fmi2GetReal: value read back differs from the value set",
                            format!(
                                "{} = {} (set {}), phase {:?}",
                                var.name, dv[k], core.reals[v as usize], core.phase
                            ),
                        );
                    }
                    if matches!(core.phase, Ph::StepComplete | Ph::Terminated) && !dv[k].is_finite() {
                        self.finding(
                            "fmi2GetReal: non-finite value with status OK",
                            format!("{} = {}", var.name, dv[k]),
                        );
                    }
                } else if iv[k] != core.ints[v as usize] {
                    self.finding(
                        "fmi2GetInteger: value read back differs from the value set",
                        format!("{} = {} (set {})", var.name, iv[k], core.ints[v as usize]),
                    );
                }
            }
        }
        (s, want, format!("phase {:?}, vrs {vrs:?}, NULL vr {null_vr}, NULL value {null_val}", core.phase))
    }

    fn fuzz_set_real(&mut self, c: fmi2Component, i: usize, core: &Core) -> (fmi2Status, Expect, String) {
        let n = self.n_values();
        let hostile = self.rng.chance(0.3);
        let mut vrs = Vec::with_capacity(n);
        // mostly inputs once stepping, parameters before
        for _ in 0..n {
            let v = if self.rng.chance(0.6) {
                let want = if core.phase == Ph::StepComplete && self.rng.chance(0.8) {
                    Causality::Input
                } else {
                    Causality::Parameter
                };
                let cands: Vec<u32> =
                    table().iter().filter(|v| v.ty == Type::Real && v.causality == want).map(|v| v.vr).collect();
                *self.rng.pick(&cands)
            } else {
                self.pick_vr(true)
            };
            vrs.push(v);
        }
        let vals: Vec<f64> =
            vrs.iter().map(|&v| if v < self.n_vars { self.value_for(v, hostile) } else { 1.0 }).collect();
        let null_vr = n > 0 && self.rng.chance(0.03);
        let null_val = n > 0 && self.rng.chance(0.03);
        let s = unsafe {
            (self.api.set_real)(
                c,
                if null_vr { null() } else { vrs.as_ptr() },
                n,
                if null_val { null() } else { vals.as_ptr() },
            )
        };
        let ph = core.phase;
        let mut bad = null_vr || null_val || ph == Ph::Terminated;
        let mut params = false;
        for (&v, &x) in vrs.iter().zip(&vals) {
            if v >= self.n_vars {
                bad = true;
                continue;
            }
            let var = &table()[v as usize];
            let settable = var.ty == Type::Real
                && match var.causality {
                    Causality::Parameter => matches!(ph, Ph::Instantiated | Ph::Init),
                    Causality::Input => ph != Ph::Terminated,
                    _ => false,
                };
            if !settable || !x.is_finite() {
                bad = true;
            }
            params |= var.causality == Causality::Parameter;
        }
        if s == FMI2_OK && !bad {
            let sc = &mut self.slots[i].core;
            for (&v, &x) in vrs.iter().zip(&vals) {
                sc.reals[v as usize] = x;
            }
            if params {
                sc.t = sc.start;
            }
        }
        let desc: Vec<String> = vrs
            .iter()
            .zip(&vals)
            .map(|(&v, x)| format!("{}={x}", if v < self.n_vars { name_of(v).to_string() } else { format!("vr {v}") }))
            .collect();
        (s, err_if(bad), format!("phase {ph:?}, [{}], NULL vr {null_vr}, NULL value {null_val}", desc.join(", ")))
    }

    fn fuzz_set_integer(&mut self, c: fmi2Component, i: usize, core: &Core) -> (fmi2Status, Expect, String) {
        let n = *self.rng.pick(&[0usize, 0, 1, 1, 2]);
        let vrs: Vec<u32> = (0..n).map(|_| self.pick_vr(false)).collect();
        let vals: Vec<i32> = vrs
            .iter()
            .map(|&v| {
                if v < self.n_vars && table()[v as usize].name == "mode" {
                    *self.rng.pick(&[0, 1, 1, 2, -1, i32::MAX])
                } else {
                    *self.rng.pick(&[100_000, 20, 3, 1, 0, -5])
                }
            })
            .collect();
        let null_vr = n > 0 && self.rng.chance(0.03);
        let s = unsafe { (self.api.set_integer)(c, if null_vr { null() } else { vrs.as_ptr() }, n, vals.as_ptr()) };
        let ph = core.phase;
        let mut bad = null_vr || ph == Ph::Terminated;
        for (&v, &x) in vrs.iter().zip(&vals) {
            if v >= self.n_vars || table()[v as usize].ty != Type::Integer || !matches!(ph, Ph::Instantiated | Ph::Init)
            {
                bad = true;
                continue;
            }
            let ok = if table()[v as usize].name == "mode" { x == 0 || x == 1 } else { x >= 1 };
            bad |= !ok;
        }
        if s == FMI2_OK && !bad {
            let sc = &mut self.slots[i].core;
            for (&v, &x) in vrs.iter().zip(&vals) {
                sc.ints[v as usize] = x;
            }
            if n > 0 {
                sc.t = sc.start;
            }
        }
        (s, err_if(bad), format!("phase {ph:?}, vrs {vrs:?} = {vals:?}, NULL vr {null_vr}"))
    }

    fn fuzz_serialize(&mut self, c: fmi2Component) -> (fmi2Status, Expect, String) {
        if self.states.is_empty() || self.rng.chance(0.05) {
            let mut buf = vec![0u8; 4096];
            let s =
                unsafe { (self.api.serialize_fmu_state)(c, null_mut(), buf.as_mut_ptr() as *mut fmi2Byte, buf.len()) };
            return (s, Expect::Is(FMI2_ERROR), "NULL state".into());
        }
        let k = self.rng.below(self.states.len());
        let st = self.states[k].ptr;
        let mut n = 0usize;
        let s0 = unsafe { (self.api.serialized_fmu_state_size)(c, st, &mut n) };
        self.count("fmi2SerializedFMUstateSize", Some(s0));
        if s0 != FMI2_OK {
            self.finding("fmi2SerializedFMUstateSize of a live state failed", format!("{s0}"));
            return (FMI2_ERROR, Expect::Is(FMI2_ERROR), String::new());
        }
        let variant = self.rng.below(10);
        let (size, null_buf) = match variant {
            0 => (n - 1, false),
            1 => (self.rng.below(n), false),
            2 => (n, true),
            3 => (n + 100, false),
            _ => (n, false),
        };
        let mut buf = vec![0xAAu8; n + 100];
        let s = unsafe {
            (self.api.serialize_fmu_state)(
                c,
                st,
                if null_buf { null_mut() } else { buf.as_mut_ptr() as *mut fmi2Byte },
                size,
            )
        };
        let bad = size < n || null_buf;
        if s == FMI2_OK && !bad {
            if buf[n..].iter().any(|&b| b != 0xAA) {
                self.finding("fmi2SerializeFMUstate wrote past the serialized size", String::new());
            }
            buf.truncate(n);
            if self.bytes.len() >= MAX_BYTES {
                self.bytes.remove(0);
            }
            self.bytes.push((buf, self.states[k].core.clone()));
        }
        (s, err_if(bad), format!("size {size} of {n}, NULL buffer {null_buf}"))
    }

    fn fuzz_deserialize(&mut self, c: fmi2Component) -> (fmi2Status, Expect, String) {
        let null_arg = self.rng.chance(0.03);
        let (bytes, core, kind): (Vec<u8>, Option<Core>, &str) = if self.bytes.is_empty() || self.rng.chance(0.1) {
            let n = *self.rng.pick(&[0usize, 8, 24, 100, 700]);
            let mut b: Vec<u8> = (0..n).map(|_| self.rng.next_u64() as u8).collect();
            if n >= 8 && self.rng.chance(0.5) {
                b[..8].copy_from_slice(b"C3PFMUST");
            }
            (b, None, "garbage")
        } else {
            let (b, core) = self.bytes[self.rng.below(self.bytes.len())].clone();
            let len = b.len();
            match self.rng.below(8) {
                0 => (b[..self.rng.below(len)].to_vec(), None, "truncated"),
                1 => {
                    let mut x = b.clone();
                    x.push(0);
                    (x, None, "extended")
                }
                2 => {
                    let mut x = b.clone();
                    let p = self.rng.below(len);
                    x[p] ^= 1 << self.rng.below(8);
                    (x, None, "bit flip")
                }
                3 => {
                    // crafted: a changed byte in the payload with a valid checksum
                    let mut x = b.clone();
                    let p = 60 + self.rng.below(len - 64);
                    x[p] ^= (1 + self.rng.below(255)) as u8;
                    let crc = crc32(&x[..len - 4]);
                    x[len - 4..].copy_from_slice(&crc.to_le_bytes());
                    (x, None, "crafted")
                }
                _ => (b, Some(core), "valid"),
            }
        };
        let reuse = !self.states.is_empty() && self.rng.chance(0.3);
        let mut fresh: fmi2FMUstate = null_mut();
        let k = if reuse { self.rng.below(self.states.len()) } else { 0 };
        let slot: *mut fmi2FMUstate = if null_arg {
            null_mut()
        } else if reuse {
            &mut self.states[k].ptr
        } else {
            &mut fresh
        };
        let null_bytes = !bytes.is_empty() && self.rng.chance(0.03);
        let s = unsafe {
            (self.api.de_serialize_fmu_state)(
                c,
                if null_bytes { null() } else { bytes.as_ptr() as *const fmi2Byte },
                bytes.len(),
                slot,
            )
        };
        if s == FMI2_OK {
            let tainted_core = Core { tainted: true, ..default_core() };
            let new_core = match (&core, kind) {
                (Some(cc), _) => cc.clone(),
                _ => tainted_core,
            };
            if kind == "crafted" {
                self.report.crafted_states_accepted += 1;
            }
            if reuse && !null_arg {
                self.states[k].core = new_core;
            } else if !fresh.is_null() {
                self.report.states_created += 1;
                self.push_state(fresh, new_core);
            }
        }
        let want = if null_arg || null_bytes {
            Expect::Is(FMI2_ERROR)
        } else {
            match kind {
                "valid" => Expect::Is(FMI2_OK),
                "crafted" => Expect::Either(FMI2_OK, FMI2_ERROR),
                _ => Expect::Is(FMI2_ERROR),
            }
        };
        (s, want, format!("{kind}, {} bytes, reuse {reuse}, NULL arg {null_arg}, NULL bytes {null_bytes}", bytes.len()))
    }

    fn fuzz_do_step(&mut self, c: fmi2Component, i: usize, core: &Core) -> (fmi2Status, Expect, String) {
        let t = core.t;
        let tol = 1e-9 * t.abs().max(1.0);
        let u = self.rng.unit();
        let (tc, tc_ok) = if u < 0.82 {
            (t, true)
        } else if u < 0.87 {
            (t + *self.rng.pick(&[0.3, -0.3, 0.5, -0.5]) * tol, true)
        } else {
            (
                *self.rng.pick(&[
                    t + 10.0 * tol,
                    t - 10.0 * tol,
                    t - 1.0 - 100.0 * tol,
                    t + 0.5 + 100.0 * tol,
                    f64::NAN,
                    f64::INFINITY,
                    -f64::INFINITY,
                ]),
                false,
            )
        };
        let h = if self.rng.chance(0.85) {
            *self.rng.pick(&[1e-3, 1e-3, 1e-2, 1e-2, 0.02, 0.05, 0.1, 0.3])
        } else {
            *self.rng.pick(&[1e-9, 1e-300, 1e-20, 0.0, -0.0, -0.01, f64::NAN, f64::INFINITY, -f64::INFINITY, 5e-324])
        };
        let s = unsafe { (self.api.do_step)(c, tc, h, self.rng.chance(0.5) as i32) };
        let bad = core.phase != Ph::StepComplete || !(h > 0.0 && h.is_finite()) || !tc_ok || t + h == t;
        // FMI 2.0: past a defined stopTime (beyond the FMU's rounding tolerance) it is fmi2Error
        let past_stop = core.stop.is_some_and(|stop| t + h > stop + 1e-9 * stop.abs().max(1.0));
        let want = if bad {
            Expect::Is(FMI2_ERROR)
        } else if past_stop {
            if s == FMI2_OK || s == FMI2_DISCARD {
                self.report.steps_past_stop_time_accepted += 1;
            }
            Expect::Is(FMI2_ERROR)
        } else {
            Expect::Step
        };
        let what = format!("phase {:?}, t {t}, tc {tc}, h {h}, mode {}", core.phase, mode_of(core));
        if core.tainted || bad {
            return (s, want, what);
        }
        if s == FMI2_OK || s == FMI2_DISCARD {
            // the checking calls
            let (sl, lst) = {
                let mut v = f64::NAN;
                let sl = unsafe { (self.api.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut v) };
                (sl, v)
            };
            self.count("fmi2GetRealStatus", Some(sl));
            let new_t = if s == FMI2_OK {
                self.report.steps_ok += 1;
                if lst.to_bits() != (t + h).to_bits() {
                    self.finding(
                        "fmi2DoStep OK: time did not advance exactly to t + h",
                        format!("{what}: lastSuccessfulTime {lst}"),
                    );
                }
                t + h
            } else {
                self.report.steps_discard += 1;
                if !(lst >= t && lst < t + h) {
                    self.finding("fmi2DoStep Discard: lastSuccessfulTime outside [t, t + h)", format!("{what}: {lst}"));
                }
                lst
            };
            if new_t.is_finite() {
                self.report.simulated_time += new_t - t;
            }
            self.slots[i].core.t = new_t;
            let snap = snapshot_of(&self.api, c);
            self.count("fmi2GetReal", Some(if snap.is_ok() { FMI2_OK } else { FMI2_ERROR }));
            match snap {
                Err(e) => self.finding("fmi2GetReal of the outputs failed after a step", format!("{what}: {e}")),
                Ok(sn) => {
                    if let Some((k, x)) = sn.all.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                        self.finding(
                            &format!("non-finite output after doStep {}", status_name(s)),
                            format!("{what}: {} = {x}", crate::check::output_names()[k]),
                        );
                    } else if s == FMI2_OK {
                        let r = residuals(&phys(core), &sn);
                        self.report.max_residual = self.report.max_residual.max(r.max_rel());
                        if r.max_rel() > 1e-9 {
                            self.finding("inconsistent outputs after an OK doStep", format!("{what}: {r:?}"));
                        }
                    }
                }
            }
        }
        (s, want, what)
    }
}

/// Runs `calls` random calls with `seed` through `api` and returns the report.
pub fn fuzz(api: Api, seed: u64, calls: u64, progress: impl FnMut(&Report)) -> Report {
    let mut fz = Fuzzer::new(api, seed);
    fz.run(calls, progress);
    fz.report.clone()
}
