//! A second FMI 2.0 and FMI 3.0 master for C3P.fmu and C3P3.fmu that we did not write the
//! importer of: the FMU is unzipped, its `modelDescription.xml` parsed and `C3P.so` loaded by the
//! crates.io `fmi` crate (rust-fmi, features `fmi2` and `fmi3`).  This program only chooses the
//! values, steps the FMU with a fixed communication step and prints CSV.  The FMI version is read
//! from the FMU (`fmi::import::peek_descr_path`); for FMI 3.0 see `fmi3.rs` (names `NAME` and
//! `NAME[i]` of arrays).
//!
//! ```text
//! c3p-rust-fmi-client FMU [--scenario torque|fig9p] [--param NAME=VALUE]... [--input NAME=VALUE]...
//!                         [--t-end T] [--step H] [--outputs NAME,NAME,...]
//!                         [--interface cs|me] [--substeps K]
//! ```
//!
//! * `--interface me`: Model Exchange. This program is then the solver: classical Runge–Kutta
//!   (RK4) with `K` substeps per output step (default 10), through `fmi2SetTime`,
//!   `fmi2SetContinuousStates`, `fmi2GetDerivatives` and `fmi2CompletedIntegratorStep`.
//!
//! * `--scenario` presets (applied first, the other options override them):
//!   `torque`: mode 0, theta_s_0 = (45, -45, 90) deg, tau = (0.5, -0.3, 0.2) N m;
//!   `fig9p`: mode 1, theta_s_0 = (135, 135.5, 134.5) deg, v_ref = (0.5, 0.5, 0)
//!   (FMI 3.0: X_dot_ref, Y_dot_ref, phi_dot_ref).
//!   Both run 2 s with 10 ms steps.
//! * `--param`: set after `fmi2SetupExperiment`, before `fmi2EnterInitializationMode`
//!   (Integer variables such as `mode` through `fmi2SetInteger`, the rest through `fmi2SetReal`).
//!   FMI 3.0: before `fmi3EnterInitializationMode`, Int32 through `fmi3SetInt32`.
//! * `--input`: set in initialization mode and then held (never re-set).
//! * Steps: `fmi2DoStep(k*h, h)` for k = 0..n-1 with n = round(t_end / h).
//! * Output: a header `time,<outputs>` and one row after initialization and after every step,
//!   `time = k*h`, values printed with Rust's shortest round-trip formatting (exact as f64).
//!
//! FMU log messages (through the `fmi` crate's logger, which forwards to the `log` crate) go to
//! stderr.  Exit code 0 on success, 1 on any FMI error (message on stderr).

use std::process::ExitCode;

mod fmi3;
mod rk4;

use fmi::EventFlags;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, ModelExchange};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::traits::FmiImport;

const DEFAULT_OUTPUTS: &[&str] = &[
    "X",
    "Y",
    "phi",
    "v[1]",
    "v[2]",
    "v[3]",
    "theta_s[1]",
    "theta_s[2]",
    "theta_s[3]",
    "tau_applied[1]",
    "tau_applied[2]",
    "tau_applied[3]",
];

/// Writes the FMU's log messages (forwarded by `fmi` through the `log` crate) to stderr.
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        eprintln!("[{} {}] {}", record.level(), record.target(), record.args());
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

/// The command line as given; [`Args::config`] applies the preset for the FMU's FMI version.
#[derive(Debug, Default)]
struct Args {
    fmu: String,
    scenario: Option<String>,
    params: Vec<(String, f64)>,
    inputs: Vec<(String, f64)>,
    t_end: Option<f64>,
    step: Option<f64>,
    outputs: Option<Vec<String>>,
    model_exchange: bool,
    substeps: u32,
}

#[derive(Debug, Default)]
struct Config {
    fmu: String,
    params: Vec<(String, f64)>,
    inputs: Vec<(String, f64)>,
    t_end: f64,
    step: f64,
    outputs: Vec<String>,
    model_exchange: bool,
    substeps: u32,
}

fn set_kv(list: &mut Vec<(String, f64)>, name: &str, value: f64) {
    list.retain(|(n, _)| n != name);
    list.push((name.to_owned(), value));
}

