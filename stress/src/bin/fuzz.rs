//! Long fuzz runs of the C API:
//! `cargo run --release -p c3p-stress --bin fuzz -- --calls 1000000 --seed 7 [--lib path/to/C3P.so]`
//! Prints progress and a summary (calls per function, statuses, findings); exit status 1 if
//! there are findings.

use c3p_loader::fmi2::Api;
use c3p_stress::fuzz::fuzz;
use std::time::Instant;

fn main() {
    let mut calls: u64 = 1_000_000;
    let mut seed: u64 = 1;
    let mut lib: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--calls" => calls = val().replace('_', "").parse().expect("--calls N"),
            "--seed" => seed = val().parse().expect("--seed S"),
            "--lib" => lib = Some(val()),
            "-h" | "--help" => {
                println!("fuzz [--calls N] [--seed S] [--lib path/to/C3P.so]");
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
