//! `c3p.Params`: every parameter of C3P.fmu by its FMI 2.0 name, checked when it is set. The
//! Real ones are [`Param::all`] (one table with the FMU: names, ranges, places in
//! [`ModelParams`]); beside them the Integer parameters `mode` and `max_internal_steps`.

use c3p_generated::{self as gen, PARAMS};
use c3p_model::slip::params as slip_params;
use c3p_model::{ModelParams, Param};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString, PyTuple};

/// The unit of a Real parameter (Modelica convention, as in modelDescription.xml).
pub fn unit(p: Param) -> &'static str {
    use Param::*;
    match p {
        Phys(i) => PARAMS[i].unit,
        Kp => gen::runtime_param("K_p").unit,
        Ki => gen::runtime_param("K_i").unit,
        Lambda2 => gen::runtime_param("lambda2").unit,
        RelTol => gen::runtime_param("rel_tol").unit,
        AbsTol => gen::runtime_param("abs_tol").unit,
        MaxStep => gen::runtime_param("max_step").unit,
        KAx => gen::runtime_param("k_ax").unit,
        TauMax => gen::runtime_param("tau_max").unit,
        X0 | Y0 => "m",
        Phi0 | ThetaS0(_) | ThetaX0(_) => "rad",
        V0(2) => "rad/s",
        V0(_) => "m/s",
        EIntMax(2) => "rad",
        EIntMax(_) => "m",
    }
}

/// What a parameter is, for `Params.info()`.
fn description(p: Param) -> String {
    use Param::*;
    let axis = |k: usize| ["X", "Y", "phi"][k];
    match p {
        Phys(i) => PARAMS[i].description.to_string(),
        Kp | Ki | Lambda2 | RelTol | AbsTol | MaxStep | KAx | TauMax => {
            gen::runtime_param(&p.name()).description.to_string()
        }
        X0 => "initial X position (world frame)".into(),
        Y0 => "initial Y position (world frame)".into(),
        Phi0 => "initial yaw angle".into(),
        ThetaS0(i) => format!("initial steering angle of caster {}", i + 1),
        ThetaX0(i) => format!("initial wheel angle of caster {}", i + 1),
        V0(k) => format!("initial platform velocity d{}/dt (world frame)", axis(k)),
        EIntMax(k) => {
            format!("anti-windup bound of the PI integrator e_int[{}] (mode 1); the default means no limit", k + 1)
        }
    }
}

