//! One run as `simulate` takes it: the parameters with the keyword overrides, the grid and the
//! inputs (constant, or a callable asked at each grid point), checked while holding the GIL.

use crate::params::{apply, Contact, PyParams};
use c3p_generated::N_CASTERS as N;
use c3p_model::slip::SlipParams;
use c3p_model::{Grid, InputSet, ModelParams, Sampling};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// What the master sets at the grid points.
pub(super) enum Drive {
    /// Set once at `t_start`, then held (mode 1: `v_ref + a_ref (t - t_start)`).
    Constant(InputSet),
    /// `tau(t, outputs) -> torques` at every grid point (mode 0).
    Torque(Py<PyAny>),
    /// `reference(t) -> {"v_ref": ..., "a_ref": ...} or None` at every grid point (mode 1).
    Reference(Py<PyAny>),
}

/// One run: parameters (with the keyword overrides applied), grid and inputs.
pub struct Spec {
    pub(super) mp: ModelParams,
    /// The slip model's contact, or none (the no-slip C3P).
    pub(super) contact: Option<Contact>,
    pub(super) grid: Grid,
    pub(super) drive: Drive,
    /// How the grid is sampled (`grid="dense"` or `"land"`).
    pub(super) sampling: Sampling,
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
    /// `"dense"` or `"land"`.
    pub grid: &'a str,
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
pub(super) fn torques(v: &Bound<'_, PyAny>) -> PyResult<InputSet> {
    Ok(InputSet { tau: Some(reals::<N>("tau", "N.m", v)?), ..InputSet::default() })
}

/// The reference of a `{"v_ref": [...], "a_ref": [...]}` dict (either key may be absent).
pub(super) fn reference(v: &Bound<'_, PyAny>) -> PyResult<InputSet> {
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
        let sampling = match opt.grid {
            "dense" => Sampling::Dense,
            "land" => Sampling::Land,
            g => return Err(PyValueError::new_err(format!("grid = {g:?} must be \"dense\" or \"land\""))),
        };
        Ok(Spec { mp, contact, grid, drive, sampling })
    }

    /// The slip model's parameters, if the run is of the slip model.
    pub(super) fn slip(&self) -> Option<SlipParams> {
        self.contact.map(|c| SlipParams { base: self.mp, mu: c.mu, v_c: c.v_c })
    }
}
