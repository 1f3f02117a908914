//! Emits `generated/src/c3p.rs`: the functions of the model as straight-line
//! Rust, formatted by prettyplease, with a header giving the description's
//! hash and the operation counts. Byte-for-byte deterministic.
//!
//! Every function takes the prepared parameters (`p: &PreparedParams`, see [`crate::prepare`]):
//! its parameter-only work is done once in `Params::prepare`, and its operation count is the
//! work per state evaluation, with the hoisted part counted apart.

use crate::description::{Description, PHYSICAL};
use crate::emit;
use crate::{codegen_jacobian, codegen_loop_jacobian};
use crate::ir::{Ir, Node};
use crate::lower::Lower;
use crate::model::Model;
use crate::prepare::{ParamInput, Prepared};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use sha2::{Digest, Sha256};

/// Operation counts of the emitted functions (after CSE): per state evaluation in `rows`, the
/// parameter-only work hoisted into `Params::prepare` in `prepare_rows` (per function; shared
/// values counted in each function that reads them) and `prepare` (all of `Params::prepare`).
#[derive(Clone, Debug, Default)]
pub struct OpCounts {
    pub rows: Vec<(String, usize)>,
    pub prepare_rows: Vec<(String, usize)>,
    pub prepare: usize,
}

impl OpCounts {
    /// Operations of `name` per state evaluation.
    pub fn get(&self, name: &str) -> usize {
        self.rows.iter().find(|(n, _)| n == name).map(|r| r.1).unwrap_or(0)
    }

    /// Operations of `name` hoisted into `Params::prepare`.
    pub fn prepare_of(&self, name: &str) -> usize {
        self.prepare_rows.iter().find(|(n, _)| n == name).map(|r| r.1).unwrap_or(0)
    }
}

pub struct Generated {
    pub source: String,
    pub ops: OpCounts,
    pub description_hash: String,
    pub model_hash: String,
}

#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Rates {
    /// Independent speeds `pdot[k]`; dependent rates computed from them.
    Reduced,
    /// Every coordinate rate is an input `qdot[k]`.
    Full,
    /// No rates at all.
    None,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// How the per-state functions read physical parameter `field`.
fn param_source(field: &str) -> String {
    format!("p.params.{field}")
}

/// The physical parameters as [`Prepared`] sees them.
fn param_inputs() -> Vec<ParamInput> {
    PHYSICAL
        .iter()
        .map(|(f, fmu, _)| ParamInput { field: f.to_string(), state_source: param_source(f), name: fmu.to_string() })
        .collect()
}

