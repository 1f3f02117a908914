//! Consistency of the outputs of one instant, recomputed independently from the outputs
//! themselves with the generated kinematics (`c3p_generated::j_ins`, `j_inx`,
//! `kinetic_energy`): the identities of the model behind the linked FMI crate ([`slip_model`]).
//! C3P.fmu: the steering and rolling constraints, power, kinetic energy, body-frame velocity,
//! det J_inx. C3Pslip.fmu, whose wheels slip: power, body-frame velocity and det J_inx as
//! there, and its own, the §11 friction law at its own slips and `slip_indicator` as the norm of
//! `slip_residual` (no rolling constraints, and T is the slip model's).

use crate::harness::{vr, Fmu};
use c3p_fmu::fmi2::types::{fmi2Component, FMI2_OK};
use c3p_fmu::variables::{table, Causality, Type};
use c3p_generated::{self as gen, Params, N_CASTERS as N, N_Q};
use c3p_loader::fmi2::Api;
use c3p_testkit::det3;
use std::sync::OnceLock;

/// Everything readable at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub q: [f64; N_Q],
    pub v: [f64; 3],
    pub v_body: [f64; 3],
    pub a: [f64; 3],
    pub theta_s_dot: [f64; N],
    pub theta_x_dot: [f64; N],
    pub tau_applied: [f64; N],
    pub det_j_inx: f64,
    pub kinetic_energy: f64,
    pub power: f64,
    /// The slip model's contact (C3Pslip.fmu), else None.
    pub contact: Option<Contact>,
    /// All Real outputs and locals, in table order (for finiteness and bitwise comparisons);
    /// C3Pslip.fmu: then `mu` and `v_c`.
    pub all: Vec<f64>,
}

/// The contact quantities of the slip model at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub mu: f64,
    pub v_c: f64,
    pub slip_long: [f64; N],
    pub slip_lat: [f64; N],
    pub force_long: [f64; N],
    pub force_lat: [f64; N],
    pub normal_load: [f64; N],
    pub slip_residual: [f64; 2 * N],
    pub slip_indicator: f64,
}

/// Whether the linked FMI crate is the slip model's (C3Pslip.fmu).
pub fn slip_model() -> bool {
    c3p_fmu::model::MODEL_IDENTIFIER == "C3Pslip"
}

struct Layout {
    vrs: Vec<u32>,
    names: Vec<String>,
}

fn layout() -> &'static Layout {
    static L: OnceLock<Layout> = OnceLock::new();
    L.get_or_init(|| {
        let contact_params = |v: &&c3p_fmu::variables::Variable| slip_model() && (v.name == "mu" || v.name == "v_c");
        let vars: Vec<_> = table()
            .iter()
            .filter(|v| v.ty == Type::Real && matches!(v.causality, Causality::Output | Causality::Local))
            .chain(table().iter().filter(contact_params))
            .collect();
        Layout { vrs: vars.iter().map(|v| v.vr).collect(), names: vars.iter().map(|v| v.name.clone()).collect() }
    })
}

/// Names of the values in [`Snapshot::all`].
pub fn output_names() -> &'static [String] {
    &layout().names
}

fn pick<const K: usize>(all: &[f64], base: &str) -> [f64; K] {
    let mut out = [0.0; K];
    for (i, o) in out.iter_mut().enumerate() {
        *o = one(all, &format!("{base}[{}]", i + 1));
    }
    out
}

fn one(all: &[f64], name: &str) -> f64 {
    let l = layout();
    let i = l.names.iter().position(|n| n == name).unwrap_or_else(|| panic!("output {name}"));
    all[i]
}

/// Reads every output; Err if fmi2GetReal does not return OK.
pub fn snapshot(f: &mut Fmu) -> Result<Snapshot, String> {
    snapshot_of(&f.api, f.c)
}

