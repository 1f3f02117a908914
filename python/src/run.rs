//! `simulate` and `simulate_many`: runs of `c3p_model::simulate` (what C3P.fmu's Co-Simulation
//! computes, bit for bit) with the GIL released, one run or many on native threads.
//!
//! A run is a [`Spec`] (parameters, grid, inputs) made while holding the GIL; constant inputs
//! then need no Python at all, a callable input takes the GIL at each grid point. A run's
//! result is the same whichever thread runs it: runs share nothing.

use crate::outputs::{flat, names_and_units, N_OUT};
use crate::params::{apply, PyParams};
use c3p_generated::N_CASTERS as N;
use c3p_model::{simulate, Grid, InputSet, ModelParams, Outputs, SimError, Trajectory};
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
        Ok(Spec { mp, grid, drive })
    }
}

/// Why a run failed: the simulation's reason, or the exception of a callable input.
pub enum Failure {
    Sim(SimError),
    Callback(PyErr),
    Panic(String),
}

impl Failure {
    fn reason(&self, py: Python<'_>) -> String {
        match self {
            Failure::Sim(e) => e.to_string(),
            Failure::Callback(e) => {
                format!("the input function raised {}", e.value(py).repr().map(|r| r.to_string()).unwrap_or_default())
            }
            Failure::Panic(m) => format!("internal error (a panic in the runtime): {m}"),
        }
    }

    fn partial(&self) -> Option<&Trajectory> {
        match self {
            Failure::Sim(SimError::Solver { done, .. } | SimError::NonFinite { done, .. }) => Some(done),
            _ => None,
        }
    }
}

/// Inputs that make `simulate` stop at the point where they are set (a non-finite output):
/// how a run ends when its input function raised.
const POISON: InputSet = InputSet { tau: Some([f64::NAN; N]), v_ref: Some([f64::NAN; 3]), a_ref: Some([f64::NAN; 3]) };

/// The outputs as a dict for a `tau(t, outputs)` callable.
fn outputs_dict<'py>(py: Python<'py>, names: &[Py<PyString>], o: &Outputs) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (n, v) in names.iter().zip(flat(o)) {
        d.set_item(n.bind(py), v)?;
    }
    Ok(d)
}

/// Runs `spec` (without the GIL; a callable input takes it per grid point).
pub fn execute(spec: &Spec) -> Result<Trajectory, Failure> {
    let Spec { mp, grid, drive } = spec;
    let mut failed: Option<PyErr> = None;
    let result = match drive {
        Drive::Constant(set) => {
            let mut first = true;
            simulate(mp, grid, |_, _| if std::mem::take(&mut first) { *set } else { InputSet::default() })
        }
        Drive::Torque(f) | Drive::Reference(f) => {
            let torque = matches!(drive, Drive::Torque(_));
            let names: Vec<Py<PyString>> =
                Python::attach(|py| names_and_units().iter().map(|(n, _)| PyString::intern(py, n).unbind()).collect());
            simulate(mp, grid, |t, o| {
                if failed.is_some() {
                    return POISON;
                }
                let set = Python::attach(|py| -> PyResult<InputSet> {
                    let f = f.bind(py);
                    if torque {
                        torques(&f.call1((t, outputs_dict(py, &names, o)?))?)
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
fn execute_caught(spec: &Spec) -> Result<Trajectory, Failure> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(spec))).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(Failure::Panic(msg))
    })
}

/// `(time, data, stats)`: the grid times (s), the outputs as an `(N_OUT, n)` array (row `j`
/// is output `j` of `output_names()`), `(accepted steps, rejected steps, rhs evaluations)`.
fn to_py<'py>(py: Python<'py>, tr: &Trajectory) -> PyResult<Bound<'py, PyTuple>> {
    let n = tr.t.len();
    let mut data = vec![0.0; N_OUT * n];
    for (k, o) in tr.outputs.iter().enumerate() {
        for (j, v) in flat(o).into_iter().enumerate() {
            data[j * n + k] = v;
        }
    }
    let data = Array2::from_shape_vec((N_OUT, n), data).expect("N_OUT x n").into_pyarray(py);
    let time = PyArray1::from_vec(py, tr.t.clone());
    let stats = (tr.stats.accepted, tr.stats.rejected, tr.stats.evaluations);
    PyTuple::new(py, [time.into_any(), data.into_any(), stats.into_pyobject(py)?.into_any()])
}

/// A run's result for Python: `(time, data, stats)`, or `(reason, partial or None)`.
fn outcome<'py>(py: Python<'py>, r: Result<Trajectory, Failure>) -> PyResult<Bound<'py, PyTuple>> {
    match r {
        Ok(tr) => to_py(py, &tr),
        Err(f) => {
            let partial = f.partial().map(|tr| to_py(py, tr)).transpose()?;
            PyTuple::new(py, [f.reason(py).into_pyobject(py)?.into_any(), partial.into_pyobject(py)?.into_any()])
        }
    }
}

/// One run with the GIL released. A callable's exception is raised as it is.
pub fn run_one<'py>(py: Python<'py>, spec: Spec) -> PyResult<Bound<'py, PyTuple>> {
    let r = py.detach(|| execute_caught(&spec));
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
    let slots: Vec<Mutex<Option<Result<Trajectory, Failure>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let (next, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    py.detach(|| {
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let r = execute_caught(&specs[i]);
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
