//! Emits `loop_jacobian`: the exact Jacobian of the Model Exchange right-hand side in mode 1,
//! the PI velocity loop with the dynamically consistent damped inverse (spec §6), whole:
//!
//! `e = v_ref − ṗ`, `p̈_d = a_ref + K_p e + K_i ∫e`, `W = M_r⁻¹ J_inxᵀ`, `G = J_inx W + λ² I`,
//! `τ = G⁻¹ J_inx (p̈_d + M_r⁻¹ h_r)`, `p̈ = M_r⁻¹ (J_inxᵀ τ − h_r)`, and per known
//! `dW = M_r⁻¹ (dJᵀ − dM_r W)`, `dG = dJ W + J dW`, `dτ = G⁻¹ (db − dG τ)`,
//! `dp̈ = M_r⁻¹ (dJᵀ τ + Jᵀ dτ − dh_r − dM_r p̈)`.
//!
//! Formed in the emission graph from the symbolic partials, so structural zeros fold away at
//! generation time and every factor is shared. It assumes `G` positive definite (`λ² > 0`, or
//! a regular `J_inx`); the runtime's chained tangents also cover `λ² = 0` at a singularity.

use super::function::{finish, matrix_tokens, solve_spd3, Func};
use super::jacobian::{lowered_terms, pattern_matrix, rate_partials, LoweredTerms};
use crate::ir::{Ir, Node};
use crate::model::Model;
use crate::partials::Partials;
use crate::prepare::Prepared;
use quote::quote;

/// `L D Lᵀ` solve of the symmetric positive definite `n×n` system `A x = b`.
fn solve_spd(ir: &mut Ir, a: &[Vec<Node>], b: &[Node]) -> Vec<Node> {
    let n = b.len();
    let zero = ir.constant(0.0);
    let mut l = vec![vec![zero; n]; n];
    let mut d = vec![zero; n];
    let mut d_inv = vec![zero; n];
    for j in 0..n {
        // L_ij D_j = A_ij − Σ_k<j L_ik D_k L_jk
        let mut dj = a[j][j];
        for k in 0..j {
            let t = ir.mul(l[j][k], l[j][k]);
            let t = ir.mul(t, d[k]);
            dj = ir.sub(dj, t);
        }
        d[j] = dj;
        d_inv[j] = ir.recip(dj);
        for i in j + 1..n {
            let mut s = a[i][j];
            for k in 0..j {
                let t = ir.mul(l[i][k], l[j][k]);
                let t = ir.mul(t, d[k]);
                s = ir.sub(s, t);
            }
            l[i][j] = ir.mul(s, d_inv[j]);
        }
    }
    let mut y = b.to_vec();
    for i in 0..n {
        for k in 0..i {
            let t = ir.mul(l[i][k], y[k]);
            y[i] = ir.sub(y[i], t);
        }
    }
    let mut x = vec![zero; n];
    for i in (0..n).rev() {
        let mut s = ir.mul(y[i], d_inv[i]);
        for k in i + 1..n {
            let t = ir.mul(l[k][i], x[k]);
            s = ir.sub(s, t);
        }
        x[i] = s;
    }
    x
}

fn dot(ir: &mut Ir, a: &[Node], b: &[Node]) -> Node {
    let mut acc = ir.constant(0.0);
    for (&x, &y) in a.iter().zip(b) {
        let t = ir.mul(x, y);
        acc = ir.add(acc, t);
    }
    acc
}

fn mat_vec(ir: &mut Ir, m: &[Vec<Node>], v: &[Node]) -> Vec<Node> {
    m.iter().map(|row| dot(ir, row, v)).collect()
}

fn vsub(ir: &mut Ir, a: &[Node], b: &[Node]) -> Vec<Node> {
    a.iter().zip(b).map(|(&x, &y)| ir.sub(x, y)).collect()
}

fn vadd(ir: &mut Ir, a: &[Node], b: &[Node]) -> Vec<Node> {
    a.iter().zip(b).map(|(&x, &y)| ir.add(x, y)).collect()
}

/// `Jᵀ x` for `J` with rows over casters.
fn mat_t_vec(ir: &mut Ir, j: &[Vec<Node>], x: &[Node]) -> Vec<Node> {
    (0..3)
        .map(|k| {
            let col: Vec<Node> = j.iter().map(|row| row[k]).collect();
            dot(ir, &col, x)
        })
        .collect()
}

/// One known's partials: `dJ_inx` (rows over casters), `dM_r`, `dh_r`, `dp̈_d`.
struct Seed {
    dj: Vec<Vec<Node>>,
    dm: Vec<Vec<Node>>,
    dh: Vec<Node>,
    dpdd_d: Vec<Node>,
}