/// [`snapshot`] of a raw component.
pub fn snapshot_of(api: &Api, c: fmi2Component) -> Result<Snapshot, String> {
    let l = layout();
    let mut all = vec![f64::NAN; l.vrs.len()];
    // SAFETY: a live component and buffers of the right length.
    let s = unsafe { (api.get_real)(c, l.vrs.as_ptr(), l.vrs.len(), all.as_mut_ptr()) };
    if s != FMI2_OK {
        return Err(format!("fmi2GetReal of all outputs returned {s}"));
    }
    Ok(from_values(all))
}

pub fn from_values(all: Vec<f64>) -> Snapshot {
    let ts: [f64; N] = pick(&all, "theta_s");
    let tx: [f64; N] = pick(&all, "theta_x");
    let mut q = [0.0; N_Q];
    q[0] = one(&all, "X");
    q[1] = one(&all, "Y");
    q[2] = one(&all, "phi");
    q[3..3 + N].copy_from_slice(&ts);
    q[3 + N..3 + 2 * N].copy_from_slice(&tx);
    Snapshot {
        q,
        v: pick(&all, "v"),
        v_body: pick(&all, "v_body"),
        a: pick(&all, "a"),
        theta_s_dot: pick(&all, "theta_s_dot"),
        theta_x_dot: pick(&all, "theta_x_dot"),
        tau_applied: pick(&all, "tau_applied"),
        det_j_inx: one(&all, "det_J_inx"),
        kinetic_energy: one(&all, "kinetic_energy"),
        power: one(&all, "power"),
        contact: slip_model().then(|| Contact {
            mu: one(&all, "mu"),
            v_c: one(&all, "v_c"),
            slip_long: pick(&all, "slip_long"),
            slip_lat: pick(&all, "slip_lat"),
            force_long: pick(&all, "friction_force_long"),
            force_lat: pick(&all, "friction_force_lat"),
            normal_load: pick(&all, "normal_load"),
            slip_residual: pick(&all, "slip_residual"),
            slip_indicator: one(&all, "slip_indicator"),
        }),
        all,
    }
}

/// Residuals, each relative to the size of the terms it compares (so 1e-12 means "equal up to
/// rounding" whatever the speed).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Residuals {
    /// max_i |θ̇s_i − (J_ins ṗ)_i| / (1 + Σ|J_ins,ij ṗ_j|)
    pub steer: f64,
    /// the same for θ̇x and J_inx (rolling without slip)
    pub roll: f64,
    /// |power − τ·θ̇x| / (1 + Σ|τ_i θ̇x_i|)
    pub power: f64,
    /// |T − T(q, ṗ)| / (1 + T)
    pub energy: f64,
    /// |v_body − R(φ)ᵀ v| / (1 + |v|)
    pub body: f64,
    /// |det_J_inx − det J_inx(q)| / (1 + |det|)
    pub det: f64,
    /// The absolute steering residual max_i |θ̇s_i − (J_ins ṗ)_i| [rad/s].
    pub steer_abs: f64,
    /// The slip model: max_i |F_i − law(s_i)| / (μ N_i), the law `−μ N s / √(|s|² + v_c²)` at the
    /// FMU's own slips (c3p-model.md §11).
    pub friction: f64,
    /// The slip model: |slip_indicator − ‖slip_residual‖| / (1 + ‖slip_residual‖).
    pub indicator: f64,
}

impl Residuals {
    pub fn max_rel(&self) -> f64 {
        [self.steer, self.roll, self.power, self.energy, self.body, self.det, self.friction, self.indicator]
            .into_iter()
            .fold(0.0, f64::max)
    }
}

