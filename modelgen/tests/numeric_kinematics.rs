//! The robot's kinematics evaluated numerically, without the generator: the same
//! [`Caster`] code that builds the symbolic model, run on `f64` and on dual numbers
//! (value + rate, so positions come with their velocities), against the closed forms of
//! c3p-model.md §1 and §2.1.

#![allow(non_snake_case)] // Drake monograms: p_NC is the position of C in N

mod common;
use common::*;
use modelgen::planar::V2;
use modelgen::robot::{Caster, Geometry};
use modelgen::scalar::Scalar;
use std::ops::{Add, Mul, Neg, Sub};

/// A dual number `v + d ε` (ε² = 0): evaluating with `d = q̇` carries `d/dt` along.
#[derive(Clone, Copy, Debug)]
struct Dual {
    v: f64,
    d: f64,
}

fn c(v: f64) -> Dual {
    Dual { v, d: 0.0 }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual { v: self.v + o.v, d: self.d + o.d }
    }
}
impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual { v: self.v - o.v, d: self.d - o.d }
    }
}
impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual { v: self.v * o.v, d: self.d * o.v + self.v * o.d }
    }
}
impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual { v: -self.v, d: -self.d }
    }
}
impl Mul<V2<Dual>> for Dual {
    type Output = V2<Dual>;
    fn mul(self, v: V2<Dual>) -> V2<Dual> {
        v * self
    }
}
impl Scalar for Dual {
    fn sin(self) -> Dual {
        Dual { v: self.v.sin(), d: self.d * self.v.cos() }
    }
    fn cos(self) -> Dual {
        Dual { v: self.v.cos(), d: -self.d * self.v.sin() }
    }
}

/// The lengths of the C3P description.
fn lengths() -> Geometry<f64> {
    let p = c3p().parameters;
    Geometry {
        h: p.value("h").unwrap(),
        d: p.value("d").unwrap(),
        r: p.value("r").unwrap(),
        e_l: p.value("e_l").unwrap(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-13 * (1.0 + b.abs())
}

#[test]
fn positions_are_the_closed_forms_of_the_spec() {
    let p = lengths();
    let g = Geometry { h: p.h, d: p.d, r: p.r, e_l: p.e_l };
    let mut rng = Rng::new(3);
    for _ in 0..100 {
        let (x, y, phi, alpha, ts) = (
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(-4.0, 4.0),
            rng.range(0.0, 6.3),
            rng.range(-7.0, 7.0),
        );
        let cst = Caster::new(&g, V2::new(x, y), phi, alpha, ts);
        let beta = phi + ts;
        // H = (X, Y) + h (cos(φ+α), sin(φ+α)); w = (−sin β, cos β); a = (cos β, sin β); C = H − d w.
        let (hx, hy) = (x + p.h * (phi + alpha).cos(), y + p.h * (phi + alpha).sin());
        let (wx, wy) = (-beta.sin(), beta.cos());
        assert!(close(cst.p_NH.x, hx) && close(cst.p_NH.y, hy));
        assert!(close(cst.w_L.x, wx) && close(cst.w_L.y, wy));
        assert!(close(cst.a_L.x, beta.cos()) && close(cst.a_L.y, beta.sin()));
        assert!(close(cst.p_NC.x, hx - p.d * wx) && close(cst.p_NC.y, hy - p.d * wy));
        assert!(close(cst.p_NLo.x, hx - p.e_l * p.d * wx) && close(cst.p_NLo.y, hy - p.e_l * p.d * wy));
    }
}

#[test]
fn the_spec_jacobians_satisfy_the_no_slip_constraints_of_the_description() {
    let p = lengths();
    let g = Geometry { h: c(p.h), d: c(p.d), r: c(p.r), e_l: c(p.e_l) };
    let mut rng = Rng::new(5);
    for _ in 0..200 {
        let (x, y, phi) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-4.0, 4.0));
        let pdot = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.5, 1.5)];
        let (alpha, ts) = (rng.range(0.0, 6.3), rng.range(-7.0, 7.0));
        // Eqs (2), (3): θ̇x = J_inx ṗ, θ̇s = J_ins ṗ.
        let (sb, cb) = (phi + ts).sin_cos();
        let j_inx = [-sb / p.r, cb / p.r, p.h * (alpha - ts).cos() / p.r];
        let j_ins = [-cb / p.d, -sb / p.d, (p.h * (alpha - ts).sin() - p.d) / p.d];
        let rate = |j: [f64; 3]| j[0] * pdot[0] + j[1] * pdot[1] + j[2] * pdot[2];
        let (tsd, txd) = (rate(j_ins), rate(j_inx));
        let p_NP = V2::new(Dual { v: x, d: pdot[0] }, Dual { v: y, d: pdot[1] });
        let phi_d = Dual { v: phi, d: pdot[2] };
        let cst = Caster::new(&g, p_NP, phi_d, c(alpha), Dual { v: ts, d: tsd });
        let v_NC = cst.p_NC.map(|e| c(e.d));
        let [rolling, lateral] = cst.no_slip(&g, v_NC, c(txd));
        assert!(rolling.v.abs() < 1e-12 && lateral.v.abs() < 1e-12, "residuals {} {}", rolling.v, lateral.v);
        // §2.1: v_C = v_H + (φ̇ + θ̇s) d a, and the wheel centre moves along w only.
        let v_NH = cst.p_NH.map(|e| e.d);
        let omega = pdot[2] + tsd;
        let a = cst.a_L.map(|e| e.v);
        assert!(close(v_NC.x.v, v_NH.x + omega * p.d * a.x) && close(v_NC.y.v, v_NH.y + omega * p.d * a.y));
    }
}
