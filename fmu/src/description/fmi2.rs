//! The FMI 2.0 `modelDescription.xml`, from the variable table, and the GUID
//! (a hash of the table and of the generated equations).

use super::xml::MODEL_HASH;
use crate::description::structure;
use crate::description::xml::{
    description_attributes, esc, log_categories_and_experiment_xml, num, units_xml, MODEL_IDENTIFIER,
};
use crate::variables::{index_in, states, table, Causality, Field, Type, Variable};
use c3p_generated::N_CASTERS;
use sha2::{Digest, Sha256};
use std::fmt::Write;
use std::sync::OnceLock;

fn start_attr(v: &Variable) -> String {
    match (v.start, v.ty) {
        (None, _) => String::new(),
        (Some(s), Type::Integer) => format!(" start=\"{}\"", s as i64),
        (Some(s), Type::Real) => format!(" start=\"{}\"", num(s)),
    }
}

fn variable_xml(vars: &[Variable], v: &Variable, out: &mut String) {
    let idx = v.vr + 1;
    let _ = writeln!(out, "    <!-- index {idx} -->");
    let initial = match v.causality {
        Causality::Parameter => " initial=\"exact\"",
        Causality::Output => " initial=\"calculated\"",
        _ => "",
    };
    let _ = writeln!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"{}>",
        esc(&v.name),
        v.vr,
        esc(&v.description),
        v.causality.as_str(),
        v.variability.as_str(),
        initial
    );
    let mut attrs = String::new();
    if let Some(u) = v.unit {
        let _ = write!(attrs, " unit=\"{}\"", esc(u));
    }
    if let Some(d) = v.display_unit {
        let _ = write!(attrs, " displayUnit=\"{}\"", esc(d));
    }
    let fmt_bound = |b: f64| if v.ty == Type::Integer { format!("{}", b as i64) } else { num(b) };
    if let Some(m) = v.min {
        let _ = write!(attrs, " min=\"{}\"", fmt_bound(m));
    }
    if let Some(m) = v.max {
        let _ = write!(attrs, " max=\"{}\"", fmt_bound(m));
    }
    if let Some(x) = v.derivative_of {
        let _ = write!(attrs, " derivative=\"{}\"", index_in(vars, x));
    }
    attrs.push_str(&start_attr(v));
    let tag = match v.ty {
        Type::Real => "Real",
        Type::Integer => "Integer",
    };
    let _ = writeln!(out, "      <{tag}{attrs}/>");
    let _ = writeln!(out, "    </ScalarVariable>");
}

/// One `<Unknown>` of ModelStructure with its dependencies and their kinds, by index in `vars`.
fn unknown_xml(vars: &[Variable], o: &mut String, index: u32, deps: &[(Field, structure::Kind)]) {
    let mut deps: Vec<(usize, structure::Kind)> = deps.iter().map(|(f, k)| (index_in(vars, *f), *k)).collect();
    deps.sort_unstable();
    let ix: Vec<String> = deps.iter().map(|d| d.0.to_string()).collect();
    let kinds: Vec<&str> = deps.iter().map(|d| d.1.as_str()).collect();
    let _ = writeln!(
        o,
        "      <Unknown index=\"{index}\" dependencies=\"{}\" dependenciesKind=\"{}\"/>",
        ix.join(" "),
        kinds.join(" ")
    );
}

/// `<ModelVariables>` and `<ModelStructure>`: the part of the XML that defines the model.
fn variables_and_structure_xml() -> String {
    variables_and_structure_xml_of(table())
}

fn variables_and_structure_xml_of(vars: &[Variable]) -> String {
    let mut o = String::new();
    o.push_str("  <ModelVariables>\n");
    for v in vars {
        variable_xml(vars, v, &mut o);
    }
    o.push_str("  </ModelVariables>\n");
    o.push_str("  <ModelStructure>\n    <Outputs>\n");
    let unknown = |o: &mut String, v: &Variable| {
        unknown_xml(vars, o, v.vr + 1, &structure::runtime(v.field).expect("an output or derivative"))
    };
    let outputs: Vec<&Variable> = vars.iter().filter(|v| v.causality == Causality::Output).collect();
    for v in &outputs {
        unknown(&mut o, v);
    }
    o.push_str("    </Outputs>\n    <Derivatives>\n");
    for (_, d) in states() {
        unknown(&mut o, &vars[index_in(vars, d) - 1]);
    }
    o.push_str("    </Derivatives>\n    <InitialUnknowns>\n");
    // Outputs, and the states and derivatives that are not outputs (all calculated), by index.
    let state_fields: Vec<Field> = states().iter().flat_map(|&(x, d)| [x, d]).collect();
    for v in vars.iter().filter(|v| v.causality == Causality::Output || state_fields.contains(&v.field)) {
        unknown_xml(vars, &mut o, v.vr + 1, &structure::initial(v.field));
    }
    o.push_str("    </InitialUnknowns>\n  </ModelStructure>\n");
    o
}

