//! Mode 1's wind-up warning (fmu-interface.md, Robustness guarantees): when the platform cannot
//! follow the reference because the configuration is singular (the default start θs = 0 cannot
//! move along X), one warning naming the cause per episode, whatever `e_int_max` is.
//!
//! The criterion. At each check (Co-Simulation: the end of every `DoStep`; Model Exchange: every
//! `CompletedIntegratorStep` and event update) the instance is *stuck* when the configuration is
//! singular ([`c3p_model::conditioning`] below [`SINGULAR_CONDITIONING`]) and the velocity
//! error on some axis exceeds [`TRACKING_TOLERANCE`]·(1 + |reference|). An episode is a run of
//! checks that are all stuck; it warns once it has lasted [`WINDUP_PERSISTENCE`] of model time,
//! by when the integrator on that axis has grown by more than the tolerance times that time (or
//! sits at its bound `e_int_max`): the un-actuated error persists and the integrator winds up.
//! A transient passage through a singular configuration that the loop recovers from is shorter
//! and does not warn: the paper's fig9p passes one at t ≈ 1.0–1.24 s while its casters flip.
//! The episode ends at the first check that is not stuck.

use super::Instance;
use crate::fmi::func::{Func, Status, Version};
use crate::model::{conditioning, output_value, unactuated_direction};
use crate::variables::Field;
use c3p_generated::N_CASTERS as N;

/// Below this normalised |det J_inx| ([`c3p_model::conditioning`]) a configuration counts as
/// singular for the mode-1 wind-up warning.
pub const SINGULAR_CONDITIONING: f64 = 1e-6;
/// A velocity error above this (relative to 1 + |reference|) counts as not following.
pub const TRACKING_TOLERANCE: f64 = 1e-2;
/// How long (s of model time) an episode lasts before it warns.
pub const WINDUP_PERSISTENCE: f64 = 0.5;

/// The episode going on, if any.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindupWatch {
    /// Model time of the first stuck check of the episode.
    since: Option<f64>,
    /// The episode's warning has been logged.
    warned: bool,
}

impl WindupWatch {
    /// One check at model time `t`: returns true when the warning is due now.
    pub fn check(&mut self, t: f64, stuck: bool) -> bool {
        if !stuck {
            *self = WindupWatch::default();
            return false;
        }
        let since = *self.since.get_or_insert(t);
        if !self.warned && t - since >= WINDUP_PERSISTENCE {
            self.warned = true;
            return true;
        }
        false
    }
}

impl Instance {
    /// The check of the module header, made by `func`; logs the warning when it is due.
    pub(crate) fn watch_windup(&mut self, func: Func) {
        if self.core.params.mode != 1 {
            self.windup = WindupWatch::default();
            return;
        }
        let o = self.outputs();
        let val = |f: Field| output_value(&o, f).unwrap_or(f64::NAN);
        // the velocity the loop tracks: the sensed one of eq. (5) where the model has it (the slip
        // model), else ṗ (the no-slip model's sensed velocity is ṗ)
        let tracked = |k: usize| output_value(&o, Field::VSensed(k)).unwrap_or_else(|| val(Field::V(k)));
        let (v, v_ref_eff): ([f64; 3], [f64; 3]) =
            (std::array::from_fn(tracked), std::array::from_fn(|k| val(Field::VRefEff(k))));
        let cond = conditioning(&self.core.params, &self.core.y);
        let singular = cond < SINGULAR_CONDITIONING;
        // the error along the un-actuated direction n, and its largest component
        let n = if singular { unactuated_direction(&self.core.params, &self.core.y) } else { [0.0; 3] };
        let along = |v: &[f64; 3]| (0..3).map(|k| n[k] * v[k]).sum::<f64>();
        let err: [f64; 3] = std::array::from_fn(|k| v_ref_eff[k] - v[k]);
        let (e_n, ref_n) = (along(&err), along(&v_ref_eff));
        let err: [f64; 3] = std::array::from_fn(|k| e_n * n[k]);
        let worst = (0..3).max_by(|&a, &b| err[a].abs().total_cmp(&err[b].abs())).unwrap_or(0);
        let stuck = singular && e_n.abs() > TRACKING_TOLERANCE * (1.0 + ref_n.abs());
        if !self.windup.check(self.core.t, stuck) {
            return;
        }
        let axis = ["X", "Y", "phi"][worst];
        // the names of the integrator and its bound in the instance's FMI version
        let (e_int, e_int_max) = match self.version {
            Version::Fmi2 => ("e_int", "e_int_max"),
            Version::Fmi3 => ("(e_int_X, e_int_Y, e_int_phi)", "(e_int_max_X, e_int_max_Y, e_int_max_phi)"),
        };
        let msg = format!(
            "{}: mode 1 cannot follow the reference at t = {:?}: the configuration is singular \
(det J_inx = {:.3e}, normalised {:.3e}; steering angles theta_s = {:?} rad), so the wheels cannot drive the \
platform along {axis}: velocity error {:.3e} on {axis} for {WINDUP_PERSISTENCE} s or more, PI integrator \
{e_int} = {:?}. The integrator winds up unless {e_int_max} bounds it ({e_int_max} = {:?}). Logged once per episode.",
            self.name(func),
            self.core.t,
            val(Field::DetJInx),
            cond,
            (0..N).map(|i| val(Field::ThetaS(i))).collect::<Vec<_>>(),
            err[worst],
            [0, 1, 2].map(|k| val(Field::EInt(k))),
            self.core.params.e_int_max
        );
        self.logger.status(Status::Warning, &msg);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_episode_warns_once_after_the_persistence_time_and_ends_at_the_first_free_check() {
        let mut w = WindupWatch::default();
        assert!(!w.check(1.0, true));
        assert!(!w.check(1.0 + WINDUP_PERSISTENCE / 2.0, true));
        assert!(w.check(1.0 + WINDUP_PERSISTENCE, true));
        assert!(!w.check(5.0, true), "once per episode");
        assert!(!w.check(5.1, false));
        // a new episode, and a transient one shorter than the persistence time
        assert!(!w.check(6.0, true));
        assert!(!w.check(6.0 + 0.9 * WINDUP_PERSISTENCE, true));
        assert!(!w.check(6.0 + WINDUP_PERSISTENCE, false));
        assert!(!w.check(7.0, true));
        assert!(w.check(7.0 + 2.0 * WINDUP_PERSISTENCE, true));
    }
}
