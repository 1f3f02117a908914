//! `rhs`, `jacobian`, `linearize`: the Model Exchange right-hand side of C3P.fmu and its exact
//! Jacobians ([`Linearization`], from the generated symbolic derivatives), over a batch of
//! points (a leading batch shape of any rank), computed with the GIL released.
//!
//! As in Model Exchange the reference is not extrapolated (`t_set = t`): `u` is `τ` (N m) in
//! mode 0 and `[τ, v_ref, a_ref]` in mode 1, where `a_ref` is the PI feed-forward.

use crate::outputs::{flat, N_OUT};
use crate::params::PyParams;
use c3p_generated::N_CASTERS as N;
use c3p_model::slip::{self, SlipParams};
use c3p_model::tangent::{Direction, Linearization, N_INPUTS};
use c3p_model::{derivative, Inputs, ModelParams, NS};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::borrow::Cow;

/// Number of inputs `u` of a mode: the torques, or torques and reference.
fn n_u(mode: i32) -> usize {
    if mode == 1 {
        N_INPUTS
    } else {
        N
    }
}

/// The parameters with the mode of the call.
fn params(p: &PyParams, mode: Option<i32>) -> PyResult<ModelParams> {
    let mut mp = p.mp;
    if let Some(m) = mode {
        if m != 0 && m != 1 {
            return Err(PyValueError::new_err(format!("mode = {m} must be 0 (torque input) or 1 (velocity loop)")));
        }
        mp.mode = m;
    }
    mp.refresh();
    Ok(mp)
}

/// The slip model's parameters (with the mode of the call), if `p` is of the slip model.
fn slip_of(p: &PyParams, mp: &ModelParams) -> Option<SlipParams> {
    p.contact.map(|c| SlipParams { base: *mp, mu: c.mu, v_c: c.v_c })
}

/// The points of a call: the leading (batch) shape and the states and inputs, row-major, as
/// numpy holds them (borrowed: read only while the GIL is held, see [`Batch::point`]).
struct Batch<'a> {
    lead: Vec<usize>,
    xs: Cow<'a, [f64]>,
    us: Cow<'a, [f64]>,
    nu: usize,
    n: usize,
}

impl Batch<'_> {
    /// Point `k`: its state and inputs, copied (a single `x` or `u` serves every point), or a
    /// ValueError for a non-finite value. Called with the GIL held: Python code in another
    /// thread may write into the arrays while it is released, so the runtime only ever sees
    /// these copies.
    fn point<const D: usize>(&self, k: usize) -> PyResult<([f64; D], Inputs)> {
        let (nx_pts, nu_pts) = (self.xs.len() / D, self.us.len() / self.nu);
        let mut y = [0.0; D];
        y.copy_from_slice(&self.xs[(k % nx_pts) * D..][..D]);
        let uk = &self.us[(k % nu_pts) * self.nu..][..self.nu];
        for (which, v) in [("x", &y[..]), ("u", uk)] {
            if v.iter().any(|v| !v.is_finite()) {
                return Err(PyValueError::new_err(format!("{which} holds a non-finite value (NaN or inf)")));
            }
        }
        let mut inp = Inputs::new(0.0);
        inp.tau.copy_from_slice(&uk[..N]);
        if self.nu == N_INPUTS {
            inp.v_ref.copy_from_slice(&uk[N..N + 3]);
            inp.a_ref.copy_from_slice(&uk[N + 3..N + 6]);
        }
        Ok((y, inp))
    }

    /// Every point, copied (for the Jacobians, whose cost per point dwarfs the copy).
    fn points<const D: usize>(&self) -> PyResult<Vec<([f64; D], Inputs)>> {
        (0..self.n).map(|k| self.point(k)).collect()
    }

    /// `width` values per point from `f(state, inputs, out)`, row-major over the batch. The
    /// points go in chunks of [`CHUNK`]: copied (GIL held) into one small buffer, then computed
    /// with the GIL released; so a large batch makes no state-sized copy of its inputs.
    fn map<const D: usize, F>(&self, py: Python<'_>, width: usize, f: F) -> PyResult<Vec<f64>>
    where
        F: Fn(&[f64; D], &Inputs, &mut [f64]) + Sync,
    {
        let mut out = vec![0.0; self.n * width];
        let mut pts = Vec::with_capacity(CHUNK.min(self.n));
        for (c, chunk) in out.chunks_mut(CHUNK * width).enumerate() {
            pts.clear();
            for k in c * CHUNK..c * CHUNK + chunk.len() / width {
                pts.push(self.point(k)?);
            }
            py.detach(|| {
                for ((y, inp), o) in pts.iter().zip(chunk.chunks_exact_mut(width)) {
                    f(y, inp, o);
                }
            });
        }
        Ok(out)
    }
}

