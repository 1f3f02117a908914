//! # c3p-python — the extension module `c3p._native` of the Python package `c3p`
//!
//! The C3P model runtime of C3P.fmu ([`c3p_model`]) for numpy: runs on a communication grid
//! through [`c3p_model::simulate()`] (bit for bit what the FMU's Co-Simulation computes), batches
//! of runs on native threads, and the Model Exchange right-hand side with its exact Jacobians.
//! The GIL is released while Rust runs. The public API and its documentation are in
//! `python/c3p/__init__.py` (normative: `python-api.md` of the specs); this module is its
//! engine and is not meant to be imported on its own.

mod outputs;
mod params;
mod run;
mod tangent;

use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use params::PyParams;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use run::{Engine, Options, Spec};

/// The options of a run from the arguments of `simulate` / `simulate_many`.
#[allow(clippy::too_many_arguments)]
fn options<'a, 'py>(
    t_end: f64,
    t_start: f64,
    output_interval: f64,
    mode: Option<i32>,
    tau: &'a Option<Bound<'py, PyAny>>,
    reference: &'a Option<Bound<'py, PyAny>>,
    rel_tol: &'a Option<Bound<'py, PyAny>>,
    abs_tol: &'a Option<Bound<'py, PyAny>>,
    max_step: &'a Option<Bound<'py, PyAny>>,
    grid: &'a str,
) -> Options<'a, 'py> {
    Options {
        t_end,
        t_start,
        output_interval,
        mode,
        tau: tau.as_ref(),
        reference: reference.as_ref(),
        rel_tol: rel_tol.as_ref(),
        abs_tol: abs_tol.as_ref(),
        max_step: max_step.as_ref(),
        grid,
    }
}

/// One run: `(time, data, stats)` or, if it failed, `(reason, partial or None)`. `grid`:
/// "dense" (samples from the integrator's continuous extension) or "land" (the solver stops at
/// every sample, C3P.fmu's Co-Simulation bit for bit; the default here, the package's is dense).
#[pyfunction]
#[pyo3(signature = (params, t_end, t_start, output_interval, mode, tau, reference, rel_tol, abs_tol, max_step, grid="land"))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyParams>,
    t_end: f64,
    t_start: f64,
    output_interval: f64,
    mode: Option<i32>,
    tau: Option<Bound<'py, PyAny>>,
    reference: Option<Bound<'py, PyAny>>,
    rel_tol: Option<Bound<'py, PyAny>>,
    abs_tol: Option<Bound<'py, PyAny>>,
    max_step: Option<Bound<'py, PyAny>>,
    grid: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let opt = options(t_end, t_start, output_interval, mode, &tau, &reference, &rel_tol, &abs_tol, &max_step, grid);
    run::run_one(py, Spec::new(params.get(), &opt)?, Engine::Lean)
}

/// As [`simulate`], through `c3p_model::simulate` itself instead of the package's grid loop
/// (`run::grid_run`): for the test that both give the same bits.
#[pyfunction]
#[pyo3(signature = (params, t_end, t_start, output_interval, mode, tau, reference, rel_tol, abs_tol, max_step))]
#[allow(clippy::too_many_arguments)]
fn _model_simulate<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyParams>,
    t_end: f64,
    t_start: f64,
    output_interval: f64,
    mode: Option<i32>,
    tau: Option<Bound<'py, PyAny>>,
    reference: Option<Bound<'py, PyAny>>,
    rel_tol: Option<Bound<'py, PyAny>>,
    abs_tol: Option<Bound<'py, PyAny>>,
    max_step: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let opt = options(t_end, t_start, output_interval, mode, &tau, &reference, &rel_tol, &abs_tol, &max_step, "land");
    run::run_one(py, Spec::new(params.get(), &opt)?, Engine::Model)
}

