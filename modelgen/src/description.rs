//! The robot description (`robots/*.toml`): parsing and validation.
//!
//! Every parameter is `name = { value, unit, description, range? }` under
//! `[parameters.physical]` (the symbols of the equations of motion) or
//! `[parameters.runtime]` (controller and solver settings of the FMU). The
//! physical ones, in their order in the file, become the fields of the
//! generated `Params` and its `PARAMS` table: adding one to the file needs no
//! edit here. The runtime ones are exactly the settings the FMU reads
//! ([`RUNTIME_NAMES`]). Every error names the file, the key and what is wrong;
//! nothing here panics on bad input, and a description that passes
//! [`Description::validate`] derives and emits without a panic.
//!
//! Bounds are finite: the FMU contract (fmu-interface.md, "Robustness guarantees") has every
//! Real parameter carry `min`/`max` in modelDescription.xml, matching what the binary accepts,
//! so an infinite bound (`inf`) is refused with the key named, not read as "unbounded"; a
//! setting without a limit takes a large finite bound (as `e_int_max` does with the largest
//! double).

use serde::Deserialize;
use std::path::Path;

/// One parameter: FMU name, default value, unit, meaning and admissible range.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Param {
    /// The key in the description (the FMU name, e.g. `M_p`).
    #[serde(skip)]
    pub name: String,
    /// The default value.
    pub value: f64,
    pub unit: String,
    pub description: String,
    /// Closed admissible interval; without one the value must be > 0.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
}

impl Param {
    /// The Rust field of the generated `Params`: the name in lower case (`M_p` → `m_p`).
    pub fn field(&self) -> String {
        self.name.to_lowercase()
    }

    /// The admissible closed interval: `range`, or without one the positive doubles
    /// (`[f64::MIN_POSITIVE, f64::MAX]`).
    pub fn admissible(&self) -> [f64; 2] {
        self.range.unwrap_or([f64::MIN_POSITIVE, f64::MAX])
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    /// In the order of the description.
    pub physical: Vec<Param>,
    pub runtime: Vec<Param>,
}

impl Parameters {
    /// The parameter called `name` (FMU name), physical or runtime.
    pub fn get(&self, name: &str) -> Option<&Param> {
        self.physical.iter().chain(&self.runtime).find(|p| p.name == name)
    }

    /// The default of the parameter called `name`, if there is one.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.get(name).map(|p| p.value)
    }
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Caster {
    /// Hip angle in the platform frame (deg).
    pub alpha_deg: f64,
}

/// How the wheels meet the floor (`[contact] model`, c3p-model.md §11).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Contact {
    /// Rolling without slip (§2.1): the constrained 3-DOF model, the default.
    #[default]
    NoSlip,
    /// Regularised Coulomb friction at the contacts (§11): the unconstrained `3 + 2N`-DOF model,
    /// emitted beside the no-slip one (whose terms its mode-1 controller uses).
    Friction,
}

/// The physical parameters the friction contact reads (c3p-model.md §11).
pub const FRICTION_PARAMS: [&str; 2] = ["mu", "v_c"];

#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    pub name: String,
    pub parameters: Parameters,
    pub casters: Vec<Caster>,
    pub contact: Contact,
}

/// The file as written (tables keep their order: `toml` with `preserve_order`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: String,
    parameters: RawParameters,
    casters: Vec<toml::Value>,
    #[serde(default)]
    contact: Option<RawContact>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    model: String,
}

