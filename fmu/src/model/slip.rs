//! `C3Pslip.fmu`: the slip model of c3p-model.md §11 ([`c3p_model::slip`]): 21 states (`q`,
//! `q̇`, `∫e`), the contact outputs beside those of `C3P.fmu`, Rodas4 on the exact Jacobian for
//! the communication step, and the exact tangents of [`c3p_model::slip::linearize`] for the
//! directional and adjoint derivatives.
//!
//! The outputs are one flat vector: the groups of [`SlipOutputs::groups`] in their order (the
//! rows of the linearization's `C` and `D`), then what `C3P.fmu` also reports and the slip
//! model's outputs do not hold (`v_body`, the steering and wheel accelerations, `det_J_inx`).

use crate::variables::{not_unknowns, Field};
use c3p_generated::c3p_slip::unconstrained::PreparedParams;
use c3p_generated::{self as gen, N_CASTERS as N, N_Q};
use c3p_model::slip::linearize::N_OUT;
use c3p_model::slip::{self, SlipLinearization, SlipOutputs, SlipParams, I_EINT, I_QDOT, N_INPUTS};
use c3p_model::solver::{SolverError, Stats};
use c3p_model::{Inputs, ModelParams};
use std::borrow::Cow;

pub use c3p_model::all_finite;
pub use c3p_model::slip::NS;

/// `modelIdentifier` (both FMI versions) and the name of the binary.
pub const MODEL_IDENTIFIER: &str = "C3Pslip";
/// The name cargo gives the library (`lib<LIBRARY>.so`).
pub const LIBRARY: &str = "c3p_fmu_slip";

/// The slip model's parameters with the contact's prepared parameters, fresh as
/// [`c3p_model::FreshParams`] keeps the no-slip ones: a mutable access to the no-slip part
/// (`DerefMut`) or a change of `mu`, `v_c` marks them stale until [`Params::refresh`], and a
/// stale instance prepares them anew at each use.
#[derive(Clone, Copy)]
pub struct Params {
    sp: SlipParams,
    pp: PreparedParams,
    stale: bool,
}

impl Params {
    /// `mp` with the description's `mu` and `v_c`.
    pub fn new(mp: ModelParams) -> Params {
        let mut p =
            Params { sp: SlipParams { base: mp, ..SlipParams::default() }, pp: PreparedParams::default(), stale: true };
        p.refresh();
        p
    }

    pub fn refresh(&mut self) {
        self.sp.base.refresh();
        self.pp = self.sp.prepare();
        self.stale = false;
    }

    /// The slip model's parameters.
    pub fn slip(&self) -> &SlipParams {
        &self.sp
    }

    /// The contact model's prepared parameters (prepared anew while stale).
    pub fn contact_prepared(&self) -> Cow<'_, PreparedParams> {
        if self.stale {
            Cow::Owned(self.sp.prepare())
        } else {
            Cow::Borrowed(&self.pp)
        }
    }

    /// The no-slip rules and `mu`, `v_c` in their ranges.
    pub fn validate(&self) -> Result<(), String> {
        self.sp.validate()
    }

    /// The §11 start: rolling without slip at `v_0`.
    pub fn initial_state(&self) -> [f64; NS] {
        self.sp.initial_state()
    }
}

impl Default for Params {
    fn default() -> Params {
        Params::new(ModelParams::default())
    }
}

impl std::ops::Deref for Params {
    type Target = ModelParams;
    fn deref(&self) -> &ModelParams {
        &self.sp.base
    }
}

impl std::ops::DerefMut for Params {
    fn deref_mut(&mut self) -> &mut ModelParams {
        self.stale = true;
        &mut self.sp.base
    }
}

impl PartialEq for Params {
    fn eq(&self, other: &Params) -> bool {
        self.sp == other.sp
    }
}

impl std::fmt::Debug for Params {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.sp.fmt(f)
    }
}

