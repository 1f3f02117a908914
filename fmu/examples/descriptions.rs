//! `cargo run -p c3p-fmu --example descriptions -- DIR`: writes what `cargo xtask fmu` packages
//! beside the binary of C3P.fmu and C3P3.fmu, from this build's variable table
//! ([`c3p_fmu::description::write_all`]; the slip model's FMUs: c3p-fmu-slip's
//! `slip_descriptions`). The N-caster stage of `cargo xtask test` runs it inside a variant of the
//! workspace (`xtask/src/casters.rs`), whose xtask binary was built against the C3P's table.

fn main() -> std::process::ExitCode {
    let Some(dir) = std::env::args().nth(1).map(std::path::PathBuf::from) else {
        eprintln!("usage: descriptions DIR");
        return std::process::ExitCode::from(2);
    };
    match c3p_fmu::description::write_all(&dir) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("descriptions: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
