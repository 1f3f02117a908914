//! Item 2, min/max on every Real parameter, enforced by the binary, and no non-finite output
//! under OK; item 3, a step whose end overflows, and compact floats in the log.

use super::common::{assert_ok_means_finite, initialized, output_vrs};
use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::{vr, Fmu};

/// (name, min, max) of every Real parameter as modelDescription.xml declares it.
fn declared_ranges() -> Vec<(String, Option<f64>, Option<f64>)> {
    let xml = c3p_fmu::model_description_xml();
    let attr = |s: &str, a: &str| -> Option<String> {
        let k = format!(" {a}=\"");
        s.split(&k).nth(1).map(|r| r.split('"').next().unwrap().to_string())
    };
    let mut out = Vec::new();
    let mut lines = xml.lines();
    while let Some(l) = lines.next() {
        if l.contains("<ScalarVariable") && l.contains("causality=\"parameter\"") {
            let real = lines.next().unwrap();
            if real.contains("<Real") {
                let n = attr(l, "name").unwrap();
                out.push((
                    n,
                    attr(real, "min").map(|x| x.parse().unwrap()),
                    attr(real, "max").map(|x| x.parse().unwrap()),
                ));
            }
        }
    }
    out
}

#[test]
fn every_real_parameter_declares_min_and_max_and_the_binary_enforces_them() {
    let ranges = declared_ranges();
    assert!(ranges.len() >= 30, "{ranges:?}");
    for (name, min, max) in ranges {
        let (Some(min), Some(max)) = (min, max) else { panic!("parameter {name} has no min/max in the XML") };
        assert!(min < max, "{name}");
        // just outside: refused at fmi2ExitInitializationMode with a line naming the parameter
        let below = if min == 0.0 { -1e-9 } else { min - min.abs() * 1e-3 };
        let above = if max == f64::MAX { f64::INFINITY } else { max + max.abs() * 1e-3 };
        for bad in [below, above] {
            if !bad.is_finite() {
                continue; // non-finite values are refused when set (covered elsewhere)
            }
            let mut f = Fmu::new(Api::linked(), "range", false).unwrap();
            assert_eq!(f.set_real(&[vr(&name)], &[bad]), FMI2_OK, "{name} = {bad:e}");
            assert_eq!(f.enter_init(), FMI2_OK);
            assert_eq!(f.exit_init(), FMI2_ERROR, "{name} = {bad:e} outside [{min:e}, {max:e}] was accepted");
            let log = f.log.take();
            assert!(
                log.iter().any(|m| m.status == FMI2_ERROR && m.text.contains(&name)),
                "{name} = {bad:e}: no error naming it: {log:?}"
            );
        }
        // at the bounds: accepted or refused, but never OK with a non-finite output
        for good in [min, max] {
            let mut f = Fmu::new(Api::linked(), "range", false).unwrap();
            assert_eq!(f.set_real(&[vr(&name)], &[good]), FMI2_OK);
            assert_eq!(f.enter_init(), FMI2_OK);
            if f.exit_init() == FMI2_OK {
                assert_ok_means_finite(&mut f, &format!("{name} = {good:e} after initialization"));
                let s = f.do_step(0.0, 0.01);
                assert!(s == FMI2_OK || s == FMI2_DISCARD, "{name} = {good:e}: step {s}");
                assert_ok_means_finite(&mut f, &format!("{name} = {good:e} after a step"));
            }
        }
    }
}

/// The values of the issue: tiny r and d, huge h, v_0 and I_wx are refused at initialization.
#[test]
fn extreme_parameters_of_the_issue_are_refused() {
    for (name, x) in
        [("r", 1e-151), ("d", 1e-151), ("h", 1e151), ("v_0[1]", 1e300), ("I_wx", f64::MAX), ("M_p", 1e-300)]
    {
        let mut f = Fmu::new(Api::linked(), "extreme", false).unwrap();
        assert_eq!(f.set_real(&[vr(name)], &[x]), FMI2_OK);
        assert_eq!(f.enter_init(), FMI2_OK);
        assert_eq!(f.exit_init(), FMI2_ERROR, "{name} = {x:e} accepted");
        assert!(f.log.take().iter().any(|m| m.text.contains(name)));
    }
}