/// Points per chunk of [`Batch::map`]: its buffer (about 110 KB) stays below malloc's mmap
/// threshold, so it is reused memory, not fresh pages; a chunk takes tens of microseconds, so
/// taking the GIL back between chunks costs well under 1 %. (Copying the whole batch first, as
/// before, cost 2.9x the bare right-hand side per state at 20 000 states in mode 0, most of it
/// page faults of the fresh copies.)
const CHUNK: usize = 512;

fn shape(s: &[usize]) -> String {
    format!("({})", s.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", "))
}

/// The values of `a` in row-major order: numpy's buffer itself when it is contiguous (the
/// package passes contiguous arrays), else a copy.
fn values<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// `x` `(..., ns)` and `u` `(..., n_u)` as points; equal leading shapes, or one of them a
/// single point (1-D), which is then used for every point of the other.
fn batch<'a>(
    x: &'a PyReadonlyArrayDyn<'_, f64>,
    u: &'a PyReadonlyArrayDyn<'_, f64>,
    mode: i32,
    ns: usize,
) -> PyResult<Batch<'a>> {
    let (xv, uv) = (x.as_array(), u.as_array());
    let nu = n_u(mode);
    if xv.ndim() == 0 || xv.shape()[xv.ndim() - 1] != ns {
        let what = if ns == NS { "C3P.fmu" } else { "the slip model" };
        return Err(PyValueError::new_err(format!(
            "x must have shape (..., {ns}) (the states of {what} in Model Exchange order), got {}",
            shape(xv.shape())
        )));
    }
    if uv.ndim() == 0 || uv.shape()[uv.ndim() - 1] != nu {
        let what = if mode == 1 { "[tau, v_ref, a_ref] in mode 1" } else { "the torques tau in mode 0" };
        return Err(PyValueError::new_err(format!(
            "u must have shape (..., {nu}) ({what}), got {}",
            shape(uv.shape())
        )));
    }
    let (lx, lu) = (&xv.shape()[..xv.ndim() - 1], &uv.shape()[..uv.ndim() - 1]);
    let lead = if lx == lu || lu.is_empty() {
        lx.to_vec()
    } else if lx.is_empty() {
        lu.to_vec()
    } else {
        return Err(PyValueError::new_err(format!(
            "x has the batch shape {} and u {}: they must be equal, or one of them a single point",
            shape(lx),
            shape(lu)
        )));
    };
    let (xs, us) = (values(x), values(u));
    let n = lead.iter().product();
    Ok(Batch { lead, xs, us, nu, n })
}

/// An array of `lead + tail` from the row-major `data`.
fn array<'py>(py: Python<'py>, lead: &[usize], tail: &[usize], data: Vec<f64>) -> Bound<'py, PyArrayDyn<f64>> {
    let dims: Vec<usize> = lead.iter().chain(tail).copied().collect();
    ArrayD::from_shape_vec(IxDyn(&dims), data).expect("shape of the batch").into_pyarray(py)
}

