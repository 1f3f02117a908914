//! The `modelDescription.xml` of `C3P3.fmu` (FMI 3.0) and its `instantiationToken`, written from
//! the FMI 3.0 view of the one variable table ([`crate::variables::fmi3`]) and the same structure
//! ([`crate::description::structure`]) as FMI 2.0. Units, log categories and the documentation are those of
//! [`crate::description::fmi2`].

use super::xml::MODEL_HASH;
use crate::description::structure::{self, Kind};
use crate::description::xml::{
    description_attributes, esc, log_categories_and_experiment_xml, num, units_xml, MODEL_IDENTIFIER,
};
use crate::variables::fmi3::{self as variables3, Table3, Var3};
use crate::variables::{states, Causality, Field, Type};
use c3p_generated::N_CASTERS;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::OnceLock;

fn value_list(t: &Table3, v: &Var3, f: impl Fn(&crate::variables::Variable) -> Option<f64>) -> Option<String> {
    let ty = v.first(t).ty;
    let vals: Option<Vec<String>> = v
        .elements(t)
        .iter()
        .map(|e| {
            f(e).map(|x| match ty {
                Type::Integer => format!("{}", x as i64),
                Type::Real => num(x),
            })
        })
        .collect();
    vals.map(|v| v.join(" "))
}

fn variable_xml(t: &Table3, v: &Var3, out: &mut String) {
    let e = v.first(t);
    let tag = e.ty.name(crate::fmi::func::Version::Fmi3);
    let initial = match e.causality {
        Causality::Parameter => " initial=\"exact\"",
        Causality::Output => " initial=\"calculated\"",
        _ => "",
    };
    let _ = write!(
        out,
        "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"{initial}",
        esc(&v.name),
        v.vr,
        esc(&e.description),
        e.causality.as_str(),
        e.variability.as_str(),
    );
    if let Some(u) = e.unit {
        let _ = write!(out, " declaredType=\"{}\"", quantity(u));
    }
    let bound = |b: f64| if e.ty == Type::Integer { format!("{}", b as i64) } else { num(b) };
    if let Some(m) = e.min {
        let _ = write!(out, " min=\"{}\"", bound(m));
    }
    if let Some(m) = e.max {
        let _ = write!(out, " max=\"{}\"", bound(m));
    }
    if let Some(s) = value_list(t, v, |r| r.start) {
        let _ = write!(out, " start=\"{s}\"");
    }
    if let Some(x) = e.derivative_of {
        let of = t.var_of(x).expect("the state is in the table");
        let _ = write!(out, " derivative=\"{}\"", of.vr);
    }
    match v.dimension {
        Some(n) => {
            let _ = writeln!(out, ">\n      <Dimension start=\"{n}\"/>\n    </{tag}>");
        }
        None => out.push_str("/>\n"),
    }
}

/// The dependencies of a whole variable: the union over its elements, by value reference, each
/// with the least specific kind of any element's dependency on any of its elements.
fn unknown_xml(t: &Table3, o: &mut String, tag: &str, v: &Var3, deps_of: impl Fn(Field) -> Vec<(Field, Kind)>) {
    let mut deps: BTreeMap<u32, Kind> = BTreeMap::new();
    for e in v.elements(t) {
        for (f, k) in deps_of(e.field) {
            let vr = t.var_of(f).expect("a dependency in the table").vr;
            // Constant < Fixed < Dependent
            let slot = deps.entry(vr).or_insert(k);
            *slot = (*slot).max(k);
        }
    }
    let vrs: Vec<String> = deps.keys().map(|vr| vr.to_string()).collect();
    let kinds: Vec<&str> = deps.values().map(|k| k.as_str()).collect();
    let _ = writeln!(
        o,
        "    <{tag} valueReference=\"{}\" dependencies=\"{}\" dependenciesKind=\"{}\"/>",
        v.vr,
        vrs.join(" "),
        kinds.join(" ")
    );
}

/// The variables holding `fields`, each once, in the order of first appearance.
fn vars_of(t: &Table3, fields: impl IntoIterator<Item = Field>) -> Vec<&Var3> {
    let mut out: Vec<&Var3> = Vec::new();
    for f in fields {
        let v = t.var_of(f).expect("in the table");
        if !out.iter().any(|w| w.vr == v.vr) {
            out.push(v);
        }
    }
    out
}

