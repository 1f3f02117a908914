//! One regression test per finding of the stress drivers (issue 7).

use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::{vr, vrs};
use c3p_stress::scenarios::initialized;

/// Finding 1 (fuzzer, seed 1, call 302): fmi2SetInteger with nvr = 0 in StepComplete returned
/// OK and silently restarted the simulation (time and state back to the start values), so the
/// next fmi2DoStep at the master's time was refused. Fixed in fmu/src/instance.rs.
#[test]
fn set_integer_with_no_values_keeps_time_and_state() {
    let mut f = initialized(Api::linked(), "stress-reg1", 0, &[("v_0[1]", 0.5)]).unwrap();
    assert_eq!(f.do_step(0.0, 0.1), FMI2_OK);
    let before = c3p_stress::check::snapshot(&mut f).unwrap();
    assert_eq!(f.set_integer(&[], &[]), FMI2_OK);
    let after = c3p_stress::check::snapshot(&mut f).unwrap();
    assert_eq!(before, after, "outputs changed by an empty fmi2SetInteger");
    assert_eq!(f.last_successful_time(), (FMI2_OK, 0.1));
    assert_eq!(f.do_step(0.1, 0.1), FMI2_OK);
    assert_eq!(f.last_successful_time(), (FMI2_OK, 0.1 + 0.1));
    // the same for the other setters with nvr = 0
    let mut x = [0.0; 2];
    assert_eq!(f.get_real(&vrs(&["X", "theta_s[1]"]), &mut x), FMI2_OK);
    assert_eq!(f.set_real(&[], &[]), FMI2_OK);
    let mut y = [0.0; 2];
    assert_eq!(f.get_real(&vrs(&["X", "theta_s[1]"]), &mut y), FMI2_OK);
    assert_eq!(x, y);
    assert_eq!(f.get_real(&[vr("v_0[1]")], &mut y[..1]), FMI2_OK);
    assert_eq!(y[0], 0.5);
    // and a refused integer set in StepComplete changes nothing either
    assert_eq!(f.set_integer(&vrs(&["mode"]), &[1]), FMI2_ERROR);
    assert_eq!(f.last_successful_time(), (FMI2_OK, 0.2));
}

/// Finding 2 (tests/extreme.rs, tiny steps at a late start time): with startTime = 1e9 s (or a
/// Unix time such as 1.7e9 s) a 1 ms step from rest returned fmi2Discard ("step size
/// underflow") without taking a single internal step: the starting-step heuristic proposed
/// 1e-6 s, below the underflow limit 16·eps·|t| ≈ 3.6e-6 s there. A master stepping in
/// wall-clock time could never get past the first step. Fixed in fmu/src/solver.rs.
#[test]
fn late_start_times_step_normally() {
    for start in [1e8, 1e9, 1.7e9, 1e10] {
        for v0 in [0.0, 0.5] {
            let mut f = c3p_stress::harness::Fmu::new(Api::linked(), "stress-reg2", false).unwrap();
            assert_eq!(f.setup(start, None), FMI2_OK);
            assert_eq!(f.set_real(&[vr("v_0[2]")], &[v0]), FMI2_OK);
            assert_eq!(f.enter_init(), FMI2_OK);
            assert_eq!(f.exit_init(), FMI2_OK);
            let mut t = start;
            for k in 0..20 {
                let s = f.do_step(t, 1e-3);
                assert_eq!(s, FMI2_OK, "start {start}, v0 {v0}, step {k}");
                t += 1e-3;
                assert_eq!(f.last_successful_time(), (FMI2_OK, t));
            }
            let mut y = [0.0];
            assert_eq!(f.get_real(&[vr("Y")], &mut y), FMI2_OK);
            // Y moved by v0 times the elapsed time (as represented at this t)
            assert!((y[0] - v0 * (t - start)).abs() < 1e-9 + 1e-6 * v0, "start {start}: Y = {}", y[0]);
        }
    }
}
