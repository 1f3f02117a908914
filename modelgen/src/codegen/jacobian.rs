//! Emits the exact Jacobians of the model next to the model functions:
//!
//! * `rhs_jacobian`: the whole torque-mode right-hand side `(p̈, θ̇s, θ̇x)` differentiated with
//!   respect to `q`, `ṗ` and `τ`. `dp̈ = M_r⁻¹ (dJ_inxᵀ τ − dh_r − dM_r p̈)` is formed in the
//!   emission graph, so it shares the factor of `M_r` and every subexpression with `p̈` itself.
//! * `terms_jacobian`: the parts the velocity loop (mode 1) and the outputs chain at run time:
//!   `J_inx`, `J_ins`, `M_r`, `h_r`, `g_cs` and their partials in `q` and `ṗ`.
//!
//! With each function goes a `const` of the same shape holding `true` where an entry is not
//! structurally zero; the FMU's `ModelStructure` is derived from these patterns.

use super::function::{assemble, finish, matrix_tokens, setup, solve_spd3, torque_balance, vector_tokens, Func, Rates};
use crate::expr::ExprId;
use crate::ir::{Ir, Node};
use crate::lower::Lower;
use crate::model::Model;
use crate::partials::Partials;
use crate::prepare::Prepared;
use proc_macro2::TokenStream;
use quote::quote;

/// `∂M_r/∂q_m` `[i][j][m]`, `∂h_r/∂q_m` `[i][m]` and `∂h_r/∂ṗ_k` `[i][k]` from the groups and
/// the forces: `dM_r = Σ K_g (db_g b_gᵀ + b_g db_gᵀ)`, `dh_r = Σ (db_g s_g + b_g ds_g) − Σ_f d(Sᵀ Q_f)`.
pub(crate) struct ReducedPartials {
    pub(crate) d_m_r_dq: Vec<Vec<Vec<Node>>>,
    pub(crate) d_h_r_dq: Vec<Vec<Node>>,
    pub(crate) d_h_r_dpdot: Vec<Vec<Node>>,
}

pub(crate) fn reduced_partials(lw: &mut Lower, model: &Model, parts: &Partials) -> ReducedPartials {
    let nq = model.robot.system.coords.len();
    let zero = lw.ir.constant(0.0);
    let mut d_m = vec![vec![vec![zero; nq]; 3]; 3];
    let mut d_h = vec![vec![zero; nq]; 3];
    let mut d_h_u = vec![vec![zero; 3]; 3];
    for (g, gp) in model.proj.groups.iter().zip(&parts.groups) {
        let k = lw.poly(g.inertia);
        let b: Vec<Node> = g.base.iter().map(|&e| lw.poly(e)).collect();
        let s = lw.poly(g.bias);
        let db: Vec<Vec<Node>> = gp.d_base_dq.iter().map(|row| row.iter().map(|&e| lw.poly(e)).collect()).collect();
        let ds: Vec<Node> = gp.d_bias_dq.iter().map(|&e| lw.poly(e)).collect();
        let ds_u: Vec<Node> = gp.d_bias_dpdot.iter().map(|&e| lw.poly(e)).collect();
        for m in 0..nq {
            for j in 0..3 {
                for i in 0..=j {
                    let a = lw.ir.mul(db[i][m], b[j]);
                    let c = lw.ir.mul(b[i], db[j][m]);
                    let sum = lw.ir.add(a, c);
                    let t = lw.ir.mul(k, sum);
                    d_m[i][j][m] = lw.ir.add(d_m[i][j][m], t);
                }
            }
            for i in 0..3 {
                let a = lw.ir.mul(db[i][m], s);
                let c = lw.ir.mul(b[i], ds[m]);
                let t = lw.ir.add(a, c);
                d_h[i][m] = lw.ir.add(d_h[i][m], t);
            }
        }
        for i in 0..3 {
            for kk in 0..3 {
                let t = lw.ir.mul(b[i], ds_u[kk]);
                d_h_u[i][kk] = lw.ir.add(d_h_u[i][kk], t);
            }
        }
    }
    // h_r is net of the generalized forces: dh_r −= d(Σ_f Sᵀ Q_f).
    let minus = |lw: &mut Lower, acc: &mut Node, e: ExprId| {
        if !e.is_zero() {
            let d = lw.poly(e);
            *acc = lw.ir.sub(*acc, d);
        }
    };
    for (i, (dq, du)) in parts.d_force_dq.iter().zip(&parts.d_force_dpdot).enumerate() {
        for m in 0..nq {
            minus(lw, &mut d_h[i][m], dq[m]);
        }
        for kk in 0..3 {
            minus(lw, &mut d_h_u[i][kk], du[kk]);
        }
    }
    for m in 0..nq {
        for j in 0..3 {
            for i in 0..j {
                d_m[j][i][m] = d_m[i][j][m];
            }
        }
    }
    ReducedPartials { d_m_r_dq: d_m, d_h_r_dq: d_h, d_h_r_dpdot: d_h_u }
}