/// The generated equations' hash (`generated/src/c3p_slip.rs`, from the same generator and robot
/// as the controller's `c3p.rs`).
pub use c3p_generated::c3p_slip::MODEL_HASH;

/// What the model is, for the descriptions' `description` attribute.
pub const SUMMARY: &str = "wheel slip: unconstrained Lagrangian dynamics with regularised Coulomb friction at the \
wheel-floor contacts (c3p-model.md section 11), mode 0 torque input, mode 1 PI velocity loop on the sensed velocity of \
eq. (5) with damped inverse dynamics of the no-slip model, Rodas4 on the exact Jacobian";
/// The parameters of `mp` with the description's `mu`, `v_c` (prepared).
pub fn params_of(mp: ModelParams) -> Params {
    Params::new(mp)
}

/// The parameters beside those of [`c3p_model::Param`]: the contact's.
pub const EXTRA_PARAMS: &[Field] = &[Field::Mu, Field::VC];

pub fn extra_param(p: &Params, f: Field) -> Option<f64> {
    match f {
        Field::Mu => Some(p.sp.mu),
        Field::VC => Some(p.sp.v_c),
        _ => None,
    }
}

/// Sets `mu` or `v_c`; false: `f` is neither.
pub fn set_extra_param(p: &mut Params, f: Field, v: f64) -> bool {
    match f {
        Field::Mu => p.sp.mu = v,
        Field::VC => p.sp.v_c = v,
        _ => return false,
    }
    p.stale = true;
    true
}

/// Lengths of the groups of [`SlipOutputs::groups`], in their order (a test compares them).
const GROUP_LEN: [usize; 23] = [3, 3, 3, 3, N, N, N, N, N, 2 * N, 1, N, N, N, N, 1, 1, 1, 1, N, 3, 3, 3];

/// Where group `g` starts in the flat outputs.
const fn off(g: usize) -> usize {
    let mut s = 0;
    let mut k = 0;
    while k < g {
        s += GROUP_LEN[k];
        k += 1;
    }
    s
}

/// The outputs of C3P.fmu the slip model's outputs do not hold: `v_body`, `θ̈s`, `θ̈x`, det J_inx.
const N_EXTRA: usize = 3 + 2 * N + 1;
const _: () = assert!(off(23) == N_OUT);

/// Every output at one instant, flat (see the module's docs); a [`Tangent`] holds derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    pub values: [f64; N_OUT + N_EXTRA],
}

/// The place of an output or local in [`Outputs::values`].
const fn slot(f: Field) -> Option<usize> {
    Some(match f {
        Field::X => 0,
        Field::Y => 1,
        Field::Phi => 2,
        Field::V(k) => off(1) + k,
        Field::VSensed(k) => off(2) + k,
        Field::A(k) => off(3) + k,
        Field::ThetaS(i) => off(4) + i,
        Field::ThetaSDot(i) => off(5) + i,
        Field::ThetaX(i) => off(6) + i,
        Field::ThetaXDot(i) => off(7) + i,
        Field::TauApplied(i) => off(8) + i,
        Field::SlipResidual(j) => off(9) + j,
        Field::SlipIndicator => off(10),
        Field::SlipLong(i) => off(11) + i,
        Field::SlipLat(i) => off(12) + i,
        Field::FrictionLong(i) => off(13) + i,
        Field::FrictionLat(i) => off(14) + i,
        Field::PowerSlip => off(15),
        // `power` of C3P.fmu is the drives' power
        Field::PowerDrive | Field::Power => off(16),
        Field::PowerDissipated => off(17),
        Field::KineticEnergy => off(18),
        Field::NormalLoad(i) => off(19) + i,
        Field::VRefEff(k) => off(20) + k,
        Field::EInt(k) => off(21) + k,
        Field::DerEInt(k) => off(22) + k,
        Field::VBody(k) => N_OUT + k,
        Field::ThetaSDdot(i) => N_OUT + 3 + i,
        Field::ThetaXDdot(i) => N_OUT + 3 + N + i,
        Field::DetJInx => N_OUT + 3 + 2 * N,
        not_unknowns!() => return None,
    })
}

