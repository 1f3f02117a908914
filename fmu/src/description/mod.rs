//! The description writers, all from the one variable table (`crate::variables`): the FMI 2.0
//! `modelDescription.xml` ([`fmi2`]), the FMI 3.0 one ([`fmi3`]), the ModelStructure of both
//! ([`structure`]), and `documentation/index.html`.

pub mod documentation;
pub mod fmi2;
pub mod fmi3;
pub mod structure;
pub mod xml;
