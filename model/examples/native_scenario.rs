//! Run a scenario of spec §7 natively through the `c3p-model` runtime — no FMI, no Python.
//!
//! ```text
//! cargo run --release -p c3p-model --example native_scenario -- fig9p
//! cargo run --release -p c3p-model --example native_scenario -- fig7 --t-end 4 --csv /tmp/fig7.csv
//! cargo run --release -p c3p-model --example native_scenario -- --list
//! ```
//!
//! The model is exactly what `fmi2DoStep` runs in mode 1 (generated dynamics, sensed forward
//! kinematics, PI velocity loop with anti-windup, damped-least-squares inverse dynamics, the
//! Dormand–Prince solver), sampled on a 5 ms grid with the reference re-set only where its slope
//! changes. `--grid dense` (default): `c3p_model::simulate_scheduled` with `Sampling::Dense`, the
//! samples from the solver's continuous extension, the solver stopping only where the reference
//! changes; `--grid land`: `c3p_model::simulate`, every sample a stop, C3P.fmu's Co-Simulation
//! bit for bit. It prints the final pose, velocities and steering angles,
//! when each caster aligned (within 5° of its final angle for good), the wall time and the
//! real-time factor. Options: `--grid dense|land`, `--t-end S`, `--dt S`, `--rel-tol X`, `--abs-tol X`, `--smoke`
//! (1 s), `--csv PATH` (time, pose, v, θs, τ, det J_inx on the grid).

use c3p_model::{simulate, simulate_scheduled, Grid, InputSet, ModelParams, Outputs, Sampling, Schedule};
use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

const RAMP_A: f64 = 0.17; // m/s², spec §7 DEFAULT reading of [P]'s "0.17"
const RAMP_T: f64 = 3.2; // s

/// From `t_start` on the reference is `v_ref + a_ref·(t − t_start)`.
struct Segment {
    t_start: f64,
    v_ref: [f64; 3],
    a_ref: [f64; 3],
}

struct Scenario {
    id: &'static str,
    title: &'static str,
    theta_s0_deg: [f64; 3],
    k_p: f64,
    k_i: f64,
    t_end: f64,
    segments: Vec<Segment>,
}

fn ramp(axis: usize) -> Vec<Segment> {
    let mut a = [0.0; 3];
    a[axis] = RAMP_A;
    let mut v = [0.0; 3];
    v[axis] = RAMP_A * RAMP_T;
    vec![Segment { t_start: 0.0, v_ref: [0.0; 3], a_ref: a }, Segment { t_start: RAMP_T, v_ref: v, a_ref: [0.0; 3] }]
}

fn step09() -> Vec<Segment> {
    vec![Segment { t_start: 0.0, v_ref: [0.5, 0.5, 0.0], a_ref: [0.0; 3] }]
}

fn scenarios() -> Vec<Scenario> {
    let sc = |id, title, ts, k: f64, t_end, segments| Scenario {
        id,
        title,
        theta_s0_deg: ts,
        k_p: k,
        k_i: k,
        t_end,
        segments,
    };
    vec![
        sc("fig6a", "Fig. 6 ex. 1: (0,0,0), Ydot ramp, V.C. off", [0.0, 0.0, 0.0], 0.0, 6.0, ramp(1)),
        sc("fig6b", "Fig. 6 ex. 2: (45,-45,90), Ydot ramp, V.C. off", [45.0, -45.0, 90.0], 0.0, 6.0, ramp(1)),
        sc("fig7", "Fig. 7: (45,-45,90), Xdot ramp, PI 4/4", [45.0, -45.0, 90.0], 4.0, 10.0, ramp(0)),
        sc("fig7p", "Fig. 7 perturbed: (45,-45,89), Xdot ramp, PI 4/4", [45.0, -45.0, 89.0], 4.0, 10.0, ramp(0)),
        sc("fig9", "Fig. 9: 135 deg (all), step (0.5,0.5,0), PI 4/4", [135.0; 3], 4.0, 8.0, step09()),
        sc("fig9p", "Fig. 9 perturbed: (135,135.5,134.5), step, PI 4/4", [135.0, 135.5, 134.5], 4.0, 8.0, step09()),
    ]
}

