//! `simulate` and `simulate_many`: runs on a communication grid (what C3P.fmu's Co-Simulation
//! computes, bit for bit) with the GIL released, one run or many on native threads.
//!
//! A run is a [`Spec`] (parameters, grid, inputs) made while holding the GIL; constant inputs
//! then need no Python at all, a callable input takes the GIL at each grid point. A run's
//! result is the same whichever thread runs it: runs share nothing.
//!
//! The grid loop is [`grid_run`]: `c3p_model::simulate`'s loop (the same calls of
//! `c3p_model::step::advance` and `c3p_model::outputs` in the same order, so the same bits)
//! without its waste for this use: the outputs of a grid point are computed once, not once for
//! the input function and again after the inputs (they are the same unless inputs were set),
//! and they go straight into the rows of the result instead of a `Vec<Outputs>` that is then
//! transposed. `_model_simulate` runs `c3p_model::simulate` itself, for the test that both
//! give the same bits.

use crate::outputs::{flat, names_and_units, slip_flat, slip_names_and_units, N_OUT};
use crate::params::{apply, Contact, PyParams};
use c3p_generated::N_CASTERS as N;
use c3p_model::slip::{self, SlipOutputs, SlipParams, SlipTrajectory};
use c3p_model::solver::Stats;
use c3p_model::step::{advance, Integration};
use c3p_model::{
    outputs, simulate, simulate::non_finite, Grid, InputSet, Inputs, ModelParams, Outputs, SimError, Trajectory,
};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What the master sets at the grid points.
enum Drive {
    /// Set once at `t_start`, then held (mode 1: `v_ref + a_ref (t - t_start)`).
    Constant(InputSet),
    /// `tau(t, outputs) -> torques` at every grid point (mode 0).
    Torque(Py<PyAny>),
    /// `reference(t) -> {"v_ref": ..., "a_ref": ...} or None` at every grid point (mode 1).
    Reference(Py<PyAny>),
}

/// One run: parameters (with the keyword overrides applied), grid and inputs.
pub struct Spec {
    mp: ModelParams,
    /// The slip model's contact, or none (the no-slip C3P).
    contact: Option<Contact>,
    grid: Grid,
    drive: Drive,
}

/// The keyword arguments of `simulate` beside the parameters (shared by every run of
/// `simulate_many`).
#[derive(Clone, Copy)]
pub struct Options<'a, 'py> {
    pub t_end: f64,
    pub t_start: f64,
    pub output_interval: f64,
    pub mode: Option<i32>,
    pub tau: Option<&'a Bound<'py, PyAny>>,
    pub reference: Option<&'a Bound<'py, PyAny>>,
    pub rel_tol: Option<&'a Bound<'py, PyAny>>,
    pub abs_tol: Option<&'a Bound<'py, PyAny>>,
    pub max_step: Option<&'a Bound<'py, PyAny>>,
}