/// A number as a person reads it: `0.04`, `1e-10`, `1.7976931348623157e308`.
pub fn num(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A Real value for `name`, or a ValueError naming it, its range and its unit.
fn real(name: &str, p: Param, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let (min, max) = p.range();
    let range = format!("[{}, {}] {}", num(min), num(max), unit(p));
    let bad = || {
        PyValueError::new_err(format!(
            "parameter {name} must be a real number in {range}, got {} ({})",
            v.repr().map(|r| r.to_string()).unwrap_or_default(),
            type_name(v)
        ))
    };
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let x: f64 = v.extract().map_err(|_| bad())?;
    if !(x >= min && x <= max) {
        return Err(PyValueError::new_err(format!("parameter {name} = {} is outside its range {range}", num(x))));
    }
    Ok(x)
}

/// An Integer value for `name` in `[min, max]`.
fn integer(name: &str, v: &Bound<'_, PyAny>, min: i64, max: i64, what: &str) -> PyResult<i32> {
    let bad = || {
        PyValueError::new_err(format!(
            "parameter {name} must be an integer {what}, got {} ({})",
            v.repr().map(|r| r.to_string()).unwrap_or_default(),
            type_name(v)
        ))
    };
    if v.is_instance_of::<PyBool>() {
        return Err(bad());
    }
    let x: i64 = v.extract().map_err(|_| bad())?;
    if x < min || x > max {
        return Err(bad());
    }
    Ok(x as i32)
}

/// The elements of a group (`theta_s_0` -> `theta_s_0[1..3]`), empty if `base` is none.
fn group(base: &str) -> Vec<Param> {
    let prefix = format!("{base}[");
    Param::all().filter(|p| p.name().starts_with(&prefix)).collect()
}

/// Sets `key = value` in `mp`, checked.
pub fn apply(mp: &mut ModelParams, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    match key {
        "mode" => mp.mode = integer("mode", value, 0, 1, "0 (torque input) or 1 (velocity loop)")?,
        "max_internal_steps" => {
            let (lo, hi) = c3p_model::MAX_INTERNAL_STEPS_RANGE;
            mp.max_internal_steps = integer(key, value, lo as i64, hi as i64, &format!("in [{lo}, {hi}]"))?;
        }
        _ => {
            if let Some(p) = Param::by_name(key) {
                p.set(mp, real(key, p, value)?);
                return Ok(());
            }
            let members = group(key);
            if members.is_empty() {
                return Err(PyValueError::new_err(format!(
                    "unknown parameter {key:?}; the parameters are {}",
                    names().join(", ")
                )));
            }
            let n = members.len();
            let wrong = || {
                PyValueError::new_err(format!(
                    "parameter {key} must be a sequence of {n} real numbers ({}), got {}",
                    members.iter().map(|p| unit(*p)).collect::<Vec<_>>().join(", "),
                    value.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            };
            if value.is_instance_of::<PyString>() {
                return Err(wrong());
            }
            let n_given = value.len().map_err(|_| wrong())?;
            if n_given != n {
                return Err(wrong());
            }
            for (i, p) in members.into_iter().enumerate() {
                let x = real(&p.name(), p, &value.get_item(i)?)?;
                p.set(mp, x);
            }
        }
    }
    Ok(())
}

/// The names `Params` takes one by one: `mode`, the Real parameters, `max_internal_steps`.
fn names() -> Vec<String> {
    let mut v = vec!["mode".to_string()];
    v.extend(Param::all().map(Param::name));
    v.push("max_internal_steps".into());
    v
}

/// Parameters of a C3P run: every parameter of C3P.fmu by its FMI 2.0 name, defaults from the
/// robot description (robots/c3p.toml), checked when set; with ``model="c3p-slip"`` those of the
/// slip model (c3p-model.md §11): the same and ``mu``, ``v_c`` (robots/c3p-slip.toml).
///
/// ``c3p.Params(mode=1, theta_s_0=[2.356, 2.365, 2.347], K_p=4.0)``: keyword arguments by FMI
/// 2.0 name; a per-caster or per-axis group either as a sequence (``theta_s_0=[...]``,
/// ``v_0=[...]``, ``e_int_max=[...]``) or element by element (``**{"theta_s_0[1]": 2.356}``).
/// Units are SI (m, rad, s, kg, kg.m2, N.m); ``Params.info()`` lists every name with its unit,
/// default, range and meaning. A bad name, type or value raises ValueError naming the parameter
/// and its range. Params is immutable: ``p.replace(K_p=2.0)`` is a copy with changes.
#[pyclass(module = "c3p", name = "Params", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyParams {
    pub mp: ModelParams,
    /// The slip model's contact (`model="c3p-slip"`), or none (the no-slip C3P).
    pub contact: Option<Contact>,
}

/// The contact parameters of the slip model (robots/c3p-slip.toml, c3p-model.md §11).
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Contact {
    pub mu: f64,
    pub v_c: f64,
}

/// The names of the models (`c3p.models()`).
pub const MODELS: [&str; 2] = ["c3p", "c3p-slip"];
/// The contact parameters, in the order of robots/c3p-slip.toml.
const CONTACT: [&str; 2] = ["mu", "v_c"];

impl Contact {
    pub const DEFAULT: Contact = Contact { mu: slip_params::DEFAULT_MU, v_c: slip_params::DEFAULT_V_C };

    fn get(&self, name: &str) -> f64 {
        if name == "mu" {
            self.mu
        } else {
            self.v_c
        }
    }

    /// Sets `name` (`mu` or `v_c`) from a Python value, checked against robots/c3p-slip.toml.
    fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let info = slip_params::info(name);
        let range = format!("[{}, {}] {}", num(info.min), num(info.max), info.unit);
        let x: f64 =
            if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>() { None } else { v.extract().ok() }
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "parameter {name} must be a real number in {range}, got {}",
                        v.repr().map(|r| r.to_string()).unwrap_or_default()
                    ))
                })?;
        if !(x >= info.min && x <= info.max) {
            return Err(PyValueError::new_err(format!("parameter {name} = {} is outside its range {range}", num(x))));
        }
        if name == "mu" {
            self.mu = x;
        } else {
            self.v_c = x;
        }
        Ok(())
    }
}

/// The contact of the model called `model`: none for `"c3p"`, the defaults for `"c3p-slip"`.
pub fn contact_of(model: &str) -> PyResult<Option<Contact>> {
    match model {
        "c3p" => Ok(None),
        "c3p-slip" => Ok(Some(Contact::DEFAULT)),
        other => Err(PyValueError::new_err(format!(
            "unknown model {other:?}; the models are {}",
            MODELS.map(|m| format!("{m:?}")).join(", ")
        ))),
    }
}

