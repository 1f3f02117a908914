//! Values and value references: what the driver sets and reads back (fmi2Get/SetReal,
//! fmi2Get/SetInteger), mostly sensible, sometimes hostile.

use super::shadow::{allowed, err_if, name_of, params_valid, Core, Expect, Ph};
use super::Fuzzer;
use c3p_fmu::fmi::func::Func;
use c3p_fmu::fmi2::types::*;
use c3p_fmu::variables::{table, Causality, Type};
use c3p_generated::PARAMS;
use std::f64::consts::PI;
use std::ptr::{null, null_mut};

impl Fuzzer {
    /// A value for a Real variable: mostly sensible, sometimes invalid or non-finite.
    pub(super) fn value_for(&mut self, vr: u32, hostile: bool) -> f64 {
        let v = &table()[vr as usize];
        if hostile && self.rng.chance(0.12) {
            return *self.rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN]);
        }
        let start = v.start.unwrap_or(0.0);
        let (u1, u2, u3) = (self.rng.range(-7.0, 7.0), self.rng.range(-1.0, 1.0), self.rng.range(-10.0, 10.0));
        let r = &mut self.rng;
        match v.name.as_str() {
            "e_l" => {
                *r.pick(&[0.5, 0.0, 1.0, 0.25, if hostile { 1.5 } else { 0.75 }, if hostile { -0.1 } else { 0.1 }])
            }
            // the other physical parameters of the description: scaled around the default, or
            // for those off by default (the §10 extensions) small values inside their range
            n if PARAMS.iter().any(|p| p.name == n) => {
                let (lo, hi) = (v.min.unwrap_or(f64::MIN), v.max.unwrap_or(f64::MAX));
                if hostile && r.chance(0.15) {
                    *r.pick(&[0.0, -start, -0.0, lo - 1.0, 2.0 * hi])
                } else if start == 0.0 {
                    *r.pick(&[0.0, 0.0, 0.02, if lo < 0.0 { -0.03 } else { 0.01 }])
                } else {
                    start * *r.pick(&[1.0, 0.5, 2.0, 0.8, 1.25])
                }
            }
            // the slip model's contact (C3Pslip.fmu): v_c down to the smallest accepted, 1e-9 m/s
            "mu" => *r.pick(&[0.8, 0.3, 0.0, 1.0, 5.0, if hostile { -0.1 } else { 0.5 }]),
            "v_c" => *r.pick(&[1e-3, 1e-2, 1e-5, 1e-9, if hostile { 0.0 } else { 1e-4 }]),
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
    pub(super) fn pick_vr(&mut self, real: bool) -> u32 {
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

    pub(super) fn n_values(&mut self) -> usize {
        *self.rng.pick(&[0, 1, 1, 1, 2, 3, 5, 12])
    }

    pub(super) fn fuzz_get(&mut self, real: bool, c: fmi2Component, core: &Core) -> (fmi2Status, Expect, String) {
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
        } else if real && !params_valid(core) && vrs.iter().any(|&v| is_computed(&table()[v as usize])) {
            // outputs of parameters out of their range (a zero mass): the FMU may refuse to
            // evaluate them (it does not, since issue 29: that division would trap)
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

    pub(super) fn fuzz_set_real(&mut self, c: fmi2Component, i: usize, core: &Core) -> (fmi2Status, Expect, String) {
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
        let mut bad = null_vr || null_val || !allowed(Func::SetReal, ph);
        let mut params = false;
        for (&v, &x) in vrs.iter().zip(&vals) {
            if v >= self.n_vars {
                bad = true;
                continue;
            }
            let var = &table()[v as usize];
            let settable = var.ty == Type::Real
                && match var.causality {
                    Causality::Parameter => matches!(ph, Ph::Instantiated | Ph::InitializationMode),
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

    pub(super) fn fuzz_set_integer(&mut self, c: fmi2Component, i: usize, core: &Core) -> (fmi2Status, Expect, String) {
        let n = *self.rng.pick(&[0usize, 0, 1, 1, 2]);
        let vrs: Vec<u32> = (0..n).map(|_| self.pick_vr(false)).collect();
        let vals: Vec<i32> = vrs
            .iter()
            .map(|&v| {
                if v < self.n_vars && table()[v as usize].name == "mode" {
                    *self.rng.pick(&[0, 1, 1, 2, -1, i32::MAX])
                } else {
                    *self.rng.pick(&[100_000, 20, 3, 1, 0, -5, 10_000_001, i32::MAX])
                }
            })
            .collect();
        let null_vr = n > 0 && self.rng.chance(0.03);
        let s = unsafe { (self.api.set_integer)(c, if null_vr { null() } else { vrs.as_ptr() }, n, vals.as_ptr()) };
        let ph = core.phase;
        let mut bad = null_vr || !allowed(Func::SetInteger, ph);
        for (&v, &x) in vrs.iter().zip(&vals) {
            if v >= self.n_vars
                || table()[v as usize].ty != Type::Integer
                || !matches!(ph, Ph::Instantiated | Ph::InitializationMode)
            {
                bad = true;
                continue;
            }
            // the declared range (mode: 0 or 1; max_internal_steps: [1, 1e7])
            let var = &table()[v as usize];
            let ok = var.min.is_none_or(|m| x as f64 >= m) && var.max.is_none_or(|m| x as f64 <= m);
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
}

/// A value the model computes (an output or local), not one that was set.
fn is_computed(v: &c3p_fmu::variables::Variable) -> bool {
    matches!(v.causality, Causality::Output | Causality::Local)
}
