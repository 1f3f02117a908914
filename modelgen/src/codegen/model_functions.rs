//! The functions of the model proper, one emitter each: the caster Jacobians, `M_r` and `h_r`,
//! the right-hand side, the inverse-dynamics terms, the loop-closure residual, the energy, `M`
//! and the Coriolis vector of the full coordinates.

use super::function::{assemble, finish, matrix_tokens, setup, vector_tokens};
use super::function::{Func, Rates};
use crate::ir::Node;
use crate::mech;
use crate::model::Model;
use crate::prepare::Prepared;
use quote::{format_ident, quote};

pub(super) fn jacobian_rows(model: &Model, prep: &mut Prepared, rows: &[usize], doc: &str, name: &str) -> Func {
    let mut lw = setup(model, Rates::None);
    let m: Vec<Vec<Node>> = rows.iter().map(|&j| (0..3).map(|k| lw.poly(model.s[j][k])).collect()).collect();
    let flat: Vec<Node> = m.iter().flatten().copied().collect();
    let (stmts, ret, ops) = finish(&lw, prep, &flat, |r| matrix_tokens(r, &m));
    let name = format_ident!("{}", name);
    Func {
        tokens: quote! {
            #[doc = #doc]
            pub fn #name(p: &PreparedParams, q: &[f64; N_Q]) -> [[f64; 3]; N_CASTERS] { #(#stmts)* #ret }
        },
        ops,
    }
}

