//! The FMI 3.0 table driven against the FMI 2.0 one (issue 15 item 4): every random operation
//! is made twice on the same library, through fmi2 calls on an FMI 2.0 instance (whose
//! behaviour the shadow model of the FMI 2.0 fuzzer checks) and through the translated fmi3
//! calls on an FMI 3.0 instance (arrays whole, platform vectors by component, `nValues` = the
//! elements addressed). The two must answer the same status and the same values bit for bit;
//! every fmi3Error must come with an Error log line naming an fmi3 function (never an fmi2
//! one). The FMI 3.0-only calls (`REFUSED`: configuration mode, event mode in Co-Simulation,
//! types the FMU has no variables of, clocks, a wrong `nValues`) must be fmi3Error and change
//! nothing: every value reads back as before.

use super::report::Report;
use crate::harness::{callbacks, guid, status_name, LogSink};
use c3p_fmu::fmi2::types::*;
use c3p_fmu::fmi3::types::*;
use c3p_fmu::variables::fmi3::{build as build3, Table3};
use c3p_fmu::variables::{table, Causality, Type};
use c3p_loader::fmi2::Api;
use c3p_loader::fmi3::Api3;
use c3p_testkit::Rng;
use std::ffi::CString;
use std::ptr::{null, null_mut};

mod refused;

use refused::{log_message, Log3, REFUSED};

/// One FMI 2.0 instance and its FMI 3.0 twin.
struct Pair {
    c2: fmi2Component,
    c3: fmi3Instance,
    log2: Box<LogSink>,
    log3: Box<Log3>,
    me: bool,
}

pub struct Differential {
    api2: Api,
    api3: Api3,
    rng: Rng,
    t3: Table3,
    pair: Option<Pair>,
    /// FMU states saved on both sides, in pairs.
    states: Vec<(fmi2FMUstate, fmi3FMUState)>,
    pub report: Report,
    guid: CString,
    token: CString,
}

/// Values a random set draws from: valid, boundary and hostile.
const VALUES: [f64; 12] = [0.0, 0.5, -0.3, 1.0, 2.0, 0.04, 25.0, 1e-12, 1e300, -1e300, f64::NAN, f64::INFINITY];

impl Differential {
    pub fn new(api2: Api, api3: Api3, seed: u64) -> Differential {
        Differential {
            api2,
            api3,
            rng: Rng::new(seed),
            t3: build3(),
            pair: None,
            states: Vec::new(),
            report: Report { seed, origin: format!("{} (fmi2 and fmi3)", api3.origin), ..Report::default() },
            guid: guid(),
            token: CString::new(c3p_fmu::description::fmi3::instantiation_token()).unwrap(),
        }
    }

    fn finding(&mut self, kind: &str, detail: String) {
        self.report.finding(kind, detail);
    }

    /// Counts one call on both sides and checks that they agree (and that an fmi3Error was
    /// logged under an fmi3 name).
    fn both(&mut self, what: &'static str, s2: fmi2Status, s3: fmi3Status) {
        self.report.calls += 1;
        *self.report.per_function.entry(what).or_default() += 1;
        *self.report.statuses.entry((what, status_name(s3))).or_default() += 1;
        if s2 != s3 {
            self.finding(
                "fmi2 and fmi3 disagree",
                format!("{what}: fmi2 {} but fmi3 {}", status_name(s2), status_name(s3)),
            );
        }
        if s3 == FMI2_FATAL {
            self.finding("fatal", format!("{what} returned fmi3Fatal"));
        }
        self.check_log(what, s3);
    }

    fn check_log(&mut self, what: &'static str, s3: fmi3Status) {
        let Some(p) = &self.pair else { return };
        let _ = p.log2.take();
        let msgs = std::mem::take(&mut *p.log3.0.lock().unwrap());
        if let Some((_, _, m)) = msgs.iter().find(|(_, _, m)| m.contains("fmi2")) {
            self.finding("fmi2 name in an fmi3 message", format!("{what}: {m}"));
        }
        if s3 == FMI2_ERROR
            && !msgs.iter().any(|(s, c, m)| *s == FMI2_ERROR && c == "logStatusError" && m.starts_with("fmi3"))
        {
            self.finding("fmi3Error without a log line naming the function", format!("{what}: {msgs:?}"));
        }
    }

