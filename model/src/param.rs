//! The one list of the Real parameters: every element of [`ModelParams`] that a user sets, with
//! its name (FMI 2.0 style: `theta_s_0[2]`), its accepted range and its place in the struct.
//! The FMU's variable table, its FMU-state checks, the validation and the tests iterate
//! [`Param::all`]; a match on [`Param`] is exhaustive, so a new parameter that is not handled
//! somewhere fails to compile.
//!
//! Ranges: the physical parameters' and the controller and solver settings' come from the robot
//! description (the generated `PARAMS` and `RUNTIME_PARAMS`); those of the initial state are
//! generous physical bounds; `e_int_max` is [0, no limit].

use crate::params::{ModelParams, E_INT_NO_LIMIT};
use c3p_generated::{self as gen, Params, N_CASTERS as N, N_PARAMS, PARAMS};

/// A Real parameter (one element of a per-caster or per-axis group).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Param {
    /// The i-th physical parameter of the robot description (`PARAMS[i]`).
    Phys(usize),
    Kp,
    Ki,
    Lambda2,
    X0,
    Y0,
    Phi0,
    ThetaS0(usize),
    ThetaX0(usize),
    V0(usize),
    RelTol,
    AbsTol,
    MaxStep,
    KAx,
    TauMax,
    EIntMax(usize),
}

/// The range of a controller or solver setting, from the robot description.
const fn runtime_range(name: &str) -> (f64, f64) {
    let p = gen::runtime_param(name);
    (p.min, p.max)
}

impl Param {
    /// Every Real parameter, in the order of the FMU's variable table.
    pub fn all() -> impl Iterator<Item = Param> {
        use Param::*;
        (0..N_PARAMS)
            .map(Phys)
            .chain([Kp, Ki, Lambda2, X0, Y0, Phi0])
            .chain((0..N).map(ThetaS0))
            .chain((0..N).map(ThetaX0))
            .chain((0..3).map(V0))
            .chain([RelTol, AbsTol, MaxStep, KAx, TauMax])
            .chain((0..3).map(EIntMax))
    }

    /// The name, FMI 2.0 style (`K_p`, `theta_s_0[2]`, `e_int_max[1]`).
    pub fn name(self) -> String {
        use Param::*;
        let s = match self {
            Phys(i) => PARAMS[i].name,
            Kp => "K_p",
            Ki => "K_i",
            Lambda2 => "lambda2",
            X0 => "X_0",
            Y0 => "Y_0",
            Phi0 => "phi_0",
            ThetaS0(i) => return format!("theta_s_0[{}]", i + 1),
            ThetaX0(i) => return format!("theta_x_0[{}]", i + 1),
            V0(k) => return format!("v_0[{}]", k + 1),
            RelTol => "rel_tol",
            AbsTol => "abs_tol",
            MaxStep => "max_step",
            KAx => "k_ax",
            TauMax => "tau_max",
            EIntMax(k) => return format!("e_int_max[{}]", k + 1),
        };
        s.to_string()
    }

    /// The parameter of a name ([`Param::name`]).
    pub fn by_name(name: &str) -> Option<Param> {
        Param::all().find(|p| p.name() == name)
    }

    /// The accepted closed range `[min, max]`: `min`/`max` in modelDescription.xml, enforced by
    /// [`ModelParams::validate`]. Physically sensible for a mobile platform (SI units); the
    /// positivity rules of the contract are the lower bounds.
    pub const fn range(self) -> (f64, f64) {
        use Param::*;
        match self {
            Phys(i) => (PARAMS[i].min, PARAMS[i].max),
            Kp => runtime_range("K_p"),
            Ki => runtime_range("K_i"),
            Lambda2 => runtime_range("lambda2"),
            X0 | Y0 => (-1e9, 1e9),
            Phi0 | ThetaS0(_) | ThetaX0(_) => (-1e6, 1e6),
            V0(_) => (-1e3, 1e3),
            RelTol => runtime_range("rel_tol"),
            AbsTol => runtime_range("abs_tol"),
            MaxStep => runtime_range("max_step"),
            KAx => runtime_range("k_ax"),
            TauMax => runtime_range("tau_max"),
            EIntMax(_) => (0.0, E_INT_NO_LIMIT),
        }
    }

    /// The value in `mp`.
    pub fn get(self, mp: &ModelParams) -> f64 {
        match self {
            Param::Phys(i) => mp.phys.to_array()[i],
            p => *p.runtime_slot(&mut mp.clone()).expect("not physical"),
        }
    }

    /// Sets the value in `mp` (unchecked: [`ModelParams::validate`] decides).
    pub fn set(self, mp: &mut ModelParams, v: f64) {
        match self {
            Param::Phys(i) => {
                let mut a = mp.phys.to_array();
                a[i] = v;
                mp.phys = Params::from_array(a);
            }
            p => *p.runtime_slot(mp).expect("not physical") = v,
        }
    }

    /// Where a parameter other than a physical one lives in `mp`.
    fn runtime_slot(self, mp: &mut ModelParams) -> Option<&mut f64> {
        use Param::*;
        Some(match self {
            Phys(_) => return None,
            Kp => &mut mp.k_p,
            Ki => &mut mp.k_i,
            Lambda2 => &mut mp.lambda2,
            X0 => &mut mp.x_0,
            Y0 => &mut mp.y_0,
            Phi0 => &mut mp.phi_0,
            ThetaS0(i) => &mut mp.theta_s_0[i],
            ThetaX0(i) => &mut mp.theta_x_0[i],
            V0(k) => &mut mp.v_0[k],
            RelTol => &mut mp.rel_tol,
            AbsTol => &mut mp.abs_tol,
            MaxStep => &mut mp.max_step,
            KAx => &mut mp.k_ax,
            TauMax => &mut mp.tau_max,
            EIntMax(k) => &mut mp.e_int_max[k],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_has_a_unique_name_and_a_range_that_holds_its_default() {
        let mp = ModelParams::default();
        let mut names = std::collections::HashSet::new();
        for p in Param::all() {
            assert!(names.insert(p.name()), "{} twice", p.name());
            assert_eq!(Param::by_name(&p.name()), Some(p));
            let (min, max) = p.range();
            let v = p.get(&mp);
            assert!(min <= v && v <= max, "{}: default {v} outside [{min}, {max}]", p.name());
        }
    }

    #[test]
    fn set_then_get_gives_the_value_and_touches_nothing_else() {
        for (k, p) in Param::all().enumerate() {
            let mut mp = ModelParams::default();
            let v = 0.125 + k as f64 / 1024.0;
            p.set(&mut mp, v);
            assert_eq!(p.get(&mp), v);
            for q in Param::all().filter(|&q| q != p) {
                assert_eq!(q.get(&mp), q.get(&ModelParams::default()), "{} moved {}", p.name(), q.name());
            }
        }
    }
}
