//! Spec c3p-model.md §8 from `tests/data/section8.toml` (embedded at compile time, so a test
//! binary does not depend on the directory it runs in).

use std::f64::consts::PI;

const TEXT: &str = include_str!("../../tests/data/section8.toml");

/// The inputs of the forward and inverse values and the three test states.
#[derive(Clone, Debug)]
pub struct Section8 {
    /// Wheel torques of the forward values `pdd_fwd`.
    pub tau: [f64; 3],
    /// Desired acceleration of the inverse (DLS) values `tau_dls`, `pdd_achieved`.
    pub pdd_des: [f64; 3],
    /// λ² of the DLS inverse.
    pub lambda2: f64,
    /// TS1, TS2, TS3.
    pub states: Vec<TestState>,
}

/// One test state with its reference values.
#[derive(Clone, Debug)]
pub struct TestState {
    pub name: String,
    /// (X, Y, φ, θs1..3, θx1..3); the steering angles converted from degrees as deg·π/180.
    pub q: [f64; 9],
    pub pdot: [f64; 3],
    values: toml::Table,
}

/// The parsed data file (panics if it is malformed: it is checked in).
pub fn section8() -> Section8 {
    let doc: toml::Table = TEXT.parse().expect("tests/data/section8.toml parses");
    let mut states: Vec<TestState> = doc
        .iter()
        .filter_map(|(name, v)| v.as_table().map(|t| (name, t)))
        .map(|(name, t)| {
            let get = |k: &str| numbers(t.get(k).unwrap_or_else(|| panic!("{name}.{k} missing")));
            let (pose, steer, wheel) = (get("pose"), get("theta_s_deg"), get("theta_x"));
            let q: Vec<f64> = pose.iter().copied().chain(steer.iter().map(|d| d * PI / 180.0)).chain(wheel).collect();
            TestState { name: name.clone(), q: array(&q), pdot: array(&get("pdot")), values: t.clone() }
        })
        .collect();
    states.sort_by(|a, b| a.name.cmp(&b.name));
    let top = |k: &str| numbers(&doc[k]);
    Section8 { tau: array(&top("tau")), pdd_des: array(&top("pdd_des")), lambda2: top("lambda2")[0], states }
}

impl Section8 {
    pub fn state(&self, name: &str) -> &TestState {
        self.states.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("no test state {name}"))
    }
}

impl TestState {
    /// A value as a flat list (a matrix row by row).
    pub fn vector(&self, key: &str) -> Vec<f64> {
        numbers(self.values.get(key).unwrap_or_else(|| panic!("{}.{key} missing", self.name)))
    }

    pub fn scalar(&self, key: &str) -> f64 {
        let v = self.vector(key);
        assert_eq!(v.len(), 1, "{}.{key} is not a number", self.name);
        v[0]
    }

    /// A vector of known length.
    pub fn array<const N: usize>(&self, key: &str) -> [f64; N] {
        array(&self.vector(key))
    }

    /// A matrix of known shape.
    pub fn matrix<const R: usize, const C: usize>(&self, key: &str) -> [[f64; C]; R] {
        let flat = self.vector(key);
        assert_eq!(flat.len(), R * C, "{}.{key} is not {R}x{C}", self.name);
        std::array::from_fn(|i| std::array::from_fn(|j| flat[i * C + j]))
    }
}

/// A number or a (nested) list of numbers, flattened.
fn numbers(v: &toml::Value) -> Vec<f64> {
    match v {
        toml::Value::Float(x) => vec![*x],
        toml::Value::Integer(n) => vec![*n as f64],
        toml::Value::Array(a) => a.iter().flat_map(numbers).collect(),
        other => panic!("not a number: {other}"),
    }
}

fn array<const N: usize>(v: &[f64]) -> [f64; N] {
    v.try_into().unwrap_or_else(|_| panic!("{} values where {N} were expected", v.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_states_with_their_values() {
        let s = section8();
        let names: Vec<&str> = s.states.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["TS1", "TS2", "TS3"]);
        assert_eq!(s.tau, [0.5, -0.3, 0.2]);
        let ts3 = s.state("TS3");
        assert_eq!(ts3.q[5], -100.0 * PI / 180.0);
        assert_eq!(ts3.q[8], 3.0);
        assert_eq!(ts3.scalar("T"), 4.233645770592);
        assert_eq!(s.state("TS2").matrix::<9, 9>("M9")[8][8], 4e-4);
    }
}
