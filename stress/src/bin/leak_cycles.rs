//! Instantiate / step / FMU-state / free cycles for a leak checker:
//! `valgrind --leak-check=full --error-exitcode=1 target/release/leak_cycles --cycles 10000`
//! (`--lib path/to/C3P.so` drives a built shared library instead of the linked rlib;
//! `--keep-last-state` leaves one FMU state unfreed; the library releases it when it goes).

use c3p_loader::fmi2::Api;
use c3p_stress::scenarios::leak_cycles;

fn main() {
    let mut cycles: u64 = 10_000;
    let mut lib: Option<String> = None;
    let mut keep_last_state = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--cycles" => cycles = val().replace('_', "").parse().expect("--cycles N"),
            "--lib" => lib = Some(val()),
            // leave one FMU state unfreed in the last cycle (released when the library goes)
            "--keep-last-state" => keep_last_state = true,
            other => panic!("unknown argument {other} (use --cycles N [--lib path])"),
        }
    }
    let api = match &lib {
        Some(p) => Api::load(p).unwrap_or_else(|e| panic!("{e}")),
        None => Api::linked(),
    };
    match leak_cycles(api, cycles, keep_last_state) {
        Ok(r) => println!(
            "leak_cycles: {} cycles, {} steps, {} FMU states created and freed, {} refused calls ({})",
            r.cycles, r.steps, r.states, r.refusals, api.origin
        ),
        Err(e) => {
            eprintln!("leak_cycles: {e}");
            std::process::exit(2);
        }
    }
}
