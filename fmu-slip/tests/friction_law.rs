//! Issue 29 item 1: C3Pslip.fmu's friction forces are the §11 law
//! `F = −μ N v_s / √(|v_s|² + v_c²)` at the FMU's own slips, finite and accurate for every `v_c`
//! the XML accepts (1e-9 … 1e2 m/s) at every speed from 1e-6 to 10 m/s: rolling without slip
//! (where the slip is round-off and the force must be about zero, not NaN: a `v_c` of 1e-9 used
//! to be refused at ExitInitializationMode because |v_s|² came out as a difference of O(speed²)
//! terms), and with an imposed slip in Model Exchange. The reference is the spec's formula,
//! evaluated here from the FMU's outputs `slip_long`, `slip_lat`, `normal_load` and `mu`.

use c3p_fmu_slip::fmi::func::{Interface, Status};
use c3p_fmu_slip::fmi::instance::Instance;
use c3p_fmu_slip::fmi::logger::{Logger, Sink};
use c3p_fmu_slip::variables::{states, table, Field};
use c3p_generated::N_CASTERS as N;

fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

fn get(i: &mut Instance, name: &str) -> f64 {
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr(name)], &mut v), Status::Ok, "{name}");
    v[0]
}

fn log(i: &Instance) -> Vec<String> {
    i.logger.messages().iter().map(|m| m.2.clone()).collect()
}

/// Initialized at the fig9p start angles with `v_0` and `v_c`, mode 0, no torque.
fn rolling(interface: Interface, v_0: [f64; 3], v_c: f64, mu: f64) -> Instance {
    let mut i = Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "law", false), interface);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    let angles = [135.0f64, 135.5, 134.5].map(f64::to_radians);
    for (k, a) in angles.iter().enumerate().take(N) {
        assert_eq!(i.set_real(&[vr(&format!("theta_s_0[{}]", k + 1))], &[*a]), Status::Ok);
    }
    for (k, v) in v_0.iter().enumerate() {
        assert_eq!(i.set_real(&[vr(&format!("v_0[{}]", k + 1))], &[*v]), Status::Ok);
    }
    assert_eq!(i.set_real(&[vr("v_c"), vr("mu")], &[v_c, mu]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let s = i.exit_initialization_mode();
    assert_eq!(s, Status::Ok, "v_0 = {v_0:?}, v_c = {v_c:e}: {:?}", log(&i));
    i
}

/// The law against the FMU's forces for every wheel; returns the largest error in units of μN.
fn check_law(i: &mut Instance, what: &str) -> f64 {
    let (mu, v_c) = (get(i, "mu"), get(i, "v_c"));
    let mut worst: f64 = 0.0;
    for k in 1..=N {
        let (s_l, s_t) = (get(i, &format!("slip_long[{k}]")), get(i, &format!("slip_lat[{k}]")));
        let (f_l, f_t) = (get(i, &format!("friction_force_long[{k}]")), get(i, &format!("friction_force_lat[{k}]")));
        let n = get(i, &format!("normal_load[{k}]"));
        assert!(f_l.is_finite() && f_t.is_finite(), "{what}: wheel {k}: F = ({f_l}, {f_t})");
        // the spec's formula, with the norm formed without cancellation
        let norm = s_l.hypot(s_t).hypot(v_c);
        let (law_l, law_t) = (-mu * n * s_l / norm, -mu * n * s_t / norm);
        let err = (f_l - law_l).abs().max((f_t - law_t).abs()) / (mu * n);
        assert!(
            err <= 1e-12,
            "{what}: wheel {k}: F = ({f_l:e}, {f_t:e}), law ({law_l:e}, {law_t:e}) at s = ({s_l:e}, {s_t:e})"
        );
        worst = worst.max(err);
    }
    worst
}

fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64)).collect()
}

const DIRECTIONS: [[f64; 3]; 4] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.6, 0.8, 0.0], [0.5, -0.5, 1.0]];

#[test]
fn rolling_without_slip_follows_the_law_for_every_v_c_and_speed() {
    let mut worst: f64 = 0.0;
    for v_c in log_space(1e-9, 1e2, 12) {
        for speed in log_space(1e-6, 10.0, 8) {
            for dir in DIRECTIONS {
                let mut i = rolling(Interface::CoSimulation, dir.map(|d| d * speed), v_c, 0.8);
                worst = worst.max(check_law(&mut i, &format!("rolling at {speed:e} m/s, v_c = {v_c:e}")));
                // rolling: the slip is round-off of the speed, so the force is far below μN
                // unless v_c is of that order
                for k in 1..=N {
                    let f = get(&mut i, &format!("friction_force_long[{k}]")).abs();
                    let n = get(&mut i, &format!("normal_load[{k}]"));
                    assert!(
                        f <= 0.8 * n * (1e-14 * speed / v_c).min(1.0),
                        "|F| = {f:e} at {speed:e} m/s, v_c = {v_c:e}"
                    );
                }
            }
        }
    }
    println!("rolling: largest |F - law| = {worst:.2e} mu N");
}

#[test]
fn an_imposed_slip_follows_the_law_in_model_exchange() {
    let state_of = |f: Field| states().iter().position(|&(x, _)| x == f).expect("a state");
    let mut worst: f64 = 0.0;
    for v_c in log_space(1e-9, 1e2, 12) {
        for speed in [1e-6, 0.05, 0.5, 10.0] {
            for slip in [1e-12, 1e-9, 1e-6, 1e-3, 0.1] {
                let mut i = rolling(Interface::ModelExchange, [speed, 0.0, 0.0], v_c, 0.8);
                assert!(i.new_discrete_states().is_ok());
                assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
                let mut x = vec![0.0; states().len()];
                assert_eq!(i.get_continuous_states(&mut x), Status::Ok);
                // wheel 1 spins slower by slip / r: s_l = v_NC·w − r θ̇x grows by `slip`
                let r = get(&mut i, "r");
                let before = get(&mut i, "slip_long[1]");
                x[state_of(Field::ThetaXDot(0))] -= slip / r;
                assert_eq!(i.set_continuous_states(&x), Status::Ok);
                let what = format!("slip {slip:e} at {speed:e} m/s, v_c = {v_c:e}");
                let s_l = get(&mut i, "slip_long[1]");
                assert!((s_l - before - slip).abs() <= 1e-15 * (speed + slip) + 1e-9 * slip, "{what}: s_l = {s_l:e}");
                worst = worst.max(check_law(&mut i, &what));
                let mut dx = vec![0.0; states().len()];
                assert_eq!(i.get_derivatives(&mut dx), Status::Ok, "{what}");
                assert!(dx.iter().all(|d| d.is_finite()), "{what}");
            }
        }
    }
    println!("imposed slip: largest |F - law| = {worst:.2e} mu N");
}
