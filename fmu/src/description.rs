//! Writers of `modelDescription.xml` and `documentation/index.html`, both from the variable
//! table, and the GUID (a hash of the table and of the generated equations).

use crate::hash::{hex, sha256};
use crate::variables::{table, Causality, Type, Variable, LOG_CATEGORIES, UNITS};
use c3p_generated::{DESCRIPTION_HASH, MODEL_HASH, N_CASTERS};
use std::fmt::Write;
use std::sync::OnceLock;

pub const MODEL_IDENTIFIER: &str = "C3P";
const VERSION: &str = env!("CARGO_PKG_VERSION");

fn esc(s: &str) -> String {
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
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn start_attr(v: &Variable) -> String {
    match (v.start, v.ty) {
        (None, _) => String::new(),
        (Some(s), Type::Integer) => format!(" start=\"{}\"", s as i64),
        (Some(s), Type::Real) => format!(" start=\"{}\"", num(s)),
    }
}

fn variable_xml(v: &Variable, out: &mut String) {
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
    attrs.push_str(&start_attr(v));
    let tag = match v.ty {
        Type::Real => "Real",
        Type::Integer => "Integer",
    };
    let _ = writeln!(out, "      <{tag}{attrs}/>");
    let _ = writeln!(out, "    </ScalarVariable>");
}

fn indices(fields: &[crate::variables::Field]) -> String {
    let mut ix: Vec<usize> = fields.iter().map(|f| crate::variables::index_of(*f)).collect();
    ix.sort_unstable();
    ix.dedup();
    ix.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
}

/// `<ModelVariables>` and `<ModelStructure>`: the part of the XML that defines the model.
fn variables_and_structure_xml() -> String {
    let mut o = String::new();
    o.push_str("  <ModelVariables>\n");
    for v in table() {
        variable_xml(v, &mut o);
    }
    o.push_str("  </ModelVariables>\n");
    o.push_str("  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<&Variable> = table().iter().filter(|v| v.causality == Causality::Output).collect();
    for v in &outputs {
        let _ = writeln!(o, "      <Unknown index=\"{}\" dependencies=\"{}\"/>", v.vr + 1, indices(&v.output_deps));
    }
    o.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for v in &outputs {
        let _ = writeln!(o, "      <Unknown index=\"{}\" dependencies=\"{}\"/>", v.vr + 1, indices(&v.initial_deps));
    }
    o.push_str("    </InitialUnknowns>\n  </ModelStructure>\n");
    o
}

fn units_xml() -> String {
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

/// The GUID: SHA-256 of the variable table and model structure (as written into the XML),
/// the unit definitions, and the generated equations' `MODEL_HASH`, formatted as a UUID.
pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| {
        let mut src = String::new();
        src.push_str(MODEL_IDENTIFIER);
        src.push('\n');
        src.push_str(&units_xml());
        src.push_str(&variables_and_structure_xml());
        let _ = write!(src, "MODEL_HASH={MODEL_HASH}\nN_CASTERS={N_CASTERS}\n");
        let h = hex(&sha256(src.as_bytes()));
        format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
    })
}

/// The complete `modelDescription.xml`.
pub fn model_description_xml() -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        o,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_IDENTIFIER}\" guid=\"{}\" \
description=\"C3P holonomic platform with {N_CASTERS} actively driven off-centred caster wheels \
(El-Shenawy, Wagner, Badreddin, ICINCO 2007): constrained Lagrangian dynamics, mode 0 torque input, mode 1 \
PI velocity loop with damped inverse dynamics\" \
version=\"{VERSION}\" generationTool=\"c3p-fmu {VERSION} (modelgen equations {MODEL_HASH})\" \
variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        guid()
    );
    let _ = writeln!(
        o,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" \
canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
providesDirectionalDerivative=\"false\"/>"
    );
    o.push_str(&units_xml());
    o.push_str("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(o, "    <Category name=\"{}\" description=\"{}\"/>", esc(n), esc(d));
    }
    o.push_str("  </LogCategories>\n");
    o.push_str("  <DefaultExperiment startTime=\"0.0\" stopTime=\"10.0\" stepSize=\"0.01\"/>\n");
    o.push_str(&variables_and_structure_xml());
    o.push_str("</fmiModelDescription>\n");
    o
}

