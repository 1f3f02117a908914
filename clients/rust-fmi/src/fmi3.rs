//! FMI 3.0 (`C3P3.fmu`) through the `fmi` crate's `fmi3` importer: the same runs as the FMI 2.0
//! path of `main.rs`, with FMI 3.0 names.
//!
//! * Names: `NAME` for a scalar (or, as an output, a whole array, printed as columns
//!   `NAME[1]`..`NAME[n]`) and `NAME[i]` (1-based) for an element of an array.
//! * `--param` / `--input` values are gathered per variable: an array starts from its `start`
//!   values in `modelDescription.xml` and the given elements replace theirs; then all Float64
//!   values go to the FMU in one `fmi3SetFloat64` call (arrays and scalars mixed, `nValues` = the
//!   number of elements) and all Int32 values in one `fmi3SetInt32` call.
//! * Outputs: one `fmi3GetFloat64` call per row over the distinct variables, `nValues` from the
//!   crate's `get_variable_dimensions`.
//!
//! What the crate's FMI 3.0 API does not offer (fmi 0.8.0): FMU state get/set/serialize
//! (`GetSet::get_fmu_state` is `#[cfg(false)]`) and directional / adjoint derivatives (no method).
//! This client therefore only simulates.

use fmi::EventFlags;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait, InitializableVariableTrait, VariableType};
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet, ModelExchange};
use fmi::traits::FmiImport;

use crate::Config;

pub const DEFAULT_OUTPUTS: &[&str] = &["X", "Y", "phi", "X_dot", "Y_dot", "phi_dot", "theta_s", "tau_applied"];

/// A variable as this client uses it: value reference, number of elements, Int32 or Float64,
/// start values.
struct Var {
    name: String,
    vr: u32,
    n: usize,
    int: bool,
    start: Vec<f64>,
}

fn split_index(name: &str) -> Result<(&str, Option<usize>), String> {
    match name.strip_suffix(']').and_then(|s| s.split_once('[')) {
        Some((base, i)) => {
            let i: usize = i.parse().map_err(|e| format!("{name}: bad index: {e}"))?;
            if i == 0 {
                return Err(format!("{name}: indices start at 1"));
            }
            Ok((base, Some(i - 1)))
        }
        None => Ok((name, None)),
    }
}

fn lookup(import: &Fmi3Import, name: &str) -> Result<Var, String> {
    let vars = &import.model_description().model_variables;
    let v = vars.find_by_name(name).ok_or_else(|| format!("{name}: no such variable"))?;
    match v.data_type() {
        VariableType::FmiFloat64 => {
            let f = vars.float64().into_iter().find(|f| f.name() == name).expect("listed above");
            let mut n = 1usize;
            for d in f.dimensions() {
                n *= d.as_fixed().ok_or_else(|| format!("{name}: variable dimensions are not supported"))? as usize;
            }
            let start = f.start().map(|s| s.to_vec()).unwrap_or_default();
            let start = if start.len() == n { start } else { vec![0.0; n] };
            Ok(Var { name: name.to_owned(), vr: f.value_reference(), n, int: false, start })
        }
        VariableType::FmiInt32 => {
            let i = vars.int32().into_iter().find(|i| i.name() == name).expect("listed above");
            if !i.dimensions().is_empty() {
                return Err(format!("{name}: Int32 arrays are not supported"));
            }
            let start = i.start().and_then(|s| s.first().copied()).unwrap_or(0) as f64;
            Ok(Var { name: name.to_owned(), vr: i.value_reference(), n: 1, int: true, start: vec![start] })
        }
        other => Err(format!("{name}: type {other:?} is not supported (Float64, Int32)")),
    }
}

/// Sets `values` (NAME or NAME[i]) with one fmi3SetFloat64 and one fmi3SetInt32 call.
fn set_values(inst: &mut impl GetSet, import: &Fmi3Import, values: &[(String, f64)], what: &str) -> Result<(), String> {
    let mut vars: Vec<(Var, Vec<f64>)> = Vec::new();
    for (name, x) in values {
        let (base, idx) = split_index(name)?;
        let k = match vars.iter().position(|(v, _)| v.name == base) {
            Some(k) => k,
            None => {
                let v = lookup(import, base)?;
                let cur = v.start.clone();
                vars.push((v, cur));
                vars.len() - 1
            }
        };
        let (v, cur) = &mut vars[k];
        let i = match idx {
            Some(i) if i < v.n => i,
            Some(_) => return Err(format!("{name}: {base} has {} elements", v.n)),
            None if v.n == 1 => 0,
            None => return Err(format!("{name} is an array of {} elements: give {name}[i]", v.n)),
        };
        if v.int && x.fract() != 0.0 {
            return Err(format!("{name} is an Int32, got {x}"));
        }
        cur[i] = *x;
    }
    let (mut f_vr, mut f_val, mut i_vr, mut i_val) = (vec![], vec![], vec![], vec![]);
    for (v, cur) in &vars {
        if v.int {
            i_vr.push(v.vr);
            i_val.push(cur[0] as i32);
        } else {
            f_vr.push(v.vr);
            f_val.extend_from_slice(cur);
        }
    }
    let names = |int: bool| {
        let named = vars.iter().filter(|(v, _)| v.int == int).map(|(v, c)| format!("{} = {c:?}", v.name));
        named.collect::<Vec<_>>().join(", ")
    };
    if !f_vr.is_empty() {
        inst.set_float64(&f_vr, &f_val).map_err(|e| format!("fmi3SetFloat64 {what} {}: {e}", names(false)))?;
    }
    if !i_vr.is_empty() {
        inst.set_int32(&i_vr, &i_val).map_err(|e| format!("fmi3SetInt32 {what} {}: {e}", names(true)))?;
    }
    Ok(())
}

