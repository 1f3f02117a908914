//! The structure of C3Pslip.fmu from its exact linearization: a known is a dependency of an
//! unknown where the tangent along it is not zero at one of [`SAMPLES`] points (random states,
//! inputs and parameters with every §10 term and the contact on, both modes, no torque limit or
//! anti-windup acting, so no slope is zero by saturation). A structural zero is zero at every
//! point; a dependency that vanished at all of them by chance is of probability zero.

use super::Kind;
use crate::model::{self, Direction, Linearization};
use crate::variables::{self, states, Causality, Field};
use c3p_generated::N_CASTERS as N;
use c3p_model::{Inputs, ModelParams, Param};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

const SAMPLES: usize = 8;
/// Relative size below which a sampled entry counts as zero.
const ROUND_OFF: f64 = 1e-12;

/// The runtime knowns: the states, then the inputs.
fn knowns() -> Vec<Field> {
    let inputs = (0..N).map(Field::Tau).chain((0..3).map(Field::VRef)).chain((0..3).map(Field::ARef));
    states().into_iter().map(|(x, _)| x).chain(inputs).collect()
}

fn seed(f: Field) -> Direction {
    let mut d = Direction::default();
    match f {
        Field::Tau(i) => d.tau[i] = 1.0,
        Field::VRef(k) => d.v_ref[k] = 1.0,
        Field::ARef(k) => d.a_ref[k] = 1.0,
        s => d.y[states().iter().position(|&(x, _)| x == s).expect("a state")] = 1.0,
    }
    d
}

/// A point of the sampling: parameters, inputs, time and state.
fn sample(k: usize) -> (model::Params, Inputs, f64, [f64; model::NS]) {
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64 ^ (k as u64).wrapping_mul(0x2545_f491_4f6c_dd1d);
    let mut rnd = move |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut mp = ModelParams { mode: (k % 2) as i32, ..ModelParams::default() };
    for (name, lo, hi) in [
        ("x_G", -0.03, 0.03),
        ("y_G", -0.03, 0.03),
        ("b_s", 0.005, 0.02),
        ("f_s", 0.01, 0.05),
        ("b_x", 0.005, 0.02),
        ("f_x", 0.01, 0.05),
        ("c_rr", 0.005, 0.02),
        ("k_ax", 0.1, 1.0),
    ] {
        let p = Param::by_name(name).unwrap_or_else(|| panic!("parameter {name}"));
        p.set(&mut mp, rnd(lo, hi));
    }
    let mut p = model::params_of(mp);
    model::set_extra_param(&mut p, Field::Mu, rnd(0.3, 1.0));
    model::set_extra_param(&mut p, Field::VC, rnd(1e-3, 1e-2));
    p.refresh();
    let mut y = p.initial_state();
    y.iter_mut().for_each(|x| *x += rnd(-0.5, 0.5));
    let inp = Inputs {
        tau: std::array::from_fn(|_| rnd(-0.5, 0.5)),
        v_ref: std::array::from_fn(|_| rnd(-0.3, 0.3)),
        a_ref: std::array::from_fn(|_| rnd(-0.2, 0.2)),
        // at the time the reference was set: the extrapolation v_ref + a_ref (t − t_set) of
        // Co-Simulation is not part of the model (ME has none), so a_ref reaches only p̈_d
        t_set: [0.3; 3],
    };
    (p, inp, 0.3, y)
}

/// The unknowns: the outputs and the state derivatives, in table order.
fn unknowns() -> Vec<Field> {
    variables::build()
        .iter()
        .filter(|v| v.causality == Causality::Output || v.derivative_of.is_some())
        .map(|v| v.field)
        .collect()
}

/// Bounds of the dependency table (checked when it is filled).
const MAX_UNKNOWNS: usize = 256;
const MAX_KNOWNS: usize = 64;

/// `NZ[unknown][known]`: nonzero somewhere in the samples. Static data filled in place: a
/// heap map cached here outlived every dlclose (25 KB lost per load, issue 29), and a table
/// built on the stack and moved in would cost the 16 KB of thread stack the first
/// fmi2Instantiate runs on.
static NZ: [[AtomicBool; MAX_KNOWNS]; MAX_UNKNOWNS] =
    [const { [const { AtomicBool::new(false) }; MAX_KNOWNS] }; MAX_UNKNOWNS];
static FILLED: Once = Once::new();

/// The dependencies of every unknown (outputs and derivatives), computed once per load.
fn table() -> &'static [[AtomicBool; MAX_KNOWNS]; MAX_UNKNOWNS] {
    FILLED.call_once(|| {
        let (unknowns, known) = (unknowns(), knowns());
        assert!(unknowns.len() <= MAX_UNKNOWNS && known.len() <= MAX_KNOWNS, "dependency table too small");
        for k in 0..SAMPLES {
            let (p, inp, time, y) = sample(k);
            let lin = Box::new(Linearization::at(&p, &inp, time, &y));
            // d[i][j], freed before this returns
            let d: Vec<Vec<f64>> = {
                let cols: Vec<_> = known.iter().map(|&g| lin.along(&seed(g))).collect();
                let entry = |tg: &model::Tangent, u| model::output_value(&tg.outputs, u).unwrap_or(f64::NAN);
                unknowns.iter().map(|&u| cols.iter().map(|tg| entry(tg, u)).collect()).collect()
            };
            for (i, row) in d.iter().enumerate() {
                // an entry that vanishes mathematically can be round-off in floating point
                // (∂φ̇_sensed/∂φ): zero below 1e-12 of the row's largest
                let scale = row.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                for (j, x) in row.iter().enumerate() {
                    // NaN (no finite tangent at the sample) counts as a dependency
                    if x.is_nan() || x.abs() > ROUND_OFF * scale {
                        NZ[i][j].store(true, Ordering::Relaxed);
                    }
                }
            }
        }
    });
    &NZ
}

/// What a state itself is, as an unknown (the derivative of another state): itself.
fn is_state(f: Field) -> bool {
    states().iter().any(|&(x, _)| x == f)
}

pub fn runtime(f: Field) -> Option<Vec<(Field, Kind)>> {
    if is_state(f) {
        return Some(vec![(f, Kind::Constant)]);
    }
    let i = unknowns().iter().position(|&u| u == f)?;
    let nz = &table()[i];
    Some(
        knowns()
            .into_iter()
            .enumerate()
            .filter(|&(j, _)| nz[j].load(Ordering::Relaxed))
            .map(|(_, g)| (g, Kind::Dependent))
            .collect(),
    )
}

/// Every parameter and input (the slip model's initial state and outputs depend on nearly
/// all of them; a superset is what the standard allows).
pub fn initial(f: Field) -> Vec<(Field, Kind)> {
    if runtime(f).is_none() {
        return Vec::new();
    }
    let inputs = (0..N).map(Field::Tau).chain((0..3).map(Field::VRef)).chain((0..3).map(Field::ARef));
    std::iter::once(Field::Mode)
        .chain(variables::real_param_fields())
        .chain(inputs)
        .map(|g| (g, Kind::Dependent))
        .collect()
}
