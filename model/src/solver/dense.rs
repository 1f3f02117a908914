//! The continuous extension of DOPRI5 (dense output), used by [`super::integrate_observed`].

// Dense output of DOPRI5: Hairer, Nørsett and Wanner's `dopri5.f` (Solving Ordinary
// Differential Equations I, 2nd ed., Sect. II.6, "Dense output"; the code's D1 … D7 and its
// function CONTD5), a continuous extension of order 4 that reproduces y_new at θ = 1 up to
// rounding and uses no further evaluation of f.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The continuous extension of one accepted DOPRI5 step from `t0` of size `h`
/// (`dopri5.f`'s RCONT):
///
/// ```text
/// y(t0 + θh) = r1 + θ (r2 + (1−θ) (r3 + θ (r4 + (1−θ) r5)))
/// r1 = y0, r2 = y1 − y0, r3 = h k1 − r2, r4 = r2 − h k7 − r3, r5 = h Σ d_i k_i
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Dense<const D: usize> {
    pub t0: f64,
    pub h: f64,
    r: [[f64; D]; 5],
}

impl<const D: usize> Dense<D> {
    /// From the stages k1, k3, k4, k5, k6, k7 of the step (k7 = f(t0 + h, y1)).
    pub(super) fn new(t0: f64, h: f64, y0: &[f64; D], y1: &[f64; D], k: [&[f64; D]; 6]) -> Self {
        let [k1, k3, k4, k5, k6, k7] = k;
        let mut r = [[0.0; D]; 5];
        for i in 0..D {
            let ydiff = y1[i] - y0[i];
            let bspl = h * k1[i] - ydiff;
            r[0][i] = y0[i];
            r[1][i] = ydiff;
            r[2][i] = bspl;
            r[3][i] = ydiff - h * k7[i] - bspl;
            r[4][i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        Dense { t0, h, r }
    }

    /// The end of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The solution at `t` (within the step: t0 ≤ t ≤ t0 + h).
    pub fn at(&self, t: f64) -> [f64; D] {
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        let r = &self.r;
        std::array::from_fn(|i| r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i]))))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{integrate_observed, Settings, Stats};
    use super::*;

    fn settings(rel: f64, abs: f64) -> Settings {
        Settings { rel_tol: rel, abs_tol: abs, max_step: 1.0, max_steps: 1_000_000 }
    }

    /// Harmonic oscillator y'' = -y, exact solution (cos t, -sin t).
    fn osc(_t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }

    /// One step of size h from the exact start, the interpolant against the exact solution at
    /// θ = 0.3, 0.5, 0.8: an extension of order 4 has a local error ~ h⁵ (halving h divides it by
    /// about 32), independent of the step's own order 5 (its end point is y1).
    #[test]
    fn dense_output_has_order_four() {
        let local = |h: f64| {
            let s = Settings { rel_tol: 1e6, abs_tol: 1e6, max_step: h, max_steps: 10 };
            let (mut t, mut y, mut hh) = (0.0, [1.0, 0.0], h);
            let mut st = Stats::default();
            let mut worst = 0.0f64;
            let mut obs = |d: &Dense<2>, _: &mut [f64; 2]| {
                for th in [0.3, 0.5, 0.8] {
                    let tt = d.t0 + th * d.h;
                    let v = d.at(tt);
                    worst = worst.max((v[0] - tt.cos()).abs() + (v[1] + tt.sin()).abs());
                }
                false
            };
            integrate_observed(osc, &s, &mut t, &mut y, h, &mut hh, &mut None, &mut st, Some(&mut obs)).unwrap();
            worst
        };
        let (e1, e2) = (local(0.2), local(0.1));
        let order = (e1 / e2).log2();
        assert!((4.6..5.6).contains(&order), "local exponent {order} (expected 5: order 4)");
    }

    /// With adaptive steps the interpolant at every point of a fine grid stays within the
    /// tolerance's scale of the exact solution (y' = -2 t y, y = exp(-t²)), and it is exact at
    /// both ends of each step.
    #[test]
    fn dense_output_is_within_the_tolerance_between_steps() {
        let f = |t: f64, y: &[f64; 1]| [-2.0 * t * y[0]];
        let s = settings(1e-8, 1e-10);
        let (mut t, mut y, mut h) = (0.0, [1.0], 0.0);
        let mut st = Stats::default();
        let (mut worst, mut ends) = (0.0f64, 0.0f64);
        let mut prev = (0.0, 1.0);
        let mut obs = |d: &Dense<1>, y1: &mut [f64; 1]| {
            ends = ends.max((d.at(d.t0)[0] - prev.1).abs()).max((d.at(d.t1())[0] - y1[0]).abs());
            for j in 1..10 {
                let tt = d.t0 + j as f64 / 10.0 * d.h;
                worst = worst.max((d.at(tt)[0] - (-tt * tt).exp()).abs());
            }
            prev = (d.t1(), y1[0]);
            false
        };
        integrate_observed(f, &s, &mut t, &mut y, 3.0, &mut h, &mut None, &mut st, Some(&mut obs)).unwrap();
        assert!(st.accepted > 10);
        assert!(worst < 50.0 * 1e-8, "largest interpolation error {worst:e}");
        assert!(ends < 1e-15, "the ends of a step: {ends:e}");
    }
}
