//! fmi2DoStep with good and bad communication points and step sizes, and the checks after a
//! step (time, finite and consistent outputs); fmi2GetDirectionalDerivative.

use super::shadow::{allowed, mode_of, phys, Core, Expect};
use super::Fuzzer;
use crate::check::{residuals, snapshot_of};
use crate::harness::status_name;
use c3p_fmu::fmi::func::Func;
use c3p_fmu::fmi2::types::*;
use c3p_fmu::variables::{table, Causality, Type};

impl Fuzzer {
    pub(super) fn fuzz_do_step(&mut self, c: fmi2Component, i: usize, core: &Core) -> (fmi2Status, Expect, String) {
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
        let bad = !(allowed(Func::DoStep, core.phase) && h > 0.0 && h.is_finite() && tc_ok && t + h != t);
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

    /// fmi2GetDirectionalDerivative of a Co-Simulation instance: unknowns must be outputs,
    /// knowns inputs; a valid call after initialization gives finite values.
    pub(super) fn fuzz_directional_derivative(
        &mut self,
        c: fmi2Component,
        core: &Core,
    ) -> (fmi2Status, Expect, String) {
        let nu = self.rng.below(4);
        let nk = self.rng.below(4);
        let unknowns: Vec<u32> = (0..nu).map(|_| self.pick_vr(true)).collect();
        let knowns: Vec<u32> = (0..nk).map(|_| self.pick_vr(true)).collect();
        let seeds: Vec<f64> =
            (0..nk).map(|_| if self.rng.chance(0.05) { f64::NAN } else { self.rng.range(-2.0, 2.0) }).collect();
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
        let is = |v: u32, cause: Causality| {
            v < self.n_vars && table()[v as usize].causality == cause && table()[v as usize].ty == Type::Real
        };
        let valid = unknowns.iter().all(|&v| is(v, Causality::Output))
            && knowns.iter().all(|&v| is(v, Causality::Input))
            && seeds.iter().all(|x| x.is_finite())
            && !null_out;
        let want = match core.phase {
            _ if !valid => Expect::Is(FMI2_ERROR),
            ph if !allowed(Func::GetDirectionalDerivative, ph) => Expect::Is(FMI2_ERROR),
            // Singular states with lambda2 = 0 may have no finite derivative: then Error.
            _ if !core.tainted => Expect::Either(FMI2_OK, FMI2_ERROR),
            _ => Expect::NotFatal,
        };
        if s == FMI2_OK && out.iter().any(|x| !x.is_finite()) {
            self.finding(
                "fmi2GetDirectionalDerivative: OK with a non-finite value",
                format!("{unknowns:?} / {knowns:?}"),
            );
        }
        (s, want, format!("unknowns {unknowns:?}, knowns {knowns:?}"))
    }
}
