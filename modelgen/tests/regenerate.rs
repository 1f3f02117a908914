//! A changed description (other hip angles; a 4-caster platform) regenerates
//! into a temporary crate, compiles, and passes numeric self-checks against
//! the generator's own evaluation of the unsimplified derivation.

mod common;
use common::*;
use modelgen::description::Description;
use modelgen::model::Model;
use std::fmt::Write as _;
use std::process::Command;

fn lit(v: &[f64]) -> String {
    let xs: Vec<String> = v.iter().map(|x| format!("{x:.17e}")).collect();
    format!("[{}]", xs.join(", "))
}

/// Rust source of a test that checks the emitted functions at a few states.
fn self_check_source(desc: &Description, extra: &str) -> String {
    // the real model (c3p-model.md §10): at the random samples the extensions are on
    let mut m = Model::derive_variant(desc, modelgen::robot::Variant::Real).unwrap();
    let n = m.n_casters();
    let (mr, hr) = m.reduced_plain();
    let tx = m.robot.theta_x.clone();
    let ts = m.robot.theta_s.clone();
    let gcs = m.g_cs_expanded();
    let mut rng = Rng::new(99 + n as u64);
    let mut src = String::from("use c3p_generated::*;\n\nfn dev(g: &[f64], w: &[f64]) -> f64 {\n    let s = w.iter().fold(1e-300f64, |m, x| m.max(x.abs()));\n    g.iter().zip(w).fold(0.0, |m, (a, b)| m.max((a - b).abs() / s))\n}\n\n#[test]\nfn matches_the_derivation() {\n");
    for k in 0..5 {
        let s = sample(&mut rng, n, k % 2 == 1, desc);
        let e = env(&m, &s, None);
        let ev = |xs: &[modelgen::expr::ExprId]| -> Vec<f64> { xs.iter().map(|&x| eval(&m, x, &e)).collect() };
        let mr_w = ev(&mr.iter().flatten().copied().collect::<Vec<_>>());
        let hr_w = ev(&hr);
        let jx_w = ev(&tx.iter().flat_map(|&j| m.s[j].clone()).collect::<Vec<_>>());
        let js_w = ev(&ts.iter().flat_map(|&j| m.s[j].clone()).collect::<Vec<_>>());
        let g_w = ev(&gcs);
        let pv: Vec<f64> = s.params.iter().map(|x| x.1).collect();
        writeln!(src, "    {{").unwrap();
        writeln!(src, "        let v = {};", lit(&pv)).unwrap();
        writeln!(src, "        let p = Params::from_array(v).prepare();").unwrap();
        writeln!(src, "        let q: [f64; N_Q] = {};", lit(&s.q)).unwrap();
        writeln!(src, "        let pdot = {};", lit(&s.pdot)).unwrap();
        writeln!(src, "        let (mr, hr) = mr_hr(&p, &q, &pdot);").unwrap();
        writeln!(src, "        assert!(dev(&mr.concat(), &{}) < 1e-12, \"M_r\");", lit(&mr_w)).unwrap();
        writeln!(src, "        assert!(dev(&hr, &{}) < 1e-12, \"h_r\");", lit(&hr_w)).unwrap();
        writeln!(src, "        assert!(dev(&j_inx(&p, &q).concat(), &{}) < 1e-12, \"J_inx\");", lit(&jx_w)).unwrap();
        writeln!(src, "        assert!(dev(&j_ins(&p, &q).concat(), &{}) < 1e-12, \"J_ins\");", lit(&js_w)).unwrap();
        writeln!(src, "        assert!(dev(&g_cs(&p, &q, &pdot), &{}) < 1e-12, \"g_cs\");", lit(&g_w)).unwrap();
        writeln!(src, "        for i in 0..3 {{ for j in 0..3 {{ assert_eq!(mr[i][j], mr[j][i]); }} }}").unwrap();
        writeln!(src, "        let tau = [0.3; N_CASTERS];").unwrap();
        writeln!(src, "        let r = rhs(&p, &q, &pdot, &tau);").unwrap();
        writeln!(src, "        let jx = j_inx(&p, &q);").unwrap();
        writeln!(src, "        for a in 0..3 {{").unwrap();
        writeln!(src, "            let res: f64 = (0..3).map(|b| mr[a][b] * r.pdd[b]).sum::<f64>() + hr[a] - (0..N_CASTERS).map(|i| jx[i][a] * tau[i]).sum::<f64>();").unwrap();
        writeln!(src, "            assert!(res.abs() < 1e-10 * (1.0 + hr[a].abs()), \"rhs residual {{res}}\");")
            .unwrap();
        writeln!(src, "        }}").unwrap();
        writeln!(src, "    }}").unwrap();
    }
    src.push_str(extra);
    src.push_str("}\n");
    src
}

