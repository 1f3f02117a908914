//! `ModelStructure`: which knowns each unknown depends on, derived from the structural-zero
//! patterns that modelgen emits with the Jacobians (`RHS_JACOBIAN_NZ`, `TERMS_JACOBIAN_NZ`,
//! `PARAM_DEPS`), followed through the same chain rule as [`c3p_model::tangent`]. Nothing here is
//! typed in per variable: change the model and the structure follows.
//!
//! Runtime knowns (Outputs, Derivatives) are the continuous states and the inputs; the
//! structure is the union over both modes, since `mode` is a parameter. Initialization knowns
//! (InitialUnknowns) are the parameters and the inputs.

use crate::variables::{states, Field};
use c3p_generated::{
    DET_J_INX_NZ, NORMAL_LOAD_DEPS, N_CASTERS as N, N_Q, PARAMS, PARAM_DEPS, PARAM_NAMES, RHS_JACOBIAN_NZ,
    TERMS_JACOBIAN_NZ,
};

/// `dependenciesKind` of FMI 2.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// `v_unknown = v_known` (coefficient 1 whatever the parameters).
    Constant,
    /// A coefficient that depends only on fixed parameters (here: 1 in mode 1, 0 in mode 0).
    Fixed,
    /// No particular structure.
    Dependent,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Constant => "constant",
            Kind::Fixed => "fixed",
            Kind::Dependent => "dependent",
        }
    }
}

/// A set of runtime knowns with the kind of each dependency.
#[derive(Clone, Debug, Default)]
struct Deps(Vec<(Field, Kind)>);

impl Deps {
    fn add(&mut self, f: Field, k: Kind) {
        match self.0.iter_mut().find(|(g, _)| *g == f) {
            Some(e) => e.1 = e.1.max(k),
            None => self.0.push((f, k)),
        }
    }

    fn union(mut self, other: &Deps) -> Deps {
        for &(f, k) in &other.0 {
            self.add(f, k);
        }
        self
    }

    fn dependent(fields: impl IntoIterator<Item = Field>) -> Deps {
        let mut d = Deps::default();
        for f in fields {
            d.add(f, Kind::Dependent);
        }
        d
    }
}

/// The state field of coordinate `m` of `q` and of speed `k` of `ṗ`.
fn q_field(m: usize) -> Field {
    states()[m].0
}

fn v_field(k: usize) -> Field {
    Field::V(k)
}

fn coords_where(pred: impl Fn(usize) -> bool) -> impl Iterator<Item = Field> {
    (0..N_Q).filter(move |&m| pred(m)).map(q_field)
}

fn all_v() -> impl Iterator<Item = Field> {
    (0..3).map(v_field)
}

/// Coordinates any of `J_inx`, `M_r`, `h_r` depends on (what the velocity loop reads).
fn loop_coords(m: usize) -> bool {
    let t = &TERMS_JACOBIAN_NZ;
    t.d_j_inx_dq.iter().flatten().any(|c| c[m])
        || t.d_m_r_dq.iter().flatten().any(|c| c[m])
        || t.d_h_r_dq.iter().any(|c| c[m])
}

/// What the velocity loop's torque depends on: the loop's coordinates, every speed, the
/// integrator and the reference.
fn loop_knowns() -> Deps {
    let mut d = Deps::dependent(coords_where(loop_coords).chain(all_v()));
    for k in 0..3 {
        d.add(Field::EInt(k), Kind::Dependent);
        d.add(Field::VRef(k), Kind::Dependent);
        d.add(Field::ARef(k), Kind::Dependent);
    }
    d
}

fn pdd_row(k: usize) -> Deps {
    let r = &RHS_JACOBIAN_NZ;
    let torque_mode = Deps::dependent(
        coords_where(|m| r.d_pdd_dq[k][m])
            .chain((0..3).filter(|&j| r.d_pdd_dpdot[k][j]).map(v_field))
            .chain((0..N).filter(|&i| r.d_pdd_dtau[k][i]).map(Field::Tau)),
    );
    torque_mode.union(&loop_knowns())
}

fn pdd_all() -> Deps {
    (0..3).fold(Deps::default(), |d, k| d.union(&pdd_row(k)))
}

fn rate(dq: &[[bool; N_Q]; N], dv: &[[bool; 3]; N], i: usize) -> Deps {
    Deps::dependent(coords_where(|m| dq[i][m]).chain((0..3).filter(|&k| dv[i][k]).map(v_field)))
}