/// `n` finite reals from a sequence, or a ValueError naming `what` and its unit.
fn reals<const K: usize>(what: &str, unit: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; K]> {
    let bad = || {
        PyValueError::new_err(format!(
            "{what} must be a sequence of {K} finite real numbers ({unit}), got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if v.is_instance_of::<PyString>() || v.len().map_err(|_| bad())? != K {
        return Err(bad());
    }
    let mut out = [0.0; K];
    for (k, x) in out.iter_mut().enumerate() {
        *x = v.get_item(k)?.extract::<f64>().map_err(|_| bad())?;
        if !x.is_finite() {
            return Err(bad());
        }
    }
    Ok(out)
}

/// The torques of `tau` (a sequence of N_CASTERS values, N m).
fn torques(v: &Bound<'_, PyAny>) -> PyResult<InputSet> {
    Ok(InputSet { tau: Some(reals::<N>("tau", "N.m", v)?), ..InputSet::default() })
}

/// The reference of a `{"v_ref": [...], "a_ref": [...]}` dict (either key may be absent).
fn reference(v: &Bound<'_, PyAny>) -> PyResult<InputSet> {
    let d = v.cast::<PyDict>().map_err(|_| {
        PyValueError::new_err(format!(
            "reference must be a dict {{\"v_ref\": [3 values], \"a_ref\": [3 values]}} (m/s, m/s, rad/s; m/s2, m/s2, rad/s2), got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    let mut set = InputSet::default();
    for (k, x) in d.iter() {
        match k.extract::<String>().as_deref() {
            Ok("v_ref") => set.v_ref = Some(reals::<3>("reference[\"v_ref\"]", "m/s, m/s, rad/s", &x)?),
            Ok("a_ref") => set.a_ref = Some(reals::<3>("reference[\"a_ref\"]", "m/s2, m/s2, rad/s2", &x)?),
            _ => {
                return Err(PyValueError::new_err(format!("reference takes the keys \"v_ref\" and \"a_ref\", not {k}")))
            }
        }
    }
    Ok(set)
}

impl Spec {
    /// The run of `params` with `opt`, checked (ValueError on anything unusable).
    pub fn new(params: &PyParams, opt: &Options<'_, '_>) -> PyResult<Spec> {
        let mut mp = params.mp;
        if let Some(m) = opt.mode {
            if m != 0 && m != 1 {
                return Err(PyValueError::new_err(format!("mode = {m} must be 0 (torque input) or 1 (velocity loop)")));
            }
            mp.mode = m;
        }
        for (name, v) in [("rel_tol", opt.rel_tol), ("abs_tol", opt.abs_tol), ("max_step", opt.max_step)] {
            if let Some(v) = v.filter(|v| !v.is_none()) {
                apply(&mut mp, name, v)?;
            }
        }
        mp.refresh();
        mp.validate().map_err(PyValueError::new_err)?;
        let contact = params.contact;
        let grid = Grid::new(opt.t_start, opt.t_end, opt.output_interval)
            .map_err(|e| PyValueError::new_err(format!("{e} (t_start, t_end, output_interval)")))?;
        let tau = opt.tau.filter(|v| !v.is_none());
        let refr = opt.reference.filter(|v| !v.is_none());
        let drive = match (mp.mode, tau, refr) {
            (_, Some(_), Some(_)) => {
                return Err(PyValueError::new_err("give tau (mode 0) or reference (mode 1), not both"))
            }
            (1, Some(_), None) => {
                return Err(PyValueError::new_err("tau is the input of mode 0; in mode 1 give reference"))
            }
            (0, None, Some(_)) => {
                return Err(PyValueError::new_err("reference is the input of mode 1; in mode 0 give tau"))
            }
            (_, Some(f), None) if f.is_callable() => Drive::Torque(f.clone().unbind()),
            (_, Some(v), None) => Drive::Constant(torques(v)?),
            (_, None, Some(f)) if f.is_callable() => Drive::Reference(f.clone().unbind()),
            (_, None, Some(v)) => Drive::Constant(reference(v)?),
            (_, None, None) => Drive::Constant(InputSet::default()),
        };
        Ok(Spec { mp, contact, grid, drive })
    }

    /// The slip model's parameters, if the run is of the slip model.
    fn slip(&self) -> Option<SlipParams> {
        self.contact.map(|c| SlipParams { base: self.mp, mu: c.mu, v_c: c.v_c })
    }
}

/// The samples of a run: the grid times and the outputs as the rows of a `(rows, cap)` array
/// (row `j` is output `j` of the model's `output_names()`, sample `k` at column `k`), filled
/// column by column; `len` columns are filled.
pub struct Samples {
    t: Vec<f64>,
    data: Vec<f64>,
    cap: usize,
    rows: usize,
    stats: Stats,
}

impl Samples {
    fn new(cap: usize, rows: usize) -> Samples {
        Samples { t: Vec::with_capacity(cap), data: vec![0.0; rows * cap], cap, rows, stats: Stats::default() }
    }

    fn push(&mut self, t: f64, o: &Outputs) {
        self.push_flat(t, &flat(o));
    }

    /// The samples of a slip model trajectory.
    fn of_slip(tr: &SlipTrajectory) -> Samples {
        let rows = slip_names_and_units().len();
        let mut s = Samples::new(tr.t.len(), rows);
        for (t, o) in tr.t.iter().zip(&tr.outputs) {
            s.push_flat(*t, &slip_flat(o));
        }
        s.stats = tr.stats;
        s
    }

    fn push_flat(&mut self, t: f64, f: &[f64]) {
        debug_assert_eq!(f.len(), self.rows);
        let k = self.t.len();
        assert!(k < self.cap, "more samples than grid points");
        for (j, v) in f.iter().enumerate() {
            self.data[j * self.cap + k] = *v;
        }
        self.t.push(t);
    }

    /// The samples of a `c3p_model::simulate` trajectory.
    fn of_trajectory(tr: &Trajectory) -> Samples {
        let mut s = Samples::new(tr.t.len(), N_OUT);
        for (t, o) in tr.t.iter().zip(&tr.outputs) {
            s.push(*t, o);
        }
        s.stats = tr.stats;
        s
    }

    /// `(time, data, stats)` for Python: the times (s), the `(rows, len)` array of the filled
    /// columns (moved into numpy without a copy when every grid point was reached), the
    /// solver's `(accepted steps, rejected steps, rhs evaluations)`.
    fn into_py(self, py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
        let Samples { t, data, cap, rows, stats } = self;
        let n = t.len();
        let data = if n == cap {
            data
        } else {
            let mut d = Vec::with_capacity(rows * n);
            for row in data.chunks_exact(cap.max(1)).take(rows) {
                d.extend_from_slice(&row[..n]);
            }
            d
        };
        let data = Array2::from_shape_vec((rows, n), data).expect("rows x n").into_pyarray(py);
        let time = PyArray1::from_vec(py, t);
        let stats = (stats.accepted, stats.rejected, stats.evaluations);
        PyTuple::new(py, [time.into_any(), data.into_any(), stats.into_pyobject(py)?.into_any()])
    }
}

/// Why a run stopped early: `c3p_model::SimError`'s message, and the samples up to there (none
/// when the parameters or the grid were refused).
pub struct Stop {
    reason: String,
    partial: Option<Box<Samples>>,
}

impl Stop {
    /// A stop with `error` (whose `done` is not used: `partial` holds the samples).
    fn at(error: SimError, partial: Samples) -> Stop {
        Stop { reason: error.to_string(), partial: Some(Box::new(partial)) }
    }
}

/// No samples, for the `done` of a [`SimError`] that is only formatted.
fn nothing() -> Box<Trajectory> {
    Box::new(Trajectory { t: Vec::new(), outputs: Vec::new(), stats: Stats::default() })
}

/// `c3p_model::simulate(mp, grid, drive)` as [`Samples`]: the same calls in the same order
/// (parameters refreshed and validated, the start, at each grid point `drive(t_k, outputs
/// before the inputs)`, the inputs it sets, the outputs after them, then `advance` to the next
/// point), so the same bits, with each point's outputs computed once: when `drive` sets
/// nothing the outputs after the inputs are those before (the same function of the same
/// values), so they are evaluated again only when it set something.
pub fn grid_run(
    mp: &ModelParams,
    grid: &Grid,
    mut drive: impl FnMut(f64, &Outputs) -> InputSet,
) -> Result<Samples, Stop> {
    let mut mp = *mp;
    mp.refresh();
    mp.validate().map_err(|m| Stop { reason: SimError::<Trajectory>::Params(m).to_string(), partial: None })?;
    let mut inp = Inputs::new(grid.t_start);
    let mut run = Integration::start(&mp, grid.t_start);
    let n = grid.steps();
    let mut out = Samples::new(n + 1, N_OUT);
    let mut o = outputs(&mp, &inp, run.t, &run.y);
    for k in 0..=n {
        let set = drive(run.t, &o);
        if set != InputSet::default() {
            set.apply(&mut inp, run.t);
            run.fsal = None;
            o = outputs(&mp, &inp, run.t, &run.y);
        }
        // One pass over the flat outputs; `non_finite` (the model's check, by group) names the
        // first bad one only when there is one.
        let f = flat(&o);
        if !f.iter().all(|v| v.is_finite()) {
            let name = non_finite(&o).expect("a non-finite output is in a group");
            return Err(Stop::at(SimError::NonFinite { t: run.t, name, done: nothing() }, out));
        }
        out.push_flat(run.t, &f);
        if k == n {
            break;
        }
        let t_end = grid.at(k + 1);
        if let Err(error) = advance(&mp, &inp, &mut run, t_end, &mut out.stats) {
            return Err(Stop::at(SimError::Solver { t_end, error, done: nothing() }, out));
        }
        o = outputs(&mp, &inp, run.t, &run.y);
    }
    Ok(out)
}

/// Which loop runs a [`Spec`]: [`grid_run`] (what `simulate` uses), or `c3p_model::simulate`
/// itself (`_model_simulate`, only to test that both give the same bits).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    Lean,
    Model,
}

fn run_grid(
    engine: Engine,
    mp: &ModelParams,
    grid: &Grid,
    drive: impl FnMut(f64, &Outputs) -> InputSet,
) -> Result<Samples, Stop> {
    match engine {
        Engine::Lean => grid_run(mp, grid, drive),
        Engine::Model => simulate(mp, grid, drive).map(|tr| Samples::of_trajectory(&tr)).map_err(|e| {
            let partial = match &e {
                SimError::Solver { done, .. } | SimError::NonFinite { done, .. } => {
                    Some(Box::new(Samples::of_trajectory(done)))
                }
                _ => None,
            };
            Stop { reason: e.to_string(), partial }
        }),
    }
}

/// Why a run failed: the simulation's reason, or the exception of a callable input.
pub enum Failure {
    Sim(Stop),
    Callback(PyErr),
    Panic(String),
}

impl Failure {
    fn reason(&self, py: Python<'_>) -> String {
        match self {
            Failure::Sim(s) => s.reason.clone(),
            Failure::Callback(e) => {
                format!("the input function raised {}", e.value(py).repr().map(|r| r.to_string()).unwrap_or_default())
            }
            Failure::Panic(m) => format!("internal error (a panic in the runtime): {m}"),
        }
    }

    fn into_partial(self) -> Option<Box<Samples>> {
        match self {
            Failure::Sim(s) => s.partial,
            _ => None,
        }
    }
}

/// Inputs that make `simulate` stop at the point where they are set (a non-finite output):
/// how a run ends when its input function raised.
const POISON: InputSet = InputSet { tau: Some([f64::NAN; N]), v_ref: Some([f64::NAN; 3]), a_ref: Some([f64::NAN; 3]) };

/// The outputs as a dict for a `tau(t, outputs)` callable.
fn outputs_dict<'py>(py: Python<'py>, names: &[Py<PyString>], values: &[f64]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (n, v) in names.iter().zip(values) {
        d.set_item(n.bind(py), *v)?;
    }
    Ok(d)
}

/// The slip model's run (`c3p_model::slip::simulate`, Rodas4) as [`Samples`].
fn slip_run(sp: &SlipParams, grid: &Grid, drive: impl FnMut(f64, &SlipOutputs) -> InputSet) -> Result<Samples, Stop> {
    slip::simulate(sp, grid, drive).map(|tr| Samples::of_slip(&tr)).map_err(|e| {
        let partial = match &e {
            SimError::Solver { done, .. } | SimError::NonFinite { done, .. } => Some(Box::new(Samples::of_slip(done))),
            _ => None,
        };
        Stop { reason: e.to_string(), partial }
    })
}

/// Runs `spec` through `engine` (without the GIL; a callable input takes it per grid point).
pub fn execute(spec: &Spec, engine: Engine) -> Result<Samples, Failure> {
    match spec.slip() {
        None => drive_with(
            spec,
            names_and_units(),
            |o: &Outputs| flat(o).to_vec(),
            |d| run_grid(engine, &spec.mp, &spec.grid, d),
        ),
        Some(sp) => drive_with(spec, slip_names_and_units(), slip_flat, |d| slip_run(&sp, &spec.grid, d)),
    }
}

/// `run` with the master of `spec.drive`: constant inputs set once, or a callable asked at each
/// grid point (`tau(t, outputs)` gets the outputs by `names`, flattened by `flat`).
fn drive_with<O>(
    spec: &Spec,
    names: Vec<(String, &'static str)>,
    flat: impl Fn(&O) -> Vec<f64>,
    run: impl FnOnce(&mut dyn FnMut(f64, &O) -> InputSet) -> Result<Samples, Stop>,
) -> Result<Samples, Failure> {
    let mut failed: Option<PyErr> = None;
    let result = match &spec.drive {
        Drive::Constant(set) => {
            let mut first = true;
            run(&mut |_, _| if std::mem::take(&mut first) { *set } else { InputSet::default() })
        }
        Drive::Torque(f) | Drive::Reference(f) => {
            let torque = matches!(spec.drive, Drive::Torque(_));
            let names: Vec<Py<PyString>> =
                Python::attach(|py| names.iter().map(|(n, _)| PyString::intern(py, n).unbind()).collect());
            run(&mut |t, o| {
                if failed.is_some() {
                    return POISON;
                }
                let set = Python::attach(|py| -> PyResult<InputSet> {
                    let f = f.bind(py);
                    if torque {
                        torques(&f.call1((t, outputs_dict(py, &names, &flat(o))?))?)
                    } else {
                        let r = f.call1((t,))?;
                        if r.is_none() {
                            Ok(InputSet::default())
                        } else {
                            reference(&r)
                        }
                    }
                });
                set.unwrap_or_else(|e| {
                    failed = Some(e);
                    POISON
                })
            })
        }
    };
    match (failed, result) {
        (Some(e), _) => Err(Failure::Callback(e)),
        (None, r) => r.map_err(Failure::Sim),
    }
}

/// [`execute`] with a panic caught as a failure of this run only.
fn execute_caught(spec: &Spec, engine: Engine) -> Result<Samples, Failure> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(spec, engine))).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(Failure::Panic(msg))
    })
}

