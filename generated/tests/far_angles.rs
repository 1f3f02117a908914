//! Angles beyond the range of the trigonometric kernel (`SIN_COS_NEAR`): each function checks
//! the arguments of its pairs once and then runs its libm variant (`sin_cos_batch` lane by
//! lane). Its results must be those of the same physics.

use c3p_generated::*;

fn residual(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3], tau: &[f64; N_CASTERS]) -> f64 {
    let r = rhs(p, q, pdot, tau);
    let (m, h) = mr_hr(p, q, pdot);
    let jx = j_inx(p, q);
    (0..3)
        .map(|i| {
            let res: f64 = (0..3).map(|j| m[i][j] * r.pdd[j]).sum::<f64>() + h[i]
                - (0..N_CASTERS).map(|c| jx[c][i] * tau[c]).sum::<f64>();
            res.abs() / (1.0 + h[i].abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn far_angles_give_the_same_physics_as_near_ones() {
    let p = Params::DEFAULT.prepare();
    let (pdot, tau) = ([0.2, -0.1, 0.3], [0.5, -0.3, 0.2]);
    let near = [0.1, -0.2, 0.3, 0.7, -0.4, 1.9, 0.0, 0.0, 0.0];
    let two_pi = std::f64::consts::TAU;
    // φ + θs_1 beyond the range, θs_1 a whole number of turns away from the near state.
    let mut far = near;
    far[3] += 2.0 * two_pi * 1.3e5;
    assert!((far[2] + far[3]).abs() > SIN_COS_NEAR);
    assert!(residual(&p, &far, &pdot, &tau) < 1e-12);
    let (a, b) = (rhs(&p, &near, &pdot, &tau), rhs(&p, &far, &pdot, &tau));
    // The same state up to the rounding of the far angle (about 1e-10 rad at 1.6e6).
    for k in 0..3 {
        assert!((a.pdd[k] - b.pdd[k]).abs() < 1e-8, "p̈[{k}]: {} near, {} far", a.pdd[k], b.pdd[k]);
    }
}

#[test]
fn a_non_finite_angle_gives_nan_not_a_panic() {
    let p = Params::DEFAULT.prepare();
    let mut q = [0.0; N_Q];
    q[2] = f64::NAN;
    let r = rhs(&p, &q, &[0.1, 0.0, 0.0], &[0.0; N_CASTERS]);
    assert!(r.pdd.iter().all(|x| x.is_nan()));
    q[2] = f64::INFINITY;
    assert!(rhs(&p, &q, &[0.1, 0.0, 0.0], &[0.0; N_CASTERS]).pdd.iter().all(|x| x.is_nan()));
}
