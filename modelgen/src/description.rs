//! The robot description (`robots/*.toml`): parsing and validation.
//!
//! Every error names the file, the key and what is wrong; nothing here panics
//! on bad input.

use serde::Deserialize;
use std::path::Path;

/// Default values of the FMU parameters (names as in fmu-interface.md).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Parameters {
    pub h: f64,
    pub d: f64,
    pub r: f64,
    #[serde(rename = "M_p")]
    pub m_p: f64,
    #[serde(rename = "I_p")]
    pub i_p: f64,
    pub m_w: f64,
    #[serde(rename = "I_wx")]
    pub i_wx: f64,
    #[serde(rename = "I_wz")]
    pub i_wz: f64,
    pub m_l: f64,
    #[serde(rename = "I_l")]
    pub i_l: f64,
    pub e_l: f64,
    #[serde(rename = "K_p")]
    pub k_p: f64,
    #[serde(rename = "K_i")]
    pub k_i: f64,
    pub lambda2: f64,
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub max_step: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Caster {
    /// Hip angle in the platform frame (deg).
    pub alpha_deg: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Description {
    pub name: String,
    pub parameters: Parameters,
    pub casters: Vec<Caster>,
}

/// The physical parameters that become runtime fields of the generated `Params`,
/// as (field name in Rust, FMU name, unit).
pub const PHYSICAL: [(&str, &str, &str); 11] = [
    ("h", "h", "m"),
    ("d", "d", "m"),
    ("r", "r", "m"),
    ("m_p", "M_p", "kg"),
    ("i_p", "I_p", "kg.m2"),
    ("m_w", "m_w", "kg"),
    ("i_wx", "I_wx", "kg.m2"),
    ("i_wz", "I_wz", "kg.m2"),
    ("m_l", "m_l", "kg"),
    ("i_l", "I_l", "kg.m2"),
    ("e_l", "e_l", "1"),
];

impl Parameters {
    /// Value of a physical parameter by its Rust field name.
    pub fn physical(&self, field: &str) -> f64 {
        match field {
            "h" => self.h,
            "d" => self.d,
            "r" => self.r,
            "m_p" => self.m_p,
            "i_p" => self.i_p,
            "m_w" => self.m_w,
            "i_wx" => self.i_wx,
            "i_wz" => self.i_wz,
            "m_l" => self.m_l,
            "i_l" => self.i_l,
            "e_l" => self.e_l,
            _ => panic!("unknown physical parameter {field}"),
        }
    }

    fn all(&self) -> [(&'static str, f64); 17] {
        [
            ("h", self.h),
            ("d", self.d),
            ("r", self.r),
            ("M_p", self.m_p),
            ("I_p", self.i_p),
            ("m_w", self.m_w),
            ("I_wx", self.i_wx),
            ("I_wz", self.i_wz),
            ("m_l", self.m_l),
            ("I_l", self.i_l),
            ("e_l", self.e_l),
            ("K_p", self.k_p),
            ("K_i", self.k_i),
            ("lambda2", self.lambda2),
            ("rel_tol", self.rel_tol),
            ("abs_tol", self.abs_tol),
            ("max_step", self.max_step),
        ]
    }
}

impl Description {
    pub fn from_file(path: &Path) -> Result<(Description, Vec<u8>), String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        let text = std::str::from_utf8(&bytes).map_err(|e| format!("{}: not UTF-8: {e}", path.display()))?;
        let d = Description::parse(text).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok((d, bytes))
    }

    pub fn parse(text: &str) -> Result<Description, String> {
        let d: Description = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
        d.validate()?;
        Ok(d)
    }

    fn validate(&self) -> Result<(), String> {
        if self.name.trim().is_empty() {
            return Err("key `name`: must not be empty".into());
        }
        for (k, v) in self.parameters.all() {
            if !v.is_finite() {
                return Err(format!("key `parameters.{k}` = {v}: must be finite"));
            }
        }
        let p = &self.parameters;
        for (k, v) in [("h", p.h), ("d", p.d), ("r", p.r), ("M_p", p.m_p), ("I_p", p.i_p), ("m_w", p.m_w)]
            .into_iter()
            .chain([("I_wx", p.i_wx), ("I_wz", p.i_wz), ("m_l", p.m_l), ("I_l", p.i_l)])
            .chain([("rel_tol", p.rel_tol), ("abs_tol", p.abs_tol), ("max_step", p.max_step)])
        {
            if v <= 0.0 {
                return Err(format!("key `parameters.{k}` = {v}: must be > 0"));
            }
        }
        if !(0.0..=1.0).contains(&p.e_l) {
            return Err(format!("key `parameters.e_l` = {}: must lie in [0, 1]", p.e_l));
        }
        for (k, v) in [("K_p", p.k_p), ("K_i", p.k_i), ("lambda2", p.lambda2)] {
            if v < 0.0 {
                return Err(format!("key `parameters.{k}` = {v}: must be >= 0"));
            }
        }
        if self.casters.len() < 3 {
            return Err(format!(
                "key `casters`: {} caster(s); a holonomic caster platform needs at least 3",
                self.casters.len()
            ));
        }
        for (i, c) in self.casters.iter().enumerate() {
            if !c.alpha_deg.is_finite() {
                return Err(format!("key `casters[{i}].alpha_deg` = {}: must be finite", c.alpha_deg));
            }
            for (j, o) in self.casters.iter().enumerate().take(i) {
                if ((c.alpha_deg - o.alpha_deg).rem_euclid(360.0)).abs() < 1e-9 {
                    return Err(format!("key `casters[{i}].alpha_deg` = {}: same hip as casters[{j}]", c.alpha_deg));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../../robots/c3p.toml");

    #[test]
    fn the_c3p_description_parses() {
        let d = Description::parse(GOOD).unwrap();
        assert_eq!(d.casters.len(), 3);
        assert_eq!(d.parameters.h, 0.343);
    }

    #[test]
    fn errors_name_the_key_and_the_problem() {
        let bad = GOOD.replace("d = 0.04 ", "d = -0.04 ");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("parameters.d") && e.contains("> 0"), "{e}");
        let bad = GOOD.replace("e_l = 0.5", "e_l = 1.5");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("e_l") && e.contains("[0, 1]"), "{e}");
        let bad = GOOD.replace("m_w = 0.5", "m_w = \"heavy\"");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("m_w"), "{e}");
        let bad = GOOD.replace("I_l = 1.0e-3", "I_l = 1.0e-3\nbogus = 1.0");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("bogus"), "{e}");
        let bad = GOOD.replace("alpha_deg = 150.0", "alpha_deg = 30.0");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("casters[1]"), "{e}");
        let bad = GOOD.replace("r = 0.04", "");
        let e = Description::parse(&bad).unwrap_err();
        assert!(e.contains("`r`") || e.contains("r"), "{e}");
    }
}