/// `[contact] model`: `"no-slip"` or `"friction"`.
fn contact(raw: Option<RawContact>) -> Result<Contact, String> {
    match raw.as_ref().map(|c| c.model.as_str()) {
        None | Some("no-slip") => Ok(Contact::NoSlip),
        Some("friction") => Ok(Contact::Friction),
        Some(other) => Err(format!("key `contact.model` = \"{other}\": must be \"no-slip\" or \"friction\"")),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameters {
    physical: toml::Table,
    runtime: toml::Table,
}

/// The controller and solver settings of the FMU (`[parameters.runtime]`): the FMU reads each
/// of them from the generated `RUNTIME_PARAMS` (`runtime_param("K_p")`, …), and nothing else.
pub const RUNTIME_NAMES: [&str; 8] = ["K_p", "K_i", "lambda2", "rel_tol", "abs_tol", "max_step", "k_ax", "tau_max"];

/// Rust keywords (strict and reserved, 2021 edition): not usable as a field of `Params`.
const RUST_KEYWORDS: [&str; 50] = [
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in",
    "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "self", "static", "struct", "super", "trait",
    "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box", "do",
    "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
];

/// Hip angles further apart than this (deg, modulo 360) are distinct casters.
const HIP_TOLERANCE_DEG: f64 = 1e-9;

fn params(table: toml::Table, section: &str) -> Result<Vec<Param>, String> {
    table
        .into_iter()
        .map(|(name, v)| {
            let mut p: Param = v.try_into().map_err(|e: toml::de::Error| {
                format!("key `parameters.{section}.{name}`: {}", e.message().trim_end())
            })?;
            p.name = name;
            Ok(p)
        })
        .collect()
}

impl Description {
    pub fn from_file(path: &Path) -> Result<(Description, Vec<u8>), String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        let text = std::str::from_utf8(&bytes).map_err(|e| format!("{}: not UTF-8: {e}", path.display()))?;
        let d = Description::parse(text).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok((d, bytes))
    }

    pub fn parse(text: &str) -> Result<Description, String> {
        let raw: Raw = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
        let parameters = Parameters {
            physical: params(raw.parameters.physical, "physical")?,
            runtime: params(raw.parameters.runtime, "runtime")?,
        };
        let casters = raw
            .casters
            .into_iter()
            .enumerate()
            .map(|(i, v)| {
                v.try_into().map_err(|e: toml::de::Error| format!("key `casters[{i}]`: {}", e.message().trim_end()))
            })
            .collect::<Result<Vec<Caster>, String>>()?;
        let d = Description { name: raw.name, parameters, casters, contact: contact(raw.contact)? };
        d.validate()?;
        Ok(d)
    }

    /// Checks everything the generator relies on; [`crate::codegen::generate`] calls it too, so
    /// a description built in code cannot bypass it. The error names the key and the problem.
    pub fn validate(&self) -> Result<(), String> {
        if self.name.trim().is_empty() {
            return Err("key `name`: must not be empty".into());
        }
        if self.name.chars().any(char::is_control) {
            return Err("key `name`: must be one line without control characters".into());
        }
        let sections = [("physical", &self.parameters.physical), ("runtime", &self.parameters.runtime)];
        for (section, list) in sections {
            for (i, p) in list.iter().enumerate() {
                let key = format!("parameters.{section}.{}", p.name);
                let ident = p.name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                    && p.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
                if !ident {
                    return Err(format!("key `{key}`: a name is a letter, then letters, digits and `_`"));
                }
                if RUST_KEYWORDS.contains(&p.field().as_str()) {
                    return Err(format!("key `{key}`: `{}` is a Rust keyword (the field of `Params`)", p.field()));
                }
                if let Some(o) = list[..i].iter().find(|o| o.field() == p.field()) {
                    return Err(format!("key `{key}`: same field `{}` as `{}`", p.field(), o.name));
                }
                check_value(&key, p)?;
            }
        }
        let physical = &self.parameters.physical;
        if let Some(p) = self.parameters.runtime.iter().find(|p| physical.iter().any(|o| o.name == p.name)) {
            return Err(format!("key `parameters.runtime.{}`: also a physical parameter", p.name));
        }
        let runtime = &self.parameters.runtime;
        if let Some(p) = runtime.iter().find(|p| !RUNTIME_NAMES.contains(&p.name.as_str())) {
            return Err(format!(
                "key `parameters.runtime.{}`: not a setting of the FMU (those are {})",
                p.name,
                RUNTIME_NAMES.join(", ")
            ));
        }
        if let Some(name) = RUNTIME_NAMES.iter().find(|&&n| !runtime.iter().any(|p| p.name == n)) {
            return Err(format!("key `parameters.runtime.{name}`: missing (the FMU reads it)"));
        }
        if self.contact == Contact::Friction {
            if let Some(f) = FRICTION_PARAMS.iter().find(|&&f| !physical.iter().any(|p| p.field() == f)) {
                return Err(format!(
                    "key `parameters.physical`: the friction contact (`[contact] model = \"friction\"`) needs `{f}`"
                ));
            }
        }
        if self.casters.len() < 3 {
            return Err(format!(
                "key `casters`: {} caster(s); a holonomic caster platform needs at least 3",
                self.casters.len()
            ));
        }
        for (i, c) in self.casters.iter().enumerate() {
            let a = c.alpha_deg;
            if !(-360.0..=360.0).contains(&a) {
                return Err(format!("key `casters[{i}].alpha_deg` = {a}: must be a number in [-360, 360]"));
            }
            for (j, o) in self.casters.iter().enumerate().take(i) {
                let apart = (a - o.alpha_deg).rem_euclid(360.0);
                if apart.min(360.0 - apart) < HIP_TOLERANCE_DEG {
                    return Err(format!(
                        "key `casters[{i}].alpha_deg` = {a}: same hip as casters[{j}] ({}; hips are angles modulo 360)",
                        o.alpha_deg
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The default of one parameter against its range: finite bounds, not empty, holding it.
fn check_value(key: &str, p: &Param) -> Result<(), String> {
    let v = p.value;
    if !v.is_finite() {
        return Err(format!("key `{key}` = {v}: must be finite"));
    }
    match p.range {
        Some([lo, hi]) if !lo.is_finite() || !hi.is_finite() => Err(format!(
            "key `{key}.range` = [{lo}, {hi}]: bounds must be finite numbers (they are the FMU's min/max; \
             for no practical limit give a large finite bound such as 1.0e300)"
        )),
        Some([lo, hi]) if lo > hi => Err(format!("key `{key}.range` = [{lo}, {hi}]: empty (min > max)")),
        Some([lo, hi]) if !(lo <= v && v <= hi) => Err(format!("key `{key}` = {v}: must lie in [{lo}, {hi}]")),
        None if v <= 0.0 => Err(format!("key `{key}` = {v}: must be > 0 (it has no range)")),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../../robots/c3p.toml");

    #[test]
    fn the_c3p_description_parses_in_order() {
        let d = Description::parse(GOOD).unwrap();
        assert_eq!(d.casters.len(), 3);
        assert_eq!(d.parameters.value("h"), Some(0.343));
        let names: Vec<&str> = d.parameters.physical.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "h", "d", "r", "M_p", "I_p", "m_w", "I_wx", "I_wz", "m_l", "I_l", "e_l", "x_G", "y_G", "b_s", "f_s",
                "b_x", "f_x", "c_rr", "omega_c"
            ]
        );
        assert_eq!(d.parameters.get("I_p").unwrap().unit, "kg.m2");
        assert_eq!(d.parameters.runtime.len(), RUNTIME_NAMES.len());
    }

    #[test]
    fn errors_name_the_key_and_the_problem() {
        let bad = GOOD.replace(
            "value = 0.04,   unit = \"m\",     range = [1.0e-4, 10.0], description = \"caster",
            "value = -0.04, unit = \"m\", range = [1.0e-4, 10.0], description = \"caster",
        );
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("parameters.physical.d") && e.contains("[0.0001, 10]"), "{e}");
        let bad = GOOD.replace("abs_tol  = { value = 1.0e-10", "abs_tol  = { value = -1.0e-10");
        let e = Description::parse(&bad).unwrap_err();
        assert!(
            e.contains("parameters.runtime.abs_tol") && e.contains("must lie in [0.00000000000000000001, 1]"),
            "{e}"
        );
        // without a range, a parameter must be positive
        let bad = bad.replace("range = [1.0e-20, 1.0],   ", "");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("parameters.runtime.abs_tol") && e.contains("> 0"), "{e}");
        let bad = GOOD.replace("value = 0.5,    unit = \"1\"", "value = 1.5, unit = \"1\"");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("e_l") && e.contains("[0, 1]"), "{e}");
        let bad = GOOD.replace("value = 0.5,    unit = \"kg\"", "value = \"heavy\", unit = \"kg\"");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("m_w"), "{e}");
        let bad = GOOD.replace(
            "range = [1.0e-10, 1.0e3], description = \"wheel spin",
            "range = [1.0e-10, 1.0e3], about = \"wheel spin",
        );
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("I_wx") && e.contains("about"), "{e}");
        let bad = GOOD.replace(
            "[parameters.runtime]",
            "m_P = { value = 1.0, unit = \"kg\", description = \"x\" }\n[parameters.runtime]",
        );
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("m_P") && e.contains("m_p"), "{e}");
        let bad = GOOD.replace("alpha_deg = 150.0", "alpha_deg = 30.0");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("casters[1]"), "{e}");
        let bad = GOOD.replace("[[casters]]\nalpha_deg = 270.0\n", "");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("at least 3"), "{e}");
    }

    #[test]
    fn the_contact_model_is_no_slip_unless_friction_is_asked_for() {
        assert_eq!(Description::parse(GOOD).unwrap().contact, Contact::NoSlip);
        let slip = Description::parse(include_str!("../../robots/c3p-slip.toml")).unwrap();
        assert_eq!(slip.contact, Contact::Friction);
        assert_eq!(slip.parameters.value("mu"), Some(0.8));
        let with = |model: &str| {
            GOOD.replace("name = \"C3P\"\n", &format!("name = \"C3P\"\n[contact]\nmodel = \"{model}\"\n"))
        };
        assert_eq!(Description::parse(&with("no-slip")).unwrap().contact, Contact::NoSlip);
        let e = Description::parse(&with("sticky")).unwrap_err();
        assert!(e.contains("contact.model") && e.contains("sticky") && e.contains("friction"), "{e}");
        // friction without its parameters names the missing one
        let e = Description::parse(&with("friction")).unwrap_err();
        assert!(e.contains("`mu`") && e.contains("friction"), "{e}");
    }
}