/// Rows `rows` of `S` and their partials `[row][k][m]`.
pub(crate) fn s_rows(
    lw: &mut Lower,
    model: &Model,
    parts: &Partials,
    rows: &[usize],
) -> (Vec<Vec<Node>>, Vec<Vec<Vec<Node>>>) {
    let s = rows.iter().map(|&j| (0..3).map(|k| lw.poly(model.s[j][k])).collect()).collect();
    let ds = rows
        .iter()
        .map(|&j| parts.d_s_dq[j].iter().map(|col| col.iter().map(|&e| lw.poly(e)).collect()).collect())
        .collect();
    (s, ds)
}

/// `Σ_k dS[i][k][m] ṗ_k`: the `q`-partials of the rates `S ṗ`.
pub(crate) fn rate_partials(ir: &mut Ir, ds: &[Vec<Vec<Node>>], nq: usize) -> Vec<Vec<Node>> {
    let pdot: Vec<Node> = (0..3).map(|k| ir.input(&format!("pdot[{k}]"))).collect();
    ds.iter()
        .map(|row| {
            (0..nq)
                .map(|m| {
                    let mut acc = ir.constant(0.0);
                    for k in 0..3 {
                        let t = ir.mul(row[k][m], pdot[k]);
                        acc = ir.add(acc, t);
                    }
                    acc
                })
                .collect()
        })
        .collect()
}

/// `true` where a node is not the constant zero, in the shape of `tokens` of the values.
fn pattern_of(ir: &Ir, n: Node) -> TokenStream {
    if ir.const_value(n) == Some(0.0) {
        quote!(false)
    } else {
        quote!(true)
    }
}

