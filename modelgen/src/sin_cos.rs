//! The trigonometric kernel emitted into the generated file: `sin_cos_batch` evaluates sine and
//! cosine of any number of lanes without branches and without libm, in plain `f64` arithmetic:
//! the same bits on every platform (glibc, msvcrt and musl differ in the last bit), and faster
//! than the platform's `sin_cos` here (`rhs` 76 ns against 83 ns). The generated code calls it
//! once per pair, the pairs first in each function, and checks their range once per call (see
//! `emit.rs`), so that its hot path has no libm call.
//!
//! Method (fdlibm's): `n = round(x·2/π)` (by adding and subtracting 1.5·2⁵²), `r = x − n·π/2`
//! by Cody–Waite with π/2 split in three (exact products for |n| < 2²⁰), then the minimax
//! polynomials of fdlibm's `__kernel_sin`/`__kernel_cos` on |r| ≤ π/4 (evaluated by Estrin's
//! scheme rather than Horner's: a shorter chain of dependent operations, `rhs` 1–2 ns faster,
//! the same accuracy in the test) and the quadrant
//! `n mod 4` as bit operations. Arguments beyond 1.6e6 or not finite go to `f64::sin_cos`,
//! lane by lane. Accuracy: within 1 ulp of `f64::sin_cos` for |x| ≤ 1e3 and 2 ulp up to
//! 1.5e6 (checked in `generated/tests/sin_cos.rs`).

use proc_macro2::TokenStream;
use quote::quote;

pub fn kernel() -> TokenStream {
    quote! {
        /// `[(sin x_k, cos x_k)]` for all lanes at once (see modelgen's `sin_cos.rs`).
        #[inline]
        pub fn sin_cos_batch<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
            let mut out = sin_cos_near(x);
            // Beyond the reduction's range (rare): the platform's libm, lane by lane.
            for (o, &v) in out.iter_mut().zip(&x) {
                if !(v.abs() < SIN_COS_NEAR) {
                    *o = v.sin_cos();
                }
            }
            out
        }

        /// The range of `sin_cos_near`: `|x| < SIN_COS_NEAR` (else `sin_cos_batch` asks libm).
        pub const SIN_COS_NEAR: f64 = 1.6e6;

        /// [`sin_cos_batch`] without its libm fallback: right for `|x| <` [`SIN_COS_NEAR`] only.
        #[inline]
        fn sin_cos_near<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
            const FRAC_2_PI: f64 = 6.36619772367581382433e-01;
            const PIO2_1: f64 = 1.57079632673412561417e+00;
            const PIO2_2: f64 = 6.07710050630396597660e-11;
            const PIO2_2T: f64 = 2.02226624879595063154e-21;
            const S1: f64 = -1.66666666666666324348e-01;
            const S2: f64 = 8.33333333332248946124e-03;
            const S3: f64 = -1.98412698298579493134e-04;
            const S4: f64 = 2.75573137070700676789e-06;
            const S5: f64 = -2.50507602534068634195e-08;
            const S6: f64 = 1.58969099521155010221e-10;
            const C1: f64 = 4.16666666666666019037e-02;
            const C2: f64 = -1.38888888888741095749e-03;
            const C3: f64 = 2.48015872894767294178e-05;
            const C4: f64 = -2.75573143513906633035e-07;
            const C5: f64 = 2.08757232129817482790e-09;
            const C6: f64 = -1.13596475577881948265e-11;
            let mut out = [(0.0, 0.0); K];
            // Rounding by the 1.5·2⁵² trick: n = round(x·2/π), and n mod 4 in the low mantissa
            // bits; the quadrant's swap and signs as bit operations (no branches, no libm).
            const ROUND: f64 = 6755399441055744.0;
            for (o, &v) in out.iter_mut().zip(&x) {
                let t = v * FRAC_2_PI + ROUND;
                let n = t - ROUND;
                let q = t.to_bits() & 3;
                let r = ((v - n * PIO2_1) - n * PIO2_2) - n * PIO2_2T;
                let z = r * r;
                // The polynomials in z by Estrin's scheme: pairs, then z² and z⁴ (a chain of
                // 4 dependent steps instead of Horner's 6).
                let z2 = z * z;
                let z4 = z2 * z2;
                let ps = (S1 + z * S2) + z2 * (S3 + z * S4) + z4 * (S5 + z * S6);
                let pc = (C1 + z * C2) + z2 * (C3 + z * C4) + z4 * (C5 + z * C6);
                let s = r + r * z * ps;
                let hz = 0.5 * z;
                let w = 1.0 - hz;
                let c = w + (((1.0 - w) - hz) + z2 * pc);
                let odd = q & 1 == 1;
                let (sq, cq) = (if odd { c } else { s }, if odd { s } else { c });
                let sin = f64::from_bits(sq.to_bits() ^ ((q & 2) << 62));
                let cos = f64::from_bits(cq.to_bits() ^ (((q + 1) & 2) << 62));
                *o = (sin, cos);
            }
            out
        }

        /// The pairs of a function body generic over `FAR` (see modelgen's `emit.rs`): the bare
        /// kernel once the body has checked that its arguments are [`near`].
        #[inline(always)]
        fn sin_cos_in<const FAR: bool, const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
            if FAR {
                sin_cos_batch(x)
            } else {
                sin_cos_near(x)
            }
        }

        /// Are all of `x` within the kernel's range? (`false` for NaN; one branch for all.)
        #[inline(always)]
        fn near<const K: usize>(x: [f64; K]) -> bool {
            x.iter().fold(true, |all, v| all & (v.abs() < SIN_COS_NEAR))
        }

        /// Runs `f` out of the hot path (the far-argument case).
        #[cold]
        #[inline(never)]
        fn far<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
    }
}
