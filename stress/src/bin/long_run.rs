//! The long run: `cargo run --release -p c3p-stress --bin long_run -- [--duration 1000]
//! [--h 0.001] [--window 10] [--omega 0.02] [--motion both|fig9p|torque]`.
//! Prints the energy balance, constraint residuals and time per step at the start and the end.

use c3p_loader::fmi2::Api;
use c3p_stress::scenarios::{long_run, LongMotion};

fn main() {
    let (mut duration, mut h, mut window, mut omega) = (1000.0, 1e-3, 10.0, 0.02);
    let mut motion = "both".to_string();
    let mut lib: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--duration" => duration = val().parse().expect("--duration s"),
            "--h" => h = val().parse().expect("--h s"),
            "--window" => window = val().parse().expect("--window s"),
            "--omega" => omega = val().parse().expect("--omega rad/s"),
            "--motion" => motion = val(),
            "--lib" => lib = Some(val()),
            other => panic!("unknown argument {other}"),
        }
    }
    let api = match &lib {
        Some(p) => Api::load(p).unwrap_or_else(|e| panic!("{e}")),
        None => Api::linked(),
    };
    let mut failed = false;
    let runs: Vec<(&str, LongMotion)> = [
        ("mode 1, fig9p then rotating v_ref", LongMotion::Fig9pRotating { omega }),
        ("mode 0, sinusoidal wheel torques", LongMotion::TorqueSine { amplitude: 0.05 }),
    ]
    .into_iter()
    .filter(|(n, _)| {
        motion == "both"
            || (motion == "fig9p" && n.starts_with("mode 1"))
            || (motion == "torque" && n.starts_with("mode 0"))
    })
    .collect();
    for (title, m) in runs {
        match long_run(api, m, duration, h, window) {
            Ok(r) => println!("{}", r.summary(title)),
            Err(e) => {
                println!("{title}: FAILED: {e}");
                failed = true;
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
}