/// Torque mode: the input itself (1 in mode 0, 0 in mode 1: a fixed factor); the loop's
/// torque otherwise.
fn tau_applied(i: usize) -> Deps {
    let mut d = loop_knowns();
    d.add(Field::Tau(i), Kind::Fixed);
    d
}

/// θ̈ = J p̈ − g_cs for caster `i`: `row` of `g_cs`, `dj` the partials of J's row.
fn acceleration(dj: &[[bool; N_Q]; 3], row: usize) -> Deps {
    let t = &TERMS_JACOBIAN_NZ;
    let own = Deps::dependent(
        coords_where(|m| dj.iter().any(|c| c[m]) || t.d_g_cs_dq[row][m])
            .chain((0..3).filter(|&k| t.d_g_cs_dpdot[row][k]).map(v_field)),
    );
    pdd_all().union(&own)
}

use crate::variables::{not_unknowns, slip_outputs};

/// Runtime dependencies of an output or state derivative on states and inputs, with kinds;
/// `None` for a field that is neither. C3Pslip.fmu: from its exact linearization
/// (the `sampled` module, feature `slip`).
pub fn runtime(f: Field) -> Option<Vec<(Field, Kind)>> {
    #[cfg(feature = "slip")]
    return sampled::runtime(f);
    #[cfg(not(feature = "slip"))]
    derived(f)
}

/// [`runtime`] of the no-slip model, from the generated structural zeros.
#[cfg_attr(feature = "slip", allow(dead_code))]
fn derived(f: Field) -> Option<Vec<(Field, Kind)>> {
    let r = &RHS_JACOBIAN_NZ;
    let t = &TERMS_JACOBIAN_NZ;
    let constant = |g: Field| {
        let mut d = Deps::default();
        d.add(g, Kind::Constant);
        d
    };
    let d = match f {
        Field::X | Field::Y | Field::Phi | Field::ThetaS(_) | Field::ThetaX(_) | Field::V(_) | Field::EInt(_) => {
            constant(f)
        }
        Field::VBody(k) if k < 2 => Deps::dependent([Field::Phi, Field::V(0), Field::V(1)]),
        Field::VBody(k) => constant(Field::V(k)),
        Field::A(k) => pdd_row(k),
        Field::ThetaSDot(i) => rate(&r.d_theta_s_dot_dq, &r.d_theta_s_dot_dpdot, i),
        Field::ThetaXDot(i) => rate(&r.d_theta_x_dot_dq, &r.d_theta_x_dot_dpdot, i),
        Field::ThetaSDdot(i) => acceleration(&t.d_j_ins_dq[i], N + i),
        Field::ThetaXDdot(i) => acceleration(&t.d_j_inx_dq[i], i),
        Field::TauApplied(i) => tau_applied(i),
        Field::DetJInx => Deps::dependent(coords_where(|m| DET_J_INX_NZ[m])),
        Field::KineticEnergy => {
            Deps::dependent(coords_where(|m| t.d_m_r_dq.iter().flatten().any(|c| c[m])).chain(all_v()))
        }
        // τ·θ̇x: a product, so every factor is state-dependent.
        Field::Power => Deps::dependent(
            (0..N)
                .fold(Deps::default(), |d, i| {
                    d.union(&tau_applied(i)).union(&rate(&r.d_theta_x_dot_dq, &r.d_theta_x_dot_dpdot, i))
                })
                .0
                .into_iter()
                .map(|(f, _)| f),
        ),
        Field::PowerDrive => derived(Field::Power)?.into_iter().fold(Deps::default(), |mut d, (g, k)| {
            d.add(g, k);
            d
        }),
        // −Q·q̇ of the rates θ̇s = J_ins ṗ, θ̇x = J_inx ṗ
        Field::PowerDissipated => Deps::dependent(
            (0..N)
                .fold(Deps::default(), |d, i| {
                    d.union(&rate(&r.d_theta_s_dot_dq, &r.d_theta_s_dot_dpdot, i)).union(&rate(
                        &r.d_theta_x_dot_dq,
                        &r.d_theta_x_dot_dpdot,
                        i,
                    ))
                })
                .0
                .into_iter()
                .map(|(f, _)| f),
        ),
        // parameters only
        Field::NormalLoad(_) => Deps::default(),
        Field::DerEInt(k) => {
            let mut d = Deps::default();
            d.add(Field::V(k), Kind::Fixed);
            d.add(Field::VRef(k), Kind::Fixed);
            d
        }
        slip_outputs!() | Field::VRefEff(_) | not_unknowns!() => return None,
    };
    Some(d.0)
}

