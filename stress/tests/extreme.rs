//! Issue 7 part 5: extreme but valid input. Exactly singular configurations, huge torques,
//! tiny (1e-9 s) and huge (1e3 s) communication steps, stiff gains. The FMU may answer with
//! fmi2Discard, never with NaN outputs under an OK status; time advances exactly.
//! Outcomes are printed (`cargo test -p c3p-stress --test extreme -- --nocapture`).

use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::check::{params_of, residuals, snapshot};
use c3p_stress::harness::{deg, status_name, vr, vrs, Fmu};
use c3p_stress::scenarios::initialized;

/// One step with the invariants of the contract checked; returns the status.
fn step(f: &mut Fmu, t: &mut f64, h: f64) -> fmi2Status {
    let p = params_of(f).unwrap();
    let s = f.do_step(*t, h);
    let (sl, lst) = f.last_successful_time();
    assert_eq!(sl, FMI2_OK);
    match s {
        FMI2_OK => {
            assert_eq!(lst.to_bits(), (*t + h).to_bits(), "time must advance exactly");
            *t += h;
        }
        FMI2_DISCARD => {
            assert!(lst >= *t && lst < *t + h, "last successful time {lst} outside [{t}, {})", *t + h);
            *t = lst;
        }
        other => panic!("fmi2DoStep(t = {t}, h = {h}) returned {}", status_name(other)),
    }
    let sn = snapshot(f).unwrap();
    if let Some(x) = sn.all.iter().find(|x| !x.is_finite()) {
        panic!("non-finite output {x} after fmi2DoStep {} at t = {t}", status_name(s));
    }
    if s == FMI2_OK {
        let r = residuals(&p, &sn);
        assert!(r.max_rel() < 1e-9, "inconsistent outputs at t = {t}: {r:?}");
    }
    s
}

fn get(f: &mut Fmu, name: &str) -> f64 {
    let mut v = [0.0];
    assert_eq!(f.get_real(&[vr(name)], &mut v), FMI2_OK, "{name}");
    v[0]
}

fn speed(f: &mut Fmu) -> f64 {
    get(f, "v[1]").hypot(get(f, "v[2]"))
}

#[test]
fn exactly_singular_configurations() {
    let configs: [(&str, [f64; 3]); 4] = [
        ("all 0 deg", [0.0, 0.0, 0.0]),
        ("all 135 deg", [135.0, 135.0, 135.0]),
        ("all -45 deg", [-45.0, -45.0, -45.0]),
        ("(-60, 60, 180) deg", [-60.0, 60.0, 180.0]),
    ];
    for (name, ts) in configs {
        for mode in [0, 1] {
            let mut params =
                vec![("theta_s_0[1]", deg(ts[0])), ("theta_s_0[2]", deg(ts[1])), ("theta_s_0[3]", deg(ts[2]))];
            if mode == 0 {
                params.extend([("v_0[1]", 0.3), ("v_0[2]", 0.2), ("v_0[3]", 0.1)]);
            }
            let mut f = initialized(Api::linked(), "stress-singular", mode, &params).unwrap();
            let det0 = get(&mut f, "det_J_inx");
            assert!(det0.abs() < 1e-9 * 625.0, "{name}: det J_inx = {det0} (not singular?)");
            if mode == 0 {
                assert_eq!(f.set_real(&vrs(&["tau[1]", "tau[2]", "tau[3]"]), &[0.5, -0.3, 0.2]), FMI2_OK);
            } else {
                assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]"]), &[0.5, 0.5, 0.2]), FMI2_OK);
            }
            let mut t = 0.0;
            let (mut ok, mut discard) = (0, 0);
            while t < 1.0 - 1e-12 && ok + discard < 2000 {
                match step(&mut f, &mut t, 1e-3) {
                    FMI2_OK => ok += 1,
                    _ => discard += 1,
                }
            }
            println!(
                "singular {name}, mode {mode}: det J_inx(0) = {det0:.1e}; {ok} OK / {discard} Discard steps to t = {t}; speed {:.4} m/s, det {:.3e}",
                speed(&mut f),
                get(&mut f, "det_J_inx")
            );
            assert_eq!(discard, 0, "{name}, mode {mode}: discarded steps from a singular start");
        }
    }
}

