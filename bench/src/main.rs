//! `cargo run --release -p c3p-bench -- [--smoke]`: the C3P benchmark (issue 6).
//!
//! Measures the generated dynamics (crate `c3p-generated`) against CasADi-generated C of the same
//! functions, side by side in one run, plus op counts, sympy's op count, the generator's wall
//! time and the real-time factors of a 10 s scenario; prints a table and writes
//! `<target>/bench/summary.json`. See bench/README.md. It only measures: the exit code is 0
//! whether or not the targets are met (non-zero only when the bench itself cannot run).

// serde_json::json! of the summary nests deeper than the default limit.
#![recursion_limit = "256"]

mod casadi_so;
#[allow(dead_code)] // also compiled into the N-caster runner crates, which use all of it
mod driver;
mod growth;
mod harness;
mod jacobian;
mod native;
mod sides;
mod slip;
mod util;

use serde_json::{json, Value};
use util::Ctx;

/// Targets of shared/spec/architecture.md "Performance targets" (op counts per state
/// evaluation, the parameter-only work done once in `Params::prepare`).
const TARGET_MR_HR_OPS: usize = 280;
const TARGET_RHS_RATIO: f64 = 0.3;
const TARGET_GENERATOR_S: f64 = 1.0;
const TARGET_NATIVE_RTF: f64 = 10_000.0;
/// Wall time DOPRI5 gets on the slip model's fig9p (s).
const SLIP_DOPRI_BUDGET_S: f64 = 30.0;
/// Length of the scenario behind the real-time factors (s).
const SCENARIO_S: f64 = 10.0;
/// The slip model's fig9p (s), as `slip.rs` runs it natively.
const SLIP_SCENARIO_S: f64 = 8.0;

fn usage() -> ! {
    eprintln!("usage: c3p-bench [--smoke] [--no-sympy] [--no-growth]\n  --smoke      few repetitions, no sympy, no N-caster growth (for CI)\n  env C3P_BENCH_PYTHON  python with casadi/sympy/fmpy (else target/bench/.venv is made)\n  env C3P_MODELGEN      modelgen binary (else target/release/modelgen, built if missing)");
    std::process::exit(2)
}

