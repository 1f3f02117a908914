//! `cargo run -p c3p-fmu --example descriptions -- DIR`: writes what `cargo xtask fmu` packages
//! beside the binary, from this build's variable table: `modelDescription.xml` and
//! `index.html` (FMI 2.0), `modelDescription3.xml` and `index3.html` (FMI 3.0), and `identity.txt`
//! (`guid`, `instantiationToken` and the numbers of variables, one `key=value` a line, what xtask
//! checks the binary and the XML against). `cargo xtask fmu` runs the one of each model's build
//! (the slip model's: built with `--features slip`). The N-caster
//! stage of `cargo xtask test` runs it inside a variant of the workspace (`xtask/src/casters.rs`),
//! whose xtask binary was built against the C3P's table.

use c3p_fmu::fmi::func::Version;

fn main() -> std::process::ExitCode {
    let Some(dir) = std::env::args().nth(1).map(std::path::PathBuf::from) else {
        eprintln!("usage: descriptions DIR");
        return std::process::ExitCode::from(2);
    };
    let identity = format!(
        "guid={}\ninstantiationToken={}\nvariables={}\nvariables3={}\n",
        c3p_fmu::guid(),
        c3p_fmu::description::fmi3::instantiation_token(),
        c3p_fmu::variables::table().len(),
        c3p_fmu::variables::fmi3::build().vars.len()
    );
    let files = [
        ("modelDescription.xml", c3p_fmu::model_description_xml()),
        ("index.html", c3p_fmu::documentation_html()),
        ("modelDescription3.xml", c3p_fmu::description::fmi3::model_description_xml()),
        ("index3.html", c3p_fmu::documentation_html_for(Version::Fmi3)),
        ("identity.txt", identity),
    ];
    for (name, text) in files {
        let path = dir.join(name);
        if let Err(e) = std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&path, text)) {
            eprintln!("descriptions: cannot write {}: {e}", path.display());
            return std::process::ExitCode::FAILURE;
        }
    }
    std::process::ExitCode::SUCCESS
}
