//! The two models the same commands build into FMUs: the no-slip C3P (`C3P.fmu`, `C3P3.fmu`;
//! package c3p-fmu) and the slip model of c3p-model.md §11 (`C3Pslip.fmu`, `C3Pslip3.fmu`;
//! package c3p-fmu-slip, the same source with the feature `slip`). One library holds one model
//! (its C symbols are the FMU's); the two have library names of their own, so they and their
//! dependencies share one target directory.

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

    /// The cargo package of its library.
    pub fn package(self) -> &'static str {
        match self {
            Model::NoSlip => "c3p-fmu",
            Model::Slip => "c3p-fmu-slip",
        }
    }

    /// The library's crate name (`libc3p_fmu.so`, `c3p_fmu.dll`).
    pub fn lib_name(self) -> &'static str {
        match self {
            Model::NoSlip => "c3p_fmu",
            Model::Slip => "c3p_fmu_slip",
        }
    }

    /// The example of the same package that writes the descriptions (`description::write_all`).
    pub fn descriptions_example(self) -> &'static str {
        match self {
            Model::NoSlip => "descriptions",
            Model::Slip => "slip_descriptions",
        }
    }
}
