//! Writers of `modelDescription.xml` and `documentation/index.html`, both from the variable
//! table, and the GUID (a hash of the table and of the generated equations).

use crate::description::structure;
use crate::fmi::func::Version;
use crate::variables::{index_in, states, table, Causality, Field, Type, Variable, LOG_CATEGORIES, UNITS};
use c3p_generated::{DESCRIPTION_HASH, MODEL_HASH, N_CASTERS};
use sha2::{Digest, Sha256};
use std::fmt::Write;
use std::sync::OnceLock;

pub const MODEL_IDENTIFIER: &str = "C3P";
pub(crate) const VERSION: &str = env!("CARGO_PKG_VERSION");

pub(crate) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// Shortest round-trip decimal of an f64 (valid xs:double).
pub(crate) fn num(v: f64) -> String {
    format!("{v:?}")
}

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

pub(crate) fn units_xml() -> String {
    let mut o = String::from("  <UnitDefinitions>\n");
    for u in UNITS {
        let mut base = String::new();
        for (name, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(base, " {name}=\"{e}\"");
            }
        }
        let _ = writeln!(o, "    <Unit name=\"{}\">", esc(u.name));
        let _ = writeln!(o, "      <BaseUnit{base}/>");
        for (d, f) in u.display {
            let _ = writeln!(o, "      <DisplayUnit name=\"{}\" factor=\"{}\"/>", esc(d), num(*f));
        }
        o.push_str("    </Unit>\n");
    }
    o.push_str("  </UnitDefinitions>\n");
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

/// `<LogCategories>` and `<DefaultExperiment>`, the same in both FMI versions.
pub(crate) fn log_categories_and_experiment_xml() -> String {
    let mut o = String::from("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(o, "    <Category name=\"{}\" description=\"{}\"/>", esc(n), esc(d));
    }
    o.push_str("  </LogCategories>\n");
    o.push_str("  <DefaultExperiment startTime=\"0.0\" stopTime=\"10.0\" stepSize=\"0.01\"/>\n");
    o
}

