//! Singularities of J_inx (spec §2.2) and the rank of [J_inx; J_ins] (§2.4),
//! on the generated code.

#![allow(clippy::needless_range_loop)] // index loops read like the matrices they check

mod common;
use c3p_generated as g;
use common::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn q_with(phi: f64, ts: [f64; 3]) -> [f64; 9] {
    [0.3, -0.2, phi, ts[0], ts[1], ts[2], 0.0, 0.0, 0.0]
}

fn det_scale() -> f64 {
    // |det| of a well-conditioned configuration is of order (1/r)³·h.
    let p = g::Params::DEFAULT;
    (1.0 / p.r).powi(3) * p.h
}

#[test]
fn equal_steering_angles_mod_180_are_singular() {
    let p = g::Params::DEFAULT.prepare();
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        let th = rng.range(-7.0, 7.0);
        let phi = rng.range(-3.0, 3.0);
        for flips in [[0.0, 0.0, 0.0], [180.0, 0.0, 0.0], [0.0, -180.0, 540.0]] {
            let q = q_with(phi, [th + flips[0] * DEG, th + flips[1] * DEG, th + flips[2] * DEG]);
            let d = det3(&g::j_inx(&p, &q));
            assert!(d.abs() < 1e-12 * det_scale(), "det {d} at θ = {th}");
        }
    }
}

#[test]
fn concurrent_rolling_lines_are_singular() {
    // Choose θs_i so that every rolling line (through H_i along w_i) passes through P.
    let p = g::Params::DEFAULT.prepare();
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let px = rng.range(-2.0, 2.0);
        let py = rng.range(-2.0, 2.0);
        let mut ts = [0.0; 3];
        for i in 0..3 {
            let (hx, hy) = (p.params.h * g::ALPHA[i].cos(), p.params.h * g::ALPHA[i].sin());
            let (dx, dy) = (px - hx, py - hy);
            // w = (−sin θ, cos θ) ∥ (dx, dy)  (body frame, φ = 0)
            ts[i] = (-dx).atan2(dy) + if rng.unit() < 0.5 { std::f64::consts::PI } else { 0.0 };
        }
        let d = det3(&g::j_inx(&p, &q_with(0.0, ts)));
        assert!(d.abs() < 1e-9 * det_scale(), "det {d} for concurrency point ({px}, {py})");
    }
    // Radial wheels, θs = α − 90°: φ̇ is not actuated.
    let q = q_with(0.0, [-60.0 * DEG, 60.0 * DEG, 180.0 * DEG]);
    assert!(det3(&g::j_inx(&p, &q)).abs() < 1e-12 * det_scale());
    let q = q_with(0.0, [-90.0 * DEG, -90.0 * DEG, 90.0 * DEG]);
    assert!(det3(&g::j_inx(&p, &q)).abs() < 1e-12 * det_scale());
}

#[test]
fn generic_configurations_are_regular() {
    let p = g::Params::DEFAULT.prepare();
    let q = q_with(0.3, [45.0 * DEG, -45.0 * DEG, 90.0 * DEG]);
    assert!(det3(&g::j_inx(&p, &q)).abs() > 1e-3 * det_scale());
}

#[test]
fn stacked_jacobian_has_full_rank_everywhere_sampled() {
    let p = g::Params::DEFAULT.prepare();
    let mut rng = Rng::new(13);
    let mut worst = f64::INFINITY;
    for _ in 0..20_000 {
        let q = q_with(rng.range(-3.2, 3.2), [rng.range(-3.2, 3.2), rng.range(-3.2, 3.2), rng.range(-3.2, 3.2)]);
        let jx = g::j_inx(&p, &q);
        let js = g::j_ins(&p, &q);
        let mut ata = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                ata[a][b] = (0..3).map(|i| jx[i][a] * jx[i][b] + js[i][a] * js[i][b]).sum();
            }
        }
        worst = worst.min(min_eig3(ata).max(0.0).sqrt());
    }
    // Spec §2.4: min σ_min over a 4° grid is 13.12.
    assert!(worst > 12.0, "σ_min = {worst}");
    eprintln!("smallest σ_min of [J_inx; J_ins] over 20000 samples: {worst:.3}");
}