impl PyParams {
    fn with(
        mut mp: ModelParams,
        mut contact: Option<Contact>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyParams> {
        if let Some(kw) = overrides {
            for (k, v) in kw.iter() {
                let key: String = k.extract()?;
                match (CONTACT.contains(&key.as_str()), contact.as_mut()) {
                    (true, Some(c)) => c.set(&key, &v)?,
                    (true, None) => {
                        return Err(PyValueError::new_err(format!(
                            "parameter {key} belongs to the slip model: c3p.Params(model=\"c3p-slip\", {key}=...)"
                        )))
                    }
                    (false, _) => apply(&mut mp, &key, &v)?,
                }
            }
        }
        mp.refresh();
        mp.validate().map_err(PyValueError::new_err)?;
        Ok(PyParams { mp, contact })
    }

    /// The model's name.
    pub fn model_name(&self) -> &'static str {
        if self.contact.is_some() {
            "c3p-slip"
        } else {
            "c3p"
        }
    }
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(signature = (model = "c3p", **overrides))]
    fn new(model: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<PyParams> {
        PyParams::with(ModelParams::default(), contact_of(model)?, overrides)
    }

    /// A copy with the given parameters changed (the same keywords as ``Params``).
    #[pyo3(signature = (**overrides))]
    fn replace(&self, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<PyParams> {
        PyParams::with(self.mp, self.contact, overrides)
    }

    /// The model these are parameters of: ``"c3p"`` or ``"c3p-slip"``.
    #[getter]
    fn model(&self) -> &'static str {
        self.model_name()
    }

    /// ``{name: value}`` of every parameter, FMI 2.0 names (``theta_s_0[1]``); ``mode`` and
    /// ``max_internal_steps`` are ints. ``Params(**p.as_dict()) == p``.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("mode", self.mp.mode)?;
        for p in Param::all() {
            d.set_item(p.name(), p.get(&self.mp))?;
        }
        d.set_item("max_internal_steps", self.mp.max_internal_steps)?;
        if let Some(c) = self.contact {
            for n in CONTACT {
                d.set_item(n, c.get(n))?;
            }
        }
        Ok(d)
    }

    /// The value of one parameter, or of a group as a list (``p["theta_s_0"]``).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match name {
            "mode" => return Ok(self.mp.mode.into_pyobject(py)?.into_any()),
            "max_internal_steps" => return Ok(self.mp.max_internal_steps.into_pyobject(py)?.into_any()),
            "mu" | "v_c" if self.contact.is_some() => {
                return Ok(self.contact.expect("slip").get(name).into_pyobject(py)?.into_any())
            }
            _ => {}
        }
        if let Some(p) = Param::by_name(name) {
            return Ok(p.get(&self.mp).into_pyobject(py)?.into_any());
        }
        let members = group(name);
        if members.is_empty() {
            return Err(pyo3::exceptions::PyKeyError::new_err(format!("no parameter {name:?}")));
        }
        Ok(PyList::new(py, members.iter().map(|p| p.get(&self.mp)))?.into_any())
    }

    /// Every parameter of ``model``: ``{name: (unit, default, min, max, description)}``;
    /// ``mode`` and ``max_internal_steps`` with their integer ranges.
    #[staticmethod]
    #[pyo3(signature = (model = "c3p"))]
    fn info<'py>(py: Python<'py>, model: &str) -> PyResult<Bound<'py, PyDict>> {
        let slip = contact_of(model)?.is_some();
        let d = PyDict::new(py);
        let def = ModelParams::default();
        d.set_item("mode", ("1", 0, 0, 1, "0 = torque input (plant only); 1 = velocity control loop of [P] Fig. 4"))?;
        for p in Param::all() {
            let (min, max) = p.range();
            d.set_item(p.name(), (unit(p), p.get(&def), min, max, description(p)))?;
        }
        let (lo, hi) = c3p_model::MAX_INTERNAL_STEPS_RANGE;
        let max_steps =
            ("1", def.max_internal_steps, lo, hi, "largest number of internal solver steps per communication step");
        d.set_item("max_internal_steps", max_steps)?;
        if slip {
            for n in CONTACT {
                let i = slip_params::info(n);
                d.set_item(n, (i.unit, i.default, i.min, i.max, i.description))?;
            }
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let def = ModelParams::default();
        let mut parts = Vec::new();
        if let Some(c) = self.contact {
            parts.push("model=\"c3p-slip\"".to_string());
            for n in CONTACT.iter().filter(|n| c.get(n).to_bits() != Contact::DEFAULT.get(n).to_bits()) {
                parts.push(format!("{n}={}", num(c.get(n))));
            }
        }
        if self.mp.mode != def.mode {
            parts.push(format!("mode={}", self.mp.mode));
        }
        let changed = |p: &Param| p.get(&self.mp).to_bits() != p.get(&def).to_bits();
        let mut groups_done = Vec::new();
        for p in Param::all().filter(changed) {
            let name = p.name();
            match name.split_once('[') {
                // a group as one sequence, as it is given
                Some((base, _)) => {
                    if !groups_done.contains(&base.to_string()) {
                        let values: Vec<String> = group(base).iter().map(|q| num(q.get(&self.mp))).collect();
                        parts.push(format!("{base}=[{}]", values.join(", ")));
                        groups_done.push(base.to_string());
                    }
                }
                None => parts.push(format!("{name}={}", num(p.get(&self.mp)))),
            }
        }
        if self.mp.max_internal_steps != def.max_internal_steps {
            parts.push(format!("max_internal_steps={}", self.mp.max_internal_steps));
        }
        format!("c3p.Params({})", parts.join(", "))
    }

    /// Pickling (multiprocessing, Dask): rebuilt from the model and ``as_dict()``.
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = self.as_dict(py)?;
        d.set_item("model", self.model_name())?;
        Ok((PyTuple::empty(py), d))
    }
}
