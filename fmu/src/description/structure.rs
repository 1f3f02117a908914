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

/// C3Pslip.fmu's structure, from its exact linearization at sample points (`structure/sampled.rs`).
#[cfg(feature = "slip")]
mod sampled;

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
