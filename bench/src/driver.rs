//! Measures one generated crate (whatever `c3p_generated` is linked: the workspace crate for the
//! C3P, a regenerated temp crate for 4 and 6 casters) against the CasADi shared object built for
//! the same hip angles: first checks that both agree, then times both with the same harness and
//! the same inputs.
//!
//! The generated functions take prepared parameters (`Params::prepare`, the parameter-only
//! work, done once when the parameters change, as the FMU does): they are prepared once, outside
//! the timed loops. CasADi's functions take the parameters as an input and redo that work at
//! every call; `rhs_prepare_each_ns` times the generated `rhs` with `prepare` in every call too.

use crate::casadi_so::{CasadiFn, Library};
use crate::harness::{pin_to_current_core, ratios, rel_err, stats, time_interleaved, timer, unpin, Plan, Rng};
use c3p_generated::{self as generated, Params, N_CASTERS, N_Q};
use std::path::Path;

/// Agreement required before anything is timed (relative, per output vector).
pub const AGREE_TOL: f64 = 1e-10;
/// Number of precomputed random inputs that the timing loops cycle through (a power of two
/// keeps the cycle cheap; 256 inputs fit in L1 comfortably for every N here).
const N_INPUTS: usize = 256;
/// States on which the two implementations are compared before timing.
const N_CHECK: usize = 16;

pub struct Input {
    pub q: [f64; N_Q],
    pub pdot: [f64; 3],
    pub tau: [f64; N_CASTERS],
}

/// Random states: angles anywhere, positions within ±5 m, velocities within ±1 (m/s, rad/s),
/// torques within ±1 N m.
pub fn random_inputs(n: usize, seed: u64) -> Vec<Input> {
    let mut rng = Rng::new(seed);
    let pi = std::f64::consts::PI;
    (0..n)
        .map(|_| {
            let mut q = [0.0; N_Q];
            q[0] = rng.uniform(-5.0, 5.0);
            q[1] = rng.uniform(-5.0, 5.0);
            for x in q.iter_mut().skip(2) {
                *x = rng.uniform(-pi, pi);
            }
            let pdot = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
            let mut tau = [0.0; N_CASTERS];
            for t in tau.iter_mut() {
                *t = rng.uniform(-1.0, 1.0);
            }
            Input { q, pdot, tau }
        })
        .collect()
}

/// Parameters in the order of the CasADi input `params`.
pub fn params_vec(p: &Params) -> [f64; 11] {
    [p.h, p.d, p.r, p.m_p, p.i_p, p.m_w, p.i_wx, p.i_wz, p.m_l, p.i_l, p.e_l]
}

#[derive(Debug, Clone)]
pub struct Measured {
    pub n_casters: usize,
    /// Medians over the repetitions of ns per call.
    pub mr_hr_ns: f64,
    pub rhs_ns: f64,
    pub casadi_mr_hr_ns: f64,
    pub casadi_rhs_ns: f64,
    /// `prepare` and `rhs` in every call (the parameter-only work per call, as CasADi's).
    pub rhs_prepare_each_ns: f64,
    /// Minima over the repetitions.
    pub mr_hr_ns_min: f64,
    pub rhs_ns_min: f64,
    pub casadi_mr_hr_ns_min: f64,
    pub casadi_rhs_ns_min: f64,
    /// Medians and interquartile ranges of the per-repetition ratios generated / CasADi.
    pub mr_hr_ratio: f64,
    pub mr_hr_ratio_iqr: f64,
    pub rhs_ratio: f64,
    pub rhs_ratio_iqr: f64,
    /// c3p-model.md §10: the ideal model's `rhs` called directly (the function of before §10),
    /// and the public `rhs` with every extension on (the real model), medians in ns.
    pub rhs_ideal_direct_ns: f64,
    pub rhs_real_ns: f64,
    /// Medians of the per-rep ratios: public `rhs` at the defaults / ideal `rhs` direct (the cost
    /// of the switch), and extensions on / off.
    pub rhs_switch_ratio: f64,
    pub rhs_real_ratio: f64,
    /// The core the timing thread was pinned to (None: not pinned).
    pub pinned_cpu: Option<usize>,
    pub reps: usize,
    pub calls: usize,
    /// Largest relative disagreement seen on the check states (M_r, h_r and the rhs outputs).
    pub max_rel_err: f64,
    pub agree: bool,
}

