//! Issue 7 part 4, CI length: 20 s of each long-run motion with 1 ms steps (the 1000 s run is
//! `cargo run --release -p c3p-stress --bin long_run`). Every step OK, time exact, energy
//! balance and constraint residuals bounded, outputs finite.

use c3p_loader::fmi2::Api;
use c3p_stress::scenarios::{long_run, LongMotion};

#[test]
fn fig9p_then_rotating_reference_20_s() {
    let r = long_run(Api::linked(), LongMotion::Fig9pRotating { omega: 0.02 }, 20.0, 1e-3, 5.0).unwrap();
    println!("{}", r.summary("mode 1, fig9p then rotating v_ref"));
    assert_eq!(r.steps, 20_000);
    assert!((r.final_time - 20.0).abs() < 1e-9); // the sum of 20 000 steps of 1e-3; exactness is checked per step
    assert_eq!(r.non_finite_outputs, 0);
    // power is instantaneous in mode 1, so the trapezoid rule carries an O(h^2) error only
    assert!(r.max_drift_trapezoid < 1e-5 * r.max_kinetic_energy, "{}", r.summary("drift"));
    assert!((r.delta_t - r.work_trapezoid).abs() < 1e-5 * r.max_kinetic_energy);
    assert!(r.max_steer_residual < 1e-12 && r.max_rel_residual < 1e-9, "{}", r.summary("residual"));
    assert!(r.final_speed > 0.3, "the motion must go on: {}", r.summary(""));
}

#[test]
fn sinusoidal_torques_energy_balance_20_s() {
    let r = long_run(Api::linked(), LongMotion::TorqueSine { amplitude: 0.05 }, 20.0, 1e-3, 5.0).unwrap();
    println!("{}", r.summary("mode 0, sinusoidal wheel torques"));
    assert!((r.final_time - 20.0).abs() < 1e-9); // the sum of 20 000 steps of 1e-3; exactness is checked per step
    assert_eq!(r.non_finite_outputs, 0);
    // held torques: the work of a step is exactly tau . delta theta_x, so only the solver's
    // error is left (rel_tol 1e-8)
    assert!(r.max_drift_exact < 1e-9, "{}", r.summary("drift"));
    assert!(r.max_drift_trapezoid < 1e-5 * r.max_kinetic_energy);
    assert!(r.work_exact.abs() > 1e-3, "the torques must do work");
    assert!(r.max_steer_residual < 1e-12 && r.max_rel_residual < 1e-9);
}
