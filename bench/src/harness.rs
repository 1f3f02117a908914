//! The timing harness, shared by the bench binary and the N-caster runner crates it builds
//! (included there with `#[path]`, so it has no dependencies).
//!
//! Method: a fixed set of random inputs is precomputed; each timed repetition calls the function
//! `calls` times, cycling through the inputs, and adds every output into a sink that goes through
//! `black_box`, so nothing can be hoisted or thrown away. The figure is the minimum over the
//! repetitions of the mean time per call; the functions compared are timed interleaved.

use std::hint::black_box;
use std::time::Instant;

/// xorshift64* — deterministic, so every run and every side sees the same inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        lo + (hi - lo) * u
    }
}

/// How long and how often to time.
#[derive(Clone, Copy, Debug)]
pub struct Plan {
    pub reps: usize,
    pub calls: usize,
}

impl Plan {
    pub const FULL: Plan = Plan { reps: 21, calls: 40_000 };
    pub const SMOKE: Plan = Plan { reps: 3, calls: 4_000 };
}

/// Mean ns per call of `f(i)` over `calls` calls, where `i` cycles through `0..n_inputs` and the
/// returned values are summed into a black-boxed sink.
pub fn time_once_ns<F: FnMut(usize) -> f64>(calls: usize, n_inputs: usize, f: &mut F) -> f64 {
    assert!(n_inputs > 0 && calls > 0);
    let mut sink = 0.0;
    let mut i = 0;
    let t0 = Instant::now();
    for _ in 0..calls {
        sink += f(black_box(i));
        i += 1;
        if i == n_inputs {
            i = 0;
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    black_box(sink);
    dt * 1e9 / calls as f64
}

/// Wraps `f` into a timer: `timer(calls)` runs [`time_once_ns`] with `f` monomorphised inside,
/// so the only dynamic call in [`time_interleaved`] is one per repetition, not one per call.
pub fn timer<F: FnMut(usize) -> f64>(n_inputs: usize, mut f: F) -> impl FnMut(usize) -> f64 {
    move |calls| time_once_ns(calls, n_inputs, &mut f)
}

/// Runs several timers interleaved: each repetition runs every timer once (so a load change on
/// the shared machine hits all sides alike), after one untimed warm-up round. Returns the minimum
/// over the repetitions for each, in order.
pub fn time_interleaved(plan: Plan, timers: &mut [&mut dyn FnMut(usize) -> f64]) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; timers.len()];
    for rep in 0..=plan.reps {
        for (k, t) in timers.iter_mut().enumerate() {
            let ns = t(plan.calls);
            if rep > 0 {
                best[k] = best[k].min(ns);
            }
        }
    }
    best
}

/// max_i |a_i - b_i| / max(max_i |b_i|, 1e-300): the relative disagreement of two outputs.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let diff = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if diff.is_nan() || a.iter().chain(b).any(|x| !x.is_finite()) {
        f64::INFINITY
    } else {
        diff / scale
    }
}