fn main() {
    let mut smoke = false;
    let mut with_sympy = true;
    let mut with_growth = true;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--smoke" => smoke = true,
            "--no-sympy" => with_sympy = false,
            "--no-growth" => with_growth = false,
            "-h" | "--help" => usage(),
            _ => {
                eprintln!("unknown argument {a}");
                usage()
            }
        }
    }
    if smoke {
        with_sympy = false;
        with_growth = false;
    }
    let mut ctx = Ctx::new(smoke);
    let plan = if smoke { harness::Plan::SMOKE } else { harness::Plan::FULL };

    let py = match util::python(&mut ctx) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("bench: no Python with casadi: {e}");
            std::process::exit(1)
        }
    };

    // ---- C3P: generated Rust vs CasADi, same harness, same inputs ------------------------------
    let alpha_c3p: Vec<f64> = c3p_generated::ALPHA.iter().map(|a| a.to_degrees()).collect();
    let alpha_c3p: Vec<f64> = alpha_c3p.iter().map(|a| (a * 1e9).round() / 1e9).collect();
    let cas = match sides::casadi_build(&ctx, &py, &alpha_c3p) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("bench: building the CasADi model failed: {e}");
            std::process::exit(1)
        }
    };
    let load_before = harness::load_average();
    eprintln!("bench: checking agreement and timing (generated Rust vs CasADi C)…");
    let m = match driver::run(&cas.so, plan) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("bench: {e}");
            std::process::exit(1)
        }
    };
    if !m.agree {
        ctx.note(format!(
            "generated Rust and CasADi DISAGREE: max relative error {:.3e} > {:.0e}; timings are of different functions",
            m.max_rel_err,
            driver::AGREE_TOL
        ));
    }
    #[cfg(c3p_ops_consts)]
    let (mr_hr_ops, rhs_ops) = (Some(c3p_generated::MR_HR_OPS), Some(c3p_generated::RHS_OPS));
    #[cfg(not(c3p_ops_consts))]
    let (mr_hr_ops, rhs_ops) = sides::generated_ops(&ctx.root.join("generated/src"));
    if mr_hr_ops.is_none() || rhs_ops.is_none() {
        ctx.fail("generated crate exports no MR_HR_OPS/RHS_OPS and its header has no `// ops:` lines");
    }

    // ---- Jacobians (both modes) and the ME right-hand side through the C API ------------------
    eprintln!("bench: Jacobians, generated/runtime vs CasADi jacobian; ME right-hand side through the C API…");
    let jac =
        sides::casadi_jacobian_build(&ctx, &py, &alpha_c3p).and_then(|b| Ok((jacobian::run(&b.so, plan)?, b.info)));
    let (jac, jac_info) = match jac {
        Ok((m, info)) => (Some(m), info),
        Err(e) => {
            ctx.fail(format!("Jacobian bench: {e}"));
            (None, Value::Null)
        }
    };
    if let Some(j) = jac.as_ref().filter(|j| !j.agree) {
        ctx.note(format!("Jacobians DISAGREE with CasADi: max relative error {:.3e}", j.max_rel_err));
    }

    // ---- sympy, generator, real-time factors ---------------------------------------------------
    let sympy_cse_ops = if with_sympy { sides::sympy_ops(&mut ctx, &py, &alpha_c3p) } else { None };
    let modelgen = sides::modelgen_binary(&mut ctx);
    let generator_s = modelgen.as_ref().and_then(|bin| {
        let out = ctx.out.join("modelgen-c3p");
        match sides::run_modelgen(bin, &ctx.root, &ctx.root.join("robots/c3p.toml"), &out, if smoke { 1 } else { 3 }) {
            Ok(s) => Some(s),
            Err(e) => {
                ctx.fail(format!("generator_s: modelgen on robots/c3p.toml: {e}"));
                None
            }
        }
    });
    let native = native::fig9p_rtf(&mut ctx, SCENARIO_S, if smoke { 1 } else { 5 });
    let fmpy_rtf = sides::fmpy_rtf(&mut ctx, &py, "C3P.fmu", SCENARIO_S);
    let fmpy_rtf_slip = sides::fmpy_rtf(&mut ctx, &py, "C3Pslip.fmu", SLIP_SCENARIO_S);
    let fmpy_dd = sides::fmpy_dd(&mut ctx, &py, "C3P.fmu");
    let fmpy_dd_slip = sides::fmpy_dd(&mut ctx, &py, "C3Pslip.fmu");
    eprintln!("bench: the slip model (c3p-model.md §11): generated functions, fig9p with Rodas4 and DOPRI5…");
    let slip = slip::run(&mut ctx, plan, if smoke { 2.0 } else { SLIP_DOPRI_BUDGET_S }, smoke);

    // ---- growth with the number of casters ---------------------------------------------------
    let mut rows = vec![growth::Row {
        name: "c3p".into(),
        n_casters: c3p_generated::N_CASTERS,
        mr_hr_ops,
        rhs_ops,
        casadi_mr_hr_ops: cas.info["mr_hr_ops"].as_u64(),
        casadi_rhs_ops: cas.info["rhs_ops"].as_u64(),
        mr_hr_ns: Some(m.mr_hr_ns),
        rhs_ns: Some(m.rhs_ns),
        casadi_mr_hr_ns: Some(m.casadi_mr_hr_ns),
        casadi_rhs_ns: Some(m.casadi_rhs_ns),
        rhs_ratio: Some(m.rhs_ratio),
        rhs_ratio_iqr: Some(m.rhs_ratio_iqr),
        generator_s,
        max_rel_err: Some(m.max_rel_err),
    }];
    if with_growth {
        match &modelgen {
            Some(bin) => {
                for robot in ["bench/robots/c4p.toml", "bench/robots/c6p.toml"] {
                    let path = ctx.root.join(robot);
                    match growth::measure(&mut ctx, &py, bin, &path) {
                        Ok(r) => rows.push(r),
                        Err(e) => ctx.fail(format!("growth {robot}: {e}")),
                    }
                }
            }
            None => ctx.fail("N-caster growth: no modelgen binary"),
        }
    }

    // ---- report ------------------------------------------------------------------------------
    let summary = json!({
        "mr_hr_ops": mr_hr_ops,
        "rhs_ops": rhs_ops,
        "mr_hr_prepare_ops": c3p_generated::MR_HR_PREPARE_OPS,
        "rhs_prepare_ops": c3p_generated::RHS_PREPARE_OPS,
        "prepare_ops": c3p_generated::PREPARE_OPS,
        "mr_hr_ns": m.mr_hr_ns,
        "rhs_ns": m.rhs_ns,
        "casadi_mr_hr_ns": m.casadi_mr_hr_ns,
        "casadi_rhs_ns": m.casadi_rhs_ns,
        "rhs_prepare_each_ns": m.rhs_prepare_each_ns,
        "mr_hr_ns_min": m.mr_hr_ns_min,
        "rhs_ns_min": m.rhs_ns_min,
        "casadi_mr_hr_ns_min": m.casadi_mr_hr_ns_min,
        "casadi_rhs_ns_min": m.casadi_rhs_ns_min,
        "mr_hr_ratio": m.mr_hr_ratio,
        "mr_hr_ratio_iqr": m.mr_hr_ratio_iqr,
        "rhs_ratio": m.rhs_ratio,
        "rhs_ratio_iqr": m.rhs_ratio_iqr,
        "extensions": {
            "rhs_ops_off": c3p_generated::RHS_OPS,
            "rhs_ops_on": c3p_generated::REAL_RHS_OPS,
            "rhs_ideal_direct_ns": m.rhs_ideal_direct_ns,
            "rhs_ns_off": m.rhs_ns,
            "rhs_ns_on": m.rhs_real_ns,
            "rhs_switch_ratio": m.rhs_switch_ratio,
            "rhs_on_off_ratio": m.rhs_real_ratio,
        },
        "casadi_mr_hr_ops": cas.info["mr_hr_ops"],
        "casadi_rhs_ops": cas.info["rhs_ops"],
        "casadi_mr_hr_ops_no_cse": cas.info["mr_hr_ops_no_cse"],
        "casadi_rhs_ops_no_cse": cas.info["rhs_ops_no_cse"],
        "casadi_version": cas.info["casadi_version"],
        "sympy_cse_ops": sympy_cse_ops,
        "generator_s": generator_s,
        "native_rtf": native.as_ref().map(|n| n.rtf),
        "native_rtf_1ms": native.as_ref().map(|n| n.rtf_1ms),
        "native_rtf_dense_1ms": native.as_ref().map(|n| n.rtf_dense_1ms),
        "native_ms_1ms": native.as_ref().map(|n| n.ms_1ms),
        "native_ms_dense_1ms": native.as_ref().map(|n| n.ms_dense_1ms),
        "native_steps_1ms": native.as_ref().map(|n| n.steps_1ms),
        "native_steps_dense_1ms": native.as_ref().map(|n| n.steps_dense_1ms),
        "native_steps": native.as_ref().map(|n| n.steps),
        "native_evaluations": native.as_ref().map(|n| n.evaluations),
        "native_final_theta_s_deg": native.as_ref().map(|n| n.final_theta_s_deg.clone()),
        "fmpy_rtf": fmpy_rtf,
        "fmpy_rtf_slip": fmpy_rtf_slip,
        "fmpy_dd": fmpy_dd,
        "fmpy_dd_slip": fmpy_dd_slip,
        "slip": slip.as_ref().map(slip::SlipBench::to_json),
        "jacobian_ops": c3p_generated::RHS_JACOBIAN_OPS,
        "jacobian_mode1_ops": c3p_generated::LOOP_JACOBIAN_OPS,
        "jacobian_mode1_runtime_ns": jac.as_ref().map(|j| j.runtime_mode1_ns),
        "casadi_jacobian_ops": jac_info["jac0_ops"],
        "casadi_jacobian_mode1_ops": jac_info["jac1_ops"],
        "jacobian_ns": jac.as_ref().map(|j| j.jacobian_ns),
        "casadi_jacobian_ns": jac.as_ref().map(|j| j.casadi_jacobian_ns),
        "jacobian_mode1_ns": jac.as_ref().map(|j| j.jacobian_mode1_ns),
        "casadi_jacobian_mode1_ns": jac.as_ref().map(|j| j.casadi_jacobian_mode1_ns),
        "me_rhs_ns": jac.as_ref().map(|j| j.me_rhs_ns),
        "me_rhs_bare_rhs_ns": jac.as_ref().map(|j| j.bare_rhs_ns),
        "jacobian_agreement": jac.as_ref().map(|j| json!({ "max_rel_err": j.max_rel_err, "tolerance": jacobian::AGREE_TOL, "ok": j.agree })),
        "agreement": { "max_rel_err": m.max_rel_err, "tolerance": driver::AGREE_TOL, "ok": m.agree },
        "growth": rows.iter().map(growth::Row::to_json).collect::<Vec<Value>>(),
        "targets": {
            "mr_hr_ops_max": TARGET_MR_HR_OPS,
            "rhs_ns_max_ratio_to_casadi": TARGET_RHS_RATIO,
            "generator_s_max": TARGET_GENERATOR_S,
            "native_rtf_min": TARGET_NATIVE_RTF,
        },
        "timing": {
            "reps": plan.reps,
            "calls_per_rep": plan.calls,
            "warmup_reps": plan.warmup,
            "statistic": "*_ns: median over reps of mean ns per call; *_ns_min: minimum; *_ratio: median of the per-rep ratios generated/CasADi (same rep), *_ratio_iqr: their interquartile range",
            "pinned_cpu": m.pinned_cpu,
        },
        "load_average": { "before": load_before, "after": harness::load_average(), "cpus": std::thread::available_parallelism().map(|n| n.get()).ok() },
        "date_utc": util::utc_now(),
        "smoke": smoke,
        "notes": ctx.notes,
    });
    print_table(&summary, &rows);
    let path = ctx.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary).unwrap() + "\n").expect("write summary.json");
    println!("\nwrote {}", path.display());
    if !ctx.failures.is_empty() {
        eprintln!("\nc3p-bench: {} figure(s) could not be produced:", ctx.failures.len());
        for f in &ctx.failures {
            eprintln!("  {f}");
        }
        std::process::exit(1);
    }
}

