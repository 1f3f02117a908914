//! Shared helpers of the modelgen integration tests.
#![allow(dead_code)]

use modelgen::description::Description;
use modelgen::expr::ExprId;
use modelgen::model::Model;

/// Deterministic pseudo-random numbers, so failures reproduce; and det of a 3×3 matrix.
#[allow(unused_imports)] // each test binary uses its own part of this module
pub use c3p_testkit::{det3, Rng};

pub fn c3p() -> Description {
    Description::parse(include_str!("../../../robots/c3p.toml")).unwrap()
}

/// A description with other hip angles (and the C3P's parameters).
pub fn with_hips(alpha_deg: &[f64]) -> Description {
    let mut d = c3p();
    d.name = format!("test-{}", alpha_deg.len());
    d.casters = alpha_deg.iter().map(|&a| modelgen::description::Caster { alpha_deg: a }).collect();
    d
}

/// One random state and parameter set (parameters by Rust field, in the description's order).
pub struct Sample {
    pub params: Vec<(String, f64)>,
    pub q: Vec<f64>,
    pub pdot: [f64; 3],
}

/// With `random_params`, every parameter random in its range (the §10 extensions in a range of
/// the size of a real robot's: an offset of centimetres, friction of a tenth of a N m, a
/// rate `omega_c` of the order of the speeds); else the defaults.
pub fn sample(rng: &mut Rng, n_casters: usize, random_params: bool, defaults: &Description) -> Sample {
    let params = defaults
        .parameters
        .physical
        .iter()
        .map(|p| {
            let ext = modelgen::robot::EXTENSIONS.contains(&p.field().as_str()) || p.field() == "omega_c";
            let v = match p.range {
                _ if !random_params => p.value,
                Some([lo, _]) if ext && p.field() == "omega_c" => lo.max(0.05) * rng.range(1.0, 10.0),
                Some([lo, hi]) if ext => rng.range(lo.max(-0.1), hi.min(0.3)),
                Some([lo, hi]) => rng.range(lo, hi),
                None => p.value * rng.range(0.5, 2.0),
            };
            (p.field(), v)
        })
        .collect();
    let mut q = vec![rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-3.2, 3.2)];
    for _ in 0..n_casters {
        q.push(rng.range(-6.3, 6.3));
    }
    for _ in 0..n_casters {
        q.push(rng.range(-10.0, 10.0));
    }
    Sample { params, q, pdot: [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.5, 1.5)] }
}

/// The symbol environment of a sample for `Ctx::eval` (rates: ṗ, and `qdot_all` if given).
pub fn env(model: &Model, s: &Sample, qdot_all: Option<&[f64]>) -> Vec<f64> {
    let mut env = vec![0.0; model.ctx.n_syms()];
    for (f, v) in &s.params {
        env[model.robot.param(f).index()] = *v;
    }
    let sys = &model.robot.system;
    for (k, c) in sys.coords.iter().enumerate() {
        env[c.q.index()] = s.q[k];
    }
    for (k, &i) in sys.independent.iter().enumerate() {
        env[sys.coords[i].qdot.index()] = s.pdot[k];
    }
    if let Some(qd) = qdot_all {
        for (k, c) in sys.coords.iter().enumerate() {
            env[c.qdot.index()] = qd[k];
        }
    }
    env
}

pub fn eval(model: &Model, e: ExprId, env: &[f64]) -> f64 {
    model.ctx.eval(e, env)
}

/// Worst relative deviation, scaled by the largest entry of `want`.
pub fn rel_dev(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    got.iter().zip(want).fold(0.0f64, |m, (g, w)| m.max((g - w).abs() / scale))
}

/// Smallest eigenvalue of a symmetric 3×3 matrix (cyclic Jacobi).
pub fn min_eig3(mut a: [[f64; 3]; 3]) -> f64 {
    for _ in 0..50 {
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut b = a;
            for k in 0..3 {
                b[k][p] = c * a[k][p] - s * a[k][q];
                b[k][q] = s * a[k][p] + c * a[k][q];
            }
            let b2 = b;
            for k in 0..3 {
                b[p][k] = c * b2[p][k] - s * b2[q][k];
                b[q][k] = s * b2[p][k] + c * b2[q][k];
            }
            a = b;
        }
    }
    a[0][0].min(a[1][1]).min(a[2][2])
}

impl Sample {
    /// The sample with every §10 parameter at its default (zero): a state of the ideal model.
    pub fn ideal(mut self) -> Sample {
        for (f, v) in self.params.iter_mut() {
            if modelgen::robot::EXTENSIONS.contains(&f.as_str()) {
                *v = 0.0;
            }
        }
        self
    }
}
