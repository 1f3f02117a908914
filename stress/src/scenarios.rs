//! Deterministic scenarios: leak cycles (issue 7 part 2), recorded runs for the thread test
//! (part 3), the long run with energy and constraint drift (part 4).

use crate::check::{params_of, residuals, snapshot, Snapshot};
use crate::harness::{deg, vr, vrs, Fmu};
use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use std::ptr::null_mut;
use std::time::Instant;

/// Instantiates and initializes an instance: mode, Real parameters by name, start time 0.
pub fn initialized(api: Api, name: &str, mode: i32, params: &[(&str, f64)]) -> Result<Fmu, String> {
    let mut f = Fmu::new(api, name, false).ok_or("fmi2Instantiate returned NULL")?;
    let ck = |s: fmi2Status, what: &str| if s == FMI2_OK { Ok(()) } else { Err(format!("{what}: status {s}")) };
    ck(f.setup(0.0, None), "fmi2SetupExperiment")?;
    ck(f.set_integer(&[vr("mode")], &[mode]), "fmi2SetInteger(mode)")?;
    let names: Vec<&str> = params.iter().map(|p| p.0).collect();
    let vals: Vec<f64> = params.iter().map(|p| p.1).collect();
    ck(f.set_real(&vrs(&names), &vals), "fmi2SetReal(parameters)")?;
    ck(f.enter_init(), "fmi2EnterInitializationMode")?;
    ck(f.exit_init(), "fmi2ExitInitializationMode")?;
    Ok(f)
}

/// The fig9p initial steering angles (spec c3p-model.md §7).
pub fn fig9p_params() -> Vec<(&'static str, f64)> {
    vec![("theta_s_0[1]", deg(135.0)), ("theta_s_0[2]", deg(135.5)), ("theta_s_0[3]", deg(134.5))]
}

// ---------------------------------------------------------------------------------------------
// Leak cycles

/// Counts of one leak-cycle run.
#[derive(Clone, Copy, Debug, Default)]
pub struct LeakReport {
    pub cycles: u64,
    pub steps: u64,
    pub states: u64,
    pub refusals: u64,
}