pub(crate) fn setup<'a>(model: &'a Model, rates: Rates) -> Lower<'a> {
    let ctx = &model.ctx;
    let mut lw = Lower::new(ctx);
    for (field, sym) in &model.robot.params {
        lw.bind_input(*sym, &param_source(field));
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

/// `M_r = Σ_g K_g b_g b_gᵀ` and `h_r = Σ_g b_g s_g` in the emission graph, each sum over the
/// groups as a balanced tree (depth log₂ of the number of groups, not the number).
pub(crate) fn assemble(lw: &mut Lower, model: &Model) -> ([[Node; 3]; 3], [Node; 3]) {
    let mut mr_terms: [[Vec<Node>; 3]; 3] = Default::default();
    let mut hr_terms: [Vec<Node>; 3] = Default::default();
    for g in &model.proj.groups {
        let k = lw.poly(g.inertia);
        let b: Vec<Node> = g.base.iter().map(|&e| lw.poly(e)).collect();
        let s = lw.poly(g.bias);
        for j in 0..3 {
            let kb = lw.ir.mul(k, b[j]);
            for i in 0..=j {
                let t = lw.ir.mul(b[i], kb);
                mr_terms[i][j].push(t);
            }
            let t = lw.ir.mul(b[j], s);
            hr_terms[j].push(t);
        }
    }
    let zero = lw.ir.constant(0.0);
    let mut mr = [[zero; 3]; 3];
    for j in 0..3 {
        for i in 0..=j {
            mr[i][j] = lw.ir.sum(&mr_terms[i][j]);
            mr[j][i] = mr[i][j];
        }
    }
    let hr = std::array::from_fn(|j| lw.ir.sum(&hr_terms[j]));
    (mr, hr)
}

/// `J_inxᵀ τ − h_r`, with `h_r` (the last of the terms to be known) subtracted last.
pub(crate) fn torque_balance(ir: &mut Ir, jx: &[Vec<Node>], tau: &[Node], hr: &[Node; 3]) -> [Node; 3] {
    std::array::from_fn(|k| {
        let terms: Vec<Node> = jx.iter().zip(tau).map(|(row, &t)| ir.mul(row[k], t)).collect();
        let s = ir.sum(&terms);
        ir.sub(s, hr[k])
    })
}

/// The solve of the symmetric positive definite 3×3 system `M x = b` by the adjugate,
/// `x = (adj(M)/det M) b`: the six cofactors are independent and there is one division, so the
/// chain of dependent operations is much shorter than an unrolled `LDLᵀ`'s (three divisions, one
/// after the other), which is what the time of `rhs` follows. Several right-hand sides share
/// the cofactors and `1/det M`. `M_r` is well conditioned (its eigenvalues are at least the
/// platform's mass and inertia), so the two agree to rounding.
pub(crate) fn solve_spd3(ir: &mut Ir, m: &[[Node; 3]; 3], b: &[Node; 3]) -> [Node; 3] {
    let mut cofactor = |(i, j): (usize, usize), (k, l): (usize, usize)| {
        let x = ir.mul(m[i][j], m[k][l]);
        let y = ir.mul(m[i][l], m[k][j]);
        ir.sub(x, y)
    };
    // adj(M)[r][c] = C[c][r] = C[r][c] (M symmetric), C[r][c] from the minors of rows ≠ r.
    let c00 = cofactor((1, 1), (2, 2));
    let c01 = cofactor((1, 2), (2, 0));
    let c02 = cofactor((1, 0), (2, 1));
    let c11 = cofactor((0, 0), (2, 2));
    let c12 = cofactor((0, 2), (1, 0));
    let c22 = cofactor((0, 0), (1, 1));
    let adj = [[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]];
    let dot = |ir: &mut Ir, a: &[Node; 3], v: &[Node; 3]| {
        let t0 = ir.mul(a[0], v[0]);
        let t1 = ir.mul(a[1], v[1]);
        let t2 = ir.mul(a[2], v[2]);
        let s = ir.add(t0, t1);
        ir.add(s, t2)
    };
    let det = dot(ir, &m[0], &adj[0]);
    let inv_det = ir.recip(det);
    // M⁻¹ = adj(M)/det M, ready before b (the bias comes last): x = M⁻¹ b.
    let inv = adj.map(|row| row.map(|c| ir.mul(c, inv_det)));
    std::array::from_fn(|r| dot(ir, &inv[r], b))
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

fn jacobian_rows(model: &Model, prep: &mut Prepared, rows: &[usize], doc: &str, name: &str) -> Func {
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

fn mr_hr(model: &Model, prep: &mut Prepared) -> Func {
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

fn rhs(model: &Model, prep: &mut Prepared) -> Func {
    let n = model.n_casters();
    let ts = model.robot.theta_s.clone();
    let tx = model.robot.theta_x.clone();
    let (tsd_syms, txd_syms): (Vec<_>, Vec<_>) = {
        let sys = &model.robot.system;
        (ts.iter().map(|&j| sys.coords[j].qdot).collect(), tx.iter().map(|&j| sys.coords[j].qdot).collect())
    };
    let mut lw = setup(model, Rates::Reduced);
    let (mr, hr) = assemble(&mut lw, model);
    let jx: Vec<Vec<Node>> = tx.iter().map(|&j| (0..3).map(|k| lw.poly(model.s[j][k])).collect()).collect();
    let tau: Vec<Node> = (0..n).map(|i| lw.ir.input(&format!("tau[{i}]"))).collect();
    let b = torque_balance(&mut lw.ir, &jx, &tau, &hr);
    let pdd = solve_spd3(&mut lw.ir, &mr, &b);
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
fn dynamics_terms(model: &Model, prep: &mut Prepared) -> Func {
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

fn g_cs(model: &mut Model, prep: &mut Prepared) -> Func {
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

fn kinetic_energy(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup(model, Rates::Reduced);
    let t = lw.poly(model.t);
    let (stmts, ret, ops) = finish(&lw, prep, &[t], |r| r(t));
    Func {
        tokens: quote! {
            /// Kinetic energy `T` [J] on the constraint manifold (`q̇ = S(q) ṗ`).
            pub fn kinetic_energy(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> f64 { #(#stmts)* #ret }
        },
        ops,
    }
}

fn mass_matrix(model: &Model, prep: &mut Prepared) -> Func {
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

fn coriolis(model: &Model, prep: &mut Prepared) -> Func {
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

/// Derives the model of `desc` and emits the Rust source of `c3p.rs`.
pub fn generate(desc: &Description, desc_bytes: &[u8], source_name: &str) -> Result<Generated, String> {
    let mut model = Model::derive(desc)?;
    let n = model.n_casters();
    // The cost of M_r + h_r as the plain projection SᵀMS, Sᵀ(MṠṗ + G) would evaluate it,
    // term by term: what factoring and CSE start from.
    let (mr_plain, hr_plain) = model.reduced_plain();
    let expanded: usize = mr_plain.iter().flatten().chain(&hr_plain).map(|&e| model.ctx.naive_ops(e)).sum();
    let ts = model.robot.theta_s.clone();
    let tx = model.robot.theta_x.clone();
    let parts = model.partials();
    // The functions in the order of the file; the prepared fields are numbered in this order.
    let prep = &mut Prepared::new(param_inputs());
    let j_inx_doc = "Wheel Jacobian `J_inx(q)` of eq. (2), world frame: `θ̇x = J_inx ṗ`.";
    let j_ins_doc = "Steering Jacobian `J_ins(q)` of eq. (3), world frame: `θ̇s = J_ins ṗ`.";
    let mut funcs: Vec<(&str, Func)> = vec![
        ("j_inx", jacobian_rows(&model, prep, &tx, j_inx_doc, "j_inx")),
        ("j_ins", jacobian_rows(&model, prep, &ts, j_ins_doc, "j_ins")),
        ("mr_hr", mr_hr(&model, prep)),
        ("rhs", rhs(&model, prep)),
        ("dynamics_terms", dynamics_terms(&model, prep)),
        ("g_cs", g_cs(&mut model, prep)),
    ];
    let rhs_jac = codegen_jacobian::rhs_jacobian(&model, &parts, prep);
    let terms_jac = codegen_jacobian::terms_jacobian(&model, &parts, prep);
    let loop_jac = codegen_loop_jacobian::loop_jacobian(&model, &parts, prep);
    let param_deps = codegen_jacobian::parameter_dependencies(&mut model, &parts);
    let patterns = [rhs_jac.pattern, terms_jac.pattern, loop_jac.pattern, param_deps];
    funcs.extend([
        ("rhs_jacobian", rhs_jac.func),
        ("terms_jacobian", terms_jac.func),
        ("loop_jacobian", loop_jac.func),
        ("kinetic_energy", kinetic_energy(&model, prep)),
        ("mass_matrix", mass_matrix(&model, prep)),
        ("coriolis", coriolis(&model, prep)),
    ]);
    let mut ops = OpCounts {
        rows: funcs.iter().map(|(n, f)| (n.to_string(), f.ops.per_state)).collect(),
        prepare_rows: funcs.iter().map(|(n, f)| (n.to_string(), f.ops.prepare)).collect(),
        prepare: prep.op_count(),
    };
    ops.rows.push(("mr_hr_expanded".to_string(), expanded));
    let bodies = funcs.iter().map(|(_, f)| emit::checked_trig(f.tokens.clone()));
    let prepared = prep.tokens();
    let functions = quote!(#prepared #(#bodies)*);
    let model_hash = hex(&Sha256::digest(functions.to_string().as_bytes()));
    let description_hash = hex(&Sha256::digest(desc_bytes));

    let alpha: Vec<TokenStream> = model.robot.alpha.iter().map(|&a| emit::float_literal(a)).collect();
    let fields: Vec<_> = PHYSICAL
        .iter()
        .map(|(f, fmu, unit)| {
            let id = format_ident!("{}", f);
            let doc = format!("`{fmu}` [{unit}]");
            quote!(#[doc = #doc] pub #id: f64,)
        })
        .collect();
    let defaults: Vec<_> = PHYSICAL
        .iter()
        .map(|(f, _, _)| {
            let id = format_ident!("{}", f);
            let v = emit::float_literal(desc.parameters.physical(f));
            quote!(#id: #v,)
        })
        .collect();
    let n_q = proc_macro2::Literal::usize_unsuffixed(3 + 2 * n);
    let mr_hr_ops = proc_macro2::Literal::usize_unsuffixed(ops.get("mr_hr"));
    let rhs_ops = proc_macro2::Literal::usize_unsuffixed(ops.get("rhs"));
    let mr_hr_prepare_ops = proc_macro2::Literal::usize_unsuffixed(ops.prepare_of("mr_hr"));
    let rhs_prepare_ops = proc_macro2::Literal::usize_unsuffixed(ops.prepare_of("rhs"));
    let rhs_jac_ops = proc_macro2::Literal::usize_unsuffixed(ops.get("rhs_jacobian"));
    let terms_jac_ops = proc_macro2::Literal::usize_unsuffixed(ops.get("terms_jacobian"));
    let loop_jac_ops = proc_macro2::Literal::usize_unsuffixed(ops.get("loop_jacobian"));
    let n_lit = proc_macro2::Literal::usize_unsuffixed(n);
    let name = &desc.name;
    let jacobian_types = codegen_jacobian::types();
    let loop_types = codegen_loop_jacobian::types();
    let sin_cos_kernel = crate::sin_cos::kernel();
    let file = quote! {
        #![allow(unused_variables, clippy::all)]
        /// Number of casters.
        pub const N_CASTERS: usize = #n_lit;
        /// Number of generalized coordinates `(X, Y, φ, θs_1..N, θx_1..N)`.
        pub const N_Q: usize = #n_q;
        /// Hip angles `α_i` [rad] in the platform frame, baked in from the description.
        pub const ALPHA: [f64; N_CASTERS] = [#(#alpha),*];
        /// Name of the robot description.
        pub const ROBOT_NAME: &str = #name;
        /// SHA-256 of the robot description this file was generated from.
        pub const DESCRIPTION_HASH: &str = #description_hash;
        /// SHA-256 of the emitted equations (changes when the model changes).
        pub const MODEL_HASH: &str = #model_hash;
        /// Floating-point operations of `mr_hr` per state evaluation, after CSE.
        pub const MR_HR_OPS: usize = #mr_hr_ops;
        /// Parameter-only operations of `mr_hr`, done in [`Params::prepare`] instead.
        pub const MR_HR_PREPARE_OPS: usize = #mr_hr_prepare_ops;
        /// Floating-point operations of `rhs` per state evaluation, after CSE.
        pub const RHS_OPS: usize = #rhs_ops;
        /// Parameter-only operations of `rhs`, done in [`Params::prepare`] instead.
        pub const RHS_PREPARE_OPS: usize = #rhs_prepare_ops;
        /// Floating-point operations of `rhs_jacobian` per state evaluation, after CSE.
        pub const RHS_JACOBIAN_OPS: usize = #rhs_jac_ops;
        /// Floating-point operations of `terms_jacobian` per state evaluation, after CSE.
        pub const TERMS_JACOBIAN_OPS: usize = #terms_jac_ops;
        /// Floating-point operations of `loop_jacobian` per state evaluation, after CSE.
        pub const LOOP_JACOBIAN_OPS: usize = #loop_jac_ops;

        /// Physical parameters (runtime values; SI units).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Params { #(#fields)* }

        impl Params {
            /// The `[parameters]` of the robot description.
            pub const DEFAULT: Params = Params { #(#defaults)* };
        }

        impl Default for Params {
            fn default() -> Params { Params::DEFAULT }
        }

        /// Output of [`rhs`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Rhs {
            /// `p̈ = (Ẍ, Ÿ, φ̈)`, world frame.
            pub pdd: [f64; 3],
            /// Steering rates `θ̇s`.
            pub theta_s_dot: [f64; N_CASTERS],
            /// Wheel rates `θ̇x`.
            pub theta_x_dot: [f64; N_CASTERS],
        }

        /// Output of [`dynamics_terms`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Terms {
            /// Wheel Jacobian `J_inx` (eq. 2), world frame.
            pub j_inx: [[f64; 3]; N_CASTERS],
            /// Steering Jacobian `J_ins` (eq. 3), world frame.
            pub j_ins: [[f64; 3]; N_CASTERS],
            /// Reduced mass matrix `M_r`.
            pub m_r: [[f64; 3]; 3],
            /// Reduced bias `h_r`.
            pub h_r: [f64; 3],
        }

        #jacobian_types

        #loop_types

        #sin_cos_kernel

        #(#patterns)*

        #functions
    };
    let syntax: syn::File = syn::parse2(file).map_err(|e| format!("internal: emitted code does not parse: {e}"))?;
    let body = prettyplease::unparse(&syntax);
    let mut header = String::new();
    header.push_str("// @generated by modelgen — do not edit. Regenerate with `cargo xtask regen`.\n");
    header.push_str(&format!("// robot description: {source_name} (sha256 {description_hash})\n"));
    header.push_str(&format!(
        "// robot: {name}, {n} casters, hip angles [deg]: {}\n",
        desc.casters.iter().map(|c| format!("{}", c.alpha_deg)).collect::<Vec<_>>().join(", ")
    ));
    header.push_str("// ops after CSE (+ - * / neg sin cos) per state evaluation, and the parameter-only\n");
    header.push_str("// work of each function, done once in `Params::prepare` when the parameters change:\n");
    for (f, k) in ops.rows.iter().filter(|r| r.0 != "mr_hr_expanded") {
        header.push_str(&format!("// ops: {f} = {k} per state evaluation, {} in prepare\n", ops.prepare_of(f)));
    }
    header.push_str(&format!("// ops: prepare = {} (all functions, shared values once)\n", ops.prepare));
    header.push_str(&format!(
        "// (M_r + h_r as the expanded plain projection SᵀMS, Sᵀ(MṠṗ + G), term by term: {expanded} ops)\n"
    ));
    header.push_str("// generator wall time: printed by modelgen and written to target/modelgen-report.txt by\n");
    header.push_str("// `cargo xtask regen` (kept out of this file so that regeneration is byte-for-byte identical)\n");
    header.push('\n');
    Ok(Generated { source: header + &body, ops, description_hash, model_hash })
}
