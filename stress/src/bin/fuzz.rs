//! Long fuzz runs of the C API:
//! `cargo run --release -p c3p-stress --bin fuzz -- --calls 1000000 --seed 7 [--lib path/to/C3P.so] [--fmi3]`
//! Prints progress and a summary (calls per function, statuses, findings); exit status 1 if
//! there are findings. `--fmi3`: the FMI 3.0 table driven against the FMI 2.0 one
//! ([`c3p_stress::fuzz::fmi3::differential`]), `--calls` random operations in rounds of 10 000.

use c3p_loader::fmi2::Api;
use c3p_loader::fmi3::Api3;
use c3p_stress::fuzz::fuzz;
use std::time::Instant;

fn main() {
    let mut calls: u64 = 1_000_000;
    let mut seed: u64 = 1;
    let mut lib: Option<String> = None;
    let mut fmi3 = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--calls" => calls = val().replace('_', "").parse().expect("--calls N"),
            "--seed" => seed = val().parse().expect("--seed S"),
            "--lib" => lib = Some(val()),
            "--fmi3" => fmi3 = true,
            "-h" | "--help" => {
                println!("fuzz [--calls N] [--seed S] [--lib path/to/C3P.so] [--fmi3]");
                return;
            }
            other => panic!("unknown argument {other}"),
        }
    }
    let api = match &lib {
        Some(p) => Api::load(p).unwrap_or_else(|e| panic!("{e}")),
        None => Api::linked(),
    };
    let t0 = Instant::now();
    if fmi3 {
        return differential3(api, lib.as_deref(), seed, calls, t0);
    }
    println!("fuzzing {calls} calls, seed {seed}, functions from {}", api.origin);
    let report = fuzz(api, seed, calls, |r| {
        println!(
            "  {:>10} calls  {:>7.1} s  steps OK {} / Discard {}  findings {}",
            r.calls,
            t0.elapsed().as_secs_f64(),
            r.steps_ok,
            r.steps_discard,
            r.findings.len()
        );
    });
    print!("{}", report.summary());
    println!("  wall time {:.1} s", t0.elapsed().as_secs_f64());
    if !report.findings.is_empty() {
        std::process::exit(1);
    }
}

/// The FMI 3.0 differential fuzzer in rounds of 10 000 operations (a fresh pair of instances
/// and a seed of its own per round), with a progress line per round.
fn differential3(api: Api, lib: Option<&str>, seed: u64, ops: u64, t0: Instant) {
    const ROUND: u64 = 10_000;
    let api3 = match lib {
        Some(p) => Api3::load(p).unwrap_or_else(|e| panic!("{e}")),
        None => Api3::linked(),
    };
    println!("fuzzing {ops} FMI 3.0 operations against FMI 2.0, seed {seed}, functions from {}", api.origin);
    let (mut done, mut calls, mut findings) = (0, 0, Vec::new());
    for round in 0..ops.div_ceil(ROUND) {
        let n = ROUND.min(ops - done);
        let r = c3p_stress::fuzz::fmi3::differential(api, api3, seed.wrapping_add(round), n);
        done += n;
        calls += r.calls;
        findings.extend(
            r.findings.values().map(|f| format!("{} (seed {}, call {}): {}", f.kind, r.seed, f.first_call, f.detail)),
        );
        println!(
            "  {done:>10} operations  {calls:>10} calls  {:>7.1} s  findings {}",
            t0.elapsed().as_secs_f64(),
            findings.len()
        );
    }
    for f in &findings {
        println!("  finding: {f}");
    }
    println!(
        "  {done} operations, {calls} calls, {} findings, wall time {:.1} s",
        findings.len(),
        t0.elapsed().as_secs_f64()
    );
    if !findings.is_empty() {
        std::process::exit(1);
    }
}
