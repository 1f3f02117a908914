//! The exact Jacobians against CasADi's `jacobian` of the same right-hand side, and the cost of
//! one Model Exchange right-hand side through the C API.
//!
//! * mode 0: `c3p_generated::rhs_jacobian` (emitted by modelgen) vs `c3p_jac0`;
//! * mode 1: `c3p_generated::loop_jacobian` (the PI + damped inverse differentiated in the
//!   generator) vs `c3p_jac1`; also what the FMU runtime spends on the full Jacobian of the 15
//!   derivatives with respect to the 15 states and 9 inputs (`Linearization::at` +
//!   `state_jacobian`, values included);
//! * `me_rhs_ns`: `fmi2SetContinuousStates` + `fmi2GetDerivatives` of a Model Exchange instance
//!   vs the bare generated `rhs`.
//!
//! Both sides are first compared on the check states (relative, per matrix).

use crate::casadi_so::Library;
use crate::driver::{params_vec, random_inputs, Input};
use crate::harness::{pin_to_current_core, rel_err, stats, time_interleaved, timer, unpin, Plan, Rng};
use c3p_fmu::fmi2::types::*;
use c3p_generated::{self as generated, Params, N_CASTERS as N, N_Q};
use c3p_model::tangent::{Linearization, N_INPUTS};
use c3p_model::{Inputs, ModelParams, I_EINT, I_PDOT, NS};
use std::hint::black_box;
use std::path::Path;

/// Agreement required of the Jacobians (relative to the largest entry of each matrix).
pub const AGREE_TOL: f64 = 1e-8;
const N_INPUTS_TIMED: usize = 256;
const N_CHECK: usize = 16;

#[derive(Debug, Clone, Default)]
pub struct Measured {
    pub jacobian_ns: f64,
    pub casadi_jacobian_ns: f64,
    pub jacobian_mode1_ns: f64,
    pub casadi_jacobian_mode1_ns: f64,
    pub me_rhs_ns: f64,
    pub bare_rhs_ns: f64,
    /// What the FMU does for a full mode-1 Jacobian: `Linearization::at` + `state_jacobian`.
    pub runtime_mode1_ns: f64,
    pub max_rel_err: f64,
    pub agree: bool,
}

/// Mode-1 inputs beside the state: the integrator and the reference.
struct Loop {
    e_int: [f64; 3],
    v_ref: [f64; 3],
    a_ref: [f64; 3],
}

fn loops(n: usize) -> Vec<Loop> {
    let mut rng = Rng::new(0x1AC0);
    let mut v = || [rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)];
    (0..n).map(|_| Loop { e_int: v(), v_ref: v(), a_ref: v() }).collect()
}

const GAINS: [f64; 3] = [4.0, 4.0, 1e-2];

fn mode1_params() -> ModelParams {
    ModelParams { mode: 1, k_p: GAINS[0], k_i: GAINS[1], lambda2: GAINS[2], ..Default::default() }
}

fn state_of(x: &Input, l: &Loop) -> [f64; NS] {
    let mut y = [0.0; NS];
    y[..N_Q].copy_from_slice(&x.q);
    y[I_PDOT..I_PDOT + 3].copy_from_slice(&x.pdot);
    y[I_EINT..I_EINT + 3].copy_from_slice(&l.e_int);
    y
}

fn mode1_inputs(l: &Loop) -> Inputs {
    Inputs { tau: [0.0; N], v_ref: l.v_ref, a_ref: l.a_ref, t_set: [0.0; 3] }
}

/// CasADi's J0 (rows pdd, θ̇s, θ̇x; columns q, ṗ, τ) from the emitted blocks, column-major.
fn j0_of(j: &generated::RhsJacobian) -> Vec<f64> {
    let rows = 3 + 2 * N;
    let cols = N_Q + 3 + N;
    let mut out = vec![0.0; rows * cols];
    let mut put = |r: usize, c: usize, v: f64| out[c * rows + r] = v;
    for k in 0..3 {
        (0..N_Q).for_each(|m| put(k, m, j.d_pdd_dq[k][m]));
        (0..3).for_each(|u| put(k, N_Q + u, j.d_pdd_dpdot[k][u]));
        (0..N).for_each(|t| put(k, N_Q + 3 + t, j.d_pdd_dtau[k][t]));
    }
    for i in 0..N {
        (0..N_Q).for_each(|m| put(3 + i, m, j.d_theta_s_dot_dq[i][m]));
        (0..3).for_each(|u| put(3 + i, N_Q + u, j.d_theta_s_dot_dpdot[i][u]));
        (0..N_Q).for_each(|m| put(3 + N + i, m, j.d_theta_x_dot_dq[i][m]));
        (0..3).for_each(|u| put(3 + N + i, N_Q + u, j.d_theta_x_dot_dpdot[i][u]));
    }
    out
}