pub(super) fn mr_hr(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup(model, Rates::Reduced);
    let (mr, hr) = assemble(&mut lw, model);
    let mut outs: Vec<Node> = mr.iter().flatten().copied().collect();
    outs.extend(hr);
    let mrv: Vec<Vec<Node>> = mr.iter().map(|r| r.to_vec()).collect();
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let m = matrix_tokens(r, &mrv);
        let h = vector_tokens(r, &hr);
        quote!((#m, #h))
    });
    Func {
        tokens: quote! {
            /// Reduced mass matrix `M_r(q)` and bias `h_r(q, ṗ)` of `M_r p̈ + h_r = J_inxᵀ τ` (spec §5).
            pub fn mr_hr(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> ([[f64; 3]; 3], [f64; 3]) { #(#stmts)* #ret }
        },
        ops,
    }
}

pub(super) fn rhs(model: &Model, prep: &mut Prepared) -> Func {
    let n = model.n_casters();
    let ts = model.robot.theta_s.clone();
    let tx = model.robot.theta_x.clone();
    let (tsd_syms, txd_syms): (Vec<_>, Vec<_>) = {
        let sys = &model.robot.system;
        (ts.iter().map(|&j| sys.coords[j].qdot).collect(), tx.iter().map(|&j| sys.coords[j].qdot).collect())
    };
    let mut lw = setup(model, Rates::Reduced);
    let (mr, hr) = mech::reduced_dynamics(&mut lw, &model.proj);
    let nu = hr.len();
    let jx: Vec<Vec<Node>> = tx.iter().map(|&j| (0..nu).map(|k| lw.poly(model.s[j][k])).collect()).collect();
    let tau: Vec<Node> = (0..n).map(|i| lw.ir.input(&format!("tau[{i}]"))).collect();
    let b = mech::torque_balance(&mut lw.ir, &jx, &tau, &hr);
    let pdd = mech::solve_spd(&mut lw.ir, &mr, &b);
    let definition = |s| model.dependent_rates.iter().find(|d| d.0 == s).expect("dependent rate").1;
    let tsd: Vec<Node> = tsd_syms.iter().map(|&s| lw.poly(definition(s))).collect();
    let txd: Vec<Node> = txd_syms.iter().map(|&s| lw.poly(definition(s))).collect();
    let mut outs = pdd.to_vec();
    outs.extend(&tsd);
    outs.extend(&txd);
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let a = vector_tokens(r, &pdd);
        let s = vector_tokens(r, &tsd);
        let x = vector_tokens(r, &txd);
        quote!(Rhs { pdd: #a, theta_s_dot: #s, theta_x_dot: #x })
    });
    Func {
        tokens: quote! {
            /// The right-hand side: `p̈ = M_r⁻¹ (J_inxᵀ τ − h_r)` (solved by the adjugate), `θ̇s = J_ins ṗ`, `θ̇x = J_inx ṗ`.
            pub fn rhs(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3], tau: &[f64; N_CASTERS]) -> Rhs { #(#stmts)* #ret }
        },
        ops,
    }
}

/// J_inx, J_ins, M_r and h_r from one emission graph, so the trigonometry and the shared
/// subexpressions are computed once (what the closed loop needs at every stage).
pub(super) fn dynamics_terms(model: &Model, prep: &mut Prepared) -> Func {
    let tx = model.robot.theta_x.clone();
    let ts = model.robot.theta_s.clone();
    let mut lw = setup(model, Rates::Reduced);
    let (mr, hr) = assemble(&mut lw, model);
    let jx: Vec<Vec<Node>> = tx.iter().map(|&j| (0..3).map(|k| lw.poly(model.s[j][k])).collect()).collect();
    let js: Vec<Vec<Node>> = ts.iter().map(|&j| (0..3).map(|k| lw.poly(model.s[j][k])).collect()).collect();
    let mut outs: Vec<Node> = mr.iter().flatten().copied().collect();
    outs.extend(hr);
    outs.extend(jx.iter().flatten());
    outs.extend(js.iter().flatten());
    let mrv: Vec<Vec<Node>> = mr.iter().map(|r| r.to_vec()).collect();
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let m = matrix_tokens(r, &mrv);
        let h = vector_tokens(r, &hr);
        let x = matrix_tokens(r, &jx);
        let s = matrix_tokens(r, &js);
        quote!(Terms { j_inx: #x, j_ins: #s, m_r: #m, h_r: #h })
    });
    Func {
        tokens: quote! {
            /// `J_inx`, `J_ins`, `M_r` and `h_r` in one pass (shared trigonometry and subexpressions).
            pub fn dynamics_terms(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> Terms { #(#stmts)* #ret }
        },
        ops,
    }
}

pub(super) fn g_cs(model: &mut Model, prep: &mut Prepared) -> Func {
    let exprs = model.g_cs_rows();
    let mut lw = setup(model, Rates::Reduced);
    let outs: Vec<Node> = exprs.iter().map(|&e| lw.poly(e)).collect();
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| vector_tokens(r, &outs));
    Func {
        tokens: quote! {
            /// `g_cs(q, ṗ)` of eq. (7): `[q̈x; q̈s] = [J_inx; J_ins] p̈ − g_cs`, rows `[wheel; steer]`.
            pub fn g_cs(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> [f64; 2 * N_CASTERS] { #(#stmts)* #ret }
        },
        ops,
    }
}

pub(super) fn kinetic_energy(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup(model, Rates::Reduced);
    let t = lw.poly(model.t);
    let (stmts, ret, ops) = finish(&lw, prep, &[t], |r| r(t));
    Func {
        tokens: quote! {
            /// Kinetic energy `T` (J) on the constraint manifold (`q̇ = S(q) ṗ`).
            pub fn kinetic_energy(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> f64 { #(#stmts)* #ret }
        },
        ops,
    }
}

pub(super) fn mass_matrix(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup(model, Rates::None);
    let m: Vec<Vec<Node>> = model.m.iter().map(|row| row.iter().map(|&e| lw.poly(e)).collect()).collect();
    let flat: Vec<Node> = m.iter().flatten().copied().collect();
    let (stmts, ret, ops) = finish(&lw, prep, &flat, |r| matrix_tokens(r, &m));
    Func {
        tokens: quote! {
            /// Unconstrained mass matrix `M(q) = ∂²T/∂q̇²` of eq. (12), coordinates `(X, Y, φ, θs…, θx…)`.
            pub fn mass_matrix(p: &PreparedParams, q: &[f64; N_Q]) -> [[f64; N_Q]; N_Q] { #(#stmts)* #ret }
        },
        ops,
    }
}

pub(super) fn coriolis(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup(model, Rates::Full);
    let g: Vec<Node> = model.g.iter().map(|&e| lw.poly(e)).collect();
    let (stmts, ret, ops) = finish(&lw, prep, &g, |r| vector_tokens(r, &g));
    Func {
        tokens: quote! {
            /// `G(q, q̇) = (∂(M q̇)/∂q) q̇ − ∂T/∂q` of eq. (12).
            pub fn coriolis(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q]) -> [f64; N_Q] { #(#stmts)* #ret }
        },
        ops,
    }
}