/// Value of an output or local continuous variable.
pub fn output_value(o: &Outputs, f: Field) -> Option<f64> {
    slot(f).map(|k| o.values[k])
}

fn split(y: &[f64; NS]) -> [f64; N_Q] {
    std::array::from_fn(|k| y[k])
}

/// The platform velocity in the platform frame (`R(φ)ᵀ ṗ`).
fn body_velocity(phi: f64, v: &[f64]) -> [f64; 3] {
    let (s, c) = phi.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]
}

pub fn outputs(p: &Params, inp: &Inputs, t: f64, y: &[f64; NS]) -> Outputs {
    let pp = p.contact_prepared();
    let so: SlipOutputs = slip::outputs(&p.sp, &pp, inp, t, y);
    let ev = slip::evaluate(&p.sp, &pp, inp, t, y);
    let mut values = [0.0; N_OUT + N_EXTRA];
    let mut k = 0;
    for (_, g) in so.groups() {
        values[k..k + g.len()].copy_from_slice(g);
        k += g.len();
    }
    values[N_OUT..N_OUT + 3].copy_from_slice(&body_velocity(y[2], &y[I_QDOT..I_QDOT + 3]));
    values[N_OUT + 3..N_OUT + 3 + 2 * N].copy_from_slice(&ev.qdd[3..3 + 2 * N]);
    values[N_OUT + 3 + 2 * N] = c3p_model::det_j_inx(&gen::j_inx(&p.sp.base.prepared(), &split(y)));
    Outputs { values }
}

pub fn derivative(p: &Params, inp: &Inputs, t: f64, y: &[f64; NS]) -> [f64; NS] {
    slip::derivative(&p.sp, &p.contact_prepared(), inp, t, y)
}

/// [`derivative`] into `dy` if it is finite (true), else `dy` untouched (false).
pub fn finite_derivative_into(p: &Params, inp: &Inputs, t: f64, y: &[f64; NS], dy: &mut [f64; NS]) -> bool {
    let d = derivative(p, inp, t, y);
    let ok = all_finite(&d);
    if ok {
        *dy = d;
    }
    ok
}

/// The no-slip loop's state at the slip state (the pose and angles, the true `ṗ`, `∫e`): what
/// the wind-up watch reads.
fn loop_state(y: &[f64; NS]) -> [f64; c3p_model::NS] {
    let mut s = [0.0; c3p_model::NS];
    s[..N_Q].copy_from_slice(&y[..N_Q]);
    s[c3p_model::I_PDOT..c3p_model::I_PDOT + 3].copy_from_slice(&y[I_QDOT..I_QDOT + 3]);
    s[c3p_model::I_EINT..].copy_from_slice(&y[I_EINT..]);
    s
}

/// The normalised |det J_inx| at the configuration ([`c3p_model::conditioning`]).
pub fn conditioning(p: &Params, y: &[f64; NS]) -> f64 {
    c3p_model::conditioning(&p.sp.base, &loop_state(y))
}

/// The platform direction the wheels cannot drive at the configuration.
pub fn unactuated_direction(p: &Params, y: &[f64; NS]) -> [f64; 3] {
    c3p_model::dynamics::unactuated_direction(&p.sp.base, &loop_state(y))
}

/// A direction in the knowns: the continuous states and the inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Direction {
    pub y: [f64; NS],
    pub tau: [f64; N],
    pub v_ref: [f64; 3],
    pub a_ref: [f64; 3],
}

/// Directional derivatives of `ẏ` and of every output along a [`Direction`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    pub dy: [f64; NS],
    pub outputs: Outputs,
}

/// The exact linearization at a point (`A`, `B`, `C`, `D` of [`slip::linearize()`]) and what the
/// extra outputs' tangents need.
pub struct Linearization {
    lin: SlipLinearization,
    phi: f64,
    v: [f64; 3],
    j_inx: [[f64; 3]; N],
    d_j_inx_dq: [[[f64; N_Q]; 3]; N],
}