/// Seconds (best of `repeats`) and right-hand-side evaluations of the bare integration of a
/// run with constant inputs on its grid, without outputs or samples (for the bench: the floor
/// of any run on that grid, fmpy's or `simulate`'s).
#[pyfunction]
#[pyo3(signature = (params, t_end, t_start, output_interval, mode, tau, reference, rel_tol, abs_tol, max_step, repeats))]
#[allow(clippy::too_many_arguments)]
fn _integration_seconds<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyParams>,
    t_end: f64,
    t_start: f64,
    output_interval: f64,
    mode: Option<i32>,
    tau: Option<Bound<'py, PyAny>>,
    reference: Option<Bound<'py, PyAny>>,
    rel_tol: Option<Bound<'py, PyAny>>,
    abs_tol: Option<Bound<'py, PyAny>>,
    max_step: Option<Bound<'py, PyAny>>,
    repeats: usize,
) -> PyResult<(f64, u64)> {
    let opt = options(t_end, t_start, output_interval, mode, &tau, &reference, &rel_tol, &abs_tol, &max_step, "land");
    let spec = Spec::new(params.get(), &opt)?;
    py.detach(|| run::integration_seconds(&spec, repeats)).map_err(PyValueError::new_err)
}

/// Many runs with the same options on `threads` native threads: a list of what [`simulate`]
/// returns, in order.
#[pyfunction]
#[pyo3(signature = (params, t_end, t_start, output_interval, mode, tau, reference, rel_tol, abs_tol, max_step, threads, progress, grid="land"))]
#[allow(clippy::too_many_arguments)]
fn simulate_many<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyList>,
    t_end: f64,
    t_start: f64,
    output_interval: f64,
    mode: Option<i32>,
    tau: Option<Bound<'py, PyAny>>,
    reference: Option<Bound<'py, PyAny>>,
    rel_tol: Option<Bound<'py, PyAny>>,
    abs_tol: Option<Bound<'py, PyAny>>,
    max_step: Option<Bound<'py, PyAny>>,
    threads: Option<usize>,
    progress: bool,
    grid: &str,
) -> PyResult<Vec<Bound<'py, PyTuple>>> {
    let opt = options(t_end, t_start, output_interval, mode, &tau, &reference, &rel_tol, &abs_tol, &max_step, grid);
    let mut specs = Vec::with_capacity(params.len());
    for (i, p) in params.iter().enumerate() {
        let p = p
            .cast::<PyParams>()
            .map_err(|_| PyValueError::new_err(format!("params[{i}] is not a c3p.Params but {}", p.get_type())))?;
        specs.push(Spec::new(p.get(), &opt).map_err(|e| PyValueError::new_err(format!("run {i}: {}", e.value(py))))?);
    }
    let threads = match threads {
        Some(0) => return Err(PyValueError::new_err("threads must be >= 1 (None: all cores)")),
        Some(t) => t,
        None => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
    };
    run::run_many(py, specs, threads, progress)
}

#[pyfunction]
#[pyo3(signature = (x, u, params, mode=None))]
fn rhs<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    params: &Bound<'py, PyParams>,
    mode: Option<i32>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    tangent::rhs(py, x, u, params.get(), mode)
}

#[pyfunction]
#[pyo3(signature = (x, u, params, mode=None))]
fn jacobian<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    params: &Bound<'py, PyParams>,
    mode: Option<i32>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    tangent::jacobian(py, x, u, params.get(), mode)
}

#[pyfunction]
#[pyo3(signature = (x, u, params, mode=None))]
fn linearize<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    params: &Bound<'py, PyParams>,
    mode: Option<i32>,
) -> PyResult<[Bound<'py, PyArrayDyn<f64>>; 4]> {
    tangent::linearize(py, x, u, params.get(), mode)
}

/// Seconds per state of the bare runtime right-hand side over the points (for the bench).
#[pyfunction]
#[pyo3(signature = (x, u, params, mode=None, repeats=5))]
fn _bare_rhs_seconds<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    params: &Bound<'py, PyParams>,
    mode: Option<i32>,
    repeats: usize,
) -> PyResult<f64> {
    tangent::bare_rhs_seconds(py, x, u, params.get(), mode, repeats)
}

/// `[(name, unit)]` of the outputs, in the order of the rows of `simulate`'s data.
#[pyfunction]
fn output_names() -> Vec<(String, &'static str)> {
    outputs::names_and_units()
}

