//! One communication step of the slip model, what `C3Pslip.fmu`'s fmi2DoStep / fmi3DoStep
//! integrate and [`super::simulate()`] runs: Rodas4 on the exact Jacobian from `t` to `t_end`
//! with the held inputs, the tolerances and limits of the parameters, then the anti-windup's
//! hold on the integrator state (as [`crate::step::advance`] does for the no-slip model).

use super::dynamics::{derivative, jacobian};
use super::params::SlipParams;
use super::state::{I_EINT, NS};
use crate::inputs::Inputs;
use crate::solver::{SolverError, Stats};
use crate::step::settings;
use c3p_generated::c3p_slip::unconstrained::PreparedParams;

/// Where an integration stands between communication points: time, state and the solver's
/// step-size proposal (0: let it choose).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integration {
    pub t: f64,
    pub y: [f64; NS],
    pub h: f64,
}

/// Advances `run` to `t_end` (`pp`: the prepared parameters of `sp`). On an error `run` is at
/// the last accepted internal step. The step counts accumulate in `stats`.
pub fn advance(
    sp: &SlipParams,
    pp: &PreparedParams,
    inp: &Inputs,
    run: &mut Integration,
    t_end: f64,
    stats: &mut Stats,
) -> Result<(), SolverError> {
    let f = |tt: f64, yy: &[f64; NS]| derivative(sp, pp, inp, tt, yy);
    let jac = |tt: f64, yy: &[f64; NS]| jacobian(sp, pp, inp, tt, yy);
    let result =
        crate::rosenbrock::integrate(f, jac, &settings(&sp.base), &mut run.t, &mut run.y, t_end, &mut run.h, stats);
    for k in 0..3 {
        let m = sp.base.e_int_max[k];
        run.y[I_EINT + k] = run.y[I_EINT + k].max(-m).min(m);
    }
    result
}