fn regenerate_build_and_check(desc: &Description, tag: &str) {
    let g = modelgen::codegen::generate(desc, format!("{desc:?}").as_bytes(), tag).unwrap();
    build_and_check(&g.source, desc, tag, "");
}

/// Writes `source` as a crate, with the self-check against `desc` plus the test lines `extra`,
/// and runs its tests.
fn build_and_check(source: &str, desc: &Description, tag: &str, extra: &str) {
    assert!(source.contains(&format!("pub const N_CASTERS: usize = {}", desc.casters.len())));
    let dir = std::env::temp_dir().join(format!("modelgen-regen-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    modelgen::write_crate(&dir, source, "c3p-generated").unwrap();
    std::fs::create_dir_all(dir.join("tests")).unwrap();
    std::fs::write(dir.join("tests/self_check.rs"), self_check_source(desc, extra)).unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["test", "--offline", "--quiet"])
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .output()
        .expect("run cargo");
    let log = format!("{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{tag}: regenerated crate failed:\n{log}");
    assert!(log.contains("1 passed"), "{tag}: self-check did not run:\n{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn other_hip_angles_regenerate_and_check() {
    regenerate_build_and_check(&with_hips(&[0.0, 100.0, 230.0]), "hips-0-100-230");
}

#[test]
fn a_four_caster_platform_regenerates_and_checks() {
    regenerate_build_and_check(&with_hips(&[45.0, 135.0, 225.0, 315.0]), "c4p");
}

#[test]
fn a_parameter_added_to_the_description_reaches_the_generated_code() {
    // A temporary copy of robots/c3p.toml with one more physical parameter, through `modelgen::run`.
    let text = include_str!("../../robots/c3p.toml").replace(
        "\n# Controller and solver",
        "K_bump = { value = 7.5, unit = \"N/m\", description = \"bumper stiffness\" }\n\n# Controller and solver",
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c3p-bump.toml");
    std::fs::write(&path, &text).unwrap();
    let report = modelgen::run(&path).unwrap();
    // an unused parameter changes no equation (MODEL_HASH does change: `PreparedParams::is_of`
    // compares every parameter)
    // the function up to the next function (of the ideal model's module, the first emitted;
    // the real model's reads the new parameter among all in `PreparedParams::is_of` too)
    let body = |src: &str, f: &str| {
        let at = src.find(&format!("pub fn {f}(")).unwrap_or_else(|| panic!("{f} emitted"));
        let end = src[at + 1..].find("pub fn ").map_or(src.len(), |e| at + 1 + e);
        src[at..end].to_string()
    };
    let current = include_str!("../../generated/src/c3p.rs");
    for f in ["mr_hr", "rhs", "dynamics_terms", "rhs_jacobian"] {
        assert_eq!(body(&report.generated.source, f), body(current, f), "{f} changed by an unused parameter");
    }
    let desc = Description::parse(&text).unwrap();
    let extra = "    assert_eq!(N_PARAMS, 20);\n    assert_eq!(Params::DEFAULT.k_bump, 7.5);\n    assert_eq!(PARAMS[19], ParamInfo { name: \"K_bump\", unit: \"N/m\", default: 7.5, min: f64::MIN_POSITIVE, max: f64::MAX, description: \"bumper stiffness\" });\n    assert_eq!(PARAM_NAMES[19], \"K_bump\");\n    assert_eq!(Params::from_array(Params::DEFAULT.to_array()), Params::DEFAULT);\n    assert!(!PARAM_DEPS.m_r[19] && PARAM_DEPS.m_r[3]);\n";
    build_and_check(&report.generated.source, &desc, "added-param", extra);
}