pub(crate) fn pattern_matrix(ir: &Ir, m: &[Vec<Node>]) -> TokenStream {
    let rows = m.iter().map(|row| {
        let xs = row.iter().map(|&n| pattern_of(ir, n));
        quote!([#(#xs),*])
    });
    quote!([#(#rows),*])
}

fn pattern_tensor(ir: &Ir, t: &[Vec<Vec<Node>>]) -> TokenStream {
    let ms = t.iter().map(|m| pattern_matrix(ir, m));
    quote!([#(#ms),*])
}

fn tensor_tokens(r: &dyn Fn(Node) -> TokenStream, t: &[Vec<Vec<Node>>]) -> TokenStream {
    let ms = t.iter().map(|m| matrix_tokens(r, m));
    quote!([#(#ms),*])
}

/// The emitted function and the `const` pattern that goes with it.
pub(crate) struct JacobianFunc {
    pub(crate) func: Func,
    pub(crate) pattern: TokenStream,
}

/// What every Jacobian emitter starts from, lowered in this order (so the emitted code does not
/// depend on which emitter asked): `M_r`, `h_r`, their partials, and the rows of `J_inx`,
/// `J_ins` with theirs.
pub(crate) struct LoweredTerms<'a> {
    pub(crate) lw: Lower<'a>,
    pub(crate) mr: [[Node; 3]; 3],
    pub(crate) hr: [Node; 3],
    pub(crate) rp: ReducedPartials,
    pub(crate) jx: Vec<Vec<Node>>,
    pub(crate) d_jx: Vec<Vec<Vec<Node>>>,
    pub(crate) js: Vec<Vec<Node>>,
    pub(crate) d_js: Vec<Vec<Vec<Node>>>,
}

pub(crate) fn lowered_terms<'a>(model: &'a Model, parts: &Partials) -> LoweredTerms<'a> {
    let tx = model.robot.theta_x.clone();
    let ts = model.robot.theta_s.clone();
    let mut lw = setup(model, Rates::Reduced);
    let (mr, hr) = assemble(&mut lw, model);
    let rp = reduced_partials(&mut lw, model, parts);
    let (jx, d_jx) = s_rows(&mut lw, model, parts, &tx);
    let (js, d_js) = s_rows(&mut lw, model, parts, &ts);
    LoweredTerms { lw, mr, hr, rp, jx, d_jx, js, d_js }
}

/// `rhs_jacobian(p, q, ṗ, τ) -> (Rhs, RhsJacobian)`.
pub(crate) fn rhs_jacobian(model: &Model, parts: &Partials, prep: &mut Prepared) -> JacobianFunc {
    let n = model.n_casters();
    let nq = model.robot.system.coords.len();
    let tx = model.robot.theta_x.clone();
    let ts = model.robot.theta_s.clone();
    let LoweredTerms { mut lw, mr, hr, rp, jx, d_jx, js, d_js } = lowered_terms(model, parts);
    let tau: Vec<Node> = (0..n).map(|i| lw.ir.input(&format!("tau[{i}]"))).collect();
    let ir = &mut lw.ir;
    // p̈ = M_r⁻¹ (J_inxᵀ τ − h_r)
    let b = torque_balance(ir, &jx, &tau, &hr);
    let pdd = solve_spd3(ir, &mr, &b);
    // Columns of dp̈: one solve with the same factor per known.
    let mut cols: Vec<[Node; 3]> = Vec::new();
    for m in 0..nq {
        let mut rhs = [ir.constant(0.0); 3];
        for k in 0..3 {
            let mut acc = ir.neg(rp.d_h_r_dq[k][m]);
            for i in 0..n {
                let t = ir.mul(d_jx[i][k][m], tau[i]);
                acc = ir.add(acc, t);
            }
            for j in 0..3 {
                let t = ir.mul(rp.d_m_r_dq[k][j][m], pdd[j]);
                acc = ir.sub(acc, t);
            }
            rhs[k] = acc;
        }
        cols.push(solve_spd3(ir, &mr, &rhs));
    }
    let d_pdd_dq: Vec<Vec<Node>> = (0..3).map(|k| cols.iter().map(|c| c[k]).collect()).collect();
    let mut cols_u: Vec<[Node; 3]> = Vec::new();
    for kk in 0..3 {
        let rhs = [ir.neg(rp.d_h_r_dpdot[0][kk]), ir.neg(rp.d_h_r_dpdot[1][kk]), ir.neg(rp.d_h_r_dpdot[2][kk])];
        cols_u.push(solve_spd3(ir, &mr, &rhs));
    }
    let d_pdd_dpdot: Vec<Vec<Node>> = (0..3).map(|k| cols_u.iter().map(|c| c[k]).collect()).collect();
    let cols_tau: Vec<[Node; 3]> = (0..n).map(|i| solve_spd3(ir, &mr, &[jx[i][0], jx[i][1], jx[i][2]])).collect();
    let d_pdd_dtau: Vec<Vec<Node>> = (0..3).map(|k| cols_tau.iter().map(|c| c[k]).collect()).collect();
    let d_tsd_dq = rate_partials(ir, &d_js, nq);
    let d_txd_dq = rate_partials(ir, &d_jx, nq);
    // The rates exactly as `rhs` forms them (same nodes, same bits).
    let sys = &model.robot.system;
    let definition =
        |j: usize| model.dependent_rates.iter().find(|d| d.0 == sys.coords[j].qdot).expect("dependent rate").1;
    let tsd: Vec<Node> = ts.iter().map(|&j| lw.poly(definition(j))).collect();
    let txd: Vec<Node> = tx.iter().map(|&j| lw.poly(definition(j))).collect();

    let blocks: [&[Vec<Node>]; 7] = [&d_pdd_dq, &d_pdd_dpdot, &d_pdd_dtau, &d_tsd_dq, &js, &d_txd_dq, &jx];
    let mut outs: Vec<Node> = pdd.to_vec();
    outs.extend(&tsd);
    outs.extend(&txd);
    for blk in blocks {
        outs.extend(blk.iter().flatten());
    }
    let ir = &lw.ir;
    let names = [
        quote!(d_pdd_dq),
        quote!(d_pdd_dpdot),
        quote!(d_pdd_dtau),
        quote!(d_theta_s_dot_dq),
        quote!(d_theta_s_dot_dpdot),
        quote!(d_theta_x_dot_dq),
        quote!(d_theta_x_dot_dpdot),
    ];
    let pats = blocks.iter().zip(&names).map(|(blk, name)| {
        let p = pattern_matrix(ir, blk);
        quote!(#name: #p)
    });
    let pattern = quote! {
        /// Structural non-zeros of [`rhs_jacobian`] (`true`: not identically zero).
        pub const RHS_JACOBIAN_NZ: RhsJacobian<bool> = RhsJacobian { #(#pats),* };
    };
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let a = vector_tokens(r, &pdd);
        let s = vector_tokens(r, &tsd);
        let x = vector_tokens(r, &txd);
        let fields = blocks.iter().zip(&names).map(|(blk, name)| {
            let m = matrix_tokens(r, blk);
            quote!(#name: #m)
        });
        quote!((Rhs { pdd: #a, theta_s_dot: #s, theta_x_dot: #x }, RhsJacobian { #(#fields),* }))
    });
    JacobianFunc {
        func: Func {
            tokens: quote! {
                /// [`rhs`] and its exact Jacobian with respect to `q`, `ṗ` and `τ` (torque mode):
                /// `dp̈ = M_r⁻¹ (dJ_inxᵀ τ − dh_r − dM_r p̈)`, sharing the factor of `M_r`.
                pub fn rhs_jacobian(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3], tau: &[f64; N_CASTERS]) -> (Rhs, RhsJacobian) {
                    #(#stmts)* #ret
                }
            },
            ops,
        },
        pattern,
    }
}

/// `terms_jacobian(p, q, ṗ) -> (Terms, g_cs, TermsJacobian)`.
pub(crate) fn terms_jacobian(model: &Model, parts: &Partials, prep: &mut Prepared) -> JacobianFunc {
    let LoweredTerms { mut lw, mr, hr, rp, jx, d_jx, js, d_js } = lowered_terms(model, parts);
    let g: Vec<Node> = parts.g_cs.iter().map(|&e| lw.poly(e)).collect();
    let d_g_dq: Vec<Vec<Node>> = parts.d_g_cs_dq.iter().map(|r| r.iter().map(|&e| lw.poly(e)).collect()).collect();
    let d_g_du: Vec<Vec<Node>> = parts.d_g_cs_dpdot.iter().map(|r| r.iter().map(|&e| lw.poly(e)).collect()).collect();
    let mrv: Vec<Vec<Node>> = mr.iter().map(|r| r.to_vec()).collect();

    let mut outs: Vec<Node> = mr.iter().flatten().copied().collect();
    outs.extend(hr);
    outs.extend(jx.iter().flatten());
    outs.extend(js.iter().flatten());
    outs.extend(&g);
    let tensors: [&[Vec<Vec<Node>>]; 3] = [&d_jx, &d_js, &rp.d_m_r_dq];
    let matrices: [&[Vec<Node>]; 4] = [&rp.d_h_r_dq, &rp.d_h_r_dpdot, &d_g_dq, &d_g_du];
    for t in tensors {
        outs.extend(t.iter().flatten().flatten());
    }
    for m in matrices {
        outs.extend(m.iter().flatten());
    }
    let tnames = [quote!(d_j_inx_dq), quote!(d_j_ins_dq), quote!(d_m_r_dq)];
    let mnames = [quote!(d_h_r_dq), quote!(d_h_r_dpdot), quote!(d_g_cs_dq), quote!(d_g_cs_dpdot)];
    let ir = &lw.ir;
    let tp = tensors.iter().zip(&tnames).map(|(t, name)| {
        let p = pattern_tensor(ir, t);
        quote!(#name: #p)
    });
    let mp = matrices.iter().zip(&mnames).map(|(m, name)| {
        let p = pattern_matrix(ir, m);
        quote!(#name: #p)
    });
    let pattern = quote! {
        /// Structural non-zeros of [`terms_jacobian`] (`true`: not identically zero).
        pub const TERMS_JACOBIAN_NZ: TermsJacobian<bool> = TermsJacobian { #(#tp,)* #(#mp),* };
    };
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let m = matrix_tokens(r, &mrv);
        let h = vector_tokens(r, &hr);
        let x = matrix_tokens(r, &jx);
        let s = matrix_tokens(r, &js);
        let gv = vector_tokens(r, &g);
        let tf = tensors.iter().zip(&tnames).map(|(t, name)| {
            let v = tensor_tokens(r, t);
            quote!(#name: #v)
        });
        let mf = matrices.iter().zip(&mnames).map(|(mm, name)| {
            let v = matrix_tokens(r, mm);
            quote!(#name: #v)
        });
        quote!((Terms { j_inx: #x, j_ins: #s, m_r: #m, h_r: #h }, #gv, TermsJacobian { #(#tf,)* #(#mf),* }))
    });
    JacobianFunc {
        func: Func {
            tokens: quote! {
                /// [`dynamics_terms`] and [`g_cs`] with their exact partials in `q` and `ṗ`, for the
                /// chain rule of the velocity loop and of the outputs (one pass, shared subexpressions).
                pub fn terms_jacobian(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> (Terms, [f64; 2 * N_CASTERS], TermsJacobian) {
                    #(#stmts)* #ret
                }
            },
            ops,
        },
        pattern,
    }
}

/// The type definitions that go with the two functions (generic over the entry type, so the
/// patterns share them).
pub fn types() -> TokenStream {
    quote! {
        /// The exact Jacobian of [`rhs`] (torque mode), rows by output, columns by known:
        /// `q` (all [`N_Q`] coordinates, in state order), `ṗ`, `τ`.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct RhsJacobian<T = f64> {
            /// `∂p̈/∂q`.
            pub d_pdd_dq: [[T; N_Q]; 3],
            /// `∂p̈/∂ṗ`.
            pub d_pdd_dpdot: [[T; 3]; 3],
            /// `∂p̈/∂τ = M_r⁻¹ J_inxᵀ`.
            pub d_pdd_dtau: [[T; N_CASTERS]; 3],
            /// `∂θ̇s/∂q`.
            pub d_theta_s_dot_dq: [[T; N_Q]; N_CASTERS],
            /// `∂θ̇s/∂ṗ = J_ins`.
            pub d_theta_s_dot_dpdot: [[T; 3]; N_CASTERS],
            /// `∂θ̇x/∂q`.
            pub d_theta_x_dot_dq: [[T; N_Q]; N_CASTERS],
            /// `∂θ̇x/∂ṗ = J_inx`.
            pub d_theta_x_dot_dpdot: [[T; 3]; N_CASTERS],
        }

        /// Partials of the model terms, the last index the coordinate `q_m` or speed `ṗ_k`.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct TermsJacobian<T = f64> {
            /// `∂J_inx[i][k]/∂q_m`.
            pub d_j_inx_dq: [[[T; N_Q]; 3]; N_CASTERS],
            /// `∂J_ins[i][k]/∂q_m`.
            pub d_j_ins_dq: [[[T; N_Q]; 3]; N_CASTERS],
            /// `∂M_r[i][j]/∂q_m`.
            pub d_m_r_dq: [[[T; N_Q]; 3]; 3],
            /// `∂h_r[i]/∂q_m`.
            pub d_h_r_dq: [[T; N_Q]; 3],
            /// `∂h_r[i]/∂ṗ_k`.
            pub d_h_r_dpdot: [[T; 3]; 3],
            /// `∂g_cs[r]/∂q_m`, rows `[wheel; steer]`.
            pub d_g_cs_dq: [[T; N_Q]; 2 * N_CASTERS],
            /// `∂g_cs[r]/∂ṗ_k`.
            pub d_g_cs_dpdot: [[T; 3]; 2 * N_CASTERS],
        }
    }
}

/// `PARAM_DEPS`: which physical parameters each model term depends on (for the
/// `InitialUnknowns` of `ModelStructure`), and `PARAM_NAMES` in the same order.
pub(crate) fn parameter_dependencies(model: &mut Model, parts: &Partials) -> TokenStream {
    let rows = |model: &Model, js: &[usize]| -> Vec<ExprId> { js.iter().flat_map(|&j| model.s[j].clone()).collect() };
    let tx = model.robot.theta_x.clone();
    let ts = model.robot.theta_s.clone();
    let j_inx = rows(model, &tx);
    let j_ins = rows(model, &ts);
    let m_r: Vec<ExprId> =
        model.proj.groups.iter().flat_map(|g| std::iter::once(g.inertia).chain(g.base.clone())).collect();
    let h_r: Vec<ExprId> = model
        .proj
        .groups
        .iter()
        .flat_map(|g| std::iter::once(g.inertia).chain(g.base.clone()).chain([g.bias]))
        .chain(model.proj.forces.iter().flat_map(|f| f.components.clone()))
        .collect();
    let sets = [
        ("j_inx", j_inx),
        ("j_ins", j_ins),
        ("m_r", m_r),
        ("h_r", h_r),
        ("g_cs", parts.g_cs.clone()),
        ("dissipated_power", vec![model.robot.dissipated_power]),
    ];
    let fields: Vec<TokenStream> = sets
        .iter()
        .map(|(name, exprs)| {
            let deps = model.parameter_dependencies(exprs);
            let id = quote::format_ident!("{}", name);
            quote!(#id: [#(#deps),*])
        })
        .collect();
    // per caster and parameter: 0 no dependency, 1 a constant factor (∂N_i/∂p has no symbol),
    // 2 any other (the ModelStructure's kinds)
    let syms: Vec<_> = model.robot.params.iter().map(|&(_, s)| s).collect();
    let loads: Vec<TokenStream> = model
        .robot
        .normal_loads
        .clone()
        .into_iter()
        .map(|e| {
            let kinds = syms.iter().map(|&p| {
                let d = model.ctx.diff(e, p);
                if d.is_zero() {
                    0u8
                } else if syms.iter().all(|&q| !model.ctx.depends_on(d, q)) {
                    1
                } else {
                    2
                }
            });
            quote!([#(#kinds),*])
        })
        .collect();
    let det = model.det_j_inx_dependencies();
    let names = model.robot.params.iter().map(|(p, _)| p.name.as_str());
    let n = proc_macro2::Literal::usize_unsuffixed(model.robot.params.len());
    quote! {
        /// FMU names of the physical parameters, in the order of [`PARAM_DEPS`].
        pub const PARAM_NAMES: [&str; #n] = [#(#names),*];
        /// Which physical parameters (order of [`PARAM_NAMES`]) each model term depends on.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ParamDeps {
            pub j_inx: [bool; #n],
            pub j_ins: [bool; #n],
            pub m_r: [bool; #n],
            pub h_r: [bool; #n],
            pub g_cs: [bool; #n],
            pub dissipated_power: [bool; #n],
        }
        /// Parameter dependencies of the model terms, from the symbolic expressions.
        pub const PARAM_DEPS: ParamDeps = ParamDeps { #(#fields),* };
        /// How each static normal load depends on each physical parameter (order of
        /// [`PARAM_NAMES`]): 0 not, 1 with a constant factor, 2 otherwise.
        pub const NORMAL_LOAD_DEPS: [[u8; #n]; N_CASTERS] = [#(#loads),*];
        /// The coordinates `det J_inx` depends on (formed symbolically; not the yaw).
        pub const DET_J_INX_NZ: [bool; N_Q] = [#(#det),*];
    }
}
