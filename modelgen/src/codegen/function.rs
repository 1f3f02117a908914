//! What every emitter shares: binding the inputs of a function (parameters, coordinates,
//! rates) in a fresh emission graph, the method code of [`crate::mech`] on fixed-size arrays,
//! and finishing a function (its statements, the returned value, its operation counts, the
//! parameter-only work hoisted into `Params::prepare`).

use crate::description::Description;
use crate::emit;
use crate::ir::{Ir, Node};
use crate::lower::Lower;
use crate::mech;
use crate::model::Model;
use crate::prepare::{ParamInput, Prepared};
use proc_macro2::TokenStream;
use quote::quote;

/// Which rates a function takes as inputs.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Rates {
    /// Independent speeds `pdot[k]`; dependent rates computed from them.
    Reduced,
    /// Every coordinate rate is an input `qdot[k]`.
    Full,
    /// No rates at all.
    None,
}

/// How the per-state functions read physical parameter `field`.
fn param_source(field: &str) -> String {
    format!("p.params.{field}")
}

/// The physical parameters as [`Prepared`] sees them.
pub(crate) fn param_inputs(desc: &Description) -> Vec<ParamInput> {
    desc.parameters
        .physical
        .iter()
        .map(|p| ParamInput { field: p.field(), state_source: param_source(&p.field()), name: p.name.clone() })
        .collect()
}

pub(crate) fn setup<'a>(model: &'a Model, rates: Rates) -> Lower<'a> {
    let ctx = &model.ctx;
    let mut lw = Lower::new(ctx);
    for (param, sym) in &model.robot.params {
        lw.bind_input(*sym, &param_source(&param.field()));
    }
    let sys = &model.robot.system;
    for (k, c) in sys.coords.iter().enumerate() {
        lw.bind_input(c.q, &format!("q[{k}]"));
    }
    match rates {
        Rates::Full => {
            for (k, c) in sys.coords.iter().enumerate() {
                lw.bind_input(c.qdot, &format!("qdot[{k}]"));
            }
        }
        Rates::Reduced => {
            for (k, &i) in sys.independent.iter().enumerate() {
                lw.bind_input(sys.coords[i].qdot, &format!("pdot[{k}]"));
            }
            for &(s, d) in model.dependent_rates.iter().chain(&model.group_speeds) {
                let n = lw.poly(d);
                lw.bind_node(s, n);
            }
        }
        Rates::None => {}
    }
    lw
}

/// [`mech::reduced_dynamics`] in the emission graph, as the fixed-size arrays of the emitters.
pub(crate) fn assemble(lw: &mut Lower, model: &Model) -> ([[Node; 3]; 3], [Node; 3]) {
    let (mr, hr) = mech::reduced_dynamics(lw, &model.proj);
    (mr.iter().map(|r| array3(r)).collect::<Vec<_>>().try_into().expect("3 speeds"), array3(&hr))
}

pub(crate) fn array3(v: &[Node]) -> [Node; 3] {
    v.try_into().expect("3 speeds")
}

/// [`mech::torque_balance`] in the emission graph.
pub(crate) fn torque_balance(ir: &mut Ir, jx: &[Vec<Node>], tau: &[Node], hr: &[Node; 3]) -> [Node; 3] {
    array3(&mech::torque_balance(ir, jx, tau, hr))
}

/// [`mech::solve_spd`] in the emission graph for the 3×3 `M_r`.
pub(crate) fn solve_spd3(ir: &mut Ir, m: &[[Node; 3]; 3], b: &[Node; 3]) -> [Node; 3] {
    let rows: Vec<Vec<Node>> = m.iter().map(|r| r.to_vec()).collect();
    array3(&mech::solve_spd(ir, &rows, b))
}

/// Operations of one function: per state evaluation, and hoisted into `Params::prepare`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FuncOps {
    pub(crate) per_state: usize,
    pub(crate) prepare: usize,
}

pub(crate) struct Func {
    pub(crate) tokens: TokenStream,
    pub(crate) ops: FuncOps,
}

/// The statements and the returned expression of the function computing `outputs`, its
/// parameter-only work hoisted into `prep`.
pub(crate) fn finish(
    lw: &Lower,
    prep: &mut Prepared,
    outputs: &[Node],
    build: impl Fn(&dyn Fn(Node) -> TokenStream) -> TokenStream,
) -> (Vec<TokenStream>, TokenStream, FuncOps) {
    let hoisted = prep.hoist(&lw.ir, outputs);
    let body = emit::body(&lw.ir, outputs, &hoisted, emit::Trig::Checked);
    let r = |n: Node| body.refer(&lw.ir, n);
    let ret = build(&r);
    let per_state = lw.ir.op_count_to(outputs, &|n| hoisted.contains_key(&n));
    let prepare = lw.ir.op_count(outputs) - per_state;
    (body.stmts, ret, FuncOps { per_state, prepare })
}

pub(crate) fn matrix_tokens(r: &dyn Fn(Node) -> TokenStream, m: &[Vec<Node>]) -> TokenStream {
    let rows = m.iter().map(|row| {
        let xs = row.iter().map(|&n| r(n));
        quote!([#(#xs),*])
    });
    quote!([#(#rows),*])
}

pub(crate) fn vector_tokens(r: &dyn Fn(Node) -> TokenStream, v: &[Node]) -> TokenStream {
    let xs = v.iter().map(|&n| r(n));
    quote!([#(#xs),*])
}