/// Finite inputs near f64::MAX: refused (and not taken) or finite; steps OK with finite
/// outputs, or Discard.
#[test]
fn huge_finite_inputs_never_give_non_finite_outputs_under_ok() {
    for (mode, input) in [(0, "tau[1]"), (0, "tau[2]"), (1, "a_ref[1]"), (1, "v_ref[2]"), (1, "a_ref[3]")] {
        for x in [f64::MAX, -1e300, 1e200] {
            let mut f = initialized(mode, &[]);
            let s = f.set_real(&[vr(input)], &[x]);
            let what = format!("mode {mode}, {input} = {x:e}");
            if s == FMI2_ERROR {
                let (_, back) = f.get_reals(&[vr(input)]);
                assert_eq!(back[0], 0.0, "{what}: refused but taken");
            } else {
                assert_eq!(s, FMI2_OK, "{what}");
            }
            assert_ok_means_finite(&mut f, &what);
            let st = f.do_step(0.0, 0.01);
            assert!(st == FMI2_OK || st == FMI2_DISCARD, "{what}: step {st}");
            assert_ok_means_finite(&mut f, &format!("{what}, after the step"));
        }
    }
}

/// fmi2GetReal of outputs before initialization with r = 0 or d = 0: finite or refused.
#[test]
fn outputs_before_initialization_are_finite_or_refused() {
    for (name, x) in [("r", 0.0), ("d", 0.0), ("h", 0.0), ("I_wx", 0.0)] {
        let mut f = Fmu::new(Api::linked(), "pre-init", false).unwrap();
        assert_eq!(f.set_real(&[vr("v_0[1]"), vr(name)], &[0.3, x]), FMI2_OK);
        assert_ok_means_finite(&mut f, &format!("{name} = {x} in Instantiated"));
        assert_eq!(f.enter_init(), FMI2_OK);
        assert_ok_means_finite(&mut f, &format!("{name} = {x} in InitializationMode"));
    }
}

#[test]
fn a_step_whose_end_overflows_is_refused_up_front() {
    let mut f = Fmu::new(Api::linked(), "overflow", false).unwrap();
    let t0 = 1.5e308;
    assert_eq!(f.setup(t0, None), FMI2_OK);
    assert_eq!(f.enter_init(), FMI2_OK);
    assert_eq!(f.exit_init(), FMI2_OK);
    let before = f.get_reals(&output_vrs()).1;
    assert_eq!(f.do_step(t0, 1e308), FMI2_ERROR, "t + h = inf must be refused");
    assert_eq!(f.last_successful_time(), (FMI2_OK, t0));
    assert_eq!(f.get_reals(&output_vrs()).1, before);
    let log = f.log.take();
    let m = log.iter().find(|m| m.status == FMI2_ERROR).expect("an error line");
    assert!(m.text.contains("fmi2DoStep") && m.text.len() < 400, "{}", m.text);
    // the instance goes on
    assert_eq!(assert_ok_means_finite(&mut f, "after the refused step"), FMI2_OK);
    // (no finite step can advance time here with max_step = 0.05: ulp(1.5e308) is 2e292)
    let st = f.do_step(t0, 1e293);
    assert!(st == FMI2_DISCARD || st == FMI2_OK, "{st}");
    assert_ok_means_finite(&mut f, "after the step");
}

#[test]
fn log_messages_print_floats_compactly() {
    let mut f = initialized(0, &[]);
    assert_eq!(f.do_step(1e300, 0.1), FMI2_ERROR);
    assert_eq!(f.do_step(0.0, -1e300), FMI2_ERROR);
    for m in f.log.take() {
        assert!(m.text.len() < 300, "{} characters: {}", m.text.len(), m.text);
        assert!(!m.text.contains("00000000000000000000"), "{}", m.text);
    }
}
