//! Runs whose inputs are known functions of time, sampled from the integrator's continuous
//! extension instead of stopping at every grid point.
//!
//! A [`Schedule`] says what is set at which times (constant inputs: once at the start; a ramp of
//! mode 1: `v_ref` and `a_ref` once, the reference `v_ref + a_ref (t − t_set)` is then a function
//! of t; piecewise inputs: one entry per breakpoint). [`simulate_scheduled`] runs it either way:
//!
//! * [`Sampling::Dense`] (the fast one): the solver stops only at the breakpoints (hit exactly,
//!   the inputs set there, as a master would set them at a communication point) and at `t_end`;
//!   between them the grid's samples come from the step's continuous extension
//!   ([`crate::solver::Dense`], order 4; [`crate::rosenbrock::Dense`], order 3 for the slip
//!   model). It integrates the ODE the landing path integrates: between two breakpoints both
//!   hold the same inputs and the same reference function of t. What differs: the internal steps
//!   (not cut at the samples, so the states differ within the tolerance's scale, not in bits),
//!   the anti-windup's hold of `e_int` on ±e_int_max (after every accepted internal step instead
//!   of at every grid point: both are the same saturation, applied at different instants), and
//!   a solver's limit of `max_internal_steps` per communication step becomes that many per grid
//!   interval of a stretch between breakpoints.
//! * [`Sampling::Land`]: [`crate::simulate()`] itself, every grid point a stop, the inputs of an
//!   entry set at the first grid point at or after its time (a master sets inputs at
//!   communication points only): C3P.fmu's Co-Simulation bit for bit.
//!
//! The interpolant's error is not what the step-size control bounds (only the steps' ends are):
//! the models' `max_step` (0.05 s by default) keeps it within the tolerance's scale.

use crate::inputs::Inputs;
use crate::outputs::{outputs, Outputs};
use crate::params::ModelParams;
use crate::simulate::{non_finite, simulate, Grid, InputSet, SimError, Trajectory};
use crate::solver::{integrate_observed, Dense, Settings, Stats};
use crate::state::{I_EINT, NS};
use crate::step::{settings, Integration};

/// How a run's grid is sampled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampling {
    /// From the continuous extension; the solver stops at the breakpoints and the end only.
    #[default]
    Dense,
    /// The solver stops at every grid point (C3P.fmu's Co-Simulation, bit for bit).
    Land,
}

/// What is set at which times: entries `(t, set)` in time order (an entry at or before the
/// grid's start is set at the start).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schedule {
    entries: Vec<(f64, InputSet)>,
}

impl Schedule {
    /// Nothing set: at rest (mode 0), or a zero reference (mode 1).
    pub fn new() -> Schedule {
        Schedule::default()
    }

    /// `set` at the start, then held.
    pub fn constant(set: InputSet) -> Schedule {
        Schedule::new().then(f64::NEG_INFINITY, set)
    }

    /// Adds an entry at `t`: after the entries at earlier or equal times, so that an entry at
    /// the same time overrides what it sets too.
    pub fn then(mut self, t: f64, set: InputSet) -> Schedule {
        let at = self.entries.partition_point(|(te, _)| *te <= t);
        self.entries.insert(at, (t, set));
        self
    }

    pub fn entries(&self) -> &[(f64, InputSet)] {
        &self.entries
    }

    /// The breakpoints strictly inside `(t_start, t_end)`, each once, in order.
    pub(crate) fn breakpoints(&self, t_start: f64, t_end: f64) -> Vec<f64> {
        let mut b: Vec<f64> = self.entries.iter().map(|e| e.0).filter(|t| *t > t_start && *t < t_end).collect();
        b.dedup();
        b
    }

    /// Applies, at `t`, every entry with a time at or before `t` from `*next` on; advances
    /// `*next`. Whether anything was set.
    pub(crate) fn apply_due(&self, next: &mut usize, inp: &mut Inputs, t: f64) -> bool {
        let mut any = false;
        while let Some((te, set)) = self.entries.get(*next) {
            if *te > t {
                break;
            }
            set.apply(inp, t);
            any |= *set != InputSet::default();
            *next += 1;
        }
        any
    }

    /// The master of the landing path: at each grid point, the entries due there.
    pub fn drive<O>(&self) -> impl FnMut(f64, &O) -> InputSet + '_ {
        let mut next = 0;
        move |t, _| {
            let mut merged = InputSet::default();
            while let Some((te, set)) = self.entries.get(next) {
                if *te > t {
                    break;
                }
                merged.tau = set.tau.or(merged.tau);
                merged.v_ref = set.v_ref.or(merged.v_ref);
                merged.a_ref = set.a_ref.or(merged.a_ref);
                next += 1;
            }
            merged
        }
    }
}

/// The solver settings of one stretch between breakpoints covering `intervals` grid intervals:
/// `max_internal_steps` per grid interval, as the landing path allows per communication step.
pub(crate) fn stretch_settings(base: Settings, intervals: usize) -> Settings {
    Settings { max_steps: base.max_steps.saturating_mul(intervals.max(1) as u64), ..base }
}