/// The start parameter of a state (the integrator starts at zero: none).
fn start_parameter(state: Field) -> Option<Field> {
    Some(match state {
        Field::X => Field::X0,
        Field::Y => Field::Y0,
        Field::Phi => Field::Phi0,
        Field::ThetaS(i) => Field::ThetaS0(i),
        Field::ThetaX(i) => Field::ThetaX0(i),
        Field::V(k) => Field::V0(k),
        Field::EInt(_) => return None,
        Field::VBody(_)
        | Field::A(_)
        | Field::ThetaSDot(_)
        | Field::ThetaSDdot(_)
        | Field::ThetaXDot(_)
        | Field::ThetaXDdot(_)
        | Field::TauApplied(_)
        | Field::DetJInx
        | Field::KineticEnergy
        | Field::Power
        | Field::PowerDrive
        | Field::PowerDissipated
        | Field::NormalLoad(_)
        | Field::VRefEff(_)
        | Field::DerEInt(_)
        | slip_outputs!()
        | not_unknowns!() => return None,
    })
}

/// The parameter field named `name` in [`PARAM_NAMES`].
fn physical(deps: &[bool]) -> Vec<Field> {
    let by_name = |n: &str| {
        let i = PARAMS.iter().position(|p| p.name == n);
        Field::Phys(i.unwrap_or_else(|| panic!("generated parameter {n} is not in PARAMS")))
    };
    PARAM_NAMES.iter().zip(deps).filter(|(_, &d)| d).map(|(n, _)| by_name(n)).collect()
}

/// Which model terms an unknown is computed from (for its parameter dependencies).
fn physical_deps(f: Field) -> Vec<Field> {
    let p = &PARAM_DEPS;
    let or = |sets: &[&[bool; PARAM_NAMES.len()]]| -> Vec<bool> {
        (0..PARAM_NAMES.len()).map(|k| sets.iter().any(|s| s[k])).collect()
    };
    let dynamics = [&p.j_inx, &p.m_r, &p.h_r];
    match f {
        Field::ThetaSDot(_) => physical(&p.j_ins),
        Field::ThetaXDot(_) | Field::DetJInx => physical(&p.j_inx),
        Field::KineticEnergy => physical(&p.m_r),
        Field::A(_) | Field::TauApplied(_) => physical(&or(&dynamics)),
        Field::Power | Field::PowerDrive => physical(&or(&dynamics)),
        Field::PowerDissipated => physical(&p.dissipated_power),
        Field::NormalLoad(i) => physical(&NORMAL_LOAD_DEPS[i].map(|k| k != 0)),
        Field::ThetaSDdot(_) => physical(&or(&[&p.j_inx, &p.m_r, &p.h_r, &p.j_ins, &p.g_cs])),
        Field::ThetaXDdot(_) => physical(&or(&[&p.j_inx, &p.m_r, &p.h_r, &p.g_cs])),
        // the states and what follows from them without a model term
        Field::X
        | Field::Y
        | Field::Phi
        | Field::ThetaS(_)
        | Field::ThetaX(_)
        | Field::V(_)
        | Field::VBody(_)
        | Field::EInt(_)
        | Field::DerEInt(_)
        | Field::VRefEff(_)
        | slip_outputs!()
        | not_unknowns!() => Vec::new(),
    }
}

/// Initialization dependencies of an unknown, with kinds: the start parameters of the states
/// it depends on, the physical parameters of the terms it is computed from, the mode and the
/// gains where the velocity loop enters (not `K_i`: the integrator starts at zero), and the
/// inputs. `constant` where the runtime factor is constant, `dependent` elsewhere (the only
/// kinds for InitialUnknowns).
pub fn initial(f: Field) -> Vec<(Field, Kind)> {
    if matches!(f, Field::EInt(_)) {
        return Vec::new(); // the integrator starts at zero
    }
    #[cfg(feature = "slip")]
    return sampled::initial(f);
    #[cfg(not(feature = "slip"))]
    derived_initial(f)
}

