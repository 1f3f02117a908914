//! The fixed-step RK4 of both versions' Model Exchange runs: `substeps` classic RK4 steps per
//! output step on the FMU's continuous states, the step reported to the FMU after each, one table
//! row per output step. The version-specific calls come in as closures.

use crate::Config;

/// Integrates from t = 0 to `cfg.t_end`. `rhs(inst, t, x)` sets time and states and returns the
/// derivatives; `accept(inst, t, x)` sets the accepted state and calls CompletedIntegratorStep,
/// returning whether the FMU asked for an event or to stop; `row(inst, t)` writes the outputs.
pub fn integrate<I>(
    inst: &mut I,
    x: &mut [f64],
    cfg: &Config,
    mut rhs: impl FnMut(&mut I, f64, &[f64]) -> Result<Vec<f64>, String>,
    mut accept: impl FnMut(&mut I, f64, &[f64]) -> Result<bool, String>,
    mut row: impl FnMut(&mut I, f64) -> Result<(), String>,
) -> Result<(), String> {
    let n = (cfg.t_end / cfg.step).round() as u64;
    let h = cfg.step / cfg.substeps as f64;
    let axpy = |x: &[f64], a: f64, k: &[f64]| -> Vec<f64> { x.iter().zip(k).map(|(x, k)| x + a * k).collect() };
    for k in 0..n {
        for j in 0..cfg.substeps {
            let t = k as f64 * cfg.step + j as f64 * h;
            let k1 = rhs(inst, t, x)?;
            let k2 = rhs(inst, t + h / 2.0, &axpy(x, h / 2.0, &k1))?;
            let k3 = rhs(inst, t + h / 2.0, &axpy(x, h / 2.0, &k2))?;
            let k4 = rhs(inst, t + h, &axpy(x, h, &k3))?;
            for i in 0..x.len() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let t_end = k as f64 * cfg.step + (j + 1) as f64 * h;
            if accept(inst, t_end, x)? {
                return Err(format!("the FMU asked for an event or to stop at t = {t_end}; C3P has none"));
            }
        }
        row(inst, (k + 1) as f64 * cfg.step)?;
    }
    Ok(())
}