/// Length of the GUID text, `{8-4-4-4-12}`.
const GUID_LEN: usize = 38;

/// The GUID: SHA-256 of the variable table and model structure (as written into the XML),
/// the unit definitions, and the generated equations' `MODEL_HASH`, formatted as a UUID.
///
/// Computed once per load of the library into a fixed-size static buffer (no heap memory is
/// kept: everything allocated for the computation, including a private copy of the table, is
/// freed before this returns, so nothing outlives a dlclose; issue 12 item 1).
pub fn guid() -> &'static str {
    static GUID: OnceLock<[u8; GUID_LEN]> = OnceLock::new();
    let bytes = GUID.get_or_init(|| {
        let g = compute_guid();
        let mut b = [0u8; GUID_LEN];
        b.copy_from_slice(g.as_bytes());
        b
    });
    std::str::from_utf8(bytes).unwrap_or("{invalid-guid}")
}

fn compute_guid() -> String {
    let vars = crate::variables::build();
    let mut src = String::new();
    src.push_str(MODEL_IDENTIFIER);
    src.push('\n');
    src.push_str(&units_xml());
    src.push_str(&variables_and_structure_xml_of(&vars));
    let _ = write!(src, "MODEL_HASH={MODEL_HASH}\nN_CASTERS={N_CASTERS}\n");
    let h = format!("{:x}", Sha256::digest(src.as_bytes()));
    let g = format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32]);
    debug_assert_eq!(g.len(), GUID_LEN);
    g
}

/// The complete `modelDescription.xml`.
pub fn model_description_xml() -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        o,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_IDENTIFIER}\" guid=\"{}\" {} \
numberOfEventIndicators=\"0\">",
        guid(),
        description_attributes()
    );
    let _ = writeln!(
        o,
        "  <ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
completedIntegratorStepNotNeeded=\"true\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
providesDirectionalDerivative=\"true\"/>"
    );
    let _ = writeln!(
        o,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" \
canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
providesDirectionalDerivative=\"true\"/>"
    );
    o.push_str(&units_xml());
    o.push_str(&log_categories_and_experiment_xml());
    o.push_str(&variables_and_structure_xml());
    o.push_str("</fmiModelDescription>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::xml::{in_schema_order, root_children};

    /// The children of `fmiModelDescription` in `fmi2ModelDescription.xsd` (FMI 2.0.x). The XSD
    /// wraps ModelExchange and CoSimulation in a `sequence maxOccurs="2"`, which formally also
    /// admits CoSimulation first; FMI Library reads them in this order only and skips the rest.
    const FMI2_SEQUENCE: [&str; 9] = [
        "ModelExchange",
        "CoSimulation",
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "VendorAnnotations",
        "ModelVariables",
        "ModelStructure",
    ];

    #[test]
    fn the_elements_follow_the_fmi2_schema_sequence() {
        let xml = model_description_xml();
        let children = root_children(&xml);
        assert_eq!(
            children,
            [
                "ModelExchange",
                "CoSimulation",
                "UnitDefinitions",
                "LogCategories",
                "DefaultExperiment",
                "ModelVariables",
                "ModelStructure"
            ]
        );
        assert!(in_schema_order(&children, &FMI2_SEQUENCE), "{children:?}");
        assert!(!in_schema_order(&["CoSimulation", "ModelExchange"], &FMI2_SEQUENCE), "the check can fail");
    }

    #[test]
    fn guid_is_stable_and_in_xml() {
        let g = guid();
        assert_eq!(g.len(), 38);
        assert!(model_description_xml().contains(g));
    }

    #[test]
    fn xml_lists_every_variable_and_output() {
        let xml = model_description_xml();
        for v in table() {
            assert!(xml.contains(&format!("name=\"{}\"", v.name)), "{}", v.name);
        }
        let n_out = table().iter().filter(|v| v.causality == Causality::Output).count();
        // Outputs, Derivatives (one per state), InitialUnknowns (outputs, and e_int and
        // der(e_int), the states and derivatives that are not outputs)
        let ns = crate::model::NS;
        assert_eq!(xml.matches("<Unknown ").count(), n_out + ns + n_out + 6);
        assert!(xml.contains(&format!("<ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\"")));
        assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
        assert!(xml.contains("variableNamingConvention=\"structured\""));
    }
}