fn fmt_opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_else(|| "—".into())
}

fn verdict(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "met",
        Some(false) => "MISSED",
        None => "n/a",
    }
}

fn print_table(s: &Value, rows: &[growth::Row]) {
    let u = |k: &str| s[k].as_u64();
    let f = |k: &str| s[k].as_f64();
    let ratio = f("rhs_ratio");
    let ns =
        |k: &str| format!("{:.1} (min {:.1})", f(k).unwrap_or(f64::NAN), f(&format!("{k}_min")).unwrap_or(f64::NAN));
    let rr =
        |k: &str| fmt_opt(f(k).map(|r| format!("{r:.3} ±{:.3}", f(&format!("{k}_iqr")).unwrap_or(f64::NAN) / 2.0)));
    println!("\nC3P benchmark{}", if s["smoke"] == true { " (smoke: few repetitions)" } else { "" });
    println!("{:<44} {:>14} {:>14}  verdict", "figure", "value", "target");
    let line = |name: &str, val: String, target: &str, ok: Option<bool>| {
        println!("{:<44} {:>14} {:>14}  {}", name, val, target, if target.is_empty() { "" } else { verdict(ok) });
    };
    line(
        "mr_hr_ops   generated M_r+h_r, per state",
        fmt_opt(u("mr_hr_ops")),
        "<= 280",
        u("mr_hr_ops").map(|v| v <= TARGET_MR_HR_OPS as u64),
    );
    line("  mr_hr_prepare_ops  hoisted into prepare", fmt_opt(u("mr_hr_prepare_ops")), "", None);
    line("rhs_ops     generated RHS, per state", fmt_opt(u("rhs_ops")), "", None);
    line("  rhs_prepare_ops    hoisted into prepare", fmt_opt(u("rhs_prepare_ops")), "", None);
    line("prepare_ops  Params::prepare, all functions", fmt_opt(u("prepare_ops")), "", None);
    line("casadi_mr_hr_ops  CasADi SX (cse=True)", fmt_opt(u("casadi_mr_hr_ops")), "", None);
    line("  CasADi SX without cse", fmt_opt(u("casadi_mr_hr_ops_no_cse")), "", None);
    line("casadi_rhs_ops    CasADi SX (cse=True)", fmt_opt(u("casadi_rhs_ops")), "", None);
    line("sympy_cse_ops     cse(basic) of M_r+h_r", fmt_opt(u("sympy_cse_ops")), "", None);
    line("mr_hr_ns          generated Rust [ns], median", ns("mr_hr_ns"), "", None);
    line("casadi_mr_hr_ns   CasADi C -O3 [ns], median", ns("casadi_mr_hr_ns"), "", None);
    line("  mr_hr_ratio (median of per-rep, ±IQR/2)", rr("mr_hr_ratio"), "", None);
    line("rhs_ns            generated Rust [ns], median", ns("rhs_ns"), "", None);
    line("casadi_rhs_ns     CasADi C -O3 [ns], median", ns("casadi_rhs_ns"), "", None);
    line("  rhs_ratio (median of per-rep, ±IQR/2)", rr("rhs_ratio"), "<= 0.3", ratio.map(|r| r <= TARGET_RHS_RATIO));
    let ext = &s["extensions"];
    let e = |k: &str| ext[k].as_f64();
    line(
        "§10 rhs_ops off / on (ideal / real model)",
        format!("{} / {}", fmt_opt(ext["rhs_ops_off"].as_u64()), fmt_opt(ext["rhs_ops_on"].as_u64())),
        "",
        None,
    );
    line(
        "  rhs_ideal_direct_ns  before §10, no switch",
        fmt_opt(e("rhs_ideal_direct_ns").map(|v| format!("{v:.1}"))),
        "",
        None,
    );
    line("  rhs_ns_on       every extension on [ns]", fmt_opt(e("rhs_ns_on").map(|v| format!("{v:.1}"))), "", None);
    let sw = e("rhs_switch_ratio");
    line("  rhs at defaults / before §10", fmt_opt(sw.map(|r| format!("{r:.3}"))), "<= 1.05", sw.map(|r| r <= 1.05));
    line("  rhs on / off", fmt_opt(e("rhs_on_off_ratio").map(|r| format!("{r:.2}"))), "", None);
    line(
        "  rhs_prepare_each_ns  prepare + rhs per call",
        format!("{:.1}", f("rhs_prepare_each_ns").unwrap_or(f64::NAN)),
        "",
        None,
    );
    let ratio_of = |a: &str, b: &str| match (f(a), f(b)) {
        (Some(x), Some(y)) if y > 0.0 => Some(x / y),
        _ => None,
    };
    let ns = |k: &str| format!("{:.1}", f(k).unwrap_or(f64::NAN));
    line("jacobian_ops      generated, mode 0 (full)", fmt_opt(u("jacobian_ops")), "", None);
    line("casadi_jacobian_ops  CasADi jacobian, mode 0", fmt_opt(u("casadi_jacobian_ops")), "", None);
    line("jacobian_ns       mode 0, generated [ns]", ns("jacobian_ns"), "", None);
    line("casadi_jacobian_ns  mode 0, CasADi [ns]", ns("casadi_jacobian_ns"), "", None);
    let jr = ratio_of("jacobian_ns", "casadi_jacobian_ns");
    line("  ratio", fmt_opt(jr.map(|r| format!("{r:.3}"))), "<= 0.5", jr.map(|r| r <= 0.5));
    line("jacobian_mode1_ops  generated, mode 1 (full)", fmt_opt(u("jacobian_mode1_ops")), "", None);
    line("casadi_jacobian_mode1_ops  CasADi, mode 1", fmt_opt(u("casadi_jacobian_mode1_ops")), "", None);
    line("jacobian_mode1_ns  mode 1, generated [ns]", ns("jacobian_mode1_ns"), "", None);
    line("casadi_jacobian_mode1_ns  mode 1 [ns]", ns("casadi_jacobian_mode1_ns"), "", None);
    let jr1 = ratio_of("jacobian_mode1_ns", "casadi_jacobian_mode1_ns");
    line("  ratio", fmt_opt(jr1.map(|r| format!("{r:.3}"))), "<= 0.5", jr1.map(|r| r <= 0.5));
    line("  runtime: values + full 15x24 Jacobian [ns]", ns("jacobian_mode1_runtime_ns"), "", None);
    line("me_rhs_ns         Set/GetDerivatives, C API [ns]", ns("me_rhs_ns"), "", None);
    let mr = ratio_of("me_rhs_ns", "me_rhs_bare_rhs_ns");
    line("  me_rhs_ns / bare rhs", fmt_opt(mr.map(|r| format!("{r:.2}"))), "<= 1.5", mr.map(|r| r <= 1.5));
    line(
        "generator_s       modelgen end to end [s]",
        fmt_opt(f("generator_s").map(|v| format!("{v:.3}"))),
        "< 1",
        f("generator_s").map(|v| v < TARGET_GENERATOR_S),
    );
    line(
        "native_rtf        fig9p 10 s, Rust runtime",
        fmt_opt(f("native_rtf").map(|v| format!("{v:.0}"))),
        ">= 10000",
        f("native_rtf").map(|v| v >= TARGET_NATIVE_RTF),
    );
    line("  same, native, 1 ms communication steps", fmt_opt(f("native_rtf_1ms").map(|v| format!("{v:.0}"))), "", None);
    line(
        "  same, native, 1 ms grid dense (landing -> dense) [ms]",
        fmt_opt(f("native_ms_1ms").zip(f("native_ms_dense_1ms")).map(|(l, d)| format!("{l:.2} -> {d:.2}"))),
        "",
        None,
    );
    line(
        "  steps, 1 ms grid (landing -> dense)",
        fmt_opt(f("native_steps_1ms").zip(f("native_steps_dense_1ms")).map(|(l, d)| format!("{l:.0} -> {d:.0}"))),
        "",
        None,
    );
    line("fmpy_rtf          fig9p 10 s, fmpy 1 ms", fmt_opt(f("fmpy_rtf").map(|v| format!("{v:.1}"))), "", None);
    line(
        "fmpy_rtf_slip     fig9p 8 s, C3Pslip.fmu, fmpy 1 ms",
        fmt_opt(f("fmpy_rtf_slip").map(|v| format!("{v:.1}"))),
        "",
        None,
    );
    let dd = |k: &str, f: &str| s[k][f].as_f64();
    line(
        "fmpy ME directional derivative, us per known: C3P / C3Pslip (first column after a state change)",
        format!(
            "{} / {} ({})",
            fmt_opt(dd("fmpy_dd", "per_column_us").map(|v| format!("{v:.1}"))),
            fmt_opt(dd("fmpy_dd_slip", "per_column_us").map(|v| format!("{v:.1}"))),
            fmt_opt(dd("fmpy_dd_slip", "first_column_us").map(|v| format!("{v:.1}")))
        ),
        "",
        None,
    );
    let sl = &s["slip"];
    let g = |k: &str| sl[k].as_f64();
    line(
        "slip rhs          ops / ns (unconstrained, 9 DOF)",
        format!("{} / {}", sl["rhs_ops"], fmt_opt(g("rhs_ns").map(|v| format!("{v:.0}")))),
        "",
        None,
    );
    line(
        "slip rhs_jacobian ops / ns",
        format!("{} / {}", sl["rhs_jacobian_ops"], fmt_opt(g("rhs_jacobian_ns").map(|v| format!("{v:.0}")))),
        "",
        None,
    );
    line(
        "slip fig9p 8 s, Rodas4: steps / evals / RTF",
        format!(
            "{} / {} / {}",
            sl["rodas"]["accepted"],
            sl["rodas"]["evaluations"],
            fmt_opt(g("rodas_rtf").map(|v| format!("{v:.0}")))
        ),
        ">= 100 RTF",
        g("rodas_rtf").map(|v| v >= 100.0),
    );
    line(
        "  DOPRI5, same model and tolerance: reached / wall",
        format!(
            "{} s of 8 / {} s, {} steps, {} evals",
            fmt_opt(g("dopri_reached_s").map(|v| format!("{v:.3}"))),
            fmt_opt(g("dopri_wall_s").map(|v| format!("{v:.1}"))),
            sl["dopri"]["accepted"],
            sl["dopri"]["evaluations"]
        ),
        "",
        None,
    );
    line(
        "  stiffest doStep: us per attempt / default / max limit",
        format!(
            "{} us x {} / {} s / {} s",
            fmt_opt(g("stiffest_step_us").map(|v| format!("{v:.1}"))),
            sl["stiffest_attempts"],
            fmt_opt(g("stiffest_default_do_step_s").map(|v| format!("{v:.2}"))),
            fmt_opt(g("stiffest_max_do_step_s").map(|v| format!("{v:.0}")))
        ),
        "",
        None,
    );
    let er = g("evaluations_per_s_ratio_dopri_over_rodas");
    line(
        "  evaluations per simulated s, DOPRI5 / Rodas4",
        fmt_opt(er.map(|v| format!("{v:.0}"))),
        ">= 100",
        er.map(|v| v >= 100.0),
    );
    line(
        "agreement         max rel err vs CasADi",
        format!("{:.1e}", s["agreement"]["max_rel_err"].as_f64().unwrap_or(f64::NAN)),
        "<= 1e-10",
        s["agreement"]["ok"].as_bool(),
    );

    println!("\nGrowth with the number of casters (ops after CSE; ns per evaluation)");
    println!(
        "{:<5} {:>2} {:>9} {:>9} {:>10} {:>10} {:>9} {:>9} {:>10} {:>10} {:>7} {:>8}",
        "robot",
        "N",
        "mrhr_ops",
        "rhs_ops",
        "cas_mrhr",
        "cas_rhs",
        "mrhr_ns",
        "rhs_ns",
        "cas_mrhr",
        "cas_rhs",
        "rhs/cas",
        "gen_s"
    );
    let ns = |v: Option<f64>| v.map(|x| format!("{x:.1}")).unwrap_or_else(|| "—".into());
    for r in rows {
        let rr = r.rhs_ratio.map(|x| format!("{x:.3}")).unwrap_or_else(|| "—".into());
        println!(
            "{:<5} {:>2} {:>9} {:>9} {:>10} {:>10} {:>9} {:>9} {:>10} {:>10} {:>7} {:>8}",
            r.name,
            r.n_casters,
            fmt_opt(r.mr_hr_ops),
            fmt_opt(r.rhs_ops),
            fmt_opt(r.casadi_mr_hr_ops),
            fmt_opt(r.casadi_rhs_ops),
            ns(r.mr_hr_ns),
            ns(r.rhs_ns),
            ns(r.casadi_mr_hr_ns),
            ns(r.casadi_rhs_ns),
            rr,
            r.generator_s.map(|x| format!("{x:.3}")).unwrap_or_else(|| "—".into())
        );
    }
    let la = &s["load_average"];
    println!(
        "\nload average (1/5/15 min) before timing {}, after the run {}; {} cpus; timing pinned to cpu {}",
        la["before"], la["after"], la["cpus"], s["timing"]["pinned_cpu"]
    );
    if let Some(notes) = s["notes"].as_array() {
        if !notes.is_empty() {
            println!("\nnotes:");
            for n in notes {
                println!("  - {}", n.as_str().unwrap_or(""));
            }
        }
    }
}