impl Linearization {
    pub fn at(p: &Params, inp: &Inputs, t: f64, y: &[f64; NS]) -> Linearization {
        let lin = slip::linearize(&p.sp, &p.contact_prepared(), inp, t, y);
        let (q, v) = (split(y), [y[I_QDOT], y[I_QDOT + 1], y[I_QDOT + 2]]);
        let pr = p.sp.base.prepared();
        let tj = gen::terms_jacobian(&pr, &q, &v).2;
        Linearization { lin, phi: y[2], v, j_inx: gen::j_inx(&pr, &q), d_j_inx_dq: tj.d_j_inx_dq }
    }

    pub fn along(&self, dir: &Direction) -> Tangent {
        let u: [f64; N_INPUTS] = std::array::from_fn(|k| match k {
            k if k < N => dir.tau[k],
            k if k < N + 3 => dir.v_ref[k - N],
            k => dir.a_ref[k - N - 3],
        });
        let row = |m: &[f64; NS], b: &[f64; N_INPUTS]| {
            m.iter().zip(&dir.y).map(|(a, d)| a * d).sum::<f64>() + b.iter().zip(&u).map(|(a, d)| a * d).sum::<f64>()
        };
        let l = &self.lin;
        let dy: [f64; NS] = std::array::from_fn(|r| row(&l.a[r], &l.b[r]));
        let mut values = [0.0; N_OUT + N_EXTRA];
        for r in 0..N_OUT {
            values[r] = row(&l.c[r], &l.d[r]);
        }
        // v_body = R(φ)ᵀ ṗ
        let (s, c) = self.phi.sin_cos();
        let (dphi, dv) = (dir.y[2], [dir.y[I_QDOT], dir.y[I_QDOT + 1], dir.y[I_QDOT + 2]]);
        let v = &self.v;
        values[N_OUT] = (-s * v[0] + c * v[1]) * dphi + c * dv[0] + s * dv[1];
        values[N_OUT + 1] = (-c * v[0] - s * v[1]) * dphi - s * dv[0] + c * dv[1];
        values[N_OUT + 2] = dv[2];
        values[N_OUT + 3..N_OUT + 3 + 2 * N].copy_from_slice(&dy[I_QDOT + 3..I_QDOT + 3 + 2 * N]);
        let dj: [[f64; 3]; N] = std::array::from_fn(|i| {
            std::array::from_fn(|k| (0..N_Q).map(|m| self.d_j_inx_dq[i][k][m] * dir.y[m]).sum())
        });
        values[N_OUT + 3 + 2 * N] = c3p_model::tangent::d_det_j_inx(&self.j_inx, &dj);
        Tangent { dy, outputs: Outputs { values } }
    }
}

/// The exact directional derivative along `dir` at `(t, y)`.
pub fn tangent(p: &Params, inp: &Inputs, t: f64, y: &[f64; NS], dir: &Direction) -> Tangent {
    Linearization::at(p, inp, t, y).along(dir)
}

/// The point a linearization was taken at, compared bit for bit in time and state.
#[derive(PartialEq)]
struct Point {
    sp: SlipParams,
    inp: Inputs,
    t: u64,
    y: [u64; NS],
}

/// The last linearization with its point: an importer asks `fmi2GetDirectionalDerivative` for
/// one column at a time (30 calls for a whole Jacobian), and each would otherwise cost a whole
/// linearization of the slip model (tens of µs). Any change of parameters, inputs, time or state
/// is a new point; the values are those of [`tangent`], bit for bit.
#[derive(Default)]
pub struct TangentCache(Option<Box<(Point, Linearization)>>);