/// CasADi's J1 (rows pdd, θ̇s, θ̇x, ė; columns q, ṗ, e_int, v_ref, a_ref) from the runtime's
/// state Jacobian, column-major.
fn j1_of(a: &[[f64; NS]; NS], b: &[[f64; N_INPUTS]; NS]) -> Vec<f64> {
    let rows: Vec<usize> = (I_PDOT..I_PDOT + 3).chain(3..3 + 2 * N).chain(I_EINT..I_EINT + 3).collect();
    let nr = rows.len();
    let mut out = vec![0.0; nr * (NS + 6)];
    for (r, &i) in rows.iter().enumerate() {
        for c in 0..NS {
            out[c * nr + r] = a[i][c];
        }
        for c in 0..6 {
            out[(NS + c) * nr + r] = b[i][N + c];
        }
    }
    out
}

/// A Model Exchange instance in continuous-time mode (mode 0), through the C API.
struct MeInstance(fmi2Component);

impl MeInstance {
    fn new() -> Result<MeInstance, String> {
        use c3p_fmu::fmi2::*;
        let cb = fmi2CallbackFunctions::NONE;
        let guid = std::ffi::CString::new(c3p_fmu::guid()).unwrap();
        // SAFETY: valid C strings and callbacks; the instance is freed in Drop.
        unsafe {
            let c = fmi2Instantiate(c"bench".as_ptr(), FMI2_MODEL_EXCHANGE, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            if c.is_null() {
                return Err("fmi2Instantiate (ModelExchange) returned NULL".into());
            }
            let ok = fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == FMI2_OK
                && fmi2EnterInitializationMode(c) == FMI2_OK
                && fmi2ExitInitializationMode(c) == FMI2_OK
                && fmi2EnterContinuousTimeMode(c) == FMI2_OK;
            if !ok {
                fmi2FreeInstance(c);
                return Err("initializing the Model Exchange instance failed".into());
            }
            Ok(MeInstance(c))
        }
    }

    fn rhs(&self, x: &[f64; NS], dx: &mut [f64; NS]) -> fmi2Status {
        // SAFETY: a live instance, buffers of NS doubles.
        unsafe {
            c3p_fmu::fmi2::fmi2SetContinuousStates(self.0, x.as_ptr(), NS);
            c3p_fmu::fmi2::fmi2GetDerivatives(self.0, dx.as_mut_ptr(), NS)
        }
    }
}

impl Drop for MeInstance {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { c3p_fmu::fmi2::fmi2FreeInstance(self.0) }
    }
}