/// The slip model's identities of [`Residuals`]: (friction, indicator).
fn contact_residuals(c: &Contact) -> (f64, f64) {
    let mut friction: f64 = 0.0;
    for i in 0..N {
        let (s_l, s_t) = (c.slip_long[i], c.slip_lat[i]);
        // the norm without cancellation, as the spec's formula reads
        let norm = s_l.hypot(s_t).hypot(c.v_c);
        let mu_n = c.mu * c.normal_load[i];
        let law = [-mu_n * s_l / norm, -mu_n * s_t / norm];
        let err = (c.force_long[i] - law[0]).abs().max((c.force_lat[i] - law[1]).abs());
        friction = friction.max(if mu_n > 0.0 { err / mu_n } else { err });
    }
    let r = c.slip_residual.iter().map(|x| x * x).sum::<f64>().sqrt();
    (friction, (c.slip_indicator - r).abs() / (1.0 + r))
}

fn row_res(j: &[[f64; 3]; N], v: &[f64; 3], out: &[f64; N]) -> (f64, f64) {
    let (mut rel, mut abs) = (0.0f64, 0.0f64);
    for i in 0..N {
        let jv: f64 = (0..3).map(|k| j[i][k] * v[k]).sum();
        let scale: f64 = 1.0 + (0..3).map(|k| (j[i][k] * v[k]).abs()).sum::<f64>();
        let r = (out[i] - jv).abs();
        abs = abs.max(r);
        rel = rel.max(r / scale);
    }
    (rel, abs)
}

pub fn residuals(p: &Params, s: &Snapshot) -> Residuals {
    let p = &p.prepare();
    let js = gen::j_ins(p, &s.q);
    let jx = gen::j_inx(p, &s.q);
    let (steer, steer_abs) = row_res(&js, &s.v, &s.theta_s_dot);
    let (roll, _) = row_res(&jx, &s.v, &s.theta_x_dot);
    let pw: f64 = (0..N).map(|i| s.tau_applied[i] * s.theta_x_dot[i]).sum();
    let pw_scale: f64 = 1.0 + (0..N).map(|i| (s.tau_applied[i] * s.theta_x_dot[i]).abs()).sum::<f64>();
    let t = gen::kinetic_energy(p, &s.q, &s.v);
    let (sn, cs) = s.q[2].sin_cos();
    let vb = [cs * s.v[0] + sn * s.v[1], -sn * s.v[0] + cs * s.v[1], s.v[2]];
    let vn = 1.0 + s.v.iter().map(|x| x.abs()).sum::<f64>();
    let body = (0..3).map(|k| (s.v_body[k] - vb[k]).abs()).fold(0.0, f64::max) / vn;
    let det = if N == 3 {
        let mut m = [[0.0; 3]; 3];
        m.copy_from_slice(&jx[..3]);
        (s.det_j_inx - det3(&m)).abs() / (1.0 + s.det_j_inx.abs())
    } else {
        0.0
    };
    let energy = (s.kinetic_energy - t).abs() / (1.0 + t.abs());
    match &s.contact {
        None => Residuals {
            steer,
            roll,
            power: (s.power - pw).abs() / pw_scale,
            energy,
            body,
            det,
            steer_abs,
            friction: 0.0,
            indicator: 0.0,
        },
        // the wheels slip: no rolling constraints, and T is the slip model's own
        Some(c) => {
            let (friction, indicator) = contact_residuals(c);
            Residuals { power: (s.power - pw).abs() / pw_scale, body, det, friction, indicator, ..Residuals::default() }
        }
    }
}

/// Physical parameters as the FMU reports them (fmi2GetReal of the parameters).
pub fn params_of(f: &mut Fmu) -> Result<Params, String> {
    // In the order of Params's fields (gen::PARAMS), so the values convert with from_array.
    let vrs: Vec<u32> = gen::PARAMS.iter().map(|p| vr(p.name)).collect();
    let (s, v) = f.get_reals(&vrs);
    if s != FMI2_OK {
        return Err(format!("fmi2GetReal of the parameters returned {s}"));
    }
    let v: [f64; gen::N_PARAMS] = v.try_into().map_err(|v: Vec<f64>| format!("{} parameter values", v.len()))?;
    Ok(Params::from_array(v))
}