/// `cycles` × (instantiate, initialize, step, get / serialize / deserialize / set / reuse /
/// free FMU states, refused calls that log, reset on some cycles, terminate, free), plus a
/// refused instantiation per cycle. Err on the first unexpected status. With
/// `keep_last_state` the last cycle does not free one FMU state before fmi2FreeInstance (a
/// leak a checker must report: fmi2FreeInstance does not free states the master still holds).
pub fn leak_cycles(api: Api, cycles: u64, keep_last_state: bool) -> Result<LeakReport, String> {
    let mut rep = LeakReport::default();
    let ck = |s: fmi2Status, want: fmi2Status, what: &str, k: u64| {
        if s == want {
            Ok(())
        } else {
            Err(format!("cycle {k}: {what} returned {s}, expected {want}"))
        }
    };
    let tau = vrs(&["tau[1]", "tau[2]", "tau[3]"]);
    let vref = vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]"]);
    for k in 0..cycles {
        let mode = (k % 2) as i32;
        let mut f = initialized(api, &format!("stress-leak-{k}"), mode, &fig9p_params())
            .map_err(|e| format!("cycle {k}: {e}"))?;
        if mode == 0 {
            ck(f.set_real(&tau, &[0.1, -0.05, 0.02]), FMI2_OK, "fmi2SetReal(tau)", k)?;
        } else {
            ck(f.set_real(&vref, &[0.5, 0.5, 0.0]), FMI2_OK, "fmi2SetReal(v_ref)", k)?;
        }
        let mut t = 0.0;
        for _ in 0..3 {
            ck(f.do_step(t, 1e-3), FMI2_OK, "fmi2DoStep", k)?;
            t += 1e-3;
            rep.steps += 1;
        }
        // FMU states: new, serialize, deserialize into a new one, set, reuse, free both.
        let mut s1: fmi2FMUstate = null_mut();
        let mut s2: fmi2FMUstate = null_mut();
        ck(f.get_state(&mut s1), FMI2_OK, "fmi2GetFMUstate", k)?;
        let bytes = f.serialize(s1).map_err(|s| format!("cycle {k}: serialize: {s}"))?;
        ck(f.deserialize(&bytes, &mut s2), FMI2_OK, "fmi2DeSerializeFMUstate", k)?;
        ck(f.do_step(t, 1e-3), FMI2_OK, "fmi2DoStep", k)?;
        ck(f.set_state(s2), FMI2_OK, "fmi2SetFMUstate", k)?;
        ck(f.deserialize(&bytes[..bytes.len() - 1], &mut s2), FMI2_ERROR, "fmi2DeSerializeFMUstate(truncated)", k)?;
        ck(f.get_state(&mut s1), FMI2_OK, "fmi2GetFMUstate(reuse)", k)?;
        ck(f.do_step(t, 1e-3), FMI2_OK, "fmi2DoStep after restore", k)?;
        ck(f.set_state(s1), FMI2_OK, "fmi2SetFMUstate", k)?;
        ck(f.free_state(&mut s1), FMI2_OK, "fmi2FreeFMUstate", k)?;
        if keep_last_state && k + 1 == cycles {
            rep.states += 1;
            drop(f);
            rep.cycles += 1;
            break;
        }
        ck(f.free_state(&mut s2), FMI2_OK, "fmi2FreeFMUstate", k)?;
        if !(s1.is_null() && s2.is_null()) {
            return Err(format!("cycle {k}: fmi2FreeFMUstate did not set the states to NULL"));
        }
        rep.states += 2;
        // refusals that allocate log messages
        let mut x = [0.0];
        ck(f.get_real(&[u32::MAX], &mut x), FMI2_ERROR, "fmi2GetReal(unknown vr)", k)?;
        ck(f.do_step(t + 1.0, 1e-3), FMI2_ERROR, "fmi2DoStep(wrong time)", k)?;
        ck(f.set_real(&tau[..1], &[f64::NAN]), FMI2_ERROR, "fmi2SetReal(NaN)", k)?;
        rep.refusals += 3;
        if k % 10 == 0 {
            ck(f.reset(), FMI2_OK, "fmi2Reset", k)?;
            ck(f.enter_init(), FMI2_OK, "fmi2EnterInitializationMode after reset", k)?;
            ck(f.exit_init(), FMI2_OK, "fmi2ExitInitializationMode after reset", k)?;
            ck(f.do_step(0.0, 1e-3), FMI2_OK, "fmi2DoStep after reset", k)?;
        }
        ck(f.terminate(), FMI2_OK, "fmi2Terminate", k)?;
        drop(f); // fmi2FreeInstance
                 // a refused instantiation (wrong GUID): must not leak its logger or name
        let sink = crate::harness::LogSink::new();
        let cb = crate::harness::callbacks(&sink);
        let c = unsafe {
            (api.instantiate)(
                c"stress-bad".as_ptr(),
                FMI2_CO_SIMULATION,
                c"{nope}".as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            )
        };
        if !c.is_null() {
            return Err(format!("cycle {k}: fmi2Instantiate accepted a wrong GUID"));
        }
        if crate::harness::LOGGER_INSTALLED && sink.by_status()[FMI2_ERROR as usize] != 1 {
            return Err(format!("cycle {k}: the refused fmi2Instantiate did not log one Error"));
        }
        drop(sink);
        rep.cycles += 1;
    }
    Ok(rep)
}

// ---------------------------------------------------------------------------------------------
// Recorded runs (thread determinism)

