//! The XML both descriptions share: escaping and numbers, the model identifier and version, the
//! root element's description attributes, `<UnitDefinitions>`, `<LogCategories>` and
//! `<DefaultExperiment>`; and, for the tests of both, a scanner of the root's children.

use crate::fmi::logger::LOG_CATEGORIES;
use crate::model::SUMMARY;
pub use crate::model::{MODEL_HASH, MODEL_IDENTIFIER};
use crate::variables::UNITS;
use c3p_generated::N_CASTERS;
use std::fmt::Write;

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
(El-Shenawy, Wagner, Badreddin, ICINCO 2007): {SUMMARY}\" \
version=\"{VERSION}\" generationTool=\"c3p-fmu {VERSION} (modelgen equations {MODEL_HASH})\" \
variableNamingConvention=\"structured\""
    )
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
