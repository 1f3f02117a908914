//! Item 7, wind-up in mode 1: a start that cannot follow warns once, `e_int_max` bounds the
//! integrator; the paper's followable near-singular start does not warn.

use super::common::initialized;
use c3p_fmu::fmi2::types::*;
use c3p_stress::harness::{vrs, Fmu};

fn run_mode1(params: &[(&str, f64)], v_ref: [f64; 3], steps: usize, dt: f64) -> (Fmu, Vec<String>) {
    let mut f = initialized(1, params);
    assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]"]), &v_ref), FMI2_OK);
    let mut warnings = Vec::new();
    for k in 0..steps {
        assert_eq!(f.do_step(k as f64 * dt, dt), FMI2_OK);
        warnings.extend(f.log.take().into_iter().filter(|m| m.status == FMI2_WARNING).map(|m| m.text));
    }
    (f, warnings)
}

#[test]
fn a_singular_start_that_cannot_follow_warns_once_and_e_int_max_bounds_the_integrator() {
    // default start θs = 0, reference along X for 100 s: the platform cannot move
    let (mut f, warnings) = run_mode1(&[], [0.5, 0.0, 0.0], 2000, 0.05);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = &warnings[0];
    assert!(w.contains("singular") && w.contains("X") && w.contains("e_int_max"), "{w}");
    // default: no limit, the paper's law: e_int = ∫ 0.5 dt = 50 after 100 s
    let (_, e) = f.get_reals(&vrs(&["e_int[1]", "v[1]"]));
    assert!((e[0] - 50.0).abs() < 1e-6 && e[1] == 0.0, "{e:?}");
    // with e_int_max[1] = 0.2 m the integrator stops there
    let (mut g, warnings) = run_mode1(&[("e_int_max[1]", 0.2)], [0.5, 0.0, 0.0], 200, 0.05);
    assert_eq!(warnings.len(), 1);
    let (_, e) = g.get_reals(&vrs(&["e_int[1]"]));
    assert!(e[0] <= 0.2 && e[0] > 0.19, "{e:?}");
    // a new episode after leaving it (another reference that can be followed, then back)
    assert_eq!(g.set_real(&vrs(&["v_ref[1]", "v_ref[2]"]), &[0.0, 0.3]), FMI2_OK);
    let mut t = 200.0 * 0.05;
    for _ in 0..100 {
        assert_eq!(g.do_step(t, 0.05), FMI2_OK);
        t += 0.05;
    }
    assert!(g.log.take().iter().all(|m| m.status != FMI2_WARNING), "a followable reference warned");
}

/// The paper's near-singular scenario (fig9p) is followed and does not warn.
#[test]
fn a_followable_near_singular_start_does_not_warn() {
    let (mut f, warnings) = run_mode1(&c3p_stress::scenarios::fig9p_params(), [0.5, 0.5, 0.0], 200, 0.05);
    assert!(warnings.is_empty(), "{warnings:?}");
    let (_, v) = f.get_reals(&vrs(&["v[1]", "v[2]"]));
    assert!((v[0] - 0.5).abs() < 1e-2 && (v[1] - 0.5).abs() < 1e-2, "{v:?}");
}
