//! Emits `generated/src/c3p.rs`: the functions of the model as straight-line
//! Rust, formatted by prettyplease, with a header giving the description's
//! hash and the operation counts. Byte-for-byte deterministic.
//!
//! Every function takes the prepared parameters (`p: &PreparedParams`, see [`crate::prepare`]):
//! its parameter-only work is done once in `Params::prepare`, and its operation count is the
//! work per state evaluation, with the hoisted part counted apart.

use crate::description::Description;
use crate::emit;
use crate::ir::{Ir, Node};
use crate::lower::Lower;
use crate::mech;
use crate::model::Model;
use crate::prepare::{ParamInput, Prepared};
use crate::{codegen_jacobian, codegen_loop_jacobian};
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
fn param_inputs(desc: &Description) -> Vec<ParamInput> {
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

fn array3(v: &[Node]) -> [Node; 3] {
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
            /// Kinetic energy `T` (J) on the constraint manifold (`q̇ = S(q) ṗ`).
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
    let prep = &mut Prepared::new(param_inputs(desc));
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
    let physical = &desc.parameters.physical;
    let ids: Vec<_> = physical.iter().map(|p| format_ident!("{}", p.field())).collect();
    let fields: Vec<_> = physical
        .iter()
        .zip(&ids)
        .map(|(p, id)| {
            let doc = format!("`{}` ({})", p.name, p.unit);
            quote!(#[doc = #doc] pub #id: f64,)
        })
        .collect();
    let values: Vec<_> = physical.iter().map(|p| emit::float_literal(p.value)).collect();
    let table: Vec<_> = physical
        .iter()
        .zip(&values)
        .map(|(p, v)| {
            let (name, unit, about) = (&p.name, &p.unit, &p.description);
            let [lo, hi] = p.admissible().map(emit::float_literal);
            quote!(ParamInfo { name: #name, unit: #unit, default: #v, min: #lo, max: #hi, description: #about })
        })
        .collect();
    let n_params = proc_macro2::Literal::usize_unsuffixed(physical.len());
    let index = (0..physical.len()).map(proc_macro2::Literal::usize_unsuffixed);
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
        /// Hip angles `α_i` (rad) in the platform frame, baked in from the description.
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
            pub const DEFAULT: Params = Params { #(#ids: #values,)* };

            /// The values, in the order of [`PARAMS`].
            pub const fn to_array(&self) -> [f64; N_PARAMS] { [#(self.#ids),*] }

            /// The parameters with values `v`, in the order of [`PARAMS`].
            pub const fn from_array(v: [f64; N_PARAMS]) -> Params { Params { #(#ids: v[#index],)* } }
        }

        impl Default for Params {
            fn default() -> Params { Params::DEFAULT }
        }

        /// Number of physical parameters (fields of [`Params`]).
        pub const N_PARAMS: usize = #n_params;

        /// One physical parameter of the robot description.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ParamInfo {
            /// FMU name.
            pub name: &'static str,
            pub unit: &'static str,
            /// The value in [`Params::DEFAULT`].
            pub default: f64,
            /// The admissible closed interval (the description's `range`; without one, the
            /// positive doubles).
            pub min: f64,
            pub max: f64,
            pub description: &'static str,
        }

        /// The physical parameters of the robot description, in the order of the fields of
        /// [`Params`] (and of [`PARAM_NAMES`]).
        pub const PARAMS: [ParamInfo; N_PARAMS] = [#(#table),*];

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