/// A run's result for Python: `(time, data, stats)`, or `(reason, partial or None)`.
fn outcome(py: Python<'_>, r: Result<Samples, Failure>) -> PyResult<Bound<'_, PyTuple>> {
    match r {
        Ok(s) => s.into_py(py),
        Err(f) => {
            let reason = f.reason(py);
            let partial = f.into_partial().map(|s| s.into_py(py)).transpose()?;
            PyTuple::new(py, [reason.into_pyobject(py)?.into_any(), partial.into_pyobject(py)?.into_any()])
        }
    }
}

/// One run with the GIL released. A callable's exception is raised as it is.
pub fn run_one(py: Python<'_>, spec: Spec, engine: Engine) -> PyResult<Bound<'_, PyTuple>> {
    let r = py.detach(|| execute_caught(&spec, engine));
    match r {
        Err(Failure::Callback(e)) => Err(e),
        r => outcome(py, r),
    }
}

/// The runs on `threads` native threads (the GIL released), results in order. With `progress`
/// and stderr a terminal, a line counts the finished runs.
pub fn run_many<'py>(
    py: Python<'py>,
    specs: Vec<Spec>,
    threads: usize,
    progress: bool,
) -> PyResult<Vec<Bound<'py, PyTuple>>> {
    let n = specs.len();
    let threads = threads.clamp(1, n.max(1));
    let show = progress && n > 1 && std::io::stderr().is_terminal();
    let slots: Vec<Mutex<Option<Result<Samples, Failure>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let (next, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    py.detach(|| {
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let r = execute_caught(&specs[i], Engine::Lean);
                    *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    done.fetch_add(1, Ordering::Release);
                });
            }
            if show {
                let t0 = Instant::now();
                loop {
                    let k = done.load(Ordering::Acquire);
                    let mut err = std::io::stderr().lock();
                    let _ = write!(
                        err,
                        "\rc3p.simulate_many: {k}/{n} runs, {threads} threads, {:.1} s",
                        t0.elapsed().as_secs_f64()
                    );
                    if k == n {
                        let _ = writeln!(err);
                        break;
                    }
                    drop(err);
                    std::thread::sleep(Duration::from_millis(200));
                }
            }
        })
    });
    slots
        .into_iter()
        .map(|m| {
            let r = m.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every run finished");
            outcome(py, r)
        })
        .collect()
}

