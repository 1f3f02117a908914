//! `simulate` and `simulate_many`: runs on a communication grid (what C3P.fmu's Co-Simulation
//! computes, bit for bit) with the GIL released, one run or many on native threads.
//!
//! A run is a [`Spec`] (parameters, grid, inputs) made while holding the GIL; constant inputs
//! then need no Python at all, a callable input takes the GIL at each grid point. A run's
//! result is the same whichever thread runs it: runs share nothing.
//!
//! The grid loop is [`grid::grid_run`]: `c3p_model::simulate`'s loop (the same calls of
//! `c3p_model::step::advance` and `c3p_model::outputs` in the same order, so the same bits)
//! without its waste for this use: the outputs of a grid point are computed once, not once for
//! the input function and again after the inputs (they are the same unless inputs were set),
//! and they go straight into the rows of the result instead of a `Vec<Outputs>` that is then
//! transposed. `_model_simulate` runs `c3p_model::simulate` itself, for the test that both
//! give the same bits.
//!
//! With `grid="dense"` (the package's default) and inputs that are functions of t, the run is
//! `c3p_model::simulate_scheduled`'s dense path instead (`dense.rs`): the samples from the
//! integrator's continuous extension, the solver stopping at the inputs' breakpoints only.
//!
//! One concept a file: `spec.rs` (a run: parameters, grid, inputs), `samples.rs` (the samples and
//! an early stop), `grid.rs` (the grid loops), `dense.rs` (the dense path), `threads.rs`
//! (`simulate_many`); here, what drives a run and its outcome for Python.

mod dense;
mod grid;
mod samples;
mod spec;
mod threads;

pub use grid::{integration_seconds, Engine};
pub use samples::{Samples, Stop};
pub use spec::{Options, Spec};
pub use threads::run_many;

use crate::outputs::{flat, names_and_units, slip_flat, slip_names_and_units};
use c3p_generated::N_CASTERS as N;
use c3p_model::{InputSet, Outputs, Sampling};
use grid::{run_grid, slip_run};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use spec::{reference, torques, Drive};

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

/// Runs `spec` through `engine` (without the GIL; a callable input takes it per grid point).
/// `grid="dense"` with inputs that are functions of t runs the dense path ([`dense`]).
pub fn execute(spec: &Spec, engine: Engine) -> Result<Samples, Failure> {
    if spec.sampling == Sampling::Dense && engine == Engine::Lean {
        match dense::schedule(spec) {
            Some(Ok(schedule)) => return dense::run(spec, &schedule).map_err(Failure::Sim),
            Some(Err(e)) => return Err(Failure::Callback(e)),
            None => {} // a tau(t, outputs) callable: it lands
        }
    }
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
pub(super) fn execute_caught(spec: &Spec, engine: Engine) -> Result<Samples, Failure> {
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
pub(super) fn outcome(py: Python<'_>, r: Result<Samples, Failure>) -> PyResult<Bound<'_, PyTuple>> {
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
