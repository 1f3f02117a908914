//! A driver for counting instructions of one Model Exchange right-hand side through the C API
//! (`fmi2SetContinuousStates` + `fmi2GetDerivatives`, mode 0, as the bench's `me_rhs_ns`) and of
//! the bare generated `rhs` on the same states, under callgrind:
//!
//! ```text
//! cargo build --release -p c3p-fmu --example me_rhs_calls
//! valgrind --tool=callgrind --callgrind-out-file=cg.out target/release/examples/me_rhs_calls [fmi2|fmi3] [calls]
//! callgrind_annotate --inclusive=yes cg.out | grep -E 'fmi[23]|c3p_generated::rhs'
//! ```
//!
//! Divide the inclusive counts by the number of calls (default 10 000). Instruction counts are
//! repeatable on a loaded machine, unlike the bench's ns.

use c3p_fmu::fmi2::types::*;
use c3p_generated::{self as generated, N_Q};
use c3p_model::{ModelParams, I_PDOT, NS};
use std::hint::black_box;

/// States like the bench's: angles anywhere, speeds of order one.
fn states(n: usize) -> Vec<[f64; NS]> {
    let mut s = 0x7AC0_u64;
    let mut u = |lo: f64, hi: f64| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..n)
        .map(|_| {
            let mut y = [0.0; NS];
            y[..N_Q].iter_mut().for_each(|v| *v = u(-4.0, 4.0));
            y[I_PDOT..I_PDOT + 3].iter_mut().for_each(|v| *v = u(-1.0, 1.0));
            y
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let fmi3 = args.get(1).is_some_and(|a| a == "fmi3");
    let calls: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let xs = states(256);
    let mut sink = 0.0;
    let mut dx = [0.0; NS];
    // SAFETY: valid strings and callbacks, buffers of NS doubles, the instance freed at the end.
    unsafe {
        if fmi3 {
            use c3p_fmu::fmi3::*;
            let token = std::ffi::CString::new(c3p_fmu::description::fmi3::instantiation_token()).unwrap();
            let c = fmi3InstantiateModelExchange(
                c"cg".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                std::ptr::null_mut(),
                None,
            );
            assert!(!c.is_null());
            assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), 0);
            assert_eq!(fmi3ExitInitializationMode(c), 0);
            assert_eq!(fmi3EnterContinuousTimeMode(c), 0);
            for k in 0..calls {
                fmi3SetContinuousStates(c, xs[k % 256].as_ptr(), NS);
                let s = fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), NS);
                sink += dx.iter().sum::<f64>() + s as f64;
            }
            fmi3FreeInstance(c);
        } else {
            use c3p_fmu::fmi2::*;
            let cb = fmi2CallbackFunctions::NONE;
            let guid = std::ffi::CString::new(c3p_fmu::guid()).unwrap();
            let c = fmi2Instantiate(c"cg".as_ptr(), FMI2_MODEL_EXCHANGE, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            assert!(!c.is_null());
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2EnterContinuousTimeMode(c), FMI2_OK);
            for k in 0..calls {
                fmi2SetContinuousStates(c, xs[k % 256].as_ptr(), NS);
                let s = fmi2GetDerivatives(c, dx.as_mut_ptr(), NS);
                sink += dx.iter().sum::<f64>() + s as f64;
            }
            fmi2FreeInstance(c);
        }
    }
    let p = ModelParams::default().prepared().into_owned();
    for k in 0..calls {
        let y = &xs[k % 256];
        let (q, pdot) = (y[..N_Q].try_into().unwrap(), [y[I_PDOT], y[I_PDOT + 1], y[I_PDOT + 2]]);
        let r = generated::rhs(black_box(&p), q, &pdot, &[0.0; 3]);
        sink += r.pdd.iter().sum::<f64>() + r.theta_s_dot.iter().sum::<f64>();
    }
    println!("{sink}");
}
