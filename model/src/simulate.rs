//! `simulate`: a run on a communication grid, as a Co-Simulation master drives C3P.fmu, without
//! FMI. At every grid point the master's input function says what it sets (as `fmi2SetReal`
//! would: setting `v_ref` restarts its extrapolation `v_ref + a_ref·(t − t_set)` there), the
//! outputs are sampled (after those inputs: right-continuous), then one communication step
//! ([`crate::step::advance`], what `fmi2DoStep` runs) goes to the next point. The examples, the
//! bench and the Python package all simulate through here.

use crate::inputs::Inputs;
use crate::outputs::{outputs, Outputs};
use crate::params::ModelParams;
use crate::solver::{SolverError, Stats};
use crate::step::{advance, Integration};
use c3p_generated::N_CASTERS as N;

/// What the master sets at a communication point; `None` leaves an input as it is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InputSet {
    /// Wheel torques (N m), mode 0.
    pub tau: Option<[f64; N]>,
    /// Reference velocity (m/s, m/s, rad/s), mode 1; its extrapolation restarts here.
    pub v_ref: Option<[f64; 3]>,
    /// Reference acceleration (m/s², m/s², rad/s²), mode 1.
    pub a_ref: Option<[f64; 3]>,
}

impl InputSet {
    /// Applies what is set at time `t`.
    pub fn apply(&self, inp: &mut Inputs, t: f64) {
        if let Some(tau) = self.tau {
            inp.tau = tau;
        }
        if let Some(v) = self.v_ref {
            inp.v_ref = v;
            inp.t_set = [t; 3];
        }
        if let Some(a) = self.a_ref {
            inp.a_ref = a;
        }
    }
}

/// The communication grid: `t_k = t_start + k·dt` for `k = 0..n`, `n = round((t_end −
/// t_start)/dt)`, the last point exactly `t_end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub t_start: f64,
    pub t_end: f64,
    pub dt: f64,
}

impl Grid {
    pub fn new(t_start: f64, t_end: f64, dt: f64) -> Result<Grid, SimError> {
        if !(t_start.is_finite() && t_end.is_finite() && t_end >= t_start) {
            return Err(SimError::Grid(format!(
                "t_start = {t_start:?} s, t_end = {t_end:?} s: need finite t_end >= t_start"
            )));
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimError::Grid(format!("output interval dt = {dt:?} s must be > 0 and finite")));
        }
        let n = ((t_end - t_start) / dt).round();
        if n > 1e8 {
            return Err(SimError::Grid(format!(
                "{n:e} communication points from {t_start:?} s to {t_end:?} s at dt = {dt:?} s: more than 1e8"
            )));
        }
        Ok(Grid { t_start, t_end, dt })
    }

    /// Number of steps.
    pub fn steps(&self) -> usize {
        ((self.t_end - self.t_start) / self.dt).round() as usize
    }

    /// Grid point `k`.
    pub fn at(&self, k: usize) -> f64 {
        if k >= self.steps() {
            self.t_end
        } else {
            self.t_start + k as f64 * self.dt
        }
    }
}

/// The sampled run: the grid times and the outputs at each, and the solver's counts.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub outputs: Vec<Outputs>,
    pub stats: Stats,
}

/// Why a run stopped. The samples up to the failure are kept (`T`: the run's samples, those of
/// the no-slip model or of the slip model's [`crate::slip::SlipTrajectory`]).
#[derive(Clone, Debug, PartialEq)]
pub enum SimError<T = Trajectory> {
    /// The parameters are refused (as at fmi2ExitInitializationMode); the message names one.
    Params(String),
    /// The grid is unusable.
    Grid(String),
    /// The solver could not meet the tolerance (the FMU's Discard) in the step ending at `t_end`.
    Solver { t_end: f64, error: SolverError, done: Box<T> },
    /// An output would be non-finite at `t` (the FMU discards such a step).
    NonFinite { t: f64, name: &'static str, done: Box<T> },
}

impl<T> std::fmt::Display for SimError<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Params(m) | SimError::Grid(m) => f.write_str(m),
            SimError::Solver { t_end, error, .. } => {
                write!(f, "the step to t = {t_end:?} s failed: {error}")
            }
            SimError::NonFinite { t, name, .. } => write!(f, "the output {name} is not finite at t = {t:?} s"),
        }
    }
}

impl<T: std::fmt::Debug> std::error::Error for SimError<T> {}

/// Simulates `mp` on `grid`; `drive(t_k, outputs before the inputs of t_k)` says what the master
/// sets at each point (the outputs at `t_0` are those of the start with no inputs set).
pub fn simulate(
    mp: &ModelParams,
    grid: &Grid,
    mut drive: impl FnMut(f64, &Outputs) -> InputSet,
) -> Result<Trajectory, SimError> {
    let mut mp = *mp;
    mp.refresh();
    mp.validate().map_err(SimError::Params)?;
    let mut inp = Inputs::new(grid.t_start);
    let mut run = Integration::start(&mp, grid.t_start);
    let n = grid.steps();
    let mut out =
        Trajectory { t: Vec::with_capacity(n + 1), outputs: Vec::with_capacity(n + 1), stats: Stats::default() };
    let mut before = outputs(&mp, &inp, run.t, &run.y);
    for k in 0..=n {
        let set = drive(run.t, &before);
        if set != InputSet::default() {
            set.apply(&mut inp, run.t);
            run.fsal = None;
        }
        let o = outputs(&mp, &inp, run.t, &run.y);
        if let Some(name) = non_finite(&o) {
            return Err(SimError::NonFinite { t: run.t, name, done: Box::new(out) });
        }
        out.t.push(run.t);
        out.outputs.push(o);
        if k == n {
            break;
        }
        let t_end = grid.at(k + 1);
        if let Err(error) = advance(&mp, &inp, &mut run, t_end, &mut out.stats) {
            return Err(SimError::Solver { t_end, error, done: Box::new(out) });
        }
        before = outputs(&mp, &inp, run.t, &run.y);
    }
    Ok(out)
}

/// The first non-finite output, by name.
pub fn non_finite(o: &Outputs) -> Option<&'static str> {
    o.groups().iter().find(|(_, v)| v.iter().any(|x| !x.is_finite())).map(|(n, _)| *n)
}