impl Measured {
    pub fn to_json(&self) -> String {
        format!(
            "{{\"n_casters\":{},\"mr_hr_ns\":{:e},\"rhs_ns\":{:e},\"casadi_mr_hr_ns\":{:e},\"casadi_rhs_ns\":{:e},\"rhs_prepare_each_ns\":{:e},\"mr_hr_ns_min\":{:e},\"rhs_ns_min\":{:e},\"casadi_mr_hr_ns_min\":{:e},\"casadi_rhs_ns_min\":{:e},\"mr_hr_ratio\":{:e},\"mr_hr_ratio_iqr\":{:e},\"rhs_ratio\":{:e},\"rhs_ratio_iqr\":{:e},\"rhs_ideal_direct_ns\":{:e},\"rhs_real_ns\":{:e},\"rhs_switch_ratio\":{:e},\"rhs_real_ratio\":{:e},\"pinned_cpu\":{},\"max_rel_err\":{:e},\"agree\":{}}}",
            self.n_casters,
            self.mr_hr_ns,
            self.rhs_ns,
            self.casadi_mr_hr_ns,
            self.casadi_rhs_ns,
            self.rhs_prepare_each_ns,
            self.mr_hr_ns_min,
            self.rhs_ns_min,
            self.casadi_mr_hr_ns_min,
            self.casadi_rhs_ns_min,
            self.mr_hr_ratio,
            self.mr_hr_ratio_iqr,
            self.rhs_ratio,
            self.rhs_ratio_iqr,
            self.rhs_ideal_direct_ns,
            self.rhs_real_ns,
            self.rhs_switch_ratio,
            self.rhs_real_ratio,
            self.pinned_cpu.map(|c| c.to_string()).unwrap_or_else(|| "null".into()),
            self.max_rel_err,
            self.agree
        )
    }
}

#[inline]
fn cas_mr_hr(f: &mut CasadiFn, par: &[f64; 11], x: &Input, m: &mut [f64; 9], h: &mut [f64; 3]) {
    f.call(&[x.q.as_ptr(), x.pdot.as_ptr(), par.as_ptr()], &[m.as_mut_ptr(), h.as_mut_ptr()]);
}

#[inline]
fn cas_rhs(
    f: &mut CasadiFn,
    par: &[f64; 11],
    x: &Input,
    pdd: &mut [f64; 3],
    tsd: &mut [f64; N_CASTERS],
    txd: &mut [f64; N_CASTERS],
) {
    f.call(
        &[x.q.as_ptr(), x.pdot.as_ptr(), x.tau.as_ptr(), par.as_ptr()],
        &[pdd.as_mut_ptr(), tsd.as_mut_ptr(), txd.as_mut_ptr()],
    );
}

fn flat_mr(m: &[[f64; 3]; 3]) -> [f64; 9] {
    // column-major, as CasADi stores a dense 3x3
    let mut out = [0.0; 9];
    for c in 0..3 {
        for r in 0..3 {
            out[c * 3 + r] = m[r][c];
        }
    }
    out
}