    /// Runs `n` random operations, then frees everything.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.one();
        }
        self.free_pair();
    }

    fn one(&mut self) {
        if self.pair.is_none() {
            self.instantiate();
            return;
        }
        match self.rng.below(100) {
            0 => self.free_pair(),
            1..=2 => self.step_or_derivatives(),
            3..=7 => self.enter_initialization(),
            8..=12 => self.lifecycle(),
            13..=32 => self.set_real(),
            33..=36 => self.set_integer(),
            37..=56 => self.step_or_derivatives(),
            57..=66 => self.compare_all_values("values"),
            67..=74 => self.fmu_states(),
            75..=82 => self.directional_derivative(),
            _ => self.refused(),
        }
    }

    fn instantiate(&mut self) {
        // Model Exchange pairs need fmi2GetDerivatives, which is not in the 34 of the FMI 2.0
        // table: only with the linked rlib
        let me = self.api2.origin == "linked rlib" && self.rng.chance(0.3);
        let log2 = LogSink::new();
        let log3 = Box::<Log3>::default();
        let cb = callbacks(&log2);
        let name = c"differential";
        let env = &*log3 as *const Log3 as fmi3InstanceEnvironment;
        // SAFETY: valid strings and callbacks; the sinks live in the pair, freed after the
        // instances.
        let (c2, c3) = unsafe {
            let ty = if me { FMI2_MODEL_EXCHANGE } else { FMI2_CO_SIMULATION };
            let c2 =
                (self.api2.instantiate)(name.as_ptr(), ty, self.guid.as_ptr(), null(), &cb, FMI2_FALSE, FMI2_FALSE);
            let c3 = if me {
                (self.api3.instantiate_model_exchange)(
                    name.as_ptr(),
                    self.token.as_ptr(),
                    null(),
                    false,
                    false,
                    env,
                    Some(log_message),
                )
            } else {
                (self.api3.instantiate_co_simulation)(
                    name.as_ptr(),
                    self.token.as_ptr(),
                    null(),
                    false,
                    false,
                    false,
                    false,
                    null(),
                    0,
                    env,
                    Some(log_message),
                    None,
                )
            };
            (c2, c3)
        };
        self.report.calls += 1;
        self.report.instances += 1;
        if c2.is_null() || c3.is_null() {
            self.finding("instantiation refused", format!("fmi2 {c2:?}, fmi3 {c3:?}"));
            return;
        }
        self.pair = Some(Pair { c2, c3, log2, log3, me });
    }

    fn free_pair(&mut self) {
        if let Some(p) = self.pair.take() {
            for (mut s2, mut s3) in std::mem::take(&mut self.states) {
                // SAFETY: states of these instances, freed once.
                unsafe {
                    (self.api2.free_fmu_state)(p.c2, &mut s2);
                    (self.api3.free_fmu_state)(p.c3, &mut s3);
                }
            }
            // SAFETY: live instances, freed once.
            unsafe {
                (self.api2.free_instance)(p.c2);
                (self.api3.free_instance)(p.c3);
            }
        }
    }

    fn handles(&self) -> (fmi2Component, fmi3Instance) {
        let p = self.pair.as_ref().expect("a pair");
        (p.c2, p.c3)
    }

    fn enter_initialization(&mut self) {
        let (c2, c3) = self.handles();
        let start = *self.rng.pick(&[0.0, 0.0, 0.0, 1.5, -2.0, f64::NAN]);
        let stop = self.rng.chance(0.3).then(|| start + *self.rng.pick(&[0.2, 1.0, -1.0]));
        // SAFETY: live instances.
        let (s2, s3) = unsafe {
            let mut s2 =
                (self.api2.setup_experiment)(c2, FMI2_FALSE, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0));
            if s2 == FMI2_OK {
                s2 = (self.api2.enter_initialization_mode)(c2);
            }
            let s3 = (self.api3.enter_initialization_mode)(c3, false, 0.0, start, stop.is_some(), stop.unwrap_or(0.0));
            (s2, s3)
        };
        self.both("enter initialization", s2, s3);
    }

    fn lifecycle(&mut self) {
        let (c2, c3) = self.handles();
        // SAFETY: live instances.
        let (what, s2, s3) = unsafe {
            match self.rng.below(8) {
                0..=5 => (
                    "exit initialization",
                    (self.api2.exit_initialization_mode)(c2),
                    (self.api3.exit_initialization_mode)(c3),
                ),
                6 => ("terminate", (self.api2.terminate)(c2), (self.api3.terminate)(c3)),
                _ => ("reset", (self.api2.reset)(c2), (self.api3.reset)(c3)),
            }
        };
        self.both(what, s2, s3);
    }

    /// Random FMI 3.0 variables of type `ty` (by value reference), with their FMI 2.0 rows.
    fn draw_vars(&mut self, ty: Type, causalities: &[Causality]) -> (Vec<u32>, Vec<u32>) {
        let t = &self.t3;
        let pool: Vec<usize> = (0..t.vars.len())
            .filter(|&k| {
                let e = t.vars[k].first(t);
                e.ty == ty && causalities.contains(&e.causality)
            })
            .collect();
        let n = 1 + self.rng.below(4);
        let mut vr3 = Vec::new();
        let mut vr2 = Vec::new();
        for _ in 0..n {
            let v = &self.t3.vars[*self.rng.pick(&pool)];
            vr3.push(v.vr);
            for e in v.elements(&self.t3) {
                vr2.push(fmi2_vr(e.field));
            }
        }
        (vr3, vr2)
    }

    fn set_real(&mut self) {
        let causalities = [Causality::Parameter, Causality::Input, Causality::Output];
        let (vr3, vr2) = self.draw_vars(Type::Real, &causalities);
        // mostly near the start value (parameters stay valid, inputs moderate), sometimes hostile
        let values: Vec<f64> = vr2
            .iter()
            .map(|&vr| {
                let row = &table()[vr as usize];
                let start = row.start.unwrap_or(0.0);
                let (lo, hi) = (row.min.unwrap_or(f64::MIN), row.max.unwrap_or(f64::MAX));
                if self.rng.chance(0.9) {
                    // inside the range (a parameter off by default, like the §10 friction, may
                    // not go negative; the torque limit's default is the largest double)
                    let off =
                        if start == 0.0 { 0.2 * self.rng.range(if lo < 0.0 { -1.0 } else { 0.0 }, 1.0) } else { 0.0 };
                    (start * (1.0 + 0.1 * self.rng.range(-1.0, 1.0)) + off).max(lo).min(hi)
                } else {
                    *self.rng.pick(&VALUES)
                }
            })
            .collect();
        let (c2, c3) = self.handles();
        // SAFETY: arrays of the lengths passed.
        let (s2, s3) = unsafe {
            (
                (self.api2.set_real)(c2, vr2.as_ptr(), vr2.len(), values.as_ptr()),
                (self.api3.set_float64)(c3, vr3.as_ptr(), vr3.len(), values.as_ptr(), values.len()),
            )
        };
        self.both("set Float64", s2, s3);
    }

    fn set_integer(&mut self) {
        let (vr3, vr2) = self.draw_vars(Type::Integer, &[Causality::Parameter]);
        let values: Vec<i32> = (0..vr2.len()).map(|_| *self.rng.pick(&[0, 1, 1, 2, -1, 100])).collect();
        let (c2, c3) = self.handles();
        // SAFETY: arrays of the lengths passed.
        let (s2, s3) = unsafe {
            (
                (self.api2.set_integer)(c2, vr2.as_ptr(), vr2.len(), values.as_ptr()),
                (self.api3.set_int32)(c3, vr3.as_ptr(), vr3.len(), values.as_ptr(), values.len()),
            )
        };
        self.both("set Int32", s2, s3);
    }

    fn step_or_derivatives(&mut self) {
        let (c2, c3) = self.handles();
        let me = self.pair.as_ref().is_some_and(|p| p.me);
        if me {
            let (mut d2, mut d3) = ([0.0; 15], [0.0; 15]);
            // SAFETY: arrays of 15, the FMU's number of states.
            let (s2, s3) = unsafe {
                (
                    self.api2_derivatives(c2, &mut d2),
                    (self.api3.get_continuous_state_derivatives)(c3, d3.as_mut_ptr(), 15),
                )
            };
            self.both("derivatives", s2, s3);
            if s2 == FMI2_OK && s3 == FMI2_OK && bits(&d2) != bits(&d3) {
                self.finding("values differ", format!("derivatives: fmi2 {d2:?}, fmi3 {d3:?}"));
            }
            return;
        }
        let mut t2 = 0.0;
        // SAFETY: live instance, out-pointer to a temporary.
        unsafe { (self.api2.get_real_status)(c2, FMI2_LAST_SUCCESSFUL_TIME, &mut t2) };
        let h = *self.rng.pick(&[0.01, 0.05, 0.1, 0.2, 0.01, 0.05, 0.1, 0.2, 0.0, -0.1, f64::NAN, 1e300]);
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: live instances, out-pointers to temporaries.
        let (s2, s3) = unsafe {
            (
                (self.api2.do_step)(c2, t2, h, FMI2_TRUE),
                (self.api3.do_step)(c3, t2, h, true, &mut event, &mut terminate, &mut early, &mut last),
            )
        };
        self.both("step", s2, s3);
        if s3 == FMI2_OK && (event || terminate || early) {
            self.finding("fmi3DoStep flags", format!("event {event}, terminate {terminate}, early return {early}"));
        }
        if s3 == FMI2_OK {
            self.report.steps_ok += 1;
        }
        self.compare_all_values("after a step");
    }

    /// fmi2GetDerivatives is not in the 34 of the Co-Simulation table: through the linked rlib.
    unsafe fn api2_derivatives(&self, c2: fmi2Component, d: &mut [f64; 15]) -> fmi2Status {
        c3p_fmu::fmi2::fmi2GetDerivatives(c2, d.as_mut_ptr(), d.len())
    }

    /// Every Float64 value read through both interfaces: same status, same bits.
    fn compare_all_values(&mut self, what: &'static str) {
        let (c2, c3) = self.handles();
        let vr3: Vec<u32> =
            self.t3.vars.iter().filter(|v| v.first(&self.t3).ty == Type::Real && v.vr != 0).map(|v| v.vr).collect();
        let vr2: Vec<u32> = vr3
            .iter()
            .flat_map(|&vr| self.t3.vars[vr as usize].elements(&self.t3).iter().map(|e| fmi2_vr(e.field)))
            .collect();
        let (mut x2, mut x3) = (vec![0.0; vr2.len()], vec![0.0; vr2.len()]);
        // SAFETY: arrays of the lengths passed.
        let (s2, s3) = unsafe {
            (
                (self.api2.get_real)(c2, vr2.as_ptr(), vr2.len(), x2.as_mut_ptr()),
                (self.api3.get_float64)(c3, vr3.as_ptr(), vr3.len(), x3.as_mut_ptr(), x3.len()),
            )
        };
        self.both(what, s2, s3);
        if s2 == FMI2_OK && s3 == FMI2_OK && bits(&x2) != bits(&x3) {
            let k = (0..x2.len()).find(|&k| x2[k].to_bits() != x3[k].to_bits()).unwrap_or(0);
            let name = &table()[vr2[k] as usize].name;
            self.finding("values differ", format!("{what}: {name}: fmi2 {:?}, fmi3 {:?}", x2[k], x3[k]));
        }
    }

    fn fmu_states(&mut self) {
        let (c2, c3) = self.handles();
        match self.rng.below(3) {
            0 if self.states.len() < 4 => {
                let (mut s2, mut s3): (fmi2FMUstate, fmi3FMUState) = (null_mut(), null_mut());
                // SAFETY: live instances, out-pointers to temporaries.
                let (a, b) =
                    unsafe { ((self.api2.get_fmu_state)(c2, &mut s2), (self.api3.get_fmu_state)(c3, &mut s3)) };
                self.both("get FMU state", a, b);
                if a == FMI2_OK && b == FMI2_OK {
                    self.states.push((s2, s3));
                }
            }
            1 if !self.states.is_empty() => {
                let (s2, s3) = *self.rng.pick(&self.states);
                // SAFETY: live states of these instances.
                let (a, b) = unsafe { ((self.api2.set_fmu_state)(c2, s2), (self.api3.set_fmu_state)(c3, s3)) };
                self.both("set FMU state", a, b);
                self.compare_all_values("after restoring a state");
            }
            _ => {
                // serialize the fmi3 state and restore it through fmi3DeserializeFMUState
                let mut s3: fmi3FMUState = null_mut();
                let mut size = 0usize;
                // SAFETY: live instance; the buffer has the size the FMU asked for.
                unsafe {
                    let st = (self.api3.get_fmu_state)(c3, &mut s3);
                    if st != FMI2_OK {
                        return;
                    }
                    (self.api3.serialized_fmu_state_size)(c3, s3, &mut size);
                    let mut buf = vec![0u8; size];
                    let a = (self.api3.serialize_fmu_state)(c3, s3, buf.as_mut_ptr(), size);
                    let cut = if self.rng.chance(0.2) { self.rng.below(size.max(1)) } else { size };
                    let b = (self.api3.deserialize_fmu_state)(c3, buf.as_ptr(), cut, &mut s3);
                    self.report.calls += 3;
                    if a != FMI2_OK || (cut == size && b != FMI2_OK) || (cut < size && b != FMI2_ERROR) {
                        self.finding(
                            "serialized state",
                            format!("serialize {a}, deserialize of {cut}/{size} bytes {b}"),
                        );
                    }
                    self.check_log("serialize FMU state", if cut < size { FMI2_ERROR } else { FMI2_OK });
                    (self.api3.free_fmu_state)(c3, &mut s3);
                }
            }
        }
    }

    fn directional_derivative(&mut self) {
        let (vu3, vu2) = self.draw_vars(Type::Real, &[Causality::Output]);
        let known_causality = if self.pair.as_ref().is_some_and(|p| p.me) {
            [Causality::Input, Causality::Output]
        } else {
            [Causality::Input, Causality::Input]
        };
        let (vk3, vk2) = self.draw_vars(Type::Real, &known_causality);
        let seed: Vec<f64> = (0..vk2.len()).map(|_| self.rng.range(-1.0, 1.0)).collect();
        let (mut d2, mut d3) = (vec![0.0; vu2.len()], vec![0.0; vu2.len()]);
        let (c2, c3) = self.handles();
        // SAFETY: arrays of the lengths passed.
        let (s2, s3) = unsafe {
            (
                (self.api2.get_directional_derivative)(
                    c2,
                    vu2.as_ptr(),
                    vu2.len(),
                    vk2.as_ptr(),
                    vk2.len(),
                    seed.as_ptr(),
                    d2.as_mut_ptr(),
                ),
                (self.api3.get_directional_derivative)(
                    c3,
                    vu3.as_ptr(),
                    vu3.len(),
                    vk3.as_ptr(),
                    vk3.len(),
                    seed.as_ptr(),
                    seed.len(),
                    d3.as_mut_ptr(),
                    d3.len(),
                ),
            )
        };
        self.both("directional derivative", s2, s3);
        if s2 == FMI2_OK && s3 == FMI2_OK && bits(&d2) != bits(&d3) {
            self.finding("values differ", format!("directional derivative: fmi2 {d2:?}, fmi3 {d3:?}"));
        }
    }

    /// An FMI 3.0-only call that must be refused (or a wrong nValues), changing nothing.
    fn refused(&mut self) {
        let (_, c3) = self.handles();
        let vrs: Vec<u32> = (0..1 + self.rng.below(3)).map(|_| self.rng.below(self.t3.vars.len() + 2) as u32).collect();
        let (name, s3) = if self.rng.chance(0.25) {
            // a count that does not match the elements the value references address
            let n: usize = vrs.iter().map(|&vr| self.t3.ranges.get(vr as usize).map_or(1, |r| r.len())).sum();
            let mut x = vec![0.0; n + 2];
            // SAFETY: the buffer holds n + 2 values, more than the count passed.
            ("fmi3GetFloat64 (wrong nValues)", unsafe {
                (self.api3.get_float64)(c3, vrs.as_ptr(), vrs.len(), x.as_mut_ptr(), n + 1)
            })
        } else {
            let (name, call) = *self.rng.pick(REFUSED);
            (name, call(&self.api3, c3, &vrs))
        };
        self.report.calls += 1;
        *self.report.per_function.entry(name).or_default() += 1;
        *self.report.statuses.entry((name, status_name(s3))).or_default() += 1;
        if s3 != FMI2_ERROR {
            self.finding("an FMI 3.0-only call not refused", format!("{name}: {}", status_name(s3)));
        }
        self.check_log(name, s3);
        self.compare_all_values("after a refused call");
    }
}

/// The FMI 2.0 value reference of the row bound to `f`.
fn fmi2_vr(f: c3p_fmu::variables::Field) -> u32 {
    table().iter().find(|v| v.field == f).map(|v| v.vr).expect("every FMI 3.0 element is an FMI 2.0 row")
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// `n` random operations on pairs of instances of the library behind the two tables.
pub fn differential(api2: Api, api3: Api3, seed: u64, n: u64) -> Report {
    let mut d = Differential::new(api2, api3, seed);
    d.run(n);
    d.report.clone()
}
