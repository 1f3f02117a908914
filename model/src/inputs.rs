//! The inputs as the master last set them: wheel torques (mode 0), reference velocity and
//! acceleration (mode 1), and when each reference velocity was set (its extrapolation).

use c3p_generated::N_CASTERS as N;

/// Inputs as last set, and when each reference velocity was set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    pub tau: [f64; N],
    pub v_ref: [f64; 3],
    pub a_ref: [f64; 3],
    /// t_set of the contract, per component of `v_ref`.
    pub t_set: [f64; 3],
}

impl Inputs {
    pub fn new(t_start: f64) -> Self {
        Self { tau: [0.0; N], v_ref: [0.0; 3], a_ref: [0.0; 3], t_set: [t_start; 3] }
    }

    /// The reference in effect at time t: v_ref + a_ref·(t − t_set).
    pub fn v_ref_at(&self, t: f64) -> [f64; 3] {
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = self.v_ref[k] + self.a_ref[k] * (t - self.t_set[k]);
        }
        v
    }
}
