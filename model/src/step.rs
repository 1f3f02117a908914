//! One communication step, exactly what `fmi2DoStep` / `fmi3DoStep` integrate: the adaptive
//! Dormand–Prince solver from `t` to `t_end` with the held inputs, then the anti-windup's hold on
//! the integrator state itself (the solver may step a little past ±e_int_max within one internal
//! step; identity without a limit). The FMU, [`crate::simulate()`] and every native user call this
//! one function, so they simulate the same model.

use crate::dynamics::derivative;
use crate::inputs::Inputs;
use crate::params::ModelParams;
use crate::solver::{integrate_fsal, Settings, SolverError, Stats};
use crate::state::{I_EINT, NS};

/// The solver settings of the parameters (tolerances, largest step, step limit).
pub fn settings(mp: &ModelParams) -> Settings {
    Settings {
        rel_tol: mp.rel_tol,
        abs_tol: mp.abs_tol,
        max_step: mp.max_step,
        max_steps: mp.max_internal_steps.max(1) as u64,
    }
}

/// Where an integration stands between communication points: time, state, the solver's
/// step-size proposal (0: let it choose) and the first-same-as-last derivative `f(t, y)` if
/// known (it must be exactly that; `None` after anything changed inputs or state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integration {
    pub t: f64,
    pub y: [f64; NS],
    pub h: f64,
    pub fsal: Option<[f64; NS]>,
}

impl Integration {
    /// At the start: the parameters' initial state at `t`.
    pub fn start(mp: &ModelParams, t: f64) -> Integration {
        Integration { t, y: mp.initial_state(), h: 0.0, fsal: None }
    }
}

/// Advances `run` to `t_end`. On an error `run` is at the last accepted internal step (its
/// time is the last successful time). The step counts accumulate in `stats`.
pub fn advance(
    mp: &ModelParams,
    inp: &Inputs,
    run: &mut Integration,
    t_end: f64,
    stats: &mut Stats,
) -> Result<(), SolverError> {
    let Integration { t, y, h, fsal } = run;
    let result = integrate_fsal(|tt, yy| derivative(mp, inp, tt, yy), &settings(mp), t, y, t_end, h, fsal, stats);
    for k in 0..3 {
        let m = mp.e_int_max[k];
        let e = &mut y[I_EINT + k];
        if e.abs() > m {
            *e = e.max(-m).min(m);
            *fsal = None;
        }
    }
    result
}
