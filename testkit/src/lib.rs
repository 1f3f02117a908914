//! # c3p-testkit — one definition of what the tests share
//!
//! * [`Rng`]: the seeded generator (SplitMix64 seeding xoshiro256**) of every randomised test
//!   and of the fuzzer, so a seed names the same run everywhere;
//! * [`det3`]: the 3×3 determinant by cofactors (an independent check of the LU-based
//!   `c3p_model::linalg::det` and of the generated `det_J_inx`);
//! * [`section8`]: the reference values of spec c3p-model.md §8 (TS1–TS3), read from
//!   `tests/data/section8.toml`, the file the Python tests read too.
//!
//! ```
//! use c3p_testkit::{det3, section8, Rng};
//! let s8 = section8();
//! let ts2 = s8.state("TS2");
//! assert_eq!(ts2.q[3], 45.0 * std::f64::consts::PI / 180.0);
//! let j_inx: [[f64; 3]; 3] = ts2.matrix("J_inx");
//! assert!((det3(&j_inx) - ts2.scalar("det")).abs() < 1e-7);
//! let mut rng = Rng::new(7);
//! assert!((0.0..1.0).contains(&rng.unit()));
//! ```

mod rng;
mod section8;

pub use rng::Rng;
pub use section8::{section8, Section8, TestState};

/// det m, by cofactors along the first row.
pub fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}
