//! Every bad robot description is an error naming the file and the key, never a panic: each case
//! edits `robots/c3p.toml`, writes it to a temporary file and runs the library's entry
//! (`modelgen::run`, what the binary and `cargo xtask regen` run); the last test runs the binary
//! itself. A case whose edit no longer applies fails (the description's layout changed).

use std::path::PathBuf;
use std::process::Command;

const C3P: &str = include_str!("../../robots/c3p.toml");

/// `robots/c3p.toml` with `from` replaced by `to` (which must occur).
fn edited(from: &str, to: &str) -> String {
    assert!(C3P.contains(from), "`{from}` is not in robots/c3p.toml any more; update this test");
    C3P.replacen(from, to, 1)
}

/// Writes `text` to a temporary `bad.toml` and returns modelgen's error for it.
fn error_of(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let e = match modelgen::run(&path) {
        Ok(_) => panic!("modelgen accepted the description:\n{text}"),
        Err(e) => e,
    };
    assert!(e.contains(&path.display().to_string()), "the error does not name the file: {e}");
    e
}

fn assert_names(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "the error does not say `{p}`: {e}");
    }
}

#[test]
fn an_infinite_upper_bound_is_refused_with_its_key() {
    let e = error_of(&edited(
        "range = [0.0, 1.0e8],     description = \"PI velocity controller, proportional",
        "range = [0.0, inf], description = \"PI velocity controller, proportional",
    ));
    assert_names(&e, &["parameters.runtime.K_p.range", "finite"]);
}

#[test]
fn an_infinite_lower_bound_is_refused_with_its_key() {
    let e = error_of(&edited("range = [1.0e-3, 1.0e2]", "range = [-inf, 1.0e2]"));
    assert_names(&e, &["parameters.physical.h.range", "finite"]);
}

#[test]
fn a_nan_value_is_refused() {
    let e = error_of(&edited("value = 25.0,", "value = nan,"));
    assert_names(&e, &["parameters.physical.M_p", "finite"]);
}

#[test]
fn a_nan_bound_is_refused() {
    let e = error_of(&edited("range = [1.0e-6, 1.0e5]", "range = [nan, 1.0e5]"));
    assert_names(&e, &["parameters.physical.I_p.range", "finite"]);
}

#[test]
fn a_range_that_excludes_its_default_is_refused() {
    let e = error_of(&edited("value = 0.05,    unit = \"s\"", "value = 5.0e3,    unit = \"s\""));
    assert_names(&e, &["parameters.runtime.max_step", "must lie in [0.000000001, 1000]"]);
}

#[test]
fn a_range_with_min_above_max_is_refused() {
    let e = error_of(&edited("range = [0.0, 1.0]", "range = [1.0, 0.0]"));
    assert_names(&e, &["parameters.physical.e_l.range", "min > max"]);
}

#[test]
fn a_range_of_one_number_is_refused() {
    let e = error_of(&edited("range = [0.0, 1.0]", "range = [0.5]"));
    assert_names(&e, &["parameters.physical.e_l", "length 2"]);
}

#[test]
fn a_non_numeric_value_is_refused() {
    let e = error_of(&edited("value = 0.5,    unit = \"kg\"", "value = \"heavy\", unit = \"kg\""));
    assert_names(&e, &["parameters.physical.m_w"]);
}

#[test]
fn a_non_numeric_hip_angle_is_refused() {
    let e = error_of(&edited("alpha_deg = 150.0", "alpha_deg = \"150\""));
    assert_names(&e, &["casters[1]", "expected f64"]);
}

#[test]
fn a_missing_value_is_refused() {
    let e = error_of(&edited(
        "value = 0.04,   unit = \"m\",     range = [1.0e-4, 10.0], description = \"wheel",
        "unit = \"m\", range = [1.0e-4, 10.0], description = \"wheel",
    ));
    assert_names(&e, &["parameters.physical.r", "value"]);
}

#[test]
fn a_missing_name_is_refused() {
    let e = error_of(&edited("name = \"C3P\"\n", ""));
    assert_names(&e, &["missing field `name`"]);
}

#[test]
fn a_missing_physical_parameter_is_refused() {
    let line = C3P.lines().find(|l| l.starts_with("I_wz ")).unwrap();
    let e = error_of(&edited(line, ""));
    assert_names(&e, &["parameters.physical", "i_wz"]);
}

#[test]
fn a_missing_runtime_parameter_is_refused() {
    let line = C3P.lines().find(|l| l.starts_with("lambda2 ")).unwrap();
    let e = error_of(&edited(line, ""));
    assert_names(&e, &["parameters.runtime.lambda2", "missing"]);
}

#[test]
fn a_missing_runtime_section_is_refused() {
    let at = C3P.find("# Controller and solver").unwrap();
    let end = C3P.find("# One entry per caster").unwrap();
    let text = format!("{}{}", &C3P[..at], &C3P[end..]);
    let e = error_of(&text);
    assert_names(&e, &["runtime"]);
}

#[test]
fn an_unknown_runtime_parameter_is_refused() {
    let e = error_of(&edited(
        "[parameters.runtime]\n",
        "[parameters.runtime]\nK_d = { value = 1.0, unit = \"1\", description = \"x\" }\n",
    ));
    assert_names(&e, &["parameters.runtime.K_d", "not a setting of the FMU"]);
}