/// Scenario `k` (0..): mode, initial angles, inputs vary with k; `steps` × 1 ms; returns the
/// bits of every output after every step, plus the final serialized state.
pub fn run_recorded(api: Api, k: usize, steps: usize) -> Result<Vec<u64>, String> {
    let mode = (k % 2) as i32;
    let a = k as f64;
    let params = vec![
        ("theta_s_0[1]", deg(135.0 + 10.0 * a)),
        ("theta_s_0[2]", deg(135.5 - 7.0 * a)),
        ("theta_s_0[3]", deg(134.5 + 3.0 * a)),
        ("v_0[1]", 0.05 * a),
        ("v_0[3]", -0.02 * a),
    ];
    let mut f = initialized(api, &format!("stress-thread-{k}"), mode, &params)?;
    let inputs =
        if mode == 0 { vrs(&["tau[1]", "tau[2]", "tau[3]"]) } else { vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]"]) };
    let mut out = Vec::with_capacity(steps * 64);
    let mut t = 0.0;
    for n in 0..steps {
        let s = (n as f64 * 1e-3 * (1.0 + 0.1 * a)).sin();
        let u = if mode == 0 { [0.2 * s, -0.1, 0.05 * a] } else { [0.5, 0.5 * s, 0.1 * a] };
        if f.set_real(&inputs, &u) != FMI2_OK {
            return Err(format!("scenario {k}: fmi2SetReal at step {n}"));
        }
        let st = f.do_step(t, 1e-3);
        if st != FMI2_OK {
            return Err(format!("scenario {k}: fmi2DoStep at step {n} returned {st}"));
        }
        t += 1e-3;
        let sn = snapshot(&mut f)?;
        out.extend(sn.all.iter().map(|x| x.to_bits()));
    }
    let mut st: fmi2FMUstate = null_mut();
    f.get_state(&mut st);
    let bytes = f.serialize(st).map_err(|s| format!("serialize {s}"))?;
    f.free_state(&mut st);
    out.extend(bytes.iter().map(|&b| b as u64));
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Long run

/// Which motion the long run drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LongMotion {
    /// Mode 1, fig9p start (θs0 = (135, 135.5, 134.5)°, v_ref = (0.5, 0.5, 0)) for 8 s, then
    /// the reference rotates: v_ref = 0.5√2 (cos(ω(t−8) + π/4), sin(ω(t−8) + π/4), 0) with
    /// its slope as a_ref, so the casters keep turning.
    Fig9pRotating { omega: f64 },
    /// Mode 0 from the fig9p angles with v_0 = (0.3, 0.2, 0.1), wheel torques
    /// τ_i = A sin(0.5 t + 2πi/3) held over each step: the work of a step is exactly
    /// τ·Δθx, so the energy balance has no quadrature error.
    TorqueSine { amplitude: f64 },
}

/// Statistics over a window of the run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Window {
    pub steps: u64,
    pub seconds_per_step: f64,
    pub max_steer_residual: f64,
    pub max_rel_residual: f64,
}

#[derive(Clone, Debug, Default)]
pub struct LongRunReport {
    pub duration: f64,
    pub h: f64,
    pub steps: u64,
    pub final_time: f64,
    /// T(end) − T(0) (J).
    pub delta_t: f64,
    /// ∫ power dt by the trapezoid rule over the communication points (J).
    pub work_trapezoid: f64,
    /// Σ τ_k·Δθx_k (mode 0 only: exact for held torques) (J).
    pub work_exact: f64,
    /// max over the run of |T(t) − T(0) − W(t)| with the trapezoid W (J).
    pub max_drift_trapezoid: f64,
    /// the same with the exact work (mode 0) (J).
    pub max_drift_exact: f64,
    pub max_kinetic_energy: f64,
    pub max_steer_residual: f64,
    pub max_rel_residual: f64,
    pub first: Window,
    pub last: Window,
    pub non_finite_outputs: u64,
    pub wall_seconds: f64,
    /// Final pose and speed (for the report).
    pub final_pose: [f64; 3],
    pub final_speed: f64,
}