/// The model's one-line description and the generating tool (attributes of both versions'
/// root element).
pub(crate) fn description_attributes() -> String {
    format!(
        "description=\"C3P holonomic platform with {N_CASTERS} actively driven off-centred caster wheels \
(El-Shenawy, Wagner, Badreddin, ICINCO 2007): constrained Lagrangian dynamics, mode 0 torque input, mode 1 \
PI velocity loop with damped inverse dynamics\" \
version=\"{VERSION}\" generationTool=\"c3p-fmu {VERSION} (modelgen equations {MODEL_HASH})\" \
variableNamingConvention=\"structured\""
    )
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

// The prose of `documentation/index.html`: HTML fragments in `src/doc/`, part of this crate.
// `{{name}}` is replaced by the start value of the variable `name` in the table (so the text
// cannot disagree with the defaults), `{{N}}` by the number of casters and `{{alpha_deg}}` by
// the hip angles.
const MODEL_HTML: &str = include_str!("doc/model.html");
const CONVENTIONS_HTML: &str = include_str!("doc/conventions.html");
const ERRATA_HTML: &str = include_str!("doc/errata.html");
const FMI_HTML: &str = include_str!("doc/fmi.html");

const CSS: &str = "\
body{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;line-height:1.45;max-width:72em;margin:1em auto;padding:0 1em;color:#222}
h1{font-size:1.6em;margin-bottom:.2em}
h2{border-bottom:2px solid #4a6fa5;padding-bottom:.15em;margin-top:1.8em;color:#223a5e}
h3{margin-bottom:.3em;color:#223a5e}
code,pre{font-family:'DejaVu Sans Mono',Menlo,Consolas,monospace;font-size:.92em}
code{background:#f2f4f7;padding:0 .2em;border-radius:3px}
pre{background:#f6f8fa;border:1px solid #dde3ea;padding:.6em .8em;overflow-x:auto;line-height:1.35}
table{border-collapse:collapse;margin:.5em 0;font-size:.92em}
td,th{border:1px solid #ccd3db;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#e8eef5}
tr:nth-child(even) td{background:#fafbfc}
table.errata td:first-child,table.errata td:last-child{white-space:nowrap}
table.errata td:nth-child(2){width:26%}
nav{background:#f6f8fa;border:1px solid #dde3ea;padding:.4em 1em;display:inline-block}
nav ol{margin:.2em 0;padding-left:1.4em}
.meta{color:#555;font-size:.9em}
";

/// `{{...}}` placeholders of the fragments, filled from the variable table.
fn fill(fragment: &str) -> String {
    let mut o = String::with_capacity(fragment.len());
    let mut rest = fragment;
    while let Some(i) = rest.find("{{") {
        o.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        let Some(j) = after.find("}}") else {
            o.push_str(&rest[i..]);
            return o;
        };
        let key = &after[..j];
        let value = match key {
            "N" => N_CASTERS.to_string(),
            "alpha_deg" => c3p_generated::ALPHA
                .iter()
                .map(|a| format!("{}°", (a.to_degrees() * 1e6).round() / 1e6))
                .collect::<Vec<_>>()
                .join(", "),
            name => match table().iter().find(|v| v.name == name).and_then(|v| v.start) {
                Some(s) => format!("{s}"),
                None => panic!("documentation placeholder {{{{{name}}}}} names no variable with a start value"),
            },
        };
        o.push_str(&value);
        rest = &after[j + 2..];
    }
    o.push_str(rest);
    o
}

/// `documentation/index.html`: the model, the conventions, the variable table, the errata of
/// \[P\] and the FMI behaviour, one self-contained file (inline CSS, no scripts).
pub fn documentation_html() -> String {
    documentation_html_for(Version::Fmi2)
}

/// The documentation page of `C3P.fmu` (FMI 2.0) or `C3P3.fmu` (FMI 3.0): the same text, the
/// title and identification of that FMU, and in both the table of FMI 2.0 and FMI 3.0 names.
pub fn documentation_html_for(version: Version) -> String {
    let (title, id) = match version {
        Version::Fmi2 => {
            ("C3P.fmu &mdash; FMI 2.0 Co-Simulation and Model Exchange", format!("guid <code>{}</code>", guid()))
        }
        Version::Fmi3 => (
            "C3P3.fmu &mdash; FMI 3.0 Co-Simulation and Model Exchange",
            format!("instantiationToken <code>{}</code>", crate::description::fmi3::instantiation_token()),
        ),
    };
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>C3P FMU</title>\n");
    let _ = writeln!(o, "<style>\n{CSS}</style>");
    let _ = writeln!(o, "</head>\n<body>\n<h1>{title}</h1>");
    let _ = writeln!(
        o,
        "<p>Holonomic platform with {N_CASTERS} actively driven off-centred caster wheels, after El-Shenawy, \
Wagner, Badreddin, <i>Kinematics and dynamics analysis for a holonomic wheeled mobile robot</i>, ICINCO 2007 \
(<b>[P]</b>). Mode 0: wheel torques in; mode 1: the PI velocity loop with damped inverse dynamics inside the FMU.</p>\n\
<p class=\"meta\">modelIdentifier <code>{MODEL_IDENTIFIER}</code>, version {VERSION}, {id}, \
generated equations <code>{}</code>, robot description <code>{}</code>.</p>",
        esc(MODEL_HASH),
        esc(DESCRIPTION_HASH)
    );
    o.push_str(
        "<nav><b>Contents</b><ol>\
<li><a href=\"#model\">The model</a></li>\
<li><a href=\"#conventions\">Conventions</a></li>\
<li><a href=\"#variables\">Variables</a> (<a href=\"#fmi3-names\">FMI 2.0 and FMI 3.0 names</a>)</li>\
<li><a href=\"#errata\">Errata and gaps of [P]</a></li>\
<li><a href=\"#fmi\">FMI behaviour</a></li>\
<li><a href=\"#log\">Log categories</a></li>\
</ol></nav>\n",
    );
    o.push_str(&fill(MODEL_HTML));
    o.push_str(&fill(CONVENTIONS_HTML));
    o.push_str("<h2 id=\"variables\">3. Variables</h2>\n");
    o.push_str("<p>Generated from the same table as <code>modelDescription.xml</code>. vr = value reference.</p>\n");
    o.push_str("<table>\n<tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for v in table() {
        let start = match (v.start, v.ty) {
            (None, _) => String::new(),
            (Some(s), Type::Integer) => format!("{}", s as i64),
            (Some(s), Type::Real) => num(s),
        };
        let _ = writeln!(
            o,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&v.name),
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            v.ty,
            esc(v.unit.unwrap_or("")),
            start,
            esc(&v.description)
        );
    }
    o.push_str("</table>\n");
    o.push_str(&fmi3_names_html());
    o.push_str(&fill(ERRATA_HTML));
    o.push_str(&fill(FMI_HTML));
    o.push_str("<h2 id=\"log\">6. Log categories</h2>\n<ul>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(o, "<li><code>{}</code>: {}</li>", esc(n), esc(d));
    }
    o.push_str("</ul>\n</body>\n</html>\n");
    o
}

/// The table FMI 2.0 name ↔ FMI 3.0 name (`C3P.fmu` ↔ `C3P3.fmu`), from the FMI 3.0 view of the
/// table ([`crate::variables::fmi3`]).
fn fmi3_names_html() -> String {
    let t = crate::variables::fmi3::build();
    let mut o = String::from(
        "<h3 id=\"fmi3-names\">FMI 2.0 and FMI 3.0 names</h3>\n<p><code>C3P3.fmu</code> (FMI 3.0) has the same \
variables as <code>C3P.fmu</code>, with other names: an FMI 3.0 array has one unit, so the per-caster groups are \
<code>Float64</code> arrays of dimension N and the platform quantities, which mix m and rad, are scalars named by \
component. Value reference 0 of C3P3.fmu is <code>time</code>; <code>v_body[3]</code> is <code>phi_dot</code>.</p>\n\
<table>\n<tr><th>FMI 3.0 name</th><th>vr (FMI 3.0)</th><th>type</th><th>dimension</th><th>FMI 2.0 name(s)</th></tr>\n",
    );
    for v in &t.vars {
        let e = v.first(&t);
        let dim = v.dimension.map(|n| n.to_string()).unwrap_or_default();
        let fmi2: Vec<String> =
            v.fmi2_names.iter().filter(|n| !n.is_empty()).map(|n| format!("<code>{}</code>", esc(n))).collect();
        let _ = writeln!(
            o,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{dim}</td><td>{}</td></tr>",
            esc(&v.name),
            v.vr,
            e.ty.name(Version::Fmi3),
            if fmi2.is_empty() { "(none)".to_string() } else { fmi2.join(", ") }
        );
    }
    o.push_str("</table>\n");
    o
}

/// The element names directly under `<fmiModelDescription>`, in document order (a scanner for
/// the XML written here: tags, quoted attribute values, no CDATA).
#[cfg(test)]
pub(crate) fn root_children(xml: &str) -> Vec<&str> {
    let mut names = Vec::new();
    let mut depth = 0usize;
    let mut rest = xml;
    while let Some(at) = rest.find('<') {
        rest = &rest[at + 1..];
        if rest.starts_with('?') || rest.starts_with('!') {
            continue;
        }
        if rest.starts_with('/') {
            depth -= 1;
            continue;
        }
        let name_len = rest.find(|c: char| c.is_whitespace() || c == '/' || c == '>').unwrap_or(rest.len());
        let mut quoted = false;
        let end = rest.find(|c: char| {
            quoted ^= c == '"';
            c == '>' && !quoted
        });
        let end = end.expect("every tag is closed");
        if depth == 1 {
            names.push(&rest[..name_len]);
        }
        if !rest[..end].ends_with('/') {
            depth += 1;
        }
        rest = &rest[end..];
    }
    names
}

/// Whether `children` appear in `sequence`'s order, each at most once and none missing from it.
#[cfg(test)]
pub(crate) fn in_schema_order(children: &[&str], sequence: &[&str]) -> bool {
    let mut next = 0;
    children.iter().all(|c| match sequence[next..].iter().position(|s| s == c) {
        Some(k) => {
            next += k + 1;
            true
        }
        None => false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(documentation_html().contains(g));
    }

    #[test]
    fn documentation_has_the_sections_and_is_self_contained() {
        let html = documentation_html();
        for id in ["model", "conventions", "variables", "errata", "fmi", "log"] {
            assert!(html.contains(&format!("<h2 id=\"{id}\">")), "{id}");
            assert!(html.contains(&format!("href=\"#{id}\"")), "{id}");
        }
        for must in [
            "M_r(q) p̈ + h_r(q, ṗ) = J_inxᵀ τ",
            "(eq. 2)",
            "(eq. 3)",
            "(eq. 5)",
            "(eq. 7)",
            "λ² I",
            "θs = 0",
            "θ̇x &gt; 0",
            "v_body",
            "E12",
        ] {
            assert!(html.contains(must), "{must}");
        }
        for v in table() {
            assert!(
                html.contains(&format!("<tr><td><code>{}</code></td><td>{}</td>", esc(&v.name), v.vr)),
                "{}",
                v.name
            );
        }
        // placeholders all filled, from the table
        assert!(!html.contains("{{") && !html.contains("}}"));
        assert!(html.contains("h = 0.343 m") && html.contains("m_w = 0.5 kg") && html.contains("30°, 150°, 270°"));
        // self-contained: no scripts, no external resources
        for bad in ["<script", "src=", "http://", "https://", "<link", "@import"] {
            assert!(!html.contains(bad), "{bad}");
        }
        // tags balanced (the fragments are hand-written)
        for tag in
            ["h2", "h3", "p", "ul", "ol", "li", "table", "tr", "td", "th", "pre", "code", "b", "nav", "sub", "sup", "a"]
        {
            let open = html.matches(&format!("<{tag}>")).count() + html.matches(&format!("<{tag} ")).count();
            let close = html.matches(&format!("</{tag}>")).count();
            assert_eq!(open, close, "<{tag}>");
        }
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
        let ns = c3p_model::NS;
        assert_eq!(xml.matches("<Unknown ").count(), n_out + ns + n_out + 6);
        assert!(xml.contains("<ModelExchange modelIdentifier=\"C3P\""));
        assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
        assert!(xml.contains("variableNamingConvention=\"structured\""));
    }
}