/// The type (and quantity) name of a unit: FMI 3.0 variables carry their unit through a
/// `<Float64Type>` of `<TypeDefinitions>` (`declaredType`), as fmi-schema, the typed parser of
/// the rust-fmi importer, reads it.
fn quantity(unit: &str) -> String {
    match unit {
        "1" => "Dimensionless",
        "m" => "Length",
        "rad" => "Angle",
        "s" => "Time",
        "kg" => "Mass",
        "kg.m2" => "MomentOfInertia",
        "m/s" => "Velocity",
        "rad/s" => "AngularVelocity",
        "m/s2" => "Acceleration",
        "rad/s2" => "AngularAcceleration",
        "N.m" => "Torque",
        "J" => "Energy",
        "W" => "Power",
        "1/m2" => "InverseArea",
        "1/s" => "Rate",
        "1/s2" => "RateSquared",
        "1/(kg.m2)" => "InverseMomentOfInertia",
        // a unit added with a parameter of the robot description: named after itself
        other => return format!("Unit_{}", other.replace('.', "_").replace('/', "_per_").replace(['(', ')'], "")),
    }
    .to_string()
}

/// `<TypeDefinitions>`: one `<Float64Type>` per unit the variables use, angles displayed in
/// degrees.
fn type_definitions_xml(t: &Table3) -> String {
    let mut units: Vec<&str> = Vec::new();
    for v in &t.vars {
        if let Some(u) = v.first(t).unit {
            if !units.contains(&u) {
                units.push(u);
            }
        }
    }
    let mut o = String::from("  <TypeDefinitions>\n");
    for u in units {
        let q = quantity(u);
        let display = crate::variables::UNITS
            .iter()
            .find(|d| d.name == u)
            .and_then(|d| d.display.first())
            .map(|(name, _)| format!(" displayUnit=\"{}\"", esc(name)))
            .unwrap_or_default();
        let _ = writeln!(o, "    <Float64Type name=\"{q}\" quantity=\"{q}\" unit=\"{}\"{display}/>", esc(u));
    }
    o.push_str("  </TypeDefinitions>\n");
    o
}

/// `<ModelVariables>` and `<ModelStructure>`.
fn variables_and_structure_xml(t: &Table3) -> String {
    let mut o = String::from("  <ModelVariables>\n");
    for v in &t.vars {
        variable_xml(t, v, &mut o);
    }
    o.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let runtime = |f: Field| structure::runtime(f).expect("an output or derivative");
    let outputs = t.vars.iter().filter(|v| v.first(t).causality == Causality::Output);
    for v in outputs.clone() {
        unknown_xml(t, &mut o, "Output", v, runtime);
    }
    // in state order: the flattened derivatives are the state vector's derivative
    for v in vars_of(t, states().into_iter().map(|(_, d)| d)) {
        unknown_xml(t, &mut o, "ContinuousStateDerivative", v, runtime);
    }
    let state_fields: Vec<Field> = states().iter().flat_map(|&(x, d)| [x, d]).collect();
    let initial = t.vars.iter().filter(|v| {
        v.first(t).causality == Causality::Output || v.elements(t).iter().any(|e| state_fields.contains(&e.field))
    });
    for v in initial {
        unknown_xml(t, &mut o, "InitialUnknown", v, structure::initial);
    }
    o.push_str("  </ModelStructure>\n");
    o
}

/// Length of the token text, `{8-4-4-4-12}`.
const TOKEN_LEN: usize = 38;

