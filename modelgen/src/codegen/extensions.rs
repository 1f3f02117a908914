//! The functions only the real model (c3p-model.md §10) has: the static normal loads and the
//! power the generalized forces dissipate, with its gradient (for the exact tangent of the
//! `power_dissipated` output).

use super::function::{finish, setup, vector_tokens, Func, Rates};
use crate::ir::Node;
use crate::model::Model;
use crate::prepare::Prepared;
use quote::quote;

pub(super) fn normal_loads(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup(model, Rates::None);
    let n: Vec<Node> = model.robot.normal_loads.iter().map(|&e| lw.poly(e)).collect();
    let (stmts, ret, ops) = finish(&lw, prep, &n, |r| vector_tokens(r, &n));
    Func {
        tokens: quote! {
            /// The static normal loads `N_i` (N) of c3p-model.md §10.2 (parameters only).
            pub fn normal_loads(p: &PreparedParams) -> [f64; N_CASTERS] { #(#stmts)* #ret }
        },
        ops,
    }
}

/// `P_diss = −Q·q̇` and its partials in `q` and `ṗ` (through the dependent rates).
pub(super) fn dissipated_power(model: &mut Model, prep: &mut Prepared) -> Func {
    let e = model.robot.dissipated_power;
    let (q, u) = (model.coordinate_syms(), model.speed_syms());
    let d_dq: Vec<_> = q.iter().map(|&s| model.total_partial(e, s)).collect();
    let d_dpdot: Vec<_> = u.iter().map(|&s| model.total_partial(e, s)).collect();
    let mut lw = setup(model, Rates::Reduced);
    let value = lw.poly(e);
    let dq: Vec<Node> = d_dq.iter().map(|&x| lw.poly(x)).collect();
    let dp: Vec<Node> = d_dpdot.iter().map(|&x| lw.poly(x)).collect();
    let mut outs = vec![value];
    outs.extend(&dq);
    outs.extend(&dp);
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let v = r(value);
        let a = vector_tokens(r, &dq);
        let b = vector_tokens(r, &dp);
        quote!((#v, #a, #b))
    });
    Func {
        tokens: quote! {
            /// The power the generalized forces dissipate, `P_diss = −Q·q̇` (W, ≥ 0), and its
            /// partials `∂P_diss/∂q`, `∂P_diss/∂ṗ` (c3p-model.md §10.2).
            pub fn dissipated_power(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> (f64, [f64; N_Q], [f64; 3]) { #(#stmts)* #ret }
        },
        ops,
    }
}