/// Runs `duration` seconds of `motion` in steps of `h`; windows of `window` seconds at the
/// start and the end give the time per step (wall time of fmi2DoStep only) and residuals.
pub fn long_run(api: Api, motion: LongMotion, duration: f64, h: f64, window: f64) -> Result<LongRunReport, String> {
    let (mode, mut params) = match motion {
        LongMotion::Fig9pRotating { .. } => (1, fig9p_params()),
        LongMotion::TorqueSine { .. } => (0, fig9p_params()),
    };
    if let LongMotion::TorqueSine { .. } = motion {
        params.extend([("v_0[1]", 0.3), ("v_0[2]", 0.2), ("v_0[3]", 0.1)]);
    }
    let mut f = initialized(api, "stress-long", mode, &params)?;
    let p = params_of(&mut f)?;
    let tau_vr = vrs(&["tau[1]", "tau[2]", "tau[3]"]);
    let ref_vr = vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]", "a_ref[1]", "a_ref[2]", "a_ref[3]"]);
    let n_steps = (duration / h).round() as u64;
    let n_window = ((window / h).round() as u64).min(n_steps);
    let mut rep = LongRunReport { duration, h, ..LongRunReport::default() };
    let wall = Instant::now();
    let mut t = 0.0f64;
    let s0 = snapshot(&mut f)?;
    let t_energy0 = s0.kinetic_energy;
    let mut tx_prev = theta_x(&s0);
    let (mut w_trap, mut w_exact) = (0.0f64, 0.0f64);
    for n in 0..n_steps {
        let tk = n as f64 * h;
        // inputs at t_k
        let mut tau = [0.0; 3];
        match motion {
            LongMotion::Fig9pRotating { omega } => {
                let (v, a) = if tk < 8.0 {
                    ([0.5, 0.5, 0.0], [0.0; 3])
                } else {
                    let ph = omega * (tk - 8.0) + std::f64::consts::FRAC_PI_4;
                    let m = 0.5 * std::f64::consts::SQRT_2;
                    ([m * ph.cos(), m * ph.sin(), 0.0], [-m * omega * ph.sin(), m * omega * ph.cos(), 0.0])
                };
                if n == 0 || tk >= 8.0 {
                    let vals = [v[0], v[1], v[2], a[0], a[1], a[2]];
                    if f.set_real(&ref_vr, &vals) != FMI2_OK {
                        return Err(format!("fmi2SetReal(v_ref, a_ref) at t = {t}"));
                    }
                }
            }
            LongMotion::TorqueSine { amplitude } => {
                for (i, x) in tau.iter_mut().enumerate() {
                    *x = amplitude * (0.5 * tk + 2.0 * std::f64::consts::PI * i as f64 / 3.0).sin();
                }
                if f.set_real(&tau_vr, &tau) != FMI2_OK {
                    return Err(format!("fmi2SetReal(tau) at t = {t}"));
                }
            }
        }
        let p_start = power_now(&mut f)?;
        let c0 = Instant::now();
        let st = f.do_step(t, h);
        let dt_wall = c0.elapsed().as_secs_f64();
        if st == FMI2_DISCARD {
            let (_, lst) = f.last_successful_time();
            return Err(format!("fmi2DoStep discarded at t = {t} (last successful time {lst})"));
        }
        if st != FMI2_OK {
            return Err(format!("fmi2DoStep at t = {t} returned {st}"));
        }
        t += h;
        rep.steps += 1;
        let sn = snapshot(&mut f)?;
        if sn.all.iter().any(|x| !x.is_finite()) {
            rep.non_finite_outputs += 1;
        }
        let r = residuals(&p, &sn);
        let tx = theta_x(&sn);
        w_trap += 0.5 * h * (p_start + sn.power);
        if mode == 0 {
            w_exact += (0..3).map(|i| tau[i] * (tx[i] - tx_prev[i])).sum::<f64>();
        }
        tx_prev = tx;
        let de = sn.kinetic_energy - t_energy0;
        rep.max_drift_trapezoid = rep.max_drift_trapezoid.max((de - w_trap).abs());
        if mode == 0 {
            rep.max_drift_exact = rep.max_drift_exact.max((de - w_exact).abs());
        }
        rep.max_kinetic_energy = rep.max_kinetic_energy.max(sn.kinetic_energy);
        rep.max_steer_residual = rep.max_steer_residual.max(r.steer_abs);
        rep.max_rel_residual = rep.max_rel_residual.max(r.max_rel());
        let win = if n < n_window {
            Some(&mut rep.first)
        } else if n >= n_steps - n_window {
            Some(&mut rep.last)
        } else {
            None
        };
        if let Some(w) = win {
            w.steps += 1;
            w.seconds_per_step += dt_wall;
            w.max_steer_residual = w.max_steer_residual.max(r.steer_abs);
            w.max_rel_residual = w.max_rel_residual.max(r.max_rel());
        }
        if n == n_steps - 1 {
            rep.delta_t = de;
            rep.final_pose = [sn.q[0], sn.q[1], sn.q[2]];
            rep.final_speed = (sn.v[0] * sn.v[0] + sn.v[1] * sn.v[1]).sqrt();
        }
    }
    for w in [&mut rep.first, &mut rep.last] {
        if w.steps > 0 {
            w.seconds_per_step /= w.steps as f64;
        }
    }
    rep.work_trapezoid = w_trap;
    rep.work_exact = w_exact;
    rep.final_time = t;
    let (s, lst) = f.last_successful_time();
    if s != FMI2_OK || lst != t {
        return Err(format!("final time {lst} (status {s}), expected {t}"));
    }
    rep.wall_seconds = wall.elapsed().as_secs_f64();
    Ok(rep)
}

