//! Every parameter of the model: the physical ones of the robot description (`Params`), the
//! controller and solver settings, the initial state, and the anti-windup bound; their defaults,
//! and the validity rules of the contract (fmu-interface.md, Behaviour on bad input). The names,
//! ranges and per-element layout are [`Param`]'s one table ([`crate::param`]).

use crate::param::Param;
use crate::state::{I_PDOT, NS};
use c3p_generated::{self as gen, Params, PreparedParams, N_CASTERS as N};
use std::borrow::Cow;

/// Defaults of the controller and solver parameters: robots/c3p.toml `[parameters.runtime]`.
pub const DEFAULT_K_P: f64 = gen::runtime_param("K_p").default;
pub const DEFAULT_K_I: f64 = gen::runtime_param("K_i").default;
pub const DEFAULT_LAMBDA2: f64 = gen::runtime_param("lambda2").default;
pub const DEFAULT_REL_TOL: f64 = gen::runtime_param("rel_tol").default;
pub const DEFAULT_ABS_TOL: f64 = gen::runtime_param("abs_tol").default;
pub const DEFAULT_MAX_STEP: f64 = gen::runtime_param("max_step").default;
pub const DEFAULT_K_AX: f64 = gen::runtime_param("k_ax").default;
pub const DEFAULT_TAU_MAX: f64 = gen::runtime_param("tau_max").default;
/// Not in the robot description: limit of attempted internal steps per communication step.
pub const DEFAULT_MAX_INTERNAL_STEPS: i32 = 100_000;
/// The accepted `max_internal_steps`: at most ten million, so that one communication step's work
/// is bounded (a slip-model step costs about 10–25 µs here, so the largest takes minutes, the
/// default about a second) while a user can still raise it a hundredfold on purpose.
pub const MAX_INTERNAL_STEPS_RANGE: (i32, i32) = (1, 10_000_000);

/// `None` when `n` is an accepted `max_internal_steps`, else why not (names the value).
pub fn max_internal_steps_refusal(n: i32) -> Option<String> {
    let (lo, hi) = MAX_INTERNAL_STEPS_RANGE;
    (!(lo..=hi).contains(&n)).then(|| format!("max_internal_steps = {n} must be in [{lo}, {hi}]"))
}
/// `e_int_max` of "no limit" (the default: the paper's law, unbounded integrator).
pub const E_INT_NO_LIMIT: f64 = f64::MAX;

/// Every parameter of the FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParams {
    pub phys: Params,
    pub mode: i32,
    pub k_p: f64,
    pub k_i: f64,
    pub lambda2: f64,
    pub x_0: f64,
    pub y_0: f64,
    pub phi_0: f64,
    pub theta_s_0: [f64; N],
    pub theta_x_0: [f64; N],
    pub v_0: [f64; 3],
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub max_step: f64,
    pub max_internal_steps: i32,
    /// Axes-level wheel-velocity gain (N m s/rad, c3p-model.md §10.3); 0 = no axes loop.
    pub k_ax: f64,
    /// Wheel torque limit (N m), both modes; `f64::MAX` = none.
    pub tau_max: f64,
    /// Anti-windup bound of the PI integrator per axis (m, m, rad); `E_INT_NO_LIMIT` = none.
    pub e_int_max: [f64; 3],
    /// `phys` prepared for the generated functions; see [`ModelParams::prepared`].
    pub prepared: Prepared,
}

/// The physical parameters prepared ([`Params::prepare`]: their parameter-only subexpressions),
/// kept beside them so that they are computed once per parameter change, not per evaluation.
/// Derived from `phys`: not part of the FMU state (never serialized) and not of the identity of
/// a [`ModelParams`] (equality ignores it; it may be stale, see [`ModelParams::prepared`]).
#[derive(Clone, Copy)]
pub struct Prepared(PreparedParams);

impl Prepared {
    pub fn of(p: &Params) -> Prepared {
        Prepared(p.prepare())
    }
}

impl PartialEq for Prepared {
    fn eq(&self, _: &Prepared) -> bool {
        true
    }
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Prepared(..)")
    }
}