/// `ẏ = f(x, u)` per point.
pub fn rhs<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    p: &PyParams,
    mode: Option<i32>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mp = params(p, mode)?;
    if let Some(sp) = slip_of(p, &mp) {
        let pp = sp.prepare();
        let b = batch(&x, &u, mp.mode, slip::NS)?;
        let data = b.map(py, slip::NS, |y, inp, out| out.copy_from_slice(&slip::derivative(&sp, &pp, inp, 0.0, y)))?;
        return Ok(array(py, &b.lead, &[slip::NS], data));
    }
    let b = batch(&x, &u, mp.mode, NS)?;
    let data = b.map(py, NS, |y, inp, out| out.copy_from_slice(&derivative(&mp, inp, 0.0, y)))?;
    Ok(array(py, &b.lead, &[NS], data))
}

/// The bench's reference: seconds per state of the bare runtime `derivative` over the points
/// (already in Rust arrays: no numpy, no copies), the best of `repeats` passes.
pub fn bare_rhs_seconds(
    py: Python<'_>,
    x: PyReadonlyArrayDyn<'_, f64>,
    u: PyReadonlyArrayDyn<'_, f64>,
    p: &PyParams,
    mode: Option<i32>,
    repeats: usize,
) -> PyResult<f64> {
    let mp = params(p, mode)?;
    if p.contact.is_some() {
        return Err(PyValueError::new_err("the bench's bare right-hand side is the no-slip model's"));
    }
    let b = batch(&x, &u, mp.mode, NS)?;
    let points = b.points::<NS>()?;
    let n = b.n.max(1) as f64;
    Ok(py.detach(|| {
        let mut best = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            let t0 = std::time::Instant::now();
            for (y, inp) in &points {
                std::hint::black_box(derivative(&mp, std::hint::black_box(inp), 0.0, std::hint::black_box(y)));
            }
            best = best.min(t0.elapsed().as_secs_f64() / n);
        }
        best
    }))
}

/// `[∂ẏ/∂x | ∂ẏ/∂u]` per point: `(..., NS, NS + n_u)`.
pub fn jacobian<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    p: &PyParams,
    mode: Option<i32>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mp = params(p, mode)?;
    let nu = n_u(mp.mode);
    if let Some(sp) = slip_of(p, &mp) {
        let (pp, ns) = (sp.prepare(), slip::NS);
        let b = batch(&x, &u, mp.mode, ns)?;
        let data = b.map(py, ns * (ns + nu), |y: &[f64; slip::NS], inp, out| {
            let j = slip::jacobian_with_inputs(&sp, &pp, inp, 0.0, y);
            for (i, row) in out.chunks_exact_mut(ns + nu).enumerate() {
                row[..ns].copy_from_slice(&j.d_dy[i]);
                // mode 0: the torques' columns; mode 1: all three inputs
                row[ns..].copy_from_slice(&j.d_du[i][..nu]);
            }
        })?;
        return Ok(array(py, &b.lead, &[ns, ns + nu], data));
    }
    let b = batch(&x, &u, mp.mode, NS)?;
    let data = b.map(py, NS * (NS + nu), |y, inp, out| {
        let (a, bu) = Linearization::at(&mp, inp, 0.0, y).state_jacobian();
        for (i, row) in out.chunks_exact_mut(NS + nu).enumerate() {
            row[..NS].copy_from_slice(&a[i]);
            row[NS..].copy_from_slice(&bu[i][..nu]);
        }
    })?;
    Ok(array(py, &b.lead, &[NS, NS + nu], data))
}