/// The `instantiationToken`: SHA-256 of the FMI 3.0 variables and structure, the units and the
/// generated equations' `MODEL_HASH`, as a UUID. Computed once per load into a fixed-size static
/// buffer, from a private table that is freed before this returns (as [`crate::guid`]).
pub fn instantiation_token() -> &'static str {
    static TOKEN: OnceLock<[u8; TOKEN_LEN]> = OnceLock::new();
    let bytes = TOKEN.get_or_init(|| {
        let t = variables3::build();
        let mut src = format!("{MODEL_IDENTIFIER} FMI 3.0\n");
        src.push_str(&units_xml());
        src.push_str(&type_definitions_xml(&t));
        src.push_str(&variables_and_structure_xml(&t));
        let _ = write!(src, "MODEL_HASH={MODEL_HASH}\nN_CASTERS={N_CASTERS}\n");
        let h = format!("{:x}", Sha256::digest(src.as_bytes()));
        let g = format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32]);
        let mut b = [0u8; TOKEN_LEN];
        b.copy_from_slice(g.as_bytes());
        b
    });
    std::str::from_utf8(bytes).unwrap_or("{invalid-token}")
}

/// The complete `modelDescription.xml` of `C3P3.fmu`.
pub fn model_description_xml() -> String {
    let t = variables3::build();
    let caps = "canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"true\" \
providesAdjointDerivatives=\"true\" providesPerElementDependencies=\"false\" needsExecutionTool=\"false\" \
canBeInstantiatedOnlyOncePerProcess=\"false\"";
    let mut o = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        o,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{MODEL_IDENTIFIER}\" instantiationToken=\"{}\" {}>",
        instantiation_token(),
        description_attributes()
    );
    let _ = writeln!(
        o,
        "  <ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\" {caps} needsCompletedIntegratorStep=\"false\"/>"
    );
    let _ = writeln!(
        o,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" {caps} canHandleVariableCommunicationStepSize=\"true\" \
hasEventMode=\"false\" maxOutputDerivativeOrder=\"0\" canReturnEarlyAfterIntermediateUpdate=\"false\" \
providesIntermediateUpdate=\"false\"/>"
    );
    o.push_str(&units_xml());
    o.push_str(&type_definitions_xml(&t));
    o.push_str(&log_categories_and_experiment_xml());
    o.push_str(&variables_and_structure_xml(&t));
    o.push_str("</fmiModelDescription>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::xml::{in_schema_order, root_children};

    /// The children of `fmiModelDescription` in `fmi3ModelDescription.xsd` (FMI 3.0): one
    /// sequence; FMI 3.0 has no `VendorAnnotations`, its `Annotations` come last.
    const FMI3_SEQUENCE: [&str; 10] = [
        "ModelExchange",
        "CoSimulation",
        "ScheduledExecution",
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "ModelVariables",
        "ModelStructure",
        "Annotations",
    ];

    #[test]
    fn the_elements_follow_the_fmi3_schema_sequence() {
        let xml = model_description_xml();
        let children = root_children(&xml);
        assert_eq!(
            children,
            [
                "ModelExchange",
                "CoSimulation",
                "UnitDefinitions",
                "TypeDefinitions",
                "LogCategories",
                "DefaultExperiment",
                "ModelVariables",
                "ModelStructure"
            ]
        );
        assert!(in_schema_order(&children, &FMI3_SEQUENCE), "{children:?}");
    }

    #[test]
    fn the_description_declares_arrays_states_and_the_token() {
        let x = model_description_xml();
        let token = instantiation_token();
        assert_eq!(token.len(), 38);
        assert!(x.contains(&format!("instantiationToken=\"{token}\"")));
        assert_eq!(token, instantiation_token(), "stable");
        assert!(x.contains("<Float64 name=\"time\" valueReference=\"0\""));
        assert!(x.contains("<Dimension start=\"3\"/>"));
        assert!(x.contains("<Int32 name=\"mode\""));
        // one ContinuousStateDerivative per state variable: X, Y, phi, theta_s, theta_x,
        // X_dot, Y_dot, phi_dot, e_int_X, e_int_Y, e_int_phi; the slip model's also theta_s_dot
        // and theta_x_dot
        let n_states = if cfg!(feature = "slip") { 13 } else { 11 };
        assert_eq!(x.matches("<ContinuousStateDerivative ").count(), n_states);
        let t = variables3::build();
        let vr = |n: &str| t.by_name(n).unwrap().vr;
        let der = format!("derivative=\"{}\"", vr("theta_s"));
        let line = x.lines().find(|l| l.contains("name=\"theta_s_dot\"")).unwrap();
        assert!(line.contains(&der), "{line}");
        assert_ne!(token, crate::guid(), "the two versions' descriptions differ");
    }
}