/// `[(name, unit)]` of the slip model's outputs, in the order of the rows of `simulate`'s data.
#[pyfunction]
fn slip_output_names() -> Vec<(String, &'static str)> {
    outputs::slip_names_and_units()
}

/// `[(name, unit)]` of the slip model's continuous states (fmu-interface.md, "Slip model"):
/// `X, Y, phi, theta_s, theta_x, v` (true ṗ), `theta_s_dot, theta_x_dot, e_int`.
#[pyfunction]
fn slip_state_names() -> Vec<(String, &'static str)> {
    let n = c3p_generated::N_CASTERS;
    let mut v: Vec<(String, &'static str)> = vec![("X".into(), "m"), ("Y".into(), "m"), ("phi".into(), "rad")];
    v.extend((1..=n).map(|i| (format!("theta_s[{i}]"), "rad")));
    v.extend((1..=n).map(|i| (format!("theta_x[{i}]"), "rad")));
    v.extend([("v[1]", "m/s"), ("v[2]", "m/s"), ("v[3]", "rad/s")].map(|(a, b)| (a.to_string(), b)));
    v.extend((1..=n).map(|i| (format!("theta_s_dot[{i}]"), "rad/s")));
    v.extend((1..=n).map(|i| (format!("theta_x_dot[{i}]"), "rad/s")));
    v.extend([("e_int[1]", "m"), ("e_int[2]", "m"), ("e_int[3]", "rad")].map(|(a, b)| (a.to_string(), b)));
    v
}

/// `[(name, unit)]` of the continuous states (Model Exchange order of C3P.fmu).
#[pyfunction]
fn state_names() -> Vec<(String, &'static str)> {
    let n = c3p_generated::N_CASTERS;
    let mut v: Vec<(String, &'static str)> = vec![("X".into(), "m"), ("Y".into(), "m"), ("phi".into(), "rad")];
    v.extend((1..=n).map(|i| (format!("theta_s[{i}]"), "rad")));
    v.extend((1..=n).map(|i| (format!("theta_x[{i}]"), "rad")));
    v.extend([("v[1]", "m/s"), ("v[2]", "m/s"), ("v[3]", "rad/s")].map(|(a, b)| (a.to_string(), b)));
    v.extend([("e_int[1]", "m"), ("e_int[2]", "m"), ("e_int[3]", "rad")].map(|(a, b)| (a.to_string(), b)));
    v
}

/// `[(name, unit)]` of the inputs `u` of a mode: `tau` (mode 0); `tau, v_ref, a_ref` (mode 1).
#[pyfunction]
fn input_names(mode: i32) -> Vec<(String, &'static str)> {
    let n = c3p_generated::N_CASTERS;
    let mut v: Vec<(String, &'static str)> = (1..=n).map(|i| (format!("tau[{i}]"), "N.m")).collect();
    if mode == 1 {
        v.extend([("v_ref[1]", "m/s"), ("v_ref[2]", "m/s"), ("v_ref[3]", "rad/s")].map(|(a, b)| (a.to_string(), b)));
        v.extend([("a_ref[1]", "m/s2"), ("a_ref[2]", "m/s2"), ("a_ref[3]", "rad/s2")].map(|(a, b)| (a.to_string(), b)));
    }
    v
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("N_CASTERS", c3p_generated::N_CASTERS)?;
    m.add("N_STATES", c3p_model::NS)?;
    m.add_class::<PyParams>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_model_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_integration_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(rhs, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add_function(wrap_pyfunction!(_bare_rhs_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(output_names, m)?)?;
    m.add_function(wrap_pyfunction!(state_names, m)?)?;
    m.add_function(wrap_pyfunction!(input_names, m)?)?;
    m.add_function(wrap_pyfunction!(slip_output_names, m)?)?;
    m.add_function(wrap_pyfunction!(slip_state_names, m)?)?;
    m.add("N_SLIP_STATES", c3p_model::slip::NS)?;
    m.add("MODELS", params::MODELS.to_vec())?;
    Ok(())
}
