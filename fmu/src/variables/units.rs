//! The units of the contract (with their SI base units and display units) and the log
//! categories: the same in both FMI versions.

/// Units of the contract with their SI base-unit exponents (kg, m, s, rad) and display units
/// (name, factor).
pub struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub display: &'static [(&'static str, f64)],
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

pub const UNITS: &[UnitDef] = &[
    UnitDef { name: "1", kg: 0, m: 0, s: 0, rad: 0, display: &[] },
    UnitDef { name: "m", kg: 0, m: 1, s: 0, rad: 0, display: &[] },
    UnitDef { name: "rad", kg: 0, m: 0, s: 0, rad: 1, display: &[("deg", DEG)] },
    UnitDef { name: "s", kg: 0, m: 0, s: 1, rad: 0, display: &[] },
    UnitDef { name: "kg", kg: 1, m: 0, s: 0, rad: 0, display: &[] },
    UnitDef { name: "kg.m2", kg: 1, m: 2, s: 0, rad: 0, display: &[] },
    UnitDef { name: "m/s", kg: 0, m: 1, s: -1, rad: 0, display: &[] },
    UnitDef { name: "rad/s", kg: 0, m: 0, s: -1, rad: 1, display: &[("deg/s", DEG)] },
    UnitDef { name: "m/s2", kg: 0, m: 1, s: -2, rad: 0, display: &[] },
    UnitDef { name: "rad/s2", kg: 0, m: 0, s: -2, rad: 1, display: &[("deg/s2", DEG)] },
    UnitDef { name: "N.m", kg: 1, m: 2, s: -2, rad: 0, display: &[] },
    UnitDef { name: "N", kg: 1, m: 1, s: -2, rad: 0, display: &[] },
    UnitDef { name: "N.m.s/rad", kg: 1, m: 2, s: -1, rad: -1, display: &[] },
    UnitDef { name: "J", kg: 1, m: 2, s: -2, rad: 0, display: &[] },
    UnitDef { name: "W", kg: 1, m: 2, s: -3, rad: 0, display: &[] },
    UnitDef { name: "1/m2", kg: 0, m: -2, s: 0, rad: 0, display: &[] },
    UnitDef { name: "1/s", kg: 0, m: 0, s: -1, rad: 0, display: &[] },
    UnitDef { name: "1/s2", kg: 0, m: 0, s: -2, rad: 0, display: &[] },
    UnitDef { name: "1/(kg.m2)", kg: -1, m: -2, s: 0, rad: 0, display: &[] },
];

/// The display unit of a unit (angles in degrees).
pub(crate) fn display_of(unit: &str) -> Option<&'static str> {
    match unit {
        "rad" => Some("deg"),
        "rad/s" => Some("deg/s"),
        "rad/s2" => Some("deg/s2"),
        _ => None,
    }
}
