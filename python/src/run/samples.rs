//! The samples of a run as they go to numpy (one row per output, filled column by column), and
//! why a run stopped early with the samples up to there.

use crate::outputs::{flat, slip_flat, slip_names_and_units, N_OUT};
use c3p_model::slip::SlipTrajectory;
use c3p_model::solver::Stats;
use c3p_model::{Outputs, SimError, Trajectory};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// The samples of a run: the grid times and the outputs as the rows of a `(rows, cap)` array
/// (row `j` is output `j` of the model's `output_names()`, sample `k` at column `k`), filled
/// column by column; `len` columns are filled.
pub struct Samples {
    t: Vec<f64>,
    data: Vec<f64>,
    cap: usize,
    rows: usize,
    pub(super) stats: Stats,
}

impl Samples {
    pub(super) fn new(cap: usize, rows: usize) -> Samples {
        Samples { t: Vec::with_capacity(cap), data: vec![0.0; rows * cap], cap, rows, stats: Stats::default() }
    }

    pub(super) fn push(&mut self, t: f64, o: &Outputs) {
        self.push_flat(t, &flat(o));
    }

    /// The samples of a slip model trajectory.
    pub(super) fn of_slip(tr: &SlipTrajectory) -> Samples {
        let rows = slip_names_and_units().len();
        let mut s = Samples::new(tr.t.len(), rows);
        for (t, o) in tr.t.iter().zip(&tr.outputs) {
            s.push_flat(*t, &slip_flat(o));
        }
        s.stats = tr.stats;
        s
    }

    pub(super) fn push_flat(&mut self, t: f64, f: &[f64]) {
        debug_assert_eq!(f.len(), self.rows);
        let k = self.t.len();
        assert!(k < self.cap, "more samples than grid points");
        for (j, v) in f.iter().enumerate() {
            self.data[j * self.cap + k] = *v;
        }
        self.t.push(t);
    }

    /// The samples of a `c3p_model::simulate` trajectory.
    pub(super) fn of_trajectory(tr: &Trajectory) -> Samples {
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
    pub(super) fn into_py(self, py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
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
    pub(super) reason: String,
    pub(super) partial: Option<Box<Samples>>,
}

impl Stop {
    /// A stop with `error` (whose `done` is not used: `partial` holds the samples).
    pub(super) fn at(error: SimError, partial: Samples) -> Stop {
        Stop { reason: error.to_string(), partial: Some(Box::new(partial)) }
    }
}

/// No samples, for the `done` of a [`SimError`] that is only formatted.
pub(super) fn nothing() -> Box<Trajectory> {
    Box::new(Trajectory { t: Vec::new(), outputs: Vec::new(), stats: Stats::default() })
}
