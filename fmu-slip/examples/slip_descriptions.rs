//! `cargo run -p c3p-fmu-slip --example slip_descriptions -- DIR`: what `cargo xtask fmu` packages
//! beside the binary of C3Pslip.fmu and C3Pslip3.fmu, from this build's variable table (the
//! files of c3p-fmu's `descriptions` example).

fn main() -> std::process::ExitCode {
    let Some(dir) = std::env::args().nth(1).map(std::path::PathBuf::from) else {
        eprintln!("usage: slip_descriptions DIR");
        return std::process::ExitCode::from(2);
    };
    match c3p_fmu_slip::description::write_all(&dir) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slip_descriptions: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