fn preset(cfg: &mut Config, name: &str, fmi3: bool) -> Result<(), String> {
    let deg = |x: f64| x.to_radians();
    let v_ref = if fmi3 { ["X_dot_ref", "Y_dot_ref", "phi_dot_ref"] } else { ["v_ref[1]", "v_ref[2]", "v_ref[3]"] };
    let (mode, th, inputs): (f64, [f64; 3], Vec<(&str, f64)>) = match name {
        "torque" => (0.0, [deg(45.0), deg(-45.0), deg(90.0)], vec![("tau[1]", 0.5), ("tau[2]", -0.3), ("tau[3]", 0.2)]),
        "fig9p" => (1.0, [deg(135.0), deg(135.5), deg(134.5)], vec![(v_ref[0], 0.5), (v_ref[1], 0.5), (v_ref[2], 0.0)]),
        other => return Err(format!("unknown scenario {other:?} (torque, fig9p)")),
    };
    set_kv(&mut cfg.params, "mode", mode);
    for (i, v) in th.iter().enumerate() {
        set_kv(&mut cfg.params, &format!("theta_s_0[{}]", i + 1), *v);
    }
    for (n, v) in inputs {
        set_kv(&mut cfg.inputs, n, v);
    }
    cfg.t_end = 2.0;
    cfg.step = 0.01;
    Ok(())
}

fn parse_kv(s: &str) -> Result<(String, f64), String> {
    let (n, v) = s.split_once('=').ok_or_else(|| format!("expected NAME=VALUE, got {s:?}"))?;
    let v: f64 = v.trim().parse().map_err(|e| format!("bad value in {s:?}: {e}"))?;
    Ok((n.trim().to_owned(), v))
}

impl Args {
    /// The run: defaults, then the preset (with the FMU's names), then the options given.
    fn config(&self, fmi3: bool) -> Result<Config, String> {
        let defaults = if fmi3 { fmi3::DEFAULT_OUTPUTS } else { DEFAULT_OUTPUTS };
        let mut cfg = Config {
            fmu: self.fmu.clone(),
            t_end: 2.0,
            step: 0.01,
            outputs: defaults.iter().map(|s| s.to_string()).collect(),
            model_exchange: self.model_exchange,
            substeps: self.substeps,
            ..Default::default()
        };
        if let Some(sc) = &self.scenario {
            preset(&mut cfg, sc, fmi3)?;
        }
        for (n, v) in &self.params {
            set_kv(&mut cfg.params, n, *v);
        }
        for (n, v) in &self.inputs {
            set_kv(&mut cfg.inputs, n, *v);
        }
        cfg.t_end = self.t_end.unwrap_or(cfg.t_end);
        cfg.step = self.step.unwrap_or(cfg.step);
        if let Some(o) = &self.outputs {
            cfg.outputs = o.clone();
        }
        if !(cfg.step > 0.0 && cfg.step.is_finite() && cfg.t_end >= 0.0 && cfg.t_end.is_finite()) {
            return Err("need --step > 0 and --t-end >= 0".into());
        }
        Ok(cfg)
    }
}

fn parse_args() -> Result<Args, String> {
    let mut cfg = Args { substeps: 10, ..Default::default() };
    let mut args = std::env::args().skip(1);
    let mut fmu = None;
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--scenario" => {
                let name = val()?;
                if !matches!(name.as_str(), "torque" | "fig9p") {
                    return Err(format!("unknown scenario {name:?} (torque, fig9p)"));
                }
                cfg.scenario = Some(name);
            }
            "--param" => {
                let (n, v) = parse_kv(&val()?)?;
                set_kv(&mut cfg.params, &n, v);
            }
            "--input" => {
                let (n, v) = parse_kv(&val()?)?;
                set_kv(&mut cfg.inputs, &n, v);
            }
            "--t-end" => cfg.t_end = Some(val()?.parse().map_err(|e| format!("--t-end: {e}"))?),
            "--step" => cfg.step = Some(val()?.parse().map_err(|e| format!("--step: {e}"))?),
            "--interface" => {
                cfg.model_exchange = match val()?.as_str() {
                    "cs" => false,
                    "me" => true,
                    other => return Err(format!("--interface: {other:?} (cs, me)")),
                }
            }
            "--substeps" => {
                cfg.substeps = val()?.parse().map_err(|e| format!("--substeps: {e}"))?;
                if cfg.substeps == 0 {
                    return Err("--substeps must be >= 1".into());
                }
            }
            "--outputs" => {
                cfg.outputs = Some(val()?.split(',').map(|s| s.trim().to_owned()).collect());
            }
            "-h" | "--help" => {
                return Err("usage: c3p-rust-fmi-client FMU [--scenario torque|fig9p] \
                            [--param NAME=VALUE]... [--input NAME=VALUE]... [--t-end T] \
                            [--step H] [--outputs A,B,...]"
                    .into());
            }
            s if s.starts_with("--") => return Err(format!("unknown option {s}")),
            s => {
                if fmu.replace(s.to_owned()).is_some() {
                    return Err("more than one FMU given".into());
                }
            }
        }
    }
    cfg.fmu = fmu.ok_or("no FMU given")?;
    Ok(cfg)
}