/// [`ModelParams`] whose stored prepared parameters are those of `phys` by construction, so that
/// a hot path can use them without [`ModelParams::prepared`]'s bit-compare of every physical
/// parameter. Made by [`FreshParams::new`] (which refreshes); read through `Deref`; every
/// mutable access (`DerefMut`, e.g. `fp.phys.d = 0.05` or `&mut *fp`) marks them stale until
/// [`FreshParams::refresh`], and while they are marked [`FreshParams::fresh_prepared`] refuses
/// them and the caller uses the checked [`ModelParams::prepared`]. So it can never hand out parameters prepared
/// from other values, whatever the caller does. Equality and `Debug` are those of the
/// [`ModelParams`] (the mark is bookkeeping, not a value).
#[derive(Clone, Copy)]
pub struct FreshParams {
    mp: ModelParams,
    /// A mutable reference was handed out since the last refresh.
    stale: bool,
}

impl FreshParams {
    pub fn new(mut mp: ModelParams) -> Self {
        mp.refresh();
        Self { mp, stale: false }
    }

    /// Prepares `phys` again if it changed; clears the stale mark.
    pub fn refresh(&mut self) {
        self.mp.refresh();
        self.stale = false;
    }

    /// The stored prepared parameters, without a check, when they are guaranteed to be those of
    /// `phys` (no mutable access since the last refresh); None after a mutable access (then
    /// [`ModelParams::prepared`], through `Deref`, checks and prepares if need be). When Some,
    /// bit for bit what `self.prepared()` gives.
    #[inline]
    pub fn fresh_prepared(&self) -> Option<&PreparedParams> {
        if self.stale {
            None
        } else {
            Some(&self.mp.prepared.0)
        }
    }

    /// The parameters (also reachable through `Deref`).
    pub fn get(&self) -> &ModelParams {
        &self.mp
    }
}

impl Default for FreshParams {
    fn default() -> Self {
        Self::new(ModelParams::default())
    }
}

impl From<ModelParams> for FreshParams {
    fn from(mp: ModelParams) -> Self {
        Self::new(mp)
    }
}

impl std::ops::Deref for FreshParams {
    type Target = ModelParams;
    fn deref(&self) -> &ModelParams {
        &self.mp
    }
}

impl std::ops::DerefMut for FreshParams {
    /// Marks the prepared parameters stale: the caller may change `phys` through the reference.
    fn deref_mut(&mut self) -> &mut ModelParams {
        self.stale = true;
        &mut self.mp
    }
}

impl PartialEq for FreshParams {
    fn eq(&self, other: &FreshParams) -> bool {
        self.mp == other.mp
    }
}

impl std::fmt::Debug for FreshParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.mp.fmt(f)
    }
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            phys: Params::DEFAULT,
            mode: 0,
            k_p: DEFAULT_K_P,
            k_i: DEFAULT_K_I,
            lambda2: DEFAULT_LAMBDA2,
            x_0: 0.0,
            y_0: 0.0,
            phi_0: 0.0,
            theta_s_0: [0.0; N],
            theta_x_0: [0.0; N],
            v_0: [0.0; 3],
            rel_tol: DEFAULT_REL_TOL,
            abs_tol: DEFAULT_ABS_TOL,
            max_step: DEFAULT_MAX_STEP,
            max_internal_steps: DEFAULT_MAX_INTERNAL_STEPS,
            k_ax: DEFAULT_K_AX,
            tau_max: DEFAULT_TAU_MAX,
            e_int_max: [E_INT_NO_LIMIT; 3],
            prepared: Prepared::of(&Params::DEFAULT),
        }
    }
}

