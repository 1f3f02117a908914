//! The two models the same commands build into FMUs: the no-slip C3P (`C3P.fmu`, `C3P3.fmu`)
//! and the slip model of c3p-model.md §11 (`C3Pslip.fmu`, `C3Pslip3.fmu`; the `slip` feature of
//! c3p-fmu). One library holds one model (the C symbols are the FMU's), so the slip library is
//! built in target directories of its own: a cdylib's file name has no hash, and the two in one
//! directory would overwrite each other.

use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    NoSlip,
    Slip,
}

impl Model {
    pub const ALL: [Model; 2] = [Model::NoSlip, Model::Slip];

    /// The `modelIdentifier`, the name of the binary in the FMUs.
    pub fn identifier(self) -> &'static str {
        match self {
            Model::NoSlip => "C3P",
            Model::Slip => "C3Pslip",
        }
    }

    /// The FMU files: FMI 2.0, FMI 3.0.
    pub fn fmu_names(self) -> [String; 2] {
        let id = self.identifier();
        [format!("{id}.fmu"), format!("{id}3.fmu")]
    }

    /// The cargo arguments that select the model.
    pub fn cargo_features(self) -> &'static [&'static str] {
        match self {
            Model::NoSlip => &[],
            Model::Slip => &["--features", "slip"],
        }
    }

    /// The target directory for a build whose no-slip one is `no_slip` (`None`: cargo's default,
    /// `<root>/target`).
    pub fn target_dir(self, root: &Path, no_slip: Option<&Path>) -> Option<PathBuf> {
        match (self, no_slip) {
            (Model::NoSlip, d) => d.map(Path::to_path_buf),
            (Model::Slip, None) => Some(root.join("target/slip")),
            (Model::Slip, Some(d)) => {
                Some(d.with_file_name(format!("{}-slip", d.file_name().unwrap_or_default().to_string_lossy())))
            }
        }
    }
}