/// The four matrices of the linearization, each row-major over the batch.
type Abcd = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// `A = ∂ẏ/∂x`, `B = ∂ẏ/∂u`, `C = ∂o/∂x`, `D = ∂o/∂u` per point (`o`: the outputs in the order
/// of `output_names()`).
pub fn linearize<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    u: PyReadonlyArrayDyn<'py, f64>,
    p: &PyParams,
    mode: Option<i32>,
) -> PyResult<[Bound<'py, PyArrayDyn<f64>>; 4]> {
    let mp = params(p, mode)?;
    if let Some(sp) = slip_of(p, &mp) {
        return linearize_slip(py, &x, &u, &sp);
    }
    let b = batch(&x, &u, mp.mode, NS)?;
    let nu = n_u(mp.mode);
    let points = b.points::<NS>()?;
    let (a, bm, c, d): Abcd = py.detach(|| {
        let m = points.len();
        let (mut av, mut bv) = (Vec::with_capacity(m * NS * NS), Vec::with_capacity(m * NS * nu));
        let (mut cv, mut dv) = (vec![0.0; m * N_OUT * NS], vec![0.0; m * N_OUT * nu]);
        for (k, (y, inp)) in points.iter().enumerate() {
            let lin = Linearization::at(&mp, inp, 0.0, y);
            let (ja, jb) = lin.state_jacobian();
            for i in 0..NS {
                av.extend_from_slice(&ja[i]);
                bv.extend_from_slice(&jb[i][..nu]);
            }
            // One direction per column: the outputs' tangents.
            for j in 0..NS + nu {
                let mut dir = Direction::default();
                match j {
                    j if j < NS => dir.y[j] = 1.0,
                    j if j < NS + N => dir.tau[j - NS] = 1.0,
                    j if j < NS + N + 3 => dir.v_ref[j - NS - N] = 1.0,
                    j => dir.a_ref[j - NS - N - 3] = 1.0,
                }
                let col = flat(&lin.along(&dir).outputs);
                for (r, v) in col.into_iter().enumerate() {
                    if j < NS {
                        cv[(k * N_OUT + r) * NS + j] = v;
                    } else {
                        dv[(k * N_OUT + r) * nu + j - NS] = v;
                    }
                }
            }
        }
        (av, bv, cv, dv)
    });
    let lead = &b.lead;
    Ok([
        array(py, lead, &[NS, NS], a),
        array(py, lead, &[NS, nu], bm),
        array(py, lead, &[N_OUT, NS], c),
        array(py, lead, &[N_OUT, nu], d),
    ])
}

/// [`linearize`] of the slip model: `C`, `D` over its outputs (`slip_output_names()`).
fn linearize_slip<'py>(
    py: Python<'py>,
    x: &PyReadonlyArrayDyn<'py, f64>,
    u: &PyReadonlyArrayDyn<'py, f64>,
    sp: &SlipParams,
) -> PyResult<[Bound<'py, PyArrayDyn<f64>>; 4]> {
    let (ns, no) = (slip::NS, slip::linearize::N_OUT);
    let b = batch(x, u, sp.base.mode, ns)?;
    let nu = b.nu;
    let points = b.points::<{ slip::NS }>()?;
    let pp = sp.prepare();
    let (a, bm, c, d): Abcd = py.detach(|| {
        let m = points.len();
        let (mut av, mut bv) = (Vec::with_capacity(m * ns * ns), Vec::with_capacity(m * ns * nu));
        let (mut cv, mut dv) = (Vec::with_capacity(m * no * ns), Vec::with_capacity(m * no * nu));
        for (y, inp) in &points {
            let l = slip::linearize(sp, &pp, inp, 0.0, y);
            l.a.iter().for_each(|r| av.extend_from_slice(r));
            l.b.iter().for_each(|r| bv.extend_from_slice(&r[..nu]));
            l.c.iter().for_each(|r| cv.extend_from_slice(r));
            l.d.iter().for_each(|r| dv.extend_from_slice(&r[..nu]));
        }
        (av, bv, cv, dv)
    });
    let lead = &b.lead;
    Ok([
        array(py, lead, &[ns, ns], a),
        array(py, lead, &[ns, nu], bm),
        array(py, lead, &[no, ns], c),
        array(py, lead, &[no, nu], d),
    ])
}