/// The CSV header and rows; columns are (variable k of `vrs`, element).
struct Table {
    vrs: Vec<u32>,
    offsets: Vec<usize>,
    cols: Vec<(usize, usize)>,
    n_values: usize,
    vals: Vec<f64>,
    text: String,
}

impl Table {
    fn new(import: &Fmi3Import, outputs: &[String]) -> Result<Table, String> {
        let mut vars: Vec<Var> = Vec::new();
        let mut cols = Vec::new();
        let mut text = String::from("time");
        for name in outputs {
            let (base, idx) = split_index(name)?;
            let k = match vars.iter().position(|v| v.name == base) {
                Some(k) => k,
                None => {
                    let v = lookup(import, base)?;
                    if v.int {
                        return Err(format!("{base}: Int32 outputs are not supported"));
                    }
                    vars.push(v);
                    vars.len() - 1
                }
            };
            let n = vars[k].n;
            let elems: Vec<usize> = match idx {
                Some(i) if i < n => vec![i],
                Some(_) => return Err(format!("{name}: {base} has {n} elements")),
                None => (0..n).collect(),
            };
            for i in elems {
                cols.push((k, i));
                text.push(',');
                if idx.is_none() && n == 1 {
                    text.push_str(base);
                } else {
                    text.push_str(&format!("{base}[{}]", i + 1));
                }
            }
        }
        text.push('\n');
        let mut offsets = Vec::new();
        let mut n_values = 0;
        for v in &vars {
            offsets.push(n_values);
            n_values += v.n;
        }
        let vrs = vars.iter().map(|v| v.vr).collect();
        Ok(Table { vrs, offsets, cols, n_values, vals: vec![0.0; n_values], text })
    }

    fn row<Tag>(
        &mut self,
        inst: &mut fmi::fmi3::instance::Instance<Tag>,
        import: &Fmi3Import,
        t: f64,
    ) -> Result<(), String>
    where
        fmi::fmi3::instance::Instance<Tag>: Common,
    {
        // nValues as the crate computes it from the model description's dimensions
        let n = inst.get_variable_dimensions(import.model_description(), &self.vrs);
        if n != self.n_values {
            return Err(format!("get_variable_dimensions = {n}, this client counted {}", self.n_values));
        }
        inst.get_float64(&self.vrs, &mut self.vals).map_err(|e| format!("fmi3GetFloat64 at t = {t}: {e}"))?;
        self.text.push_str(&format!("{t:?}"));
        for &(k, i) in &self.cols {
            self.text.push_str(&format!(",{:?}", self.vals[self.offsets[k] + i]));
        }
        self.text.push('\n');
        Ok(())
    }
}

fn platform() -> String {
    fmi::fmi3::platform_folder(std::env::consts::OS, std::env::consts::ARCH)
        .map(str::to_owned)
        .unwrap_or_else(|e| format!("{e}"))
}