#[test]
fn an_unknown_key_of_a_parameter_is_refused() {
    let e = error_of(&edited("description = \"wheel spin inertia\"", "about = \"wheel spin inertia\""));
    assert_names(&e, &["parameters.physical.I_wx", "unknown field `about`"]);
}

#[test]
fn an_unknown_top_level_key_is_refused() {
    let e = error_of(&edited("name = \"C3P\"\n", "name = \"C3P\"\ncolour = \"red\"\n"));
    assert_names(&e, &["unknown field `colour`"]);
}

#[test]
fn an_unknown_key_of_a_caster_is_refused() {
    let e = error_of(&edited("alpha_deg = 150.0", "alpha_deg = 150.0\nradius = 0.3"));
    assert_names(&e, &["casters[1]", "unknown field `radius`"]);
}

#[test]
fn fewer_than_three_casters_are_refused() {
    let e = error_of(&edited("[[casters]]\nalpha_deg = 270.0\n", ""));
    assert_names(&e, &["casters", "at least 3"]);
}

#[test]
fn no_casters_at_all_are_refused() {
    let at = C3P.find("[[casters]]").unwrap();
    let text = C3P[..at].replacen("name = \"C3P\"\n", "name = \"C3P\"\ncasters = []\n", 1);
    let e = error_of(&text);
    assert_names(&e, &["casters", "at least 3"]);
}

#[test]
fn equal_hip_angles_are_refused() {
    let e = error_of(&edited("alpha_deg = 150.0", "alpha_deg = 30.0"));
    assert_names(&e, &["casters[1].alpha_deg", "same hip as casters[0]"]);
}

#[test]
fn hip_angles_equal_modulo_a_turn_are_refused() {
    let e = error_of(&edited("alpha_deg = 150.0", "alpha_deg = -330.0"));
    assert_names(&e, &["casters[1].alpha_deg", "same hip as casters[0]"]);
    // just below a whole turn apart: the same hip too
    let text =
        edited("alpha_deg = 30.0", "alpha_deg = 0.0").replace("alpha_deg = 270.0", "alpha_deg = 359.99999999999");
    let e = error_of(&text);
    assert_names(&e, &["casters[2].alpha_deg", "same hip as casters[0]"]);
}

#[test]
fn an_infinite_or_huge_hip_angle_is_refused() {
    let e = error_of(&edited("alpha_deg = 150.0", "alpha_deg = inf"));
    assert_names(&e, &["casters[1].alpha_deg", "[-360, 360]"]);
    let e = error_of(&edited("alpha_deg = 150.0", "alpha_deg = 1.0e300"));
    assert_names(&e, &["casters[1].alpha_deg", "[-360, 360]"]);
}

#[test]
fn a_parameter_named_like_a_coordinate_is_refused() {
    let extra = "[parameters.runtime]";
    for name in ["phi", "theta_s2", "theta_x1_dot", "alpha1", "u_g0"] {
        let line = format!("{name} = {{ value = 1.0, unit = \"1\", description = \"x\" }}\n\n{extra}");
        let e = error_of(&edited(extra, &line));
        assert_names(&e, &[&format!("parameters.physical.{name}"), "coordinate, rate or constant"]);
    }
}

#[test]
fn a_parameter_named_like_a_rust_keyword_is_refused() {
    let extra = "[parameters.runtime]";
    let line = format!("type = {{ value = 1.0, unit = \"1\", description = \"x\" }}\n\n{extra}");
    let e = error_of(&edited(extra, &line));
    assert_names(&e, &["parameters.physical.type", "Rust keyword"]);
}

#[test]
fn a_name_over_two_lines_is_refused() {
    let e = error_of(&edited("name = \"C3P\"", "name = \"C3P\\nfn x() {}\""));
    assert_names(&e, &["key `name`", "one line"]);
}

#[test]
fn a_runtime_parameter_that_is_also_physical_is_refused() {
    let e = error_of(&edited(
        "[parameters.runtime]\n",
        "[parameters.runtime]\nh = { value = 1.0, unit = \"m\", description = \"x\" }\n",
    ));
    assert_names(&e, &["parameters.runtime.h"]);
}

#[test]
fn text_that_is_not_toml_is_refused() {
    let e = error_of("name = \"C3P\"\n[parameters\n");
    assert_names(&e, &["TOML parse error"]);
}

#[test]
fn a_file_that_does_not_exist_is_an_error() {
    let e = modelgen::run(std::path::Path::new("/nonexistent/robot.toml")).err().unwrap();
    assert_names(&e, &["/nonexistent/robot.toml", "cannot read"]);
}

/// The binary prints the error (file and key) and exits non-zero, without a panic or backtrace.
#[test]
fn the_binary_reports_a_bad_description_and_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("c4p-inf.toml");
    std::fs::write(
        &robot,
        edited(
            "range = [0.0, 1.0e8],     description = \"PI velocity controller, integral",
            "range = [0.0, inf], description = \"PI velocity controller, integral",
        ),
    )
    .unwrap();
    let out: PathBuf = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_modelgen"))
        .arg("--robot")
        .arg(&robot)
        .arg("--out")
        .arg(&out)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert_names(&stderr, &["modelgen: error:", &robot.display().to_string(), "parameters.runtime.K_i.range"]);
    assert!(!stderr.contains("panicked") && !stderr.contains("backtrace"), "{stderr}");
    assert!(!out.join("c3p.rs").exists(), "nothing is written for a bad description");
}