#[test]
fn huge_torques() {
    let mut f = initialized(Api::linked(), "stress-torque", 0, &[]).unwrap();
    assert_eq!(f.set_real(&vrs(&["tau[1]", "tau[2]", "tau[3]"]), &[1e6, -1e6, 1e6]), FMI2_OK);
    let mut t = 0.0;
    let mut statuses = Vec::new();
    for h in [1e-3, 1e-3, 1e-2, 0.1, 1.0] {
        statuses.push(status_name(step(&mut f, &mut t, h)));
    }
    println!(
        "tau = 1e6 N m: statuses {statuses:?}, t = {t}, speed {:.3e} m/s, yaw rate {:.3e} rad/s, T = {:.3e} J",
        speed(&mut f),
        get(&mut f, "v[3]"),
        get(&mut f, "kinetic_energy")
    );
    // and in mode 1: an absurd reference velocity step is a valid (large) motion too
    let mut f = initialized(Api::linked(), "stress-vref", 1, &[]).unwrap();
    assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]", "v_ref[3]"]), &[1e4, -1e4, 1e3]), FMI2_OK);
    let mut t = 0.0;
    let mut statuses = Vec::new();
    for _ in 0..5 {
        statuses.push(status_name(step(&mut f, &mut t, 1e-2)));
    }
    println!(
        "v_ref = (1e4, -1e4, 1e3): statuses {statuses:?}, t = {t}, max |tau_applied| {:.3e} N m",
        (1..=3).map(|i| get(&mut f, &format!("tau_applied[{i}]")).abs()).fold(0.0, f64::max)
    );
}

#[test]
fn tiny_communication_steps() {
    let mut f = initialized(Api::linked(), "stress-tiny", 1, &c3p_stress::scenarios::fig9p_params()).unwrap();
    assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]"]), &[0.5, 0.5]), FMI2_OK);
    let mut t = 0.0;
    for _ in 0..1000 {
        assert_eq!(step(&mut f, &mut t, 1e-9), FMI2_OK);
    }
    assert_eq!(t.to_bits(), (0..1000).fold(0.0f64, |a, _| a + 1e-9).to_bits());
    // a 1e-9 s step at t = 1e9 cannot advance time in double precision: refused, nothing lost
    let mut f = Fmu::new(Api::linked(), "stress-tiny-late", false).unwrap();
    assert_eq!(f.setup(1e9, None), FMI2_OK);
    assert_eq!(f.enter_init(), FMI2_OK);
    assert_eq!(f.exit_init(), FMI2_OK);
    assert_eq!(f.do_step(1e9, 1e-9), FMI2_ERROR);
    assert_eq!(f.last_successful_time(), (FMI2_OK, 1e9));
    let mut t = 1e9;
    assert_eq!(step(&mut f, &mut t, 1e-3), FMI2_OK, "a 1 ms step at t = 1e9 (regression: was a Discard)");
    // at t = 1e3 it does advance
    let mut f = Fmu::new(Api::linked(), "stress-tiny-1e3", false).unwrap();
    assert_eq!(f.setup(1e3, None), FMI2_OK);
    assert_eq!(f.enter_init(), FMI2_OK);
    assert_eq!(f.exit_init(), FMI2_OK);
    let mut t = 1e3;
    for _ in 0..100 {
        assert_eq!(step(&mut f, &mut t, 1e-9), FMI2_OK);
    }
    assert!(t > 1e3);
    println!("1e-9 s steps: 1000 from t = 0 and 100 from t = 1e3 OK, time exact; at t = 1e9 refused with fmi2Error, state kept");
}

