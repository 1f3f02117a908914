//! c3p-model.md §10: with every §10 parameter at its default, the paper's scenarios are what
//! they were before §10, bit for bit. The hashes below are of the runs of the model before §10
//! (commit 04831e7, the ideal model only), made by this same test on that code; they cover the
//! outputs the FMU had then, on the 5 ms grid, in both modes.

use c3p_model::{simulate, Grid, InputSet, ModelParams, Outputs};

/// FNV-1a over the bits of the outputs of before §10.
fn hash(run: &[Outputs]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for o in run {
        let groups: [&[f64]; 17] = [
            &o.pose,
            &o.v,
            &o.v_body,
            &o.a,
            &o.theta_s,
            &o.theta_s_dot,
            &o.theta_s_ddot,
            &o.theta_x,
            &o.theta_x_dot,
            &o.theta_x_ddot,
            &o.tau_applied,
            std::slice::from_ref(&o.det_j_inx),
            std::slice::from_ref(&o.kinetic_energy),
            std::slice::from_ref(&o.power),
            &o.v_ref_eff,
            &o.e_int,
            &o.der_e_int,
        ];
        groups.iter().flat_map(|g| g.iter()).for_each(|&x| eat(x));
    }
    h
}

/// (id, mode, θs0 in degrees, K_p = K_i, t_end, reference segments (t_start, v_ref, a_ref), torques)
type Case = (&'static str, i32, [f64; 3], f64, f64, Vec<(f64, [f64; 3], [f64; 3])>, [f64; 3]);

fn cases() -> Vec<Case> {
    let ramp = |axis: usize| {
        let (mut a, mut v) = ([0.0; 3], [0.0; 3]);
        a[axis] = 0.17;
        v[axis] = 0.17 * 3.2;
        vec![(0.0, [0.0; 3], a), (3.2, v, [0.0; 3])]
    };
    let step = vec![(0.0, [0.5, 0.5, 0.0], [0.0; 3])];
    vec![
        ("fig6a", 1, [0.0, 0.0, 0.0], 0.0, 6.0, ramp(1), [0.0; 3]),
        ("fig6b", 1, [45.0, -45.0, 90.0], 0.0, 6.0, ramp(1), [0.0; 3]),
        ("fig7", 1, [45.0, -45.0, 90.0], 4.0, 10.0, ramp(0), [0.0; 3]),
        ("fig7p", 1, [45.0, -45.0, 89.0], 4.0, 10.0, ramp(0), [0.0; 3]),
        ("fig9", 1, [135.0; 3], 4.0, 8.0, step.clone(), [0.0; 3]),
        ("fig9p", 1, [135.0, 135.5, 134.5], 4.0, 8.0, step, [0.0; 3]),
        ("torques", 0, [135.0, 135.5, 134.5], 0.0, 3.0, Vec::new(), [0.3, -0.2, 0.25]),
    ]
}

fn run(case: &Case) -> Vec<Outputs> {
    let (_, mode, ts, k, t_end, segments, tau) = case;
    let mut mp = ModelParams { mode: *mode, k_p: *k, k_i: *k, ..ModelParams::default() };
    for (i, t) in mp.theta_s_0.iter_mut().enumerate() {
        *t = ts[i.min(2)].to_radians();
    }
    let dt = 0.005;
    let grid = Grid::new(0.0, *t_end, dt).unwrap();
    let drive = |t: f64, _: &Outputs| match segments.iter().find(|s| (s.0 - t).abs() < 0.5 * dt) {
        Some(s) => InputSet { v_ref: Some(s.1), a_ref: Some(s.2), tau: Some(*tau) },
        None if t == 0.0 => InputSet { tau: Some(*tau), ..InputSet::default() },
        None => InputSet::default(),
    };
    simulate(&mp, &grid, drive).unwrap().outputs
}

/// The runs of the model before §10.
const BEFORE: [(&str, u64); 7] = [
    ("fig6a", 0xbf0c80015a60e698),
    ("fig6b", 0x71384d5b42f42e2c),
    ("fig7", 0x3f6b840c39408d65),
    ("fig7p", 0x0b02d75ca9981121),
    ("fig9", 0x91c85be44ab3d990),
    ("fig9p", 0x57ab986aef4bf8ed),
    ("torques", 0xb5719a88e3d3397b),
];

#[test]
fn the_defaults_give_the_runs_of_before_section_10_bit_for_bit() {
    let got: Vec<(&str, u64)> = cases().iter().map(|c| (c.0, hash(&run(c)))).collect();
    for (id, h) in &got {
        println!("    (\"{id}\", 0x{h:016x}),"); // the table's lines, should the model change on purpose
    }
    assert_eq!(got, BEFORE.to_vec());
}
