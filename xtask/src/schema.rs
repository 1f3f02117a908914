//! Reads the written modelDescription.xml back with `fmi-schema` (rust-fmi's typed FMI 2.0
//! schema, the same one its importer parses with): a typed parse that must succeed, and must
//! find what the variable table says, or `cargo xtask fmu` fails.

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription};
use fmi_schema::variable_counts::VariableCounts;
use std::str::FromStr;

/// Parses `xml` and checks it against the table (`n_vars` variables, GUID `guid`); returns a
/// one-line summary of what was found.
pub fn read_back(xml: &str, n_vars: usize, guid: &str) -> Result<String, String> {
    let md = Fmi2ModelDescription::from_str(xml)
        .map_err(|e| format!("fmi-schema cannot parse modelDescription.xml: {e}"))?;
    let cs = md.co_simulation.as_ref().ok_or("fmi-schema: modelDescription.xml has no <CoSimulation>")?;
    if md.fmi_version != "2.0" {
        return Err(format!("fmi-schema: fmiVersion {:?}, expected \"2.0\"", md.fmi_version));
    }
    if md.guid != guid {
        return Err(format!("fmi-schema: guid {} differs from the binary's {guid}", md.guid));
    }
    if md.num_variables() != n_vars {
        return Err(format!("fmi-schema: {} variables, the table has {n_vars}", md.num_variables()));
    }
    let c = md.model_variables.model_counts();
    let n_out_vars = md.get_model_variables().filter(|v| v.causality == Causality::Output).count();
    let n_out_structure = md.model_structure.outputs.unknowns.len();
    if n_out_vars != n_out_structure {
        return Err(format!(
            "fmi-schema: {n_out_vars} output variables but {n_out_structure} <Outputs> in <ModelStructure>"
        ));
    }
    Ok(format!(
        "fmi-schema {}: {}modelIdentifier {}, {} continuous states, {} variables ({} parameters, {} inputs, {} outputs, {} locals; {} Real, {} Integer, {} Boolean, {} String), {} outputs and {} initial unknowns in ModelStructure",
        md.model_name,
        if md.model_exchange.is_some() { "CoSimulation + ModelExchange, " } else { "CoSimulation, " },
        cs.model_identifier,
        md.num_states(),
        md.num_variables(),
        c.num_parameters,
        c.num_inputs,
        c.num_outputs,
        c.num_local,
        c.num_real_vars,
        c.num_integer_vars,
        c.num_bool_vars,
        c.num_string_vars,
        n_out_structure,
        md.model_structure.initial_unknowns.unknowns.len(),
    ))
}

/// The FMI 3.0 description of `C3P3.fmu`, parsed with fmi-schema's typed FMI 3.0 schema: the
/// version, the token, `n_vars` variables, both interfaces, and one `<ContinuousStateDerivative>`
/// per state variable.
pub fn read_back3(xml: &str, n_vars: usize, token: &str) -> Result<String, String> {
    use fmi_schema::fmi3::{ArrayableVariableTrait, Fmi3ModelDescription};
    use fmi_schema::traits::FmiModelDescription;
    let md = Fmi3ModelDescription::deserialize(xml)
        .map_err(|e| format!("fmi-schema cannot parse the FMI 3.0 modelDescription.xml: {e}"))?;
    if md.fmi_version != "3.0" {
        return Err(format!("fmi-schema: fmiVersion {:?}, expected \"3.0\"", md.fmi_version));
    }
    if md.instantiation_token != token {
        return Err(format!(
            "fmi-schema: instantiationToken {} differs from the binary's {token}",
            md.instantiation_token
        ));
    }
    if md.model_exchange.is_none() || md.co_simulation.is_none() {
        return Err("fmi-schema: C3P3.fmu must declare <ModelExchange> and <CoSimulation>".into());
    }
    let n = md.model_variables.len();
    if n != n_vars {
        return Err(format!("fmi-schema: {n} variables, the FMI 3.0 table has {n_vars}"));
    }
    let ms = &md.model_structure;
    let arrays = md.model_variables.float64().iter().filter(|v| !v.dimensions().is_empty()).count();
    Ok(format!(
        "fmi-schema {} (FMI 3.0): CoSimulation + ModelExchange, {n} variables ({} Float64 of which {arrays} arrays, {} Int32), {} outputs, {} continuous-state derivatives and {} initial unknowns in ModelStructure",
        md.model_name,
        md.model_variables.float64().len(),
        md.model_variables.int32().len(),
        ms.outputs().count(),
        ms.continuous_state_derivatives().count(),
        ms.initial_unknowns().count(),
    ))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_fmi3_description_reads_back() {
        let xml = c3p_fmu::description::fmi3::model_description_xml();
        let n = c3p_fmu::variables::fmi3::build().vars.len();
        let token = c3p_fmu::description::fmi3::instantiation_token();
        let s = super::read_back3(&xml, n, token).unwrap();
        assert!(s.contains("11 continuous-state derivatives"), "{s}");
        assert!(super::read_back3(&xml, n, "{other}").is_err());
    }

    #[test]
    fn the_written_description_reads_back() {
        let xml = c3p_fmu::model_description_xml();
        let n = c3p_fmu::variables::table().len();
        let s = super::read_back(&xml, n, c3p_fmu::guid()).unwrap();
        assert!(s.contains(&format!("{n} variables")), "{s}");
        assert!(super::read_back(
            &xml.replace("fmiVersion=\"2.0\"", "fmiVersion=\"2.0\" bogus=\"1\""),
            n,
            c3p_fmu::guid()
        )
        .is_err());
    }
}
