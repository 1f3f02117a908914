//! The FMI 2.0 functions the driver calls, as a table ([`FMI2`]: C name, how often it is drawn,
//! how it is called), and the calls with random arguments on an instance ([`Fuzzer::call_on`],
//! by name), each checked against the shadow.

use super::shadow::{allowed, default_core, err_if, params_valid, Expect, Ph, CATEGORIES, MAX_INSTANCES};
use super::Fuzzer;
use crate::harness::{callbacks, status_name, LogSink};
use c3p_fmu::fmi::func::Func;
use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::ptr::{null, null_mut};

/// How the driver calls a function.
#[derive(Clone, Copy)]
pub(super) enum Drive {
    /// Needs no live instance, or makes or frees one: `run(fuzzer, slot, NULL component drawn)`.
    Global(fn(&mut Fuzzer, usize, bool)),
    /// Called on an instance, with random arguments by [`Fuzzer::call_on`]; `null` calls it
    /// with a NULL component (which must be fmi2Error).
    OnInstance { null: fn(&Api, fmi2Component) -> fmi2Status },
}

/// One function the driver calls.
pub(super) struct Row {
    pub name: &'static str,
    /// Relative frequency of the draw before the instance steps, and once it steps.
    pub weight: u32,
    pub weight_stepping: u32,
    pub drive: Drive,
}

const fn on(name: &'static str, weight: u32, null: fn(&Api, fmi2Component) -> fmi2Status) -> Row {
    Row { name, weight, weight_stepping: weight, drive: Drive::OnInstance { null } }
}

const fn global(name: &'static str, weight: u32, run: fn(&mut Fuzzer, usize, bool)) -> Row {
    Row { name, weight, weight_stepping: weight, drive: Drive::Global(run) }
}

