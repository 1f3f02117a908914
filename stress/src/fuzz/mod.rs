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
//!
//! Files: `calls.rs` holds the table of the functions driven (name, weight, how a call is made),
//! `fmi3.rs` drives the FMI 3.0 table against it (differentially, same library) and the calls on an instance, `shadow.rs` the
//! model of the instance state, `values.rs`, `states.rs` and `step.rs` the calls that need most
//! arguments, `report.rs` what a run found.

mod calls;
pub mod fmi3;
mod report;
mod shadow;
mod states;
mod step;
mod values;

pub use report::{Finding, Report};
pub use shadow::MAX_INSTANCES;

use crate::harness::{callbacks, guid, status_name, LogSink, Message};
use c3p_fmu::fmi2::types::*;
use c3p_fmu::variables::{table, Causality, Type};
use c3p_loader::fmi2::Api;
use c3p_testkit::Rng;
use calls::{Drive, Row, FMI2};
use shadow::{default_core, params_valid, Core, Expect, Ph, SavedState, Slot, MAX_STATES};
use std::ffi::CString;
use std::ptr::{null, null_mut};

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
        self.report.finding(kind, detail);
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
        let weight = |r: &Row| if in_step { r.weight_stepping } else { r.weight };
        let total: u32 = FMI2.iter().map(weight).sum();
        let mut k = self.rng.below(total as usize) as u32;
        let mut row = &FMI2[0];
        for r in FMI2 {
            if k < weight(r) {
                row = r;
                break;
            }
            k -= weight(r);
        }
        let null_component = self.rng.chance(0.02);
        let c = if null_component { null_mut() } else { self.slots[i].c };
        match row.drive {
            Drive::Global(run) => run(self, i, null_component),
            Drive::OnInstance { null } if null_component => {
                let s = null(&self.api, c);
                self.count(row.name, Some(s));
                self.expect(row.name, s, Expect::Is(FMI2_ERROR), "NULL component");
            }
            Drive::OnInstance { .. } => {
                self.call_on(row.name, c, i);
            }
        }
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
}

/// Runs `calls` random calls with `seed` through `api` and returns the report.
pub fn fuzz(api: Api, seed: u64, calls: u64, progress: impl FnMut(&Report)) -> Report {
    let mut fz = Fuzzer::new(api, seed);
    fz.run(calls, progress);
    fz.report.clone()
}
