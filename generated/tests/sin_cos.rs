//! The emitted trigonometric kernel `sin_cos_batch` against `f64::sin_cos`: within 1 ulp over
//! the angles the model meets (|x| ≤ 1e3), 2 ulp up to 1.5e6, exact at the quadrant points, and the same
//! lanes whatever the batch width.

use c3p_generated::sin_cos_batch;

/// Distance in units in the last place between two finite doubles.
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

fn check(x: f64) -> u64 {
    let [(s, c)] = sin_cos_batch([x]);
    let (s0, c0) = x.sin_cos();
    ulps(s, s0).max(ulps(c, c0))
}

#[test]
fn within_one_ulp_of_libm() {
    let mut state = 0x243F_6A88_85A3_08D3u64;
    let mut uniform = |lo: f64, hi: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
    };
    // Angles as the model meets them (φ and θs of long runs): within 1 ulp.
    let mut worst = 0;
    for (lo, hi, n) in [(-7.0, 7.0, 200_000), (-1e3, 1e3, 200_000)] {
        for _ in 0..n {
            worst = worst.max(check(uniform(lo, hi)));
        }
    }
    for k in -600i32..600 {
        let base = k as f64 * std::f64::consts::FRAC_PI_2;
        for d in [-1e-9, -1e-12, 0.0, 1e-12, 1e-9] {
            worst = worst.max(check(base + d));
        }
    }
    println!("|x| <= 1e3: worst distance from f64::sin_cos {worst} ulp");
    assert!(worst <= 1, "sin_cos_batch is {worst} ulp away from f64::sin_cos for |x| <= 1e3");
    // Up to the end of the reduction's range: within 2 ulp.
    let mut far = 0;
    for _ in 0..100_000 {
        far = far.max(check(uniform(-1.5e6, 1.5e6)));
    }
    println!("|x| <= 1.5e6: worst {far} ulp");
    assert!(far <= 2, "sin_cos_batch is {far} ulp away from f64::sin_cos for |x| <= 1.5e6");
}

#[test]
fn exact_points_lanes_and_fallback() {
    assert_eq!(sin_cos_batch([0.0]), [(0.0, 1.0)]);
    let xs = [0.3, -1.2, 2.5, 4.0e3, 1e300, f64::NAN, -7.5];
    let batch = sin_cos_batch(xs);
    for (k, &x) in xs.iter().enumerate() {
        let [one] = sin_cos_batch([x]);
        let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        assert!(same(batch[k].0, one.0) && same(batch[k].1, one.1), "lane {k}");
    }
    // huge and non-finite arguments take the libm path
    assert_eq!(sin_cos_batch([1e300])[0], 1e300f64.sin_cos());
    assert!(sin_cos_batch([f64::INFINITY])[0].0.is_nan());
}