fn usage() -> String {
    let ids: Vec<_> = scenarios().iter().map(|s| s.id).collect();
    format!(
        "usage: native_scenario [SCENARIO] [--grid dense|land] [--t-end S] [--dt S] [--rel-tol X] [--abs-tol X] [--smoke] [--csv PATH]\n\
         scenarios: {} (default fig9p)",
        ids.join(", ")
    )
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let (mut id, mut t_end, mut dt, mut csv) = ("fig9p".to_string(), None, 0.005, None::<String>);
    let (mut rel_tol, mut abs_tol, mut smoke) = (1e-10, 1e-12, false);
    let mut sampling = Sampling::Dense;
    while let Some(a) = args.next() {
        let mut val = |name: &str| args.next().ok_or_else(|| format!("{name} needs a value\n{}", usage()));
        let num = |s: String| s.parse::<f64>().map_err(|e| format!("bad number {s:?}: {e}"));
        match a.as_str() {
            "--t-end" => t_end = Some(num(val("--t-end")?)?),
            "--dt" => dt = num(val("--dt")?)?,
            "--rel-tol" => rel_tol = num(val("--rel-tol")?)?,
            "--abs-tol" => abs_tol = num(val("--abs-tol")?)?,
            "--csv" => csv = Some(val("--csv")?),
            "--grid" => {
                sampling = match val("--grid")?.as_str() {
                    "dense" => Sampling::Dense,
                    "land" => Sampling::Land,
                    g => return Err(format!("--grid {g}: dense or land\n{}", usage())),
                }
            }
            "--smoke" => smoke = true,
            "--list" => {
                for s in scenarios() {
                    println!("{:6} {:5.1} s  {}", s.id, s.t_end, s.title);
                }
                return Ok(());
            }
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(());
            }
            s if !s.starts_with('-') => id = s.to_string(),
            s => return Err(format!("unknown option {s}\n{}", usage())),
        }
    }
    let sc =
        scenarios().into_iter().find(|s| s.id == id).ok_or_else(|| format!("unknown scenario {id}\n{}", usage()))?;
    let t_end = t_end.unwrap_or(if smoke { 1.0 } else { sc.t_end });
    if !(dt > 0.0 && t_end > 0.0) {
        return Err("--dt and --t-end must be positive".into());
    }

    // Parameters: defaults of robots/c3p.toml, mode 1, the scenario's gains and start.
    let mut mp = ModelParams { mode: 1, k_p: sc.k_p, k_i: sc.k_i, rel_tol, abs_tol, ..ModelParams::default() };
    let n = mp.theta_s_0.len(); // number of casters of the generated model
    for (i, t) in mp.theta_s_0.iter_mut().enumerate() {
        *t = sc.theta_s0_deg[i.min(2)].to_radians();
    }
    let grid = Grid::new(0.0, t_end, dt).map_err(|e| e.to_string())?;
    // The reference segments, each set at the grid point where it starts (the FMU extrapolates
    // v_ref + a_ref (t - t_set) in between).
    let drive = |t: f64, _: &Outputs| match sc.segments.iter().find(|s| (s.t_start - t).abs() < 0.5 * dt) {
        Some(s) => InputSet { v_ref: Some(s.v_ref), a_ref: Some(s.a_ref), ..InputSet::default() },
        None => InputSet::default(),
    };
    // The same segments as a schedule for the dense path: each a stop at its start.
    let schedule = sc.segments.iter().fold(Schedule::new(), |s, seg| {
        s.then(seg.t_start, InputSet { v_ref: Some(seg.v_ref), a_ref: Some(seg.a_ref), ..InputSet::default() })
    });
    let wall0 = Instant::now();
    let run = match sampling {
        Sampling::Land => simulate(&mp, &grid, drive),
        Sampling::Dense => simulate_scheduled(&mp, &grid, &schedule, Sampling::Dense),
    }
    .map_err(|e| e.to_string())?;
    let wall = wall0.elapsed().as_secs_f64();
    let stats = run.stats;
    let samples: Vec<(f64, Outputs)> = run.t.iter().copied().zip(run.outputs).collect();

    // Alignment: first grid time after which |θs − θs(T)| < 5° for good.
    let last = &samples.last().unwrap().1;
    let align: Vec<f64> = (0..n)
        .map(|i| {
            let outside = samples.iter().rposition(|(_, o)| (o.theta_s[i] - last.theta_s[i]).abs().to_degrees() >= 5.0);
            match outside {
                None => 0.0,
                Some(j) => samples[(j + 1).min(samples.len() - 1)].0,
            }
        })
        .collect();
    let (mut tau_peak, mut t_peak) = (0.0f64, 0.0);
    for (ts, o) in &samples {
        for &x in &o.tau_applied {
            if x.abs() > tau_peak {
                tau_peak = x.abs();
                t_peak = *ts;
            }
        }
    }
    let deg = |v: &[f64]| v.iter().map(|a| format!("{:.3}", a.to_degrees())).collect::<Vec<_>>().join(", ");
    let f3 = |v: &[f64]| v.iter().map(|a| format!("{a:.6}")).collect::<Vec<_>>().join(", ");
    let e: Vec<f64> = (0..3).map(|k| last.v_ref_eff[k] - last.v[k]).collect();

    println!("{}: {}  ({} casters, {t_end} s, grid {dt} s {sampling:?}, rel_tol {rel_tol:e})", sc.id, sc.title, n);
    println!("  final pose (X, Y, phi)      = ({:.6} m, {:.6} m, {:.6} rad)", last.pose[0], last.pose[1], last.pose[2]);
    println!("  final velocity v            = ({})  [m/s, m/s, rad/s]", f3(&last.v));
    println!("  reference v_ref             = ({})", f3(&last.v_ref_eff));
    println!("  velocity error |v_ref - v|  = {:.3e}", (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt());
    println!("  final steering angles       = ({}) deg", deg(&last.theta_s));
    println!(
        "  aligned (5 deg, for good)   = ({}) s",
        align.iter().map(|a| format!("{a:.3}")).collect::<Vec<_>>().join(", ")
    );
    println!("  peak |tau|                  = {tau_peak:.4} N m at t = {t_peak:.3} s");
    println!(
        "  final det J_inx             = {:.3e} 1/m2, kinetic energy {:.6} J",
        last.det_j_inx, last.kinetic_energy
    );
    println!(
        "  solver: {} accepted, {} rejected steps, {} evaluations",
        stats.accepted, stats.rejected, stats.evaluations
    );
    println!("  wall time {:.3} ms, real-time factor {:.0}x", wall * 1e3, t_end / wall);

    if let Some(path) = csv {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).map_err(|e| format!("{path}: {e}"))?);
        let idx = |b: &str| (1..=n).map(|i| format!("{b}[{i}]")).collect::<Vec<_>>().join(",");
        writeln!(f, "time,X,Y,phi,v[1],v[2],v[3],{},{},det_J_inx", idx("theta_s"), idx("tau_applied"))
            .map_err(|e| e.to_string())?;
        for (ts, o) in &samples {
            let mut row = vec![*ts, o.pose[0], o.pose[1], o.pose[2], o.v[0], o.v[1], o.v[2]];
            row.extend_from_slice(&o.theta_s);
            row.extend_from_slice(&o.tau_applied);
            row.push(o.det_j_inx);
            writeln!(f, "{}", row.iter().map(|x| format!("{x:.10e}")).collect::<Vec<_>>().join(","))
                .map_err(|e| e.to_string())?;
        }
        println!("  wrote {path}");
    }
    Ok(())
}