impl TangentCache {
    pub fn tangent(&mut self, p: &Params, inp: &Inputs, t: f64, y: &[f64; NS], dir: &Direction) -> Tangent {
        let point = Point { sp: p.sp, inp: *inp, t: t.to_bits(), y: y.map(f64::to_bits) };
        match &self.0 {
            Some(kept) if kept.0 == point => kept.1.along(dir),
            _ => {
                let lin = Linearization::at(p, inp, t, y);
                let tg = lin.along(dir);
                self.0 = Some(Box::new((point, lin)));
                tg
            }
        }
    }
}

/// Where a communication step stands between calls (as `c3p_model::step::Integration`; Rodas4
/// has no first-same-as-last derivative, so `fsal` stays `None`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integration {
    pub t: f64,
    pub y: [f64; NS],
    pub h: f64,
    pub fsal: Option<[f64; NS]>,
}

/// One communication step to `t_end`: [`c3p_model::slip::step::advance`] (Rodas4 on the exact
/// Jacobian, then the anti-windup's hold on `∫e`), the one `c3p_model::slip::simulate` takes.
pub fn advance(
    p: &Params,
    inp: &Inputs,
    run: &mut Integration,
    t_end: f64,
    stats: &mut Stats,
) -> Result<(), SolverError> {
    let mut slip_run = slip::step::Integration { t: run.t, y: run.y, h: run.h };
    let result = slip::step::advance(&p.sp, &p.contact_prepared(), inp, &mut slip_run, t_end, stats);
    (run.t, run.y, run.h, run.fsal) = (slip_run.t, slip_run.y, slip_run.h, None);
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flat_outputs_are_the_groups_in_order() {
        let p = Params::default();
        let mut y = p.initial_state();
        y.iter_mut().enumerate().for_each(|(k, x)| *x += 0.01 * k as f64);
        let inp = Inputs { tau: [0.2, -0.1, 0.3], ..Inputs::new(0.0) };
        let so = slip::outputs(p.slip(), &p.contact_prepared(), &inp, 0.0, &y);
        let lens: Vec<usize> = so.groups().iter().map(|(_, g)| g.len()).collect();
        assert_eq!(lens, GROUP_LEN);
        let o = outputs(&p, &inp, 0.0, &y);
        assert_eq!(output_value(&o, Field::VSensed(1)), Some(so.v_sensed[1]));
        assert_eq!(output_value(&o, Field::FrictionLat(2)), Some(so.friction_force_lat[2]));
        assert_eq!(output_value(&o, Field::DerEInt(2)), Some(so.der_e_int[2]));
        assert_eq!(output_value(&o, Field::Power), Some(so.power_drive));
        let dy = derivative(&p, &inp, 0.0, &y);
        assert_eq!(output_value(&o, Field::ThetaXDdot(1)), Some(dy[I_QDOT + 3 + N + 1]));
    }

    #[test]
    fn the_extra_outputs_tangents_are_their_differences() {
        let p = Params::default();
        let mut y = p.initial_state();
        y.iter_mut().enumerate().for_each(|(k, x)| *x += 0.013 * k as f64 + 0.1);
        let inp = Inputs { tau: [0.2, -0.1, 0.3], ..Inputs::new(0.0) };
        let lin = Linearization::at(&p, &inp, 0.0, &y);
        for col in 0..NS {
            let mut dir = Direction::default();
            dir.y[col] = 1.0;
            let tg = lin.along(&dir);
            let h = 1e-6;
            let (mut yp, mut ym) = (y, y);
            yp[col] += h;
            ym[col] -= h;
            let (op, om) = (outputs(&p, &inp, 0.0, &yp), outputs(&p, &inp, 0.0, &ym));
            for f in [Field::VBody(0), Field::VBody(1), Field::ThetaSDdot(0), Field::ThetaXDdot(2), Field::DetJInx] {
                let k = slot(f).unwrap();
                let fd = (op.values[k] - om.values[k]) / (2.0 * h);
                let x = tg.outputs.values[k];
                assert!((x - fd).abs() <= 1e-5 * (1.0 + fd.abs()), "{f:?} along state {col}: {x} vs {fd}");
            }
        }
    }
}
