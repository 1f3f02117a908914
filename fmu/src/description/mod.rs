//! The description writers, all from the one variable table (`crate::variables`): the FMI 2.0
//! `modelDescription.xml` ([`fmi2`]), the FMI 3.0 one ([`fmi3`]), the ModelStructure of both
//! ([`structure`]), and `documentation/index.html`; [`write_all`] writes what `cargo xtask fmu`
//! packages beside the binary.

pub mod documentation;
pub mod fmi2;
pub mod fmi3;
pub mod structure;
pub mod xml;

use crate::fmi::func::Version;
use std::path::Path;

/// Writes into `dir` what the FMUs of this build hold beside the binary: `modelDescription.xml`
/// and `index.html` (FMI 2.0), `modelDescription3.xml` and `index3.html` (FMI 3.0), and
/// `identity.txt` (`guid`, `instantiationToken` and the numbers of variables, one `key=value` a
/// line: what xtask checks the binary and the XML against).
pub fn write_all(dir: &Path) -> Result<(), String> {
    let identity = format!(
        "guid={}\ninstantiationToken={}\nvariables={}\nvariables3={}\n",
        fmi2::guid(),
        fmi3::instantiation_token(),
        crate::variables::table().len(),
        crate::variables::fmi3::build().vars.len()
    );
    let files = [
        ("modelDescription.xml", fmi2::model_description_xml()),
        ("index.html", documentation::documentation_html()),
        ("modelDescription3.xml", fmi3::model_description_xml()),
        ("index3.html", documentation::documentation_html_for(Version::Fmi3)),
        ("identity.txt", identity),
    ];
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(())
}