pub(crate) fn loop_jacobian(model: &Model, parts: &Partials, prep: &mut Prepared) -> super::jacobian::JacobianFunc {
    let n = model.n_casters();
    let nq = model.robot.system.coords.len();
    let LoweredTerms { mut lw, mr, hr, rp, jx, d_jx, d_js, .. } = lowered_terms(model, parts);
    let ir = &mut lw.ir;
    let input3 = |ir: &mut Ir, name: &str| -> Vec<Node> { (0..3).map(|k| ir.input(&format!("{name}[{k}]"))).collect() };
    let pdot = input3(ir, "pdot");
    let e_int = input3(ir, "e_int");
    let v_ref = input3(ir, "v_ref");
    let a_ref = input3(ir, "a_ref");
    let (kp, ki, lambda2) = (ir.input("gains[0]"), ir.input("gains[1]"), ir.input("gains[2]"));
    let m3: [[Node; 3]; 3] = mr;
    let solve_m = |ir: &mut Ir, b: &[Node]| -> Vec<Node> { solve_spd3(ir, &m3, &[b[0], b[1], b[2]]).to_vec() };

    // Values.
    let e = vsub(ir, &v_ref, &pdot);
    let pdd_d: Vec<Node> = (0..3)
        .map(|k| {
            let a = ir.mul(kp, e[k]);
            let b = ir.mul(ki, e_int[k]);
            let s = ir.add(a, b);
            ir.add(a_ref[k], s)
        })
        .collect();
    let w: Vec<Vec<Node>> = jx.iter().map(|row| solve_m(ir, row)).collect();
    let g: Vec<Vec<Node>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let d = dot(ir, &jx[i], &w[j]);
                    if i == j {
                        ir.add(d, lambda2)
                    } else {
                        d
                    }
                })
                .collect()
        })
        .collect();
    let minv_h = solve_m(ir, &hr);
    let c = vadd(ir, &pdd_d, &minv_h);
    let b = mat_vec(ir, &jx, &c);
    let tau = solve_spd(ir, &g, &b);
    let f = mat_t_vec(ir, &jx, &tau);
    let fh = vsub(ir, &f, &hr);
    let pdd = solve_m(ir, &fh);

    // One column per known: q_m, ṗ_k, e_int_k, v_ref_k, a_ref_k.
    let zero = ir.constant(0.0);
    let z3 = vec![zero; 3];
    let zj = vec![z3.clone(); n];
    let mut seeds: Vec<Seed> = Vec::new();
    for m in 0..nq {
        seeds.push(Seed {
            dj: (0..n).map(|i| (0..3).map(|k| d_jx[i][k][m]).collect()).collect(),
            dm: (0..3).map(|a| (0..3).map(|bb| rp.d_m_r_dq[a][bb][m]).collect()).collect(),
            dh: (0..3).map(|a| rp.d_h_r_dq[a][m]).collect(),
            dpdd_d: z3.clone(),
        });
    }
    let unit = |ir: &mut Ir, k: usize, x: Node| -> Vec<Node> {
        (0..3).map(|j| if j == k { x } else { ir.constant(0.0) }).collect()
    };
    for k in 0..3 {
        let nkp = ir.neg(kp);
        seeds.push(Seed {
            dj: zj.clone(),
            dm: vec![z3.clone(); 3],
            dh: (0..3).map(|a| rp.d_h_r_dpdot[a][k]).collect(),
            dpdd_d: unit(ir, k, nkp),
        });
    }
    let one = ir.constant(1.0);
    for gain in [ki, kp, one] {
        for k in 0..3 {
            seeds.push(Seed { dj: zj.clone(), dm: vec![z3.clone(); 3], dh: z3.clone(), dpdd_d: unit(ir, k, gain) });
        }
    }
    let mut d_pdd: Vec<Vec<Node>> = vec![Vec::new(); 3];
    let mut d_tau: Vec<Vec<Node>> = vec![Vec::new(); n];
    for s in &seeds {
        let dw: Vec<Vec<Node>> = (0..n)
            .map(|j| {
                let dmw = mat_vec(ir, &s.dm, &w[j]);
                let rhs = vsub(ir, &s.dj[j], &dmw);
                solve_m(ir, &rhs)
            })
            .collect();
        let dm_minv_h = mat_vec(ir, &s.dm, &minv_h);
        let r = vsub(ir, &s.dh, &dm_minv_h);
        let sr = solve_m(ir, &r);
        let dc = vadd(ir, &s.dpdd_d, &sr);
        let rhs: Vec<Node> = (0..n)
            .map(|i| {
                let a = dot(ir, &s.dj[i], &c);
                let bb = dot(ir, &jx[i], &dc);
                let mut acc = ir.add(a, bb);
                for j in 0..n {
                    let x = dot(ir, &s.dj[i], &w[j]);
                    let y = dot(ir, &jx[i], &dw[j]);
                    let dg = ir.add(x, y);
                    let t = ir.mul(dg, tau[j]);
                    acc = ir.sub(acc, t);
                }
                acc
            })
            .collect();
        let dtau = solve_spd(ir, &g, &rhs);
        let a = mat_t_vec(ir, &s.dj, &tau);
        let bb = mat_t_vec(ir, &jx, &dtau);
        let df = vadd(ir, &a, &bb);
        let t1 = vsub(ir, &df, &s.dh);
        let dmp = mat_vec(ir, &s.dm, &pdd);
        let t2 = vsub(ir, &t1, &dmp);
        let dp = solve_m(ir, &t2);
        for k in 0..3 {
            d_pdd[k].push(dp[k]);
        }
        for i in 0..n {
            d_tau[i].push(dtau[i]);
        }
    }
    let d_tsd_dq = rate_partials(ir, &d_js, nq);
    let d_txd_dq = rate_partials(ir, &d_jx, nq);
    // Columns: q (nq), ṗ (3), e_int (3), v_ref (3), a_ref (3).
    let blocks: [&[Vec<Node>]; 4] = [&d_pdd, &d_tau, &d_tsd_dq, &d_txd_dq];
    let names = [quote!(d_pdd), quote!(d_tau), quote!(d_theta_s_dot_dq), quote!(d_theta_x_dot_dq)];
    let mut outs: Vec<Node> = Vec::new();
    for blk in blocks {
        outs.extend(blk.iter().flatten());
    }
    let ir = &lw.ir;
    let pats = blocks.iter().zip(&names).map(|(blk, name)| {
        let p = pattern_matrix(ir, blk);
        quote!(#name: #p)
    });
    let pattern = quote! {
        /// Structural non-zeros of [`loop_jacobian`] (`true`: not identically zero).
        pub const LOOP_JACOBIAN_NZ: LoopJacobian<bool> = LoopJacobian { #(#pats),* };
    };
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let fields = blocks.iter().zip(&names).map(|(blk, name)| {
            let m = matrix_tokens(r, blk);
            quote!(#name: #m)
        });
        quote!(LoopJacobian { #(#fields),* })
    });
    super::jacobian::JacobianFunc {
        func: Func {
            tokens: quote! {
                /// The exact Jacobian of the mode-1 right-hand side (PI velocity loop + damped
                /// inverse dynamics, Model Exchange semantics `e = v_ref − ṗ`) with respect to
                /// `q`, `ṗ`, `e_int`, `v_ref`, `a_ref`; `gains = (K_p, K_i, λ²)`, `λ² > 0`.
                pub fn loop_jacobian(
                    p: &PreparedParams,
                    q: &[f64; N_Q],
                    pdot: &[f64; 3],
                    e_int: &[f64; 3],
                    v_ref: &[f64; 3],
                    a_ref: &[f64; 3],
                    gains: &[f64; 3],
                ) -> LoopJacobian {
                    #(#stmts)* #ret
                }
            },
            ops,
        },
        pattern,
    }
}

/// The type of [`loop_jacobian`]'s result (generic so that the pattern shares it).
pub(crate) fn types() -> proc_macro2::TokenStream {
    quote! {
        /// Columns of [`loop_jacobian`]: `q` ([`N_Q`]), `ṗ` (3), `e_int` (3), `v_ref` (3), `a_ref` (3).
        pub const LOOP_KNOWNS: usize = N_Q + 12;

        /// The exact Jacobian of the mode-1 loop, rows by output, columns [`LOOP_KNOWNS`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct LoopJacobian<T = f64> {
            /// `∂p̈/∂(q, ṗ, e_int, v_ref, a_ref)`.
            pub d_pdd: [[T; LOOP_KNOWNS]; 3],
            /// `∂τ/∂(q, ṗ, e_int, v_ref, a_ref)`.
            pub d_tau: [[T; LOOP_KNOWNS]; N_CASTERS],
            /// `∂θ̇s/∂q`.
            pub d_theta_s_dot_dq: [[T; N_Q]; N_CASTERS],
            /// `∂θ̇x/∂q`.
            pub d_theta_x_dot_dq: [[T; N_Q]; N_CASTERS],
        }
    }
}