/// The 34 functions of FMI 2.0 Co-Simulation (in the order of `c3p_loader::fmi2::FUNCTION_NAMES`).
// SAFETY (every `null` entry): the FMU checks the component before anything else, so the other
// arguments are never read; the out-arguments point at temporaries that outlive the call.
#[rustfmt::skip]
pub(super) const FMI2: &[Row] = &[
    global("fmi2GetTypesPlatform", 1, |fz, _, _| fz.check_constant("fmi2GetTypesPlatform", "default")),
    global("fmi2GetVersion", 1, |fz, _, _| fz.check_constant("fmi2GetVersion", "2.0")),
    on("fmi2SetDebugLogging", 3, |api, c| unsafe { (api.set_debug_logging)(c, FMI2_TRUE, 0, null()) }),
    global("fmi2Instantiate", 3, |fz, _, _| fz.fuzz_instantiate()),
    global("fmi2FreeInstance", 1, |fz, i, null_component| fz.fuzz_free_instance(i, null_component)),
    on("fmi2SetupExperiment", 4, |api, c| unsafe { (api.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0) }),
    on("fmi2EnterInitializationMode", 5, |api, c| unsafe { (api.enter_initialization_mode)(c) }),
    on("fmi2ExitInitializationMode", 5, |api, c| unsafe { (api.exit_initialization_mode)(c) }),
    on("fmi2Terminate", 2, |api, c| unsafe { (api.terminate)(c) }),
    on("fmi2Reset", 2, |api, c| unsafe { (api.reset)(c) }),
    on("fmi2GetReal", 10, |api, c| unsafe { (api.get_real)(c, [0].as_ptr(), 1, [0.0; 4].as_mut_ptr()) }),
    on("fmi2GetInteger", 3, |api, c| unsafe { (api.get_integer)(c, [0].as_ptr(), 1, [0; 4].as_mut_ptr()) }),
    on("fmi2GetBoolean", 1, |api, c| unsafe { (api.get_boolean)(c, [0].as_ptr(), 1, [0; 4].as_mut_ptr()) }),
    on("fmi2GetString", 1, |api, c| unsafe { (api.get_string)(c, [0].as_ptr(), 0, null_mut()) }),
    on("fmi2SetReal", 10, |api, c| unsafe { (api.set_real)(c, [0].as_ptr(), 1, [0.0; 4].as_ptr()) }),
    on("fmi2SetInteger", 4, |api, c| unsafe { (api.set_integer)(c, [0].as_ptr(), 1, [0; 4].as_ptr()) }),
    on("fmi2SetBoolean", 1, |api, c| unsafe { (api.set_boolean)(c, [0].as_ptr(), 1, [0; 4].as_ptr()) }),
    on("fmi2SetString", 1, |api, c| unsafe { (api.set_string)(c, [0].as_ptr(), 0, null()) }),
    on("fmi2GetFMUstate", 4, |api, c| unsafe { (api.get_fmu_state)(c, &mut null_mut()) }),
    on("fmi2SetFMUstate", 4, |api, c| unsafe { (api.set_fmu_state)(c, null_mut()) }),
    on("fmi2FreeFMUstate", 3, |api, c| unsafe { (api.free_fmu_state)(c, &mut null_mut()) }),
    on("fmi2SerializedFMUstateSize", 2, |api, c| unsafe { (api.serialized_fmu_state_size)(c, null_mut(), &mut 0) }),
    on("fmi2SerializeFMUstate", 3, |api, c| unsafe { (api.serialize_fmu_state)(c, null_mut(), null_mut(), 0) }),
    on("fmi2DeSerializeFMUstate", 3, |api, c| unsafe { (api.de_serialize_fmu_state)(c, null(), 0, &mut null_mut()) }),
    on("fmi2GetDirectionalDerivative", 1, |api, c| unsafe {
        (api.get_directional_derivative)(c, null(), 0, null(), 0, null(), null_mut())
    }),
    on("fmi2SetRealInputDerivatives", 1, |api, c| unsafe { (api.set_real_input_derivatives)(c, null(), 0, null(), null()) }),
    on("fmi2GetRealOutputDerivatives", 1, |api, c| unsafe { (api.get_real_output_derivatives)(c, null(), 0, null(), null_mut()) }),
    Row { weight_stepping: 40, ..on("fmi2DoStep", 6, |api, c| unsafe { (api.do_step)(c, 0.0, 0.1, FMI2_FALSE) }) },
    on("fmi2CancelStep", 1, |api, c| unsafe { (api.cancel_step)(c) }),
    on("fmi2GetStatus", 1, |api, c| unsafe { (api.get_status)(c, FMI2_DO_STEP_STATUS, &mut 0) }),
    on("fmi2GetRealStatus", 3, |api, c| unsafe { (api.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut 0.0) }),
    on("fmi2GetIntegerStatus", 1, |api, c| unsafe { (api.get_integer_status)(c, FMI2_DO_STEP_STATUS, &mut 0) }),
    on("fmi2GetBooleanStatus", 2, |api, c| unsafe { (api.get_boolean_status)(c, FMI2_TERMINATED, &mut 0) }),
    on("fmi2GetStringStatus", 1, |api, c| unsafe { (api.get_string_status)(c, FMI2_PENDING_STATUS, &mut null()) }),
];

#[test]
fn the_table_is_the_34_functions_in_order() {
    let names: Vec<&str> = FMI2.iter().map(|r| r.name).collect();
    assert_eq!(names, c3p_loader::fmi2::FUNCTION_NAMES);
}

impl Fuzzer {
    /// fmi2GetTypesPlatform, fmi2GetVersion: constant strings.
    fn check_constant(&mut self, f: &'static str, want: &str) {
        let p = unsafe {
            if f == "fmi2GetVersion" {
                (self.api.get_version)()
            } else {
                (self.api.get_types_platform)()
            }
        };
        self.count(f, None);
        if p.is_null() || unsafe { CStr::from_ptr(p) }.to_bytes() != want.as_bytes() {
            self.finding(f, format!("not \"{want}\""));
        }
    }

    /// fmi2FreeInstance of slot `i` (or of NULL, which must be harmless).
    fn fuzz_free_instance(&mut self, i: usize, null_component: bool) {
        const F: &str = "fmi2FreeInstance";
        if null_component {
            unsafe { (self.api.free_instance)(null_mut()) };
            self.count(F, None);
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
            self.count(F, None);
        }
    }