#[test]
fn huge_communication_steps() {
    // coasting straight ahead (casters trailing): one 1000 s step
    let mut f = initialized(Api::linked(), "stress-huge", 0, &[("v_0[1]", 0.5)]).unwrap();
    let t0 = get(&mut f, "kinetic_energy");
    let mut t = 0.0;
    let s = step(&mut f, &mut t, 1e3);
    println!(
        "mode 0 coasting, one 1e3 s step: {} at t = {t}, X = {:.6} m, T = {:.6} J",
        status_name(s),
        get(&mut f, "X"),
        get(&mut f, "kinetic_energy")
    );
    assert_eq!(s, FMI2_OK);
    let t1 = get(&mut f, "kinetic_energy");
    assert!((t1 - t0).abs() < 1e-6 * t0, "energy must be conserved without torque: {t0} -> {t1}");
    // fig9p in one 1000 s step with a fixed reference
    let mut f = initialized(Api::linked(), "stress-huge-1", 1, &c3p_stress::scenarios::fig9p_params()).unwrap();
    assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]"]), &[0.5, 0.5]), FMI2_OK);
    let mut t = 0.0;
    let s = step(&mut f, &mut t, 1e3);
    println!("mode 1 fig9p, one 1e3 s step: {} at t = {t}, speed {:.6} m/s", status_name(s), speed(&mut f));
    // a limit on internal steps turns a huge step into a Discard with a usable state
    let mut f = initialized(Api::linked(), "stress-huge-2", 0, &[("v_0[1]", 0.5)]).unwrap();
    assert_eq!(
        f.set_integer(&[vr("max_internal_steps")], &[100]),
        FMI2_ERROR,
        "parameters are fixed after initialization"
    );
    let mut f2 = Fmu::new(Api::linked(), "stress-huge-3", false).unwrap();
    assert_eq!(f2.set_integer(&[vr("max_internal_steps")], &[100]), FMI2_OK);
    assert_eq!(f2.set_real(&[vr("v_0[1]")], &[0.5]), FMI2_OK);
    assert_eq!(f2.enter_init(), FMI2_OK);
    assert_eq!(f2.exit_init(), FMI2_OK);
    let mut t = 0.0;
    assert_eq!(step(&mut f2, &mut t, 1e3), FMI2_DISCARD);
    assert!(t > 0.0);
    assert_eq!(step(&mut f2, &mut t, 1.0), FMI2_OK, "the next step starts at the last successful time");
    drop(f);
}

#[test]
fn stiff_gains_and_extreme_tolerances() {
    for (name, params) in [
        ("K_p = K_i = 1e6", vec![("K_p", 1e6), ("K_i", 1e6)]),
        ("lambda2 = 0", vec![("lambda2", 0.0)]),
        ("lambda2 = 1e6", vec![("lambda2", 1e6)]),
        ("rel_tol = abs_tol = 1e-15", vec![("rel_tol", 1e-15), ("abs_tol", 1e-15)]),
        ("max_step = 1e-6", vec![("max_step", 1e-6)]),
    ] {
        let mut p = c3p_stress::scenarios::fig9p_params();
        p.extend(params);
        let mut f = Fmu::new(Api::linked(), "stress-stiff", false).unwrap();
        assert_eq!(f.set_integer(&vrs(&["mode", "max_internal_steps"]), &[1, 20_000]), FMI2_OK);
        let names: Vec<&str> = p.iter().map(|x| x.0).collect();
        let vals: Vec<f64> = p.iter().map(|x| x.1).collect();
        assert_eq!(f.set_real(&vrs(&names), &vals), FMI2_OK);
        assert_eq!(f.enter_init(), FMI2_OK);
        assert_eq!(f.exit_init(), FMI2_OK);
        assert_eq!(f.set_real(&vrs(&["v_ref[1]", "v_ref[2]"]), &[0.5, 0.5]), FMI2_OK);
        let mut t = 0.0;
        let mut st = Vec::new();
        for _ in 0..3 {
            st.push(status_name(step(&mut f, &mut t, 0.01)));
        }
        println!("{name}: statuses {st:?}, t = {t}, speed {:.4} m/s", speed(&mut f));
    }
}