fn theta_x(s: &Snapshot) -> [f64; 3] {
    [s.q[6], s.q[7], s.q[8]]
}

fn power_now(f: &mut Fmu) -> Result<f64, String> {
    let mut v = [0.0];
    let s = f.get_real(&[vr("power")], &mut v);
    if s != FMI2_OK {
        return Err(format!("fmi2GetReal(power) returned {s}"));
    }
    Ok(v[0])
}

impl LongRunReport {
    pub fn summary(&self, title: &str) -> String {
        let rel = |x: f64| x / self.max_kinetic_energy.max(1e-300);
        format!(
            "{title}: {:.0} s in {} steps of {} s, all OK, wall {:.1} s\n\
             \x20 energy: T(end) - T(0) = {:.6e} J, work (trapezoid) = {:.6e} J{}\n\
             \x20 energy drift |dT - W|: max {:.3e} J (trapezoid){}; max T = {:.4} J (relative {:.2e}{})\n\
             \x20 constraint residual |theta_s_dot - J_ins v|: max {:.3e} rad/s (first {:.0} s: {:.3e}, last: {:.3e}); max relative output residual {:.2e}\n\
             \x20 time per step: first {:.0} s {:.2} us, last {:.0} s {:.2} us\n\
             \x20 final pose ({:.3} m, {:.3} m, {:.3} rad), speed {:.4} m/s, non-finite output steps {}",
            self.duration,
            self.steps,
            self.h,
            self.wall_seconds,
            self.delta_t,
            self.work_trapezoid,
            if self.work_exact != 0.0 { format!(", work (exact, Σ τ·Δθx) = {:.6e} J", self.work_exact) } else { String::new() },
            self.max_drift_trapezoid,
            if self.work_exact != 0.0 { format!(", {:.3e} J (exact work)", self.max_drift_exact) } else { String::new() },
            self.max_kinetic_energy,
            rel(self.max_drift_trapezoid),
            if self.work_exact != 0.0 { format!(" / {:.2e}", rel(self.max_drift_exact)) } else { String::new() },
            self.max_steer_residual,
            self.first.steps as f64 * self.h,
            self.first.max_steer_residual,
            self.last.max_steer_residual,
            self.max_rel_residual,
            self.first.steps as f64 * self.h,
            self.first.seconds_per_step * 1e6,
            self.last.steps as f64 * self.h,
            self.last.seconds_per_step * 1e6,
            self.final_pose[0],
            self.final_pose[1],
            self.final_pose[2],
            self.final_speed,
            self.non_finite_outputs,
        )
    }
}