enum Kind {
    Real,
    Integer,
}

fn lookup(import: &Fmi2Import, name: &str) -> Result<(u32, Kind), String> {
    let var = import.model_description().model_variable_by_name(name).map_err(|e| format!("{name}: {e}"))?;
    let kind = match var.elem {
        ScalarVariableElement::Real(_) => Kind::Real,
        ScalarVariableElement::Integer(_) => Kind::Integer,
        _ => return Err(format!("{name}: only Real and Integer variables are supported")),
    };
    Ok((var.value_reference, kind))
}

fn set_values(inst: &mut impl Common, import: &Fmi2Import, values: &[(String, f64)], what: &str) -> Result<(), String> {
    for (name, v) in values {
        let (vr, kind) = lookup(import, name)?;
        match kind {
            Kind::Real => inst.set_real(&[vr], &[*v]),
            Kind::Integer => {
                if v.fract() != 0.0 {
                    return Err(format!("{name} is an Integer, got {v}"));
                }
                inst.set_integer(&[vr], &[*v as i32])
            }
        }
        .map_err(|e| format!("fmi2Set {what} {name} = {v}: {e}"))?;
    }
    Ok(())
}

/// The CSV header and one row of outputs.
struct Table {
    vrs: Vec<u32>,
    vals: Vec<f64>,
    text: String,
}

impl Table {
    fn new(import: &Fmi2Import, cfg: &Config) -> Result<Table, String> {
        let vrs = cfg.outputs.iter().map(|n| lookup(import, n).map(|(vr, _)| vr)).collect::<Result<Vec<_>, _>>()?;
        let mut text = String::from("time");
        for name in &cfg.outputs {
            text.push(',');
            text.push_str(name);
        }
        text.push('\n');
        Ok(Table { vals: vec![0.0; vrs.len()], vrs, text })
    }

    fn row(&mut self, inst: &mut impl Common, t: f64) -> Result<(), String> {
        inst.get_real(&self.vrs, &mut self.vals).map_err(|e| format!("fmi2GetReal at t = {t}: {e}"))?;
        self.text.push_str(&format!("{t:?}"));
        for v in &self.vals {
            self.text.push_str(&format!(",{v:?}"));
        }
        self.text.push('\n');
        Ok(())
    }
}