/// The number of grid intervals that end in `(t_a, t_b]`.
pub(crate) fn intervals_within(grid: &Grid, t_a: f64, t_b: f64) -> usize {
    let first = ((t_a - grid.t_start) / grid.dt).floor().max(0.0) as usize;
    let last = ((t_b - grid.t_start) / grid.dt).ceil().max(0.0) as usize;
    last.saturating_sub(first).min(grid.steps()).max(1)
}

/// Simulates `mp` on `grid` with the inputs of `schedule`, sampled as `sampling` says (see the
/// module's header for what differs between the two).
pub fn simulate_scheduled(
    mp: &ModelParams,
    grid: &Grid,
    schedule: &Schedule,
    sampling: Sampling,
) -> Result<Trajectory, SimError> {
    match sampling {
        Sampling::Land => simulate(mp, grid, schedule.drive()),
        Sampling::Dense => simulate_dense(mp, grid, schedule),
    }
}

/// The anti-windup's hold of `e_int` on ±e_int_max (what [`crate::step::advance`] does after a
/// communication step); whether it changed `y`.
fn hold(mp: &ModelParams, y: &mut [f64; NS]) -> bool {
    let mut changed = false;
    for k in 0..3 {
        let m = mp.e_int_max[k];
        let e = &mut y[I_EINT + k];
        if e.abs() > m {
            *e = e.max(-m).min(m);
            changed = true;
        }
    }
    changed
}

/// [`Sampling::Dense`] for the no-slip model (DOPRI5 and its continuous extension).
fn simulate_dense(mp: &ModelParams, grid: &Grid, schedule: &Schedule) -> Result<Trajectory, SimError> {
    let n = grid.steps();
    let (mut t, mut o) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    let r = simulate_dense_into(mp, grid, schedule, |tk, ok| {
        t.push(tk);
        o.push(*ok);
    });
    let done = |stats: Stats, t, outputs| Box::new(Trajectory { t, outputs, stats });
    match r {
        Ok(stats) => Ok(Trajectory { t, outputs: o, stats }),
        Err(SimError::Params(m)) => Err(SimError::Params(m)),
        Err(SimError::Grid(m)) => Err(SimError::Grid(m)),
        Err(SimError::Solver { t_end, error, done: st }) => {
            Err(SimError::Solver { t_end, error, done: done(*st, t, o) })
        }
        Err(SimError::NonFinite { t: tf, name, done: st }) => {
            Err(SimError::NonFinite { t: tf, name, done: done(*st, t, o) })
        }
    }
}

/// [`Sampling::Dense`] for the no-slip model with each sample handed to `push(t_k, outputs)`
/// in grid order (every output finite) instead of stored: the solver's counts, or why it
/// stopped (its `done`: the counts up to there, the samples pushed so far).
pub fn simulate_dense_into(
    mp: &ModelParams,
    grid: &Grid,
    schedule: &Schedule,
    mut push: impl FnMut(f64, &Outputs),
) -> Result<Stats, SimError<Stats>> {
    let mut mp = *mp;
    mp.refresh();
    mp.validate().map_err(SimError::Params)?;
    let mut inp = Inputs::new(grid.t_start);
    let mut run = Integration::start(&mp, grid.t_start);
    let n = grid.steps();
    let mut stats = Stats::default();
    let mut next = 0;
    schedule.apply_due(&mut next, &mut inp, run.t);
    let mut stops = schedule.breakpoints(grid.t_start, grid.t_end);
    stops.push(grid.t_end);
    let base = settings(&mp);
    let mut k = 0;
    for (i, &stop) in stops.iter().chain(std::iter::once(&grid.t_end)).enumerate() {
        // The grid points at this stop, from the state (after the inputs set here).
        while k <= n && grid.at(k) <= run.t {
            let o = outputs(&mp, &inp, run.t, &run.y);
            if let Some(name) = non_finite(&o) {
                return Err(SimError::NonFinite { t: run.t, name, done: Box::new(stats) });
            }
            push(grid.at(k), &o);
            k += 1;
        }
        if k > n || i == stops.len() {
            break;
        }
        let s = stretch_settings(base, intervals_within(grid, run.t, stop));
        let mut bad = None;
        let mut observe = |d: &Dense<NS>, y: &mut [f64; NS]| {
            while bad.is_none() && k <= n && grid.at(k) < stop && grid.at(k) <= d.t1() {
                let t = grid.at(k);
                let mut yk = d.at(t);
                hold(&mp, &mut yk);
                let o = outputs(&mp, &inp, t, &yk);
                match non_finite(&o) {
                    Some(name) => bad = Some((t, name)),
                    None => {
                        push(t, &o);
                        k += 1;
                    }
                }
            }
            hold(&mp, y)
        };
        let f = |tt: f64, yy: &[f64; NS]| crate::dynamics::derivative(&mp, &inp, tt, yy);
        let Integration { t, y, h, fsal } = &mut run;
        let result = integrate_observed(f, &s, t, y, stop, h, fsal, &mut stats, Some(&mut observe));
        if let Some((t, name)) = bad {
            return Err(SimError::NonFinite { t, name, done: Box::new(stats) });
        }
        if let Err(error) = result {
            return Err(SimError::Solver { t_end: stop, error, done: Box::new(stats) });
        }
        if schedule.apply_due(&mut next, &mut inp, run.t) {
            run.fsal = None;
        }
    }
    Ok(stats)
}