pub fn run(cfg: &Config) -> Result<(), String> {
    let import: Fmi3Import = fmi::import::from_path(&cfg.fmu).map_err(|e| format!("import {}: {e}", cfg.fmu))?;
    if cfg.model_exchange {
        return run_me(cfg, &import);
    }
    let md = import.model_description();
    let mut table = Table::new(&import, &cfg.outputs)?;
    let mut inst = import
        .instantiate_cs("c3p-rust-fmi", false, true, false, false, &[])
        .map_err(|e| format!("fmi3InstantiateCoSimulation: {e}"))?;
    eprintln!(
        "fmi {} loaded {} (FMI {}, instantiationToken {}), platform {}",
        fmi::built_info::PKG_VERSION,
        md.model_name,
        Common::get_version(&inst),
        md.instantiation_token,
        platform()
    );
    set_values(&mut inst, &import, &cfg.params, "parameter")?;
    Common::enter_initialization_mode(&mut inst, None, 0.0, None)
        .map_err(|e| format!("fmi3EnterInitializationMode: {e}"))?;
    set_values(&mut inst, &import, &cfg.inputs, "input")?;
    Common::exit_initialization_mode(&mut inst).map_err(|e| format!("fmi3ExitInitializationMode: {e}"))?;
    let n = (cfg.t_end / cfg.step).round() as u64;
    table.row(&mut inst, &import, 0.0)?;
    for k in 0..n {
        let t = k as f64 * cfg.step;
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        inst.do_step(t, cfg.step, true, &mut event, &mut terminate, &mut early, &mut last)
            .map_err(|e| format!("fmi3DoStep({t}, {}): {e} (last successful time {last})", cfg.step))?;
        if event || terminate || early {
            return Err(format!(
                "fmi3DoStep({t}): event {event}, terminate {terminate}, early return {early}; C3P has none"
            ));
        }
        table.row(&mut inst, &import, (k + 1) as f64 * cfg.step)?;
    }
    Common::terminate(&mut inst).map_err(|e| format!("fmi3Terminate: {e}"))?;
    print!("{}", table.text);
    Ok(())
}

/// Model Exchange: RK4 over the FMU's derivatives, as the FMI 2.0 path.
fn run_me(cfg: &Config, import: &Fmi3Import) -> Result<(), String> {
    let mut table = Table::new(import, &cfg.outputs)?;
    let mut inst =
        import.instantiate_me("c3p-rust-fmi", false, true).map_err(|e| format!("fmi3InstantiateModelExchange: {e}"))?;
    set_values(&mut inst, import, &cfg.params, "parameter")?;
    Common::enter_initialization_mode(&mut inst, None, 0.0, None)
        .map_err(|e| format!("fmi3EnterInitializationMode: {e}"))?;
    set_values(&mut inst, import, &cfg.inputs, "input")?;
    Common::exit_initialization_mode(&mut inst).map_err(|e| format!("fmi3ExitInitializationMode: {e}"))?;
    let mut flags = EventFlags::default();
    loop {
        Common::update_discrete_states(&mut inst, &mut flags).map_err(|e| format!("fmi3UpdateDiscreteStates: {e}"))?;
        if flags.terminate_simulation {
            return Err("the FMU asked to terminate at initialization".into());
        }
        if !flags.discrete_states_need_update {
            break;
        }
    }
    ModelExchange::enter_continuous_time_mode(&mut inst).map_err(|e| format!("fmi3EnterContinuousTimeMode: {e}"))?;
    let nx = ModelExchange::get_number_of_continuous_states(&mut inst)
        .map_err(|e| format!("fmi3GetNumberOfContinuousStates: {e}"))?;
    eprintln!(
        "fmi {} loaded {} (FMI {}) as Model Exchange, {nx} states",
        fmi::built_info::PKG_VERSION,
        import.model_description().model_name,
        Common::get_version(&inst)
    );
    let mut x = vec![0.0; nx];
    ModelExchange::get_continuous_states(&mut inst, &mut x).map_err(|e| format!("fmi3GetContinuousStates: {e}"))?;
    table.row(&mut inst, import, 0.0)?;
    type Me = fmi::fmi3::instance::InstanceME;
    let f = |inst: &mut Me, t: f64, x: &[f64]| -> Result<Vec<f64>, String> {
        ModelExchange::set_time(inst, t).map_err(|e| format!("fmi3SetTime({t}): {e}"))?;
        ModelExchange::set_continuous_states(inst, x)
            .map_err(|e| format!("fmi3SetContinuousStates at t = {t}: {e}"))?;
        let mut dx = vec![0.0; x.len()];
        ModelExchange::get_continuous_state_derivatives(inst, &mut dx)
            .map_err(|e| format!("fmi3GetContinuousStateDerivatives at t = {t}: {e}"))?;
        Ok(dx)
    };
    let accept = |inst: &mut Me, t: f64, x: &[f64]| -> Result<bool, String> {
        ModelExchange::set_time(inst, t).map_err(|e| format!("fmi3SetTime: {e}"))?;
        ModelExchange::set_continuous_states(inst, x).map_err(|e| format!("fmi3SetContinuousStates: {e}"))?;
        let (mut event, mut stop) = (false, false);
        ModelExchange::completed_integrator_step(inst, true, &mut event, &mut stop)
            .map_err(|e| format!("fmi3CompletedIntegratorStep: {e}"))?;
        Ok(event || stop)
    };
    crate::rk4::integrate(&mut inst, &mut x, cfg, f, accept, |inst, t| table.row(inst, import, t))?;
    Common::terminate(&mut inst).map_err(|e| format!("fmi3Terminate: {e}"))?;
    print!("{}", table.text);
    Ok(())
}