impl ModelParams {
    /// The prepared physical parameters that the generated functions take: the stored ones when
    /// they are those of `phys` (bit for bit), else prepared now. So a change of `phys` can never
    /// be missed; [`ModelParams::refresh`] after it keeps this free.
    pub fn prepared(&self) -> Cow<'_, PreparedParams> {
        if self.prepared.0.is_of(&self.phys) {
            Cow::Borrowed(&self.prepared.0)
        } else {
            Cow::Owned(self.phys.prepare())
        }
    }

    /// Prepares `phys` again if it changed (call after setting parameters).
    pub fn refresh(&mut self) {
        if !self.prepared.0.is_of(&self.phys) {
            self.prepared = Prepared::of(&self.phys);
        }
    }

    /// Is a wheel torque limit set (`tau_max` below the largest double, its default)?
    pub fn torque_limited(&self) -> bool {
        self.tau_max < f64::MAX
    }

    /// The physical-validity rules of the contract; the error names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        // The physical parameters: the ranges of the robot description (below, with the rest).
        let positive = [("rel_tol", self.rel_tol), ("abs_tol", self.abs_tol), ("max_step", self.max_step)];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("parameter {name} = {v:e} must be positive and finite"));
            }
        }
        for (name, v) in [
            ("K_p", self.k_p),
            ("K_i", self.k_i),
            ("lambda2", self.lambda2),
            ("k_ax", self.k_ax),
            ("tau_max", self.tau_max),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("parameter {name} = {v:e} must be non-negative and finite"));
            }
        }
        if self.mode != 0 && self.mode != 1 {
            return Err(format!("parameter mode = {} must be 0 or 1", self.mode));
        }
        if let Some(why) = max_internal_steps_refusal(self.max_internal_steps) {
            return Err(format!("parameter {why}"));
        }
        let mut initial = vec![("X_0", self.x_0), ("Y_0", self.y_0), ("phi_0", self.phi_0)];
        initial.extend(self.theta_s_0.iter().map(|&v| ("theta_s_0", v)));
        initial.extend(self.theta_x_0.iter().map(|&v| ("theta_x_0", v)));
        initial.extend(self.v_0.iter().map(|&v| ("v_0", v)));
        for (name, v) in initial {
            if !v.is_finite() {
                return Err(format!("parameter {name} = {v:e} must be finite"));
            }
        }
        // The ranges declared as min/max in modelDescription.xml (one source: the table's).
        for p in Param::all() {
            let v = p.get(self);
            let (min, max) = p.range();
            if !(v >= min && v <= max) {
                return Err(format!(
                    "parameter {} = {v:e} is outside its range [{min:e}, {max:e}] (min/max in modelDescription.xml)",
                    p.name()
                ));
            }
        }
        Ok(())
    }

    /// The state at the start: pose, steering and wheel angles, velocity from the parameters,
    /// integrator zero.
    pub fn initial_state(&self) -> [f64; NS] {
        let mut y = [0.0; NS];
        y[0] = self.x_0;
        y[1] = self.y_0;
        y[2] = self.phi_0;
        y[3..3 + N].copy_from_slice(&self.theta_s_0);
        y[3 + N..3 + 2 * N].copy_from_slice(&self.theta_x_0);
        y[I_PDOT..I_PDOT + 3].copy_from_slice(&self.v_0);
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepared_parameters_follow_the_physical_parameters() {
        let mut mp = ModelParams::default();
        assert!(matches!(mp.prepared(), Cow::Borrowed(_)));
        mp.phys.d = 0.05;
        // Not refreshed yet: prepared now, from the new value.
        assert!(matches!(mp.prepared(), Cow::Owned(_)));
        assert_eq!(*mp.prepared(), mp.phys.prepare());
        mp.refresh();
        assert!(matches!(mp.prepared(), Cow::Borrowed(_)));
        assert_eq!(*mp.prepared(), mp.phys.prepare());
        // Derived, so not part of the value: a stale copy compares equal.
        let mut stale = mp;
        stale.prepared = Prepared::of(&Params::DEFAULT);
        assert_eq!(stale, mp);
    }

    #[test]
    fn fresh_parameters_are_never_stale() {
        let mut fp = FreshParams::default();
        assert_eq!(fp.fresh_prepared(), Some(&fp.phys.prepare()));
        fp.phys.d = 0.05; // through DerefMut: marked
        assert!(fp.fresh_prepared().is_none());
        assert_eq!(*fp.prepared(), fp.phys.prepare(), "the checked one, through Deref");
        fp.refresh();
        assert_eq!(fp.fresh_prepared(), Some(&fp.phys.prepare()));
        // a stale ModelParams put in is refreshed
        let mut mp = ModelParams::default();
        mp.phys.e_l = 0.3;
        let fp = FreshParams::from(mp);
        assert_eq!(fp.fresh_prepared(), Some(&mp.phys.prepare()));
        assert_eq!(fp, FreshParams::new(mp));
        assert_eq!(*fp, mp);
    }
}