/// Compares and times. `casadi_so` is the shared object built from bench/casadi/casadi_model.py
/// for the hip angles of the linked generated crate.
pub fn run(casadi_so: &Path, plan: Plan) -> Result<Measured, String> {
    let lib = Library::open(casadi_so)?;
    let mut cas_mr_hr_fn = lib.function("c3p_mr_hr", 3, 2)?;
    let mut cas_rhs_fn = lib.function("c3p_rhs", 4, 3)?;
    let params = Params::DEFAULT;
    let p = params.prepare();
    let par = params_vec(&params);
    let inputs = random_inputs(N_INPUTS, 0xC3B0 + N_CASTERS as u64);

    // ---- agreement ---------------------------------------------------------------------------
    let mut worst = 0.0f64;
    for x in inputs.iter().take(N_CHECK) {
        let (m, h) = generated::mr_hr(&p, &x.q, &x.pdot);
        let (mut cm, mut ch) = ([0.0; 9], [0.0; 3]);
        cas_mr_hr(&mut cas_mr_hr_fn, &par, x, &mut cm, &mut ch);
        worst = worst.max(rel_err(&flat_mr(&m), &cm)).max(rel_err(&h, &ch));

        let r = generated::rhs(&p, &x.q, &x.pdot, &x.tau);
        let (mut pdd, mut tsd, mut txd) = ([0.0; 3], [0.0; N_CASTERS], [0.0; N_CASTERS]);
        cas_rhs(&mut cas_rhs_fn, &par, x, &mut pdd, &mut tsd, &mut txd);
        worst = worst.max(rel_err(&r.pdd, &pdd)).max(rel_err(&r.theta_s_dot, &tsd)).max(rel_err(&r.theta_x_dot, &txd));
    }
    let agree = worst <= AGREE_TOL;

    // ---- timing: same inputs, same sink, the (prepared) parameters through black_box so that
    // nothing that depends only on them can be folded or hoisted out of the loop by the compiler --
    use std::hint::black_box;
    let n = inputs.len();
    let mut t_mr_hr = timer(n, |i: usize| {
        let x = &inputs[i];
        let (m, h) = generated::mr_hr(black_box(&p), &x.q, &x.pdot);
        m.iter().flatten().sum::<f64>() + h.iter().sum::<f64>()
    });
    let mut t_cas_mr_hr = timer(n, |i: usize| {
        let x = &inputs[i];
        let (mut m, mut h) = ([0.0; 9], [0.0; 3]);
        cas_mr_hr(&mut cas_mr_hr_fn, black_box(&par), x, &mut m, &mut h);
        m.iter().sum::<f64>() + h.iter().sum::<f64>()
    });
    let mut t_rhs = timer(n, |i: usize| {
        let x = &inputs[i];
        let r = generated::rhs(black_box(&p), &x.q, &x.pdot, &x.tau);
        r.pdd.iter().sum::<f64>() + r.theta_s_dot.iter().sum::<f64>() + r.theta_x_dot.iter().sum::<f64>()
    });
    let mut t_cas_rhs = timer(n, |i: usize| {
        let x = &inputs[i];
        let (mut pdd, mut tsd, mut txd) = ([0.0; 3], [0.0; N_CASTERS], [0.0; N_CASTERS]);
        cas_rhs(&mut cas_rhs_fn, black_box(&par), x, &mut pdd, &mut tsd, &mut txd);
        pdd.iter().sum::<f64>() + tsd.iter().sum::<f64>() + txd.iter().sum::<f64>()
    });
    let mut t_rhs_prepare_each = timer(n, |i: usize| {
        let x = &inputs[i];
        let r = generated::rhs(&black_box(&params).prepare(), &x.q, &x.pdot, &x.tau);
        r.pdd.iter().sum::<f64>() + r.theta_s_dot.iter().sum::<f64>() + r.theta_x_dot.iter().sum::<f64>()
    });

    // §10: the function of before (the ideal model's, no switch), and the real model
    let real =
        Params { x_g: 0.02, y_g: -0.01, b_s: 0.05, f_s: 0.1, b_x: 0.02, f_x: 0.05, c_rr: 0.01, ..params }.prepare();
    let mut t_rhs_ideal = timer(n, |i: usize| {
        let x = &inputs[i];
        let r = generated::ideal::rhs(black_box(&p.ideal), &x.q, &x.pdot, &x.tau);
        r.pdd.iter().sum::<f64>() + r.theta_s_dot.iter().sum::<f64>() + r.theta_x_dot.iter().sum::<f64>()
    });
    let mut t_rhs_real = timer(n, |i: usize| {
        let x = &inputs[i];
        let r = generated::rhs(black_box(&real), &x.q, &x.pdot, &x.tau);
        r.pdd.iter().sum::<f64>() + r.theta_s_dot.iter().sum::<f64>() + r.theta_x_dot.iter().sum::<f64>()
    });

    let pin = pin_to_current_core();
    let t = time_interleaved(
        plan,
        &mut [
            &mut t_mr_hr,
            &mut t_cas_mr_hr,
            &mut t_rhs,
            &mut t_cas_rhs,
            &mut t_rhs_prepare_each,
            &mut t_rhs_ideal,
            &mut t_rhs_real,
        ],
    );
    if let Some((_, old)) = &pin {
        unpin(old);
    }
    let st: Vec<_> = t.iter().map(|v| stats(v)).collect();
    let mr_ratio = stats(&ratios(&t[0], &t[1]));
    let rhs_ratio = stats(&ratios(&t[2], &t[3]));
    let switch_ratio = stats(&ratios(&t[2], &t[5]));
    let real_ratio = stats(&ratios(&t[6], &t[2]));

    Ok(Measured {
        n_casters: N_CASTERS,
        mr_hr_ns: st[0].median,
        casadi_mr_hr_ns: st[1].median,
        rhs_ns: st[2].median,
        casadi_rhs_ns: st[3].median,
        rhs_prepare_each_ns: st[4].median,
        mr_hr_ns_min: st[0].min,
        casadi_mr_hr_ns_min: st[1].min,
        rhs_ns_min: st[2].min,
        casadi_rhs_ns_min: st[3].min,
        mr_hr_ratio: mr_ratio.median,
        mr_hr_ratio_iqr: mr_ratio.iqr,
        rhs_ratio: rhs_ratio.median,
        rhs_ratio_iqr: rhs_ratio.iqr,
        rhs_ideal_direct_ns: st[5].median,
        rhs_real_ns: st[6].median,
        rhs_switch_ratio: switch_ratio.median,
        rhs_real_ratio: real_ratio.median,
        pinned_cpu: pin.map(|(c, _)| c),
        reps: plan.reps,
        calls: plan.calls,
        max_rel_err: worst,
        agree,
    })
}
