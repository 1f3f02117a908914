//! `documentation/index.html` of both FMUs, from the variable table: the prose of `doc/`, the
//! variable table, and the table of FMI 2.0 and FMI 3.0 names.

use crate::description::fmi2::guid;
use crate::description::xml::MODEL_HASH;
use crate::description::xml::{esc, num, MODEL_IDENTIFIER, VERSION};
use crate::fmi::func::Version;
use crate::fmi::logger::LOG_CATEGORIES;
use crate::variables::{table, Type};
use c3p_generated::{DESCRIPTION_HASH, N_CASTERS};
use std::fmt::Write;

// The prose of `documentation/index.html`: HTML fragments in `doc/` (beside this file), part of this crate.
// `{{name}}` is replaced by the start value of the variable `name` in the table (so the text
// cannot disagree with the defaults), `{{N}}` by the number of casters and `{{alpha_deg}}` by
// the hip angles.
const MODEL_HTML: &str = include_str!("doc/model.html");
/// The slip model's section (C3Pslip.fmu only).
const SLIP_HTML: &str = include_str!("doc/slip.html");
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
        Version::Fmi2 => (
            format!("{MODEL_IDENTIFIER}.fmu &mdash; FMI 2.0 Co-Simulation and Model Exchange"),
            format!("guid <code>{}</code>", guid()),
        ),
        Version::Fmi3 => (
            format!("{MODEL_IDENTIFIER}3.fmu &mdash; FMI 3.0 Co-Simulation and Model Exchange"),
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
    if cfg!(feature = "slip") {
        o.push_str(&fill(SLIP_HTML));
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documentation_has_the_sections_and_is_self_contained() {
        let html = documentation_html();
        assert!(html.contains(guid()), "the GUID of the FMU");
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
}