#[cfg_attr(feature = "slip", allow(dead_code))]
fn derived_initial(f: Field) -> Vec<(Field, Kind)> {
    let Some(rt) = runtime(f) else { return Vec::new() };
    let mut out = Deps::default();
    let mut loop_enters = false;
    let init_kind = |k: Kind| if k == Kind::Constant { Kind::Constant } else { Kind::Dependent };
    for &(g, k) in &rt {
        match g {
            Field::Tau(_) | Field::VRef(_) | Field::ARef(_) => out.add(g, init_kind(k)),
            Field::EInt(_) => {}
            s => {
                if let Some(p) = start_parameter(s) {
                    out.add(p, init_kind(k));
                }
            }
        }
        if matches!(g, Field::VRef(_) | Field::ARef(_) | Field::Tau(_)) && k != Kind::Constant {
            loop_enters = true;
        }
    }
    for p in physical_deps(f) {
        // a normal load's factor may be a constant (linear in the masses)
        let kind = match (f, p) {
            (Field::NormalLoad(i), Field::Phys(k)) if NORMAL_LOAD_DEPS[i][k] == 1 => Kind::Constant,
            _ => Kind::Dependent,
        };
        out.add(p, kind);
    }
    if loop_enters {
        out.add(Field::Mode, Kind::Dependent);
        if !matches!(f, Field::DerEInt(_)) {
            out.add(Field::Kp, Kind::Dependent);
            out.add(Field::Lambda2, Kind::Dependent);
            out.add(Field::KAx, Kind::Dependent);
            out.add(Field::TauMax, Kind::Dependent);
        }
    }
    out.0
}

/// The structure of C3Pslip.fmu from its exact linearization: a known is a dependency of an
/// unknown where the tangent along it is not zero at one of [`SAMPLES`] points (random states,
/// inputs and parameters with every §10 term and the contact on, both modes, no torque limit or
/// anti-windup acting, so no slope is zero by saturation). A structural zero is zero at every
/// point; a dependency that vanished at all of them by chance is of probability zero.
#[cfg(feature = "slip")]
mod sampled {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "slip")]
    #[test]
    fn the_slip_structure_reads_as_the_physics() {
        let has = |f: Field, g: Field| runtime(f).unwrap().iter().any(|(h, _)| *h == g);
        for k in 0..3 {
            // the torques act on the wheels; the platform follows through the contact forces
            assert!((0..N).all(|i| !has(Field::A(k), Field::Tau(i))));
            // translation and wheel-angle invariance
            assert!(!has(Field::A(k), Field::X) && !has(Field::A(k), Field::Y));
            assert!((0..N).all(|i| !has(Field::A(k), Field::ThetaX(i))));
            assert!(has(Field::A(k), Field::Phi) && has(Field::A(k), Field::V(k)));
        }
        assert!(has(Field::ThetaXDdot(0), Field::Tau(0)) && !has(Field::ThetaXDdot(0), Field::Tau(1)));
        assert!(has(Field::ThetaXDdot(1), Field::VRef(0)), "mode 1: the loop's torque");
        assert_eq!(runtime(Field::ThetaSDot(1)).unwrap(), vec![(Field::ThetaSDot(1), Kind::Constant)]);
        assert!(has(Field::SlipIndicator, Field::ThetaXDot(2)) && !has(Field::SlipIndicator, Field::Tau(0)));
        assert!(initial(Field::A(0)).contains(&(Field::Mu, Kind::Dependent)));
    }

    #[cfg(not(feature = "slip"))]
    #[test]
    fn the_structure_reads_as_the_physics() {
        let has = |f: Field, g: Field| runtime(f).unwrap().iter().any(|(h, _)| *h == g);
        // translation and wheel-angle invariance
        for i in 0..N {
            assert!(!has(Field::A(0), Field::ThetaX(i)));
            assert!(has(Field::A(0), Field::ThetaS(i)));
        }
        assert!(!has(Field::A(1), Field::X) && !has(Field::A(1), Field::Y) && has(Field::A(1), Field::Phi));
        // a caster's steering rate depends on its own angle only
        assert!(has(Field::ThetaSDot(0), Field::ThetaS(0)) && !has(Field::ThetaSDot(0), Field::ThetaS(1)));
        // torque mode: τ acts on p̈; the loop: the reference and the integrator
        assert!(
            has(Field::A(2), Field::Tau(1)) && has(Field::A(2), Field::VRef(0)) && has(Field::A(2), Field::EInt(2))
        );
        assert_eq!(runtime(Field::X).unwrap(), vec![(Field::X, Kind::Constant)]);
        let init = |f: Field| initial(f).into_iter().map(|d| d.0).collect::<Vec<_>>();
        let phys = |n: &str| Field::Phys(PARAMS.iter().position(|p| p.name == n).unwrap());
        assert!(init(Field::ThetaXDot(1)).contains(&phys("r")) && !init(Field::ThetaXDot(1)).contains(&phys("d")));
        assert!(init(Field::DerEInt(0)).contains(&Field::Mode));
        assert!(!init(Field::A(0)).contains(&Field::Ki), "the integrator starts at zero");
        assert_eq!(initial(Field::X), vec![(Field::X0, Kind::Constant)]);
    }
}