    /// Calls the function named `f` on component `c` (slot `i`) with random arguments, checks the
    /// result and updates the shadow.
    pub(super) fn call_on(&mut self, f: &'static str, c: fmi2Component, i: usize) -> fmi2Status {
        let api = self.api;
        let core = self.slots[i].core.clone();
        let ph = core.phase;
        let tainted = core.tainted;
        let (status, want, what): (fmi2Status, Expect, String) = match f {
            "fmi2SetDebugLogging" => {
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
            "fmi2SetupExperiment" => {
                let start = *self.rng.pick(&[0.0, 0.0, 1.5, -3.0, 1e6, 1e9, f64::NAN, f64::INFINITY]);
                let stop_def = self.rng.chance(0.3);
                let stop = *self.rng.pick(&[start + 10.0, start + 0.2, start - 1.0, f64::NAN, f64::INFINITY, start]);
                let tol_def = self.rng.chance(0.3);
                let tol = *self.rng.pick(&[1e-6, -1.0, f64::NAN]);
                let s = unsafe { (api.setup_experiment)(c, tol_def as i32, tol, start, stop_def as i32, stop) };
                let bad = !allowed(Func::SetupExperiment, ph)
                    || !start.is_finite()
                    || (stop_def && !(stop.is_finite() && stop >= start));
                if s == FMI2_OK && !bad {
                    let sc = &mut self.slots[i].core;
                    sc.start = start;
                    sc.t = start;
                    sc.stop = stop_def.then_some(stop);
                }
                (s, err_if(bad), format!("phase {ph:?}, start {start}, stop {stop_def} {stop}"))
            }
            "fmi2EnterInitializationMode" => {
                let s = unsafe { (api.enter_initialization_mode)(c) };
                let bad = !allowed(Func::EnterInitializationMode, ph);
                if s == FMI2_OK && !bad {
                    let sc = &mut self.slots[i].core;
                    sc.phase = Ph::InitializationMode;
                    sc.t = sc.start;
                }
                (s, err_if(bad), format!("phase {ph:?}"))
            }
            "fmi2ExitInitializationMode" => {
                let s = unsafe { (api.exit_initialization_mode)(c) };
                let bad = !allowed(Func::ExitInitializationMode, ph) || !params_valid(&core);
                if s == FMI2_OK && !bad {
                    let sc = &mut self.slots[i].core;
                    sc.phase = Ph::StepComplete;
                    sc.t = sc.start;
                }
                (s, err_if(bad), format!("phase {ph:?}, params valid {}", params_valid(&core)))
            }
            "fmi2Terminate" => {
                let s = unsafe { (api.terminate)(c) };
                let bad = !allowed(Func::Terminate, ph);
                if s == FMI2_OK && !bad {
                    self.slots[i].core.phase = Ph::Terminated;
                }
                (s, err_if(bad), format!("phase {ph:?}"))
            }
            "fmi2Reset" => {
                let s = unsafe { (api.reset)(c) };
                if s == FMI2_OK {
                    self.slots[i].core = default_core();
                }
                (s, Expect::Is(FMI2_OK), String::new())
            }
            "fmi2GetReal" | "fmi2GetInteger" => self.fuzz_get(f == "fmi2GetReal", c, &core),
            "fmi2GetBoolean" | "fmi2GetString" | "fmi2SetBoolean" | "fmi2SetString" => {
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
                    match f {
                        "fmi2GetBoolean" => (api.get_boolean)(c, vp, n, ints.as_mut_ptr()),
                        "fmi2GetString" => (api.get_string)(c, vp, n, strs.as_mut_ptr()),
                        "fmi2SetBoolean" => (api.set_boolean)(c, vp, n, ints.as_ptr()),
                        _ => (api.set_string)(c, vp, n, in_strs.as_ptr()),
                    }
                };
                let setter = f.starts_with("fmi2Set");
                let want = if n > 0 {
                    Expect::Is(FMI2_ERROR)
                } else if setter {
                    err_if(!allowed(Func::SetBoolean, ph) || !allowed(Func::SetString, ph))
                } else if ph == Ph::Instantiated {
                    Expect::Either(FMI2_OK, FMI2_ERROR)
                } else {
                    Expect::Is(FMI2_OK)
                };
                (s, want, format!("phase {ph:?}, n {n}, vrs {vrs:?}, NULL vr {null_ptr}"))
            }
            "fmi2SetReal" => self.fuzz_set_real(c, i, &core),
            "fmi2SetInteger" => self.fuzz_set_integer(c, i, &core),
            "fmi2GetFMUstate" => {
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
            "fmi2SetFMUstate" => {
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
            "fmi2FreeFMUstate" => {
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
            "fmi2SerializedFMUstateSize" => {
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
            "fmi2SerializeFMUstate" => self.fuzz_serialize(c),
            "fmi2DeSerializeFMUstate" => self.fuzz_deserialize(c),
            "fmi2GetDirectionalDerivative" => self.fuzz_directional_derivative(c, &core),
            "fmi2SetRealInputDerivatives" => {
                let vr = [crate::harness::vr("tau[1]")];
                let order = [1i32];
                let v = [1.0f64];
                let s = unsafe { (api.set_real_input_derivatives)(c, vr.as_ptr(), 1, order.as_ptr(), v.as_ptr()) };
                (s, Expect::Is(FMI2_ERROR), String::new())
            }
            "fmi2GetRealOutputDerivatives" => {
                let vr = [crate::harness::vr("X")];
                let order = [1i32];
                let mut v = [0.0f64];
                let s = unsafe { (api.get_real_output_derivatives)(c, vr.as_ptr(), 1, order.as_ptr(), v.as_mut_ptr()) };
                (s, Expect::Is(FMI2_ERROR), String::new())
            }
            "fmi2DoStep" => self.fuzz_do_step(c, i, &core),
            "fmi2CancelStep" => {
                let s = unsafe { (api.cancel_step)(c) };
                (s, Expect::Is(FMI2_ERROR), String::new())
            }
            "fmi2GetStatus"
            | "fmi2GetRealStatus"
            | "fmi2GetIntegerStatus"
            | "fmi2GetBooleanStatus"
            | "fmi2GetStringStatus" => {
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
                    match f {
                        "fmi2GetStatus" => (api.get_status)(c, kind, if null_v { null_mut() } else { &mut sv }),
                        "fmi2GetRealStatus" => {
                            (api.get_real_status)(c, kind, if null_v { null_mut() } else { &mut rv })
                        }
                        "fmi2GetIntegerStatus" => {
                            (api.get_integer_status)(c, kind, if null_v { null_mut() } else { &mut sv })
                        }
                        "fmi2GetBooleanStatus" => {
                            (api.get_boolean_status)(c, kind, if null_v { null_mut() } else { &mut sv })
                        }
                        _ => (api.get_string_status)(c, kind, if null_v { null_mut() } else { &mut strv }),
                    }
                };
                let readable = matches!(ph, Ph::StepComplete | Ph::Terminated);
                let want = match f {
                    "fmi2GetRealStatus" => err_if(null_v || !readable || kind != FMI2_LAST_SUCCESSFUL_TIME),
                    "fmi2GetBooleanStatus" => err_if(null_v || !readable || kind != FMI2_TERMINATED),
                    _ => Expect::Is(FMI2_ERROR),
                };
                if s == FMI2_OK && !tainted {
                    if f == "fmi2GetRealStatus" && rv.to_bits() != core.t.to_bits() {
                        self.finding(
                            "fmi2GetRealStatus(fmi2LastSuccessfulTime) is not the FMU time",
                            format!("{rv} vs {}", core.t),
                        );
                    }
                    if f == "fmi2GetBooleanStatus" && sv != FMI2_FALSE {
                        self.finding("fmi2GetBooleanStatus(fmi2Terminated) is true", String::new());
                    }
                }
                (s, want, format!("phase {ph:?}, kind {kind}, NULL value {null_v}"))
            }
            _ => unreachable!("{f} is not driven on an instance"),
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

    /// fmi2Instantiate with random arguments.
    pub(super) fn fuzz_instantiate(&mut self) {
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
}