/// Model Exchange: RK4 over the FMU's derivatives.
fn run_me(cfg: &Config, import: &Fmi2Import) -> Result<(), String> {
    let mut table = Table::new(import, cfg)?;
    let mut inst = import
        .instantiate_me("c3p-rust-fmi", false, true)
        .map_err(|e| format!("fmi2Instantiate (ModelExchange): {e}"))?;
    let nx = import.model_description().num_states();
    eprintln!(
        "fmi {} loaded {} as Model Exchange, {nx} states",
        fmi::built_info::PKG_VERSION,
        import.model_description().model_name
    );
    inst.setup_experiment(None, 0.0, None).map_err(|e| format!("fmi2SetupExperiment: {e}"))?;
    set_values(&mut inst, import, &cfg.params, "parameter")?;
    Common::enter_initialization_mode(&mut inst).map_err(|e| format!("fmi2EnterInitializationMode: {e}"))?;
    set_values(&mut inst, import, &cfg.inputs, "input")?;
    Common::exit_initialization_mode(&mut inst).map_err(|e| format!("fmi2ExitInitializationMode: {e}"))?;
    let mut flags = EventFlags::default();
    loop {
        ModelExchange::new_discrete_states(&mut inst, &mut flags).map_err(|e| format!("fmi2NewDiscreteStates: {e}"))?;
        if !flags.discrete_states_need_update {
            break;
        }
    }
    ModelExchange::enter_continuous_time_mode(&mut inst).map_err(|e| format!("fmi2EnterContinuousTimeMode: {e}"))?;
    let mut x = vec![0.0; nx];
    ModelExchange::get_continuous_states(&mut inst, &mut x).map_err(|e| format!("fmi2GetContinuousStates: {e}"))?;
    table.row(&mut inst, 0.0)?;
    let f = |inst: &mut fmi::fmi2::instance::InstanceME, t: f64, x: &[f64]| -> Result<Vec<f64>, String> {
        ModelExchange::set_time(inst, t).map_err(|e| format!("fmi2SetTime({t}): {e}"))?;
        ModelExchange::set_continuous_states(inst, x)
            .map_err(|e| format!("fmi2SetContinuousStates at t = {t}: {e}"))?;
        let mut dx = vec![0.0; x.len()];
        ModelExchange::get_derivatives(inst, &mut dx).map_err(|e| format!("fmi2GetDerivatives at t = {t}: {e}"))?;
        Ok(dx)
    };
    let accept = |inst: &mut fmi::fmi2::instance::InstanceME, t: f64, x: &[f64]| -> Result<bool, String> {
        ModelExchange::set_time(inst, t).map_err(|e| format!("fmi2SetTime: {e}"))?;
        ModelExchange::set_continuous_states(inst, x).map_err(|e| format!("fmi2SetContinuousStates: {e}"))?;
        let (mut event, mut stop) = (false, false);
        ModelExchange::completed_integrator_step(inst, true, &mut event, &mut stop)
            .map_err(|e| format!("fmi2CompletedIntegratorStep: {e}"))?;
        Ok(event || stop)
    };
    rk4::integrate(&mut inst, &mut x, cfg, f, accept, |inst, t| table.row(inst, t))?;
    Common::terminate(&mut inst).map_err(|e| format!("fmi2Terminate: {e}"))?;
    print!("{}", table.text);
    Ok(())
}

fn run(args: &Args) -> Result<(), String> {
    let version = fmi::import::peek_descr_path(&args.fmu).map_err(|e| format!("read {}: {e}", args.fmu))?.fmi_version;
    match version.split('.').next() {
        Some("3") => fmi3::run(&args.config(true)?),
        Some("2") => run_fmi2(&args.config(false)?),
        _ => Err(format!("{}: fmiVersion {version:?} (2.0 or 3.0 supported)", args.fmu)),
    }
}

fn run_fmi2(cfg: &Config) -> Result<(), String> {
    let import: Fmi2Import = fmi::import::from_path(&cfg.fmu).map_err(|e| format!("import {}: {e}", cfg.fmu))?;
    if cfg.model_exchange {
        return run_me(cfg, &import);
    }
    let mut table = Table::new(&import, cfg)?;

    let mut inst = import.instantiate_cs("c3p-rust-fmi", false, true).map_err(|e| format!("fmi2Instantiate: {e}"))?;
    eprintln!(
        "fmi {} loaded {} (FMI {}, guid {}), platform {}",
        fmi::built_info::PKG_VERSION,
        import.model_description().model_name,
        Common::get_version(&inst),
        import.model_description().guid,
        inst.get_types_platform()
    );

    inst.setup_experiment(None, 0.0, None).map_err(|e| format!("fmi2SetupExperiment: {e}"))?;
    set_values(&mut inst, &import, &cfg.params, "parameter")?;
    Common::enter_initialization_mode(&mut inst).map_err(|e| format!("fmi2EnterInitializationMode: {e}"))?;
    set_values(&mut inst, &import, &cfg.inputs, "input")?;
    Common::exit_initialization_mode(&mut inst).map_err(|e| format!("fmi2ExitInitializationMode: {e}"))?;

    let n = (cfg.t_end / cfg.step).round() as u64;
    table.row(&mut inst, 0.0)?;
    for k in 0..n {
        let t = k as f64 * cfg.step;
        inst.do_step(t, cfg.step, true).map_err(|e| format!("fmi2DoStep({t}, {}): {e}", cfg.step))?;
        table.row(&mut inst, (k + 1) as f64 * cfg.step)?;
    }
    Common::terminate(&mut inst).map_err(|e| format!("fmi2Terminate: {e}"))?;
    print!("{}", table.text);
    Ok(())
}

fn main() -> ExitCode {
    let _ = log::set_logger(&LOGGER).map(|()| log::set_max_level(log::LevelFilter::Info));
    let cfg = match parse_args() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match run(&cfg) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