/// The bench's floor of a run: seconds (best of `repeats`) and right-hand-side evaluations of
/// only the integration of `spec` over its grid, `advance` from point to point as C3P.fmu's
/// doStep runs it, with the inputs set once at the start and no outputs, no samples, no Python.
/// Any run on this grid costs at least this, whatever drives it (fmpy or `simulate`). Only for
/// constant inputs; the integration is checked to be the one `simulate` makes (its counts).
pub fn integration_seconds(spec: &Spec, repeats: usize) -> Result<(f64, u64), String> {
    let Spec { mp, grid, drive, contact } = spec;
    if contact.is_some() {
        return Err("the integration floor is the no-slip model's".into());
    }
    let Drive::Constant(set) = drive else {
        return Err("the integration floor needs constant inputs (no callable)".into());
    };
    let mut mp = *mp;
    mp.refresh();
    mp.validate()?;
    let once = || -> Result<Stats, String> {
        let mut inp = Inputs::new(grid.t_start);
        let mut run = Integration::start(&mp, grid.t_start);
        let mut stats = Stats::default();
        if *set != InputSet::default() {
            set.apply(&mut inp, run.t);
        }
        for k in 0..grid.steps() {
            let t_end = grid.at(k + 1);
            advance(&mp, &inp, &mut run, t_end, &mut stats)
                .map_err(|e| format!("the step to t = {t_end:?} s failed: {e}"))?;
        }
        std::hint::black_box(&run);
        Ok(stats)
    };
    let mut best = f64::INFINITY;
    let mut evaluations = 0;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let stats = once()?;
        best = best.min(t0.elapsed().as_secs_f64());
        evaluations = stats.evaluations;
    }
    Ok((best, evaluations))
}