/// Compares and times; `so` is built from bench/casadi/casadi_jacobian.py.
pub fn run(so: &Path, plan: Plan) -> Result<Measured, String> {
    let lib = Library::open(so)?;
    let mut jac0 = lib.function("c3p_jac0", 4, 1)?;
    let mut jac1 = lib.function("c3p_jac1", 7, 1)?;
    let params = Params::DEFAULT;
    let p = params.prepare(); // once, outside the timed loops (see driver.rs)
    let par = params_vec(&params);
    let mp0 = ModelParams::default();
    let mp1 = mode1_params();
    let inputs = random_inputs(N_INPUTS_TIMED, 0x7AC0);
    let lp = loops(N_INPUTS_TIMED);
    let n0 = (3 + 2 * N) * (N_Q + 3 + N);
    let n1 = (3 + 2 * N + 3) * (NS + 6);
    let cas0 = |f: &mut crate::casadi_so::CasadiFn, x: &Input, out: &mut [f64]| {
        f.call(&[x.q.as_ptr(), x.pdot.as_ptr(), x.tau.as_ptr(), par.as_ptr()], &[out.as_mut_ptr()])
    };
    let cas1 = |f: &mut crate::casadi_so::CasadiFn, x: &Input, l: &Loop, out: &mut [f64]| {
        let args = [
            x.q.as_ptr(),
            x.pdot.as_ptr(),
            l.e_int.as_ptr(),
            l.v_ref.as_ptr(),
            l.a_ref.as_ptr(),
            par.as_ptr(),
            GAINS.as_ptr(),
        ];
        f.call(&args, &[out.as_mut_ptr()])
    };

    let mut worst = 0.0f64;
    let (mut o0, mut o1) = (vec![0.0; n0], vec![0.0; n1]);
    for (x, l) in inputs.iter().zip(&lp).take(N_CHECK) {
        let (_, j) = generated::rhs_jacobian(&p, &x.q, &x.pdot, &x.tau);
        cas0(&mut jac0, x, &mut o0);
        worst = worst.max(rel_err(&j0_of(&j), &o0));
        let (a, b) = Linearization::at(&mp1, &mode1_inputs(l), 0.0, &state_of(x, l)).state_jacobian();
        cas1(&mut jac1, x, l, &mut o1);
        worst = worst.max(rel_err(&j1_of(&a, &b), &o1));
    }
    let me = MeInstance::new()?;

    let n = inputs.len();
    let mut t_jac = timer(n, |i: usize| {
        let x = &inputs[i];
        let (_, j) = generated::rhs_jacobian(black_box(&p), &x.q, &x.pdot, &x.tau);
        j.d_pdd_dq.iter().flatten().sum::<f64>() + j.d_pdd_dtau.iter().flatten().sum::<f64>()
    });
    let mut t_cas = timer(n, |i: usize| {
        let mut out = [0.0; (3 + 2 * N) * (N_Q + 3 + N)];
        cas0(&mut jac0, &inputs[i], &mut out);
        out.iter().sum::<f64>()
    });
    let mut t_jac1 = timer(n, |i: usize| {
        let (x, l) = (&inputs[i], &lp[i]);
        let j = generated::loop_jacobian(black_box(&p), &x.q, &x.pdot, &l.e_int, &l.v_ref, &l.a_ref, black_box(&GAINS));
        j.d_pdd.iter().flatten().sum::<f64>() + j.d_theta_s_dot_dq.iter().flatten().sum::<f64>()
    });
    let mut t_runtime1 = timer(n, |i: usize| {
        let (x, l) = (&inputs[i], &lp[i]);
        let (a, b) = Linearization::at(black_box(&mp1), &mode1_inputs(l), 0.0, &state_of(x, l)).state_jacobian();
        a.iter().flatten().sum::<f64>() + b.iter().flatten().sum::<f64>()
    });
    let mut t_cas1 = timer(n, |i: usize| {
        let mut out = [0.0; (3 + 2 * N + 3) * (NS + 6)];
        cas1(&mut jac1, &inputs[i], &lp[i], &mut out);
        out.iter().sum::<f64>()
    });
    let mut t_me = timer(n, |i: usize| {
        let mut dx = [0.0; NS];
        let s = me.rhs(&state_of(&inputs[i], &lp[i]), &mut dx);
        dx.iter().sum::<f64>() + s as f64
    });
    let p0 = mp0.prepared().into_owned();
    let mut t_bare = timer(n, |i: usize| {
        let x = &inputs[i];
        let r = generated::rhs(black_box(&p0), &x.q, &x.pdot, &x.tau);
        r.pdd.iter().sum::<f64>() + r.theta_s_dot.iter().sum::<f64>() + r.theta_x_dot.iter().sum::<f64>()
    });
    // These functions cost microseconds: a tenth of the repetitions of the RHS timing (the same
    // method: short interleaved repetitions, pinned, medians).
    let plan = Plan { reps: (plan.reps / 10).max(31), warmup: (plan.warmup / 10).max(3), ..plan };
    let pin = pin_to_current_core();
    let t = time_interleaved(
        plan,
        &mut [&mut t_jac, &mut t_cas, &mut t_jac1, &mut t_cas1, &mut t_me, &mut t_bare, &mut t_runtime1],
    );
    if let Some((_, old)) = &pin {
        unpin(old);
    }
    let t: Vec<f64> = t.iter().map(|v| stats(v).median).collect();
    Ok(Measured {
        jacobian_ns: t[0],
        casadi_jacobian_ns: t[1],
        jacobian_mode1_ns: t[2],
        casadi_jacobian_mode1_ns: t[3],
        me_rhs_ns: t[4],
        bare_rhs_ns: t[5],
        runtime_mode1_ns: t[6],
        max_rel_err: worst,
        agree: worst <= AGREE_TOL,
    })
}