const EQUATIONS_HTML: &str = r#"
<h2>Model</h2>
<p>Generalized coordinates <code>q = (X, Y, &phi;, &theta;s<sub>1..N</sub>, &theta;x<sub>1..N</sub>)</code>,
independent speeds <code>ṗ = (Ẋ, Ẏ, &phi;̇)</code> in the world frame. Hip i at
<code>H<sub>i</sub> = h (cos &alpha;<sub>i</sub>, sin &alpha;<sub>i</sub>)</code> in the platform frame,
leg heading <code>&beta;<sub>i</sub> = &phi; + &theta;s<sub>i</sub></code>, rolling direction
<code>w<sub>i</sub> = (&minus;sin &beta;<sub>i</sub>, cos &beta;<sub>i</sub>)</code>, axle
<code>a<sub>i</sub> = (cos &beta;<sub>i</sub>, sin &beta;<sub>i</sub>)</code>; the wheel trails its hip by d.</p>
<h3>Kinematics (eqs. 2, 3)</h3>
<pre>
J_inx,i = (1/r) [ -sin &beta;i,  cos &beta;i,  h cos(&alpha;i - &theta;si) ]
J_ins,i = -(1/d)[  cos &beta;i,  sin &beta;i, -h sin(&alpha;i - &theta;si) + d ]
&theta;̇x = J_inx ṗ,   &theta;̇s = J_ins ṗ
</pre>
<h3>Dynamics (constrained Lagrangian, projected on ṗ)</h3>
<pre>
J_inx<sup>T</sup> &tau; = M_r(q) p̈ + h_r(q, ṗ)       p̈ = M_r<sup>-1</sup> (J_inx<sup>T</sup> &tau; - h_r)
M_r = diag(M_p, M_p, I_p) + &Sigma;i [ k_w n_w,i n_w,i<sup>T</sup> + k_a n_a,i n_a,i<sup>T</sup> ]
k_w = m_w + m_l + I_wx/r&sup2;,  k_a = m_l (1-e_l)&sup2; + (I_l + I_wz)/d&sup2;,  k_c = m_l (1-e_l)/d
</pre>
<p>The equations are derived symbolically by <code>modelgen</code> from <code>robots/c3p.toml</code>
and emitted as straight-line Rust (crate <code>c3p-generated</code>).</p>
<h3>Outputs</h3>
<pre>
[&theta;̈x; &theta;̈s] = A p̈ - g_cs(q, ṗ),   A = [J_inx; J_ins]           (eq. 7)
det_J_inx = det J_inx,   kinetic_energy = T = &frac12; ṗ<sup>T</sup> M_r ṗ,   power = &tau; &middot; &theta;̇x
v_body = R(&phi;)<sup>T</sup> v
</pre>
<h3>Mode 0: torque input</h3>
<p>The inputs <code>tau</code> act on the wheels, held over each communication step.</p>
<h3>Mode 1: velocity loop of [P] Fig. 4</h3>
<pre>
v_ref_eff(t) = v_ref + a_ref (t - t_set)          (t_set: when v_ref was last set)
ṗ_meas     = A<sup>+</sup> [&theta;̇x; &theta;̇s]                   (sensed forward kinematics, eq. 5)
e          = v_ref_eff - ṗ_meas,   d/dt e_int = e
p̈_d        = a_ref + K_p e + K_i e_int
&tau;          = (J_inx M_r<sup>-1</sup> J_inx<sup>T</sup> + &lambda;&sup2; I)<sup>-1</sup> J_inx (p̈_d + M_r<sup>-1</sup> h_r)   (damped inverse dynamics)
</pre>
<h3>Solver</h3>
<p>Adaptive Dormand&ndash;Prince 5(4) with tolerances <code>rel_tol</code>, <code>abs_tol</code>,
largest step <code>max_step</code>, landing exactly on every communication point. If the tolerance
cannot be met (step size underflow, <code>max_internal_steps</code> exceeded) fmi2DoStep returns
fmi2Discard; the state is that at <code>fmi2LastSuccessfulTime</code>.</p>
"#;

/// `documentation/index.html`: the variable table and the model equations.
pub fn documentation_html() -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>C3P FMU</title>\n");
    o.push_str(
        "<style>body{font-family:sans-serif;max-width:70em;margin:auto}table{border-collapse:collapse}\
td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}pre{background:#f6f6f6;padding:6px}</style>\n",
    );
    o.push_str("</head>\n<body>\n<h1>C3P &mdash; FMI 2.0 Co-Simulation FMU</h1>\n");
    let _ = writeln!(
        o,
        "<p>Holonomic platform with {N_CASTERS} actively driven off-centred caster wheels. \
modelIdentifier <code>{MODEL_IDENTIFIER}</code>, version {VERSION}, guid <code>{}</code>, \
generated equations <code>{}</code>, robot description <code>{}</code>.</p>",
        guid(),
        esc(MODEL_HASH),
        esc(DESCRIPTION_HASH)
    );
    o.push_str(EQUATIONS_HTML);
    o.push_str("<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n");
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
    o.push_str("</table>\n<h2>Log categories</h2>\n<ul>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(o, "<li><code>{}</code>: {}</li>", esc(n), esc(d));
    }
    o.push_str("</ul>\n</body>\n</html>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_stable_and_in_xml() {
        let g = guid();
        assert_eq!(g.len(), 38);
        assert!(model_description_xml().contains(g));
        assert!(documentation_html().contains(g));
    }

    #[test]
    fn xml_lists_every_variable_and_output() {
        let xml = model_description_xml();
        for v in table() {
            assert!(xml.contains(&format!("name=\"{}\"", v.name)), "{}", v.name);
        }
        let n_out = table().iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(xml.matches("<Unknown ").count(), 2 * n_out);
        assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
        assert!(xml.contains("variableNamingConvention=\"structured\""));
    }
}
