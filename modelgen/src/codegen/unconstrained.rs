//! Emits the unconstrained model of a friction-contact description (c3p-model.md §11), the
//! module `unconstrained` of `c3p_slip.rs`: every coordinate independent, the no-slip
//! constraints replaced by the wheels' friction forces.
//!
//! `M(q) q̈ = B τ + f(q, q̇)` with `f = Q_c + Q_d − G` (contact friction, §10.2 dissipation,
//! bias): `rhs` solves it by `LDLᵀ` of `M` (a 9×9 for three casters, whose spin rows are
//! diagonal: the zeros fold away while emitting). `rhs_jacobian` forms
//! `dq̈ = M⁻¹ (∂f − ∂M q̈, ∂f/∂q̇, B)` in the same emission graph, so its columns share the factor
//! of `M` and every subexpression with `q̈`; the symbolic partials come from the memoised
//! [`crate::expr::Ctx::diff`], nothing is approximated.

use super::function::{finish, matrix_tokens, setup, vector_tokens, Func, Rates};
use super::jacobian::pattern_matrix;
use super::OpCounts;
use crate::contact::WheelContact;
use crate::description::Description;
use crate::expr::ExprId;
use crate::ir::Node;
use crate::lower::Lower;
use crate::mech;
use crate::model::Model;
use crate::prepare::Prepared;
use proc_macro2::TokenStream;
use quote::quote;

/// The unconstrained model of a friction-contact description (c3p-model.md §11) as the module
/// `unconstrained`, with its own prepared parameters; and its operation counts.
pub(super) fn module(desc: &Description, real: &mut Model) -> (TokenStream, OpCounts) {
    let eq = Equations::derive(real);
    let prep = &mut Prepared::new(super::function::param_inputs(desc));
    let (jac, pattern) = rhs_jacobian(real, &eq, prep);
    let [kinetic, dissipated] = energy(real, prep);
    let funcs = vec![
        ("rhs", rhs(real, &eq, prep)),
        ("rhs_jacobian", jac),
        ("contact", contact(real, prep)),
        ("kinetic_energy", kinetic),
        ("dissipated_power", dissipated),
        ("output_partials", output_partials(real, &eq, prep)),
    ];
    let ops = super::op_counts(&funcs, prep, 0);
    let lit = |name: &str| super::usize_literal(ops.get(name));
    let (rhs_ops, jac_ops, contact_ops) = (lit("rhs"), lit("rhs_jacobian"), lit("contact"));
    let prepared = prep.tokens("prepare_unconstrained");
    let types = types();
    let bodies = funcs.iter().map(|(_, f)| crate::emit::checked_trig(f.tokens.clone()));
    let module = quote! {
        /// The slip model (c3p-model.md §11): every coordinate free, regularised Coulomb
        /// friction at the contacts instead of the no-slip constraints. The functions outside
        /// this module are the same robot's no-slip model, which the mode-1 controller uses.
        pub mod unconstrained {
            use super::*;
            /// Floating-point operations of [`rhs`] per state evaluation, after CSE.
            pub const RHS_OPS: usize = #rhs_ops;
            /// Floating-point operations of [`rhs_jacobian`] per state evaluation, after CSE.
            pub const RHS_JACOBIAN_OPS: usize = #jac_ops;
            /// Floating-point operations of [`contact`] per state evaluation, after CSE.
            pub const CONTACT_OPS: usize = #contact_ops;
            #prepared
            #types
            #pattern
            #(#bodies)*
        }
    };
    (module, ops)
}

/// The header lines of the unconstrained model's operation counts.
pub(super) fn header(ops: &OpCounts) -> String {
    let mut h = String::from(
        "// the slip model (c3p-model.md §11, module `unconstrained`: no constraints, contact friction):\n",
    );
    for (f, k) in ops.rows.iter().filter(|r| r.0 != "mr_hr_expanded") {
        h.push_str(&format!(
            "// ops: unconstrained {f} = {k} per state evaluation, {} in prepare\n",
            ops.prepare_of(f)
        ));
    }
    h.push_str(&format!("// ops: unconstrained prepare = {}\n", ops.prepare));
    h + "// generator wall time"
}

/// `f = Q_c + Q_d − G` and the symbolic partials the Jacobian needs, over the coordinates.
pub(crate) struct Equations {
    f: Vec<ExprId>,
    /// `∂f_k/∂q_m` `[k][m]`, `∂f_k/∂q̇_m` `[k][m]`.
    df_dq: Vec<Vec<ExprId>>,
    df_dqdot: Vec<Vec<ExprId>>,
    /// `∂M_kj/∂q_m` `[k][j][m]`.
    dm_dq: Vec<Vec<Vec<ExprId>>>,
    /// The partials of the outputs that are not states (for the tangents of the outputs):
    /// `[quantity][caster][m]` over `q` and over `q̇` of slip_long, slip_lat, force_long,
    /// force_lat; `[m]` of `T` and of `P_diss`.
    contact_dq: Vec<Vec<Vec<ExprId>>>,
    contact_dqdot: Vec<Vec<Vec<ExprId>>>,
    energy_dq: [Vec<ExprId>; 2],
    energy_dqdot: [Vec<ExprId>; 2],
}

impl Equations {
    pub(crate) fn derive(model: &mut Model) -> Equations {
        let sys = &model.robot.system;
        let nq = sys.coords.len();
        let (q, qdot): (Vec<_>, Vec<_>) = sys.coords.iter().map(|c| (c.q, c.qdot)).unzip();
        let forces: Vec<&mech::GeneralizedForce> =
            sys.forces.iter().chain(model.robot.contacts.iter().map(|c| &c.generalized)).collect();
        let ctx = &mut model.ctx;
        let f: Vec<ExprId> = (0..nq)
            .map(|k| {
                let parts: Vec<ExprId> = forces.iter().map(|g| g.components[k]).collect();
                let q_k = ctx.sum(parts);
                ctx.sub(q_k, model.g[k])
            })
            .collect();
        // through the contacts' slip symbols (contact.rs: the law reads the slips as values)
        let contacts = &model.robot.contacts;
        let partials = |ctx: &mut crate::expr::Ctx, e: ExprId, by: &[crate::expr::SymId]| {
            by.iter().map(|&v| WheelContact::total_partial(ctx, contacts, e, v)).collect::<Vec<_>>()
        };
        let df_dq = f.iter().map(|&e| partials(ctx, e, &q)).collect();
        let df_dqdot = f.iter().map(|&e| partials(ctx, e, &qdot)).collect();
        let dm_dq = model.m.iter().map(|row| row.iter().map(|&e| partials(ctx, e, &q)).collect()).collect();
        let quantities: Vec<Vec<ExprId>> = (0..4)
            .map(|k| model.robot.contacts.iter().map(|c| if k < 2 { c.slip[k] } else { c.force[k - 2] }).collect())
            .collect();
        let by = |ctx: &mut crate::expr::Ctx, v: &[crate::expr::SymId]| -> Vec<Vec<Vec<ExprId>>> {
            quantities.iter().map(|qs| qs.iter().map(|&e| partials(ctx, e, v)).collect()).collect()
        };
        let (contact_dq, contact_dqdot) = (by(ctx, &q), by(ctx, &qdot));
        let energies = [model.t, model.robot.dissipated_power];
        let energy_dq = energies.map(|e| partials(ctx, e, &q));
        let energy_dqdot = energies.map(|e| partials(ctx, e, &qdot));
        Equations { f, df_dq, df_dqdot, dm_dq, contact_dq, contact_dqdot, energy_dq, energy_dqdot }
    }
}

/// `M` and `B τ + f` lowered, and `q̈` solved from them: what `rhs` and `rhs_jacobian` share,
/// lowered in the same order so that the two give the same bits.
struct Lowered<'a> {
    lw: Lower<'a>,
    m: Vec<Vec<Node>>,
    qdd: Vec<Node>,
}

/// [`setup`] over the free rates, with the contacts' slip symbols bound to their values.
fn setup_free<'a>(model: &'a Model) -> Lower<'a> {
    let mut lw = setup(model, Rates::Full);
    for (sigma, def) in model.robot.contacts.iter().flat_map(WheelContact::slip_definitions) {
        let n = lw.poly(def);
        lw.bind_node(sigma, n);
    }
    lw
}

fn lowered<'a>(model: &'a Model, eq: &Equations) -> Lowered<'a> {
    let mut lw = setup_free(model);
    let m: Vec<Vec<Node>> = model.m.iter().map(|row| row.iter().map(|&e| lw.poly(e)).collect()).collect();
    let mut b: Vec<Node> = eq.f.iter().map(|&e| lw.poly(e)).collect();
    for (i, &j) in model.robot.theta_x.iter().enumerate() {
        let tau = lw.ir.input(&format!("tau[{i}]"));
        b[j] = lw.ir.add(b[j], tau);
    }
    let qdd = mech::solve_ldlt(&mut lw.ir, &m, &b);
    Lowered { lw, m, qdd }
}

pub(crate) fn rhs(model: &Model, eq: &Equations, prep: &mut Prepared) -> Func {
    let Lowered { lw, qdd, .. } = lowered(model, eq);
    let (stmts, ret, ops) = finish(&lw, prep, &qdd, |r| vector_tokens(r, &qdd));
    Func {
        tokens: quote! {
            /// `q̈ = M⁻¹ (B τ + Q_c + Q_d − G)` (c3p-model.md §11): the accelerations of every
            /// coordinate `(X, Y, φ, θs…, θx…)` under wheel torques `τ` (N·m).
            pub fn rhs(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q], tau: &[f64; N_CASTERS]) -> [f64; N_Q] {
                #(#stmts)* #ret
            }
        },
        ops,
    }
}

/// `rhs_jacobian(p, q, q̇, τ) -> ([f64; N_Q], Jacobian)` and the pattern `RHS_JACOBIAN_NZ`.
pub(crate) fn rhs_jacobian(model: &Model, eq: &Equations, prep: &mut Prepared) -> (Func, TokenStream) {
    let Lowered { mut lw, m, qdd } = lowered(model, eq);
    let nq = qdd.len();
    let poly = |lw: &mut Lower, e: &[ExprId]| e.iter().map(|&x| lw.poly(x)).collect::<Vec<Node>>();
    let df_dq: Vec<Vec<Node>> = eq.df_dq.iter().map(|r| poly(&mut lw, r)).collect();
    let df_dqdot: Vec<Vec<Node>> = eq.df_dqdot.iter().map(|r| poly(&mut lw, r)).collect();
    let dm_dq: Vec<Vec<Vec<Node>>> = eq.dm_dq.iter().map(|r| r.iter().map(|e| poly(&mut lw, e)).collect()).collect();
    let ir = &mut lw.ir;
    // one solve with the factor of M per column: ∂f/∂q_m − (∂M/∂q_m) q̈, ∂f/∂q̇_m, and B e_i
    let mut cols_q = Vec::with_capacity(nq);
    for mm in 0..nq {
        let rhs: Vec<Node> = (0..nq)
            .map(|k| {
                let mut acc = df_dq[k][mm];
                for j in 0..nq {
                    let t = ir.mul(dm_dq[k][j][mm], qdd[j]);
                    acc = ir.sub(acc, t);
                }
                acc
            })
            .collect();
        cols_q.push(mech::solve_ldlt(ir, &m, &rhs));
    }
    let cols_qdot: Vec<Vec<Node>> = (0..nq)
        .map(|mm| {
            let rhs: Vec<Node> = (0..nq).map(|k| df_dqdot[k][mm]).collect();
            mech::solve_ldlt(ir, &m, &rhs)
        })
        .collect();
    let cols_tau: Vec<Vec<Node>> = model
        .robot
        .theta_x
        .iter()
        .map(|&j| {
            let e: Vec<Node> = (0..nq).map(|k| ir.constant(if k == j { 1.0 } else { 0.0 })).collect();
            mech::solve_ldlt(ir, &m, &e)
        })
        .collect();
    let rows = |cols: &[Vec<Node>]| (0..nq).map(|k| cols.iter().map(|c| c[k]).collect()).collect::<Vec<Vec<Node>>>();
    let blocks = [rows(&cols_q), rows(&cols_qdot), rows(&cols_tau)];
    let names = [quote!(d_qdd_dq), quote!(d_qdd_dqdot), quote!(d_qdd_dtau)];
    let mut outs = qdd.clone();
    for blk in &blocks {
        outs.extend(blk.iter().flatten());
    }
    let pats = blocks.iter().zip(&names).map(|(blk, name)| {
        let p = pattern_matrix(&lw.ir, blk);
        quote!(#name: #p)
    });
    let pattern = quote! {
        /// Structural non-zeros of [`rhs_jacobian`] (`true`: not identically zero).
        pub const RHS_JACOBIAN_NZ: Jacobian<bool> = Jacobian { #(#pats),* };
    };
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let a = vector_tokens(r, &qdd);
        let fields = blocks.iter().zip(&names).map(|(blk, name)| {
            let m = matrix_tokens(r, blk);
            quote!(#name: #m)
        });
        quote!((#a, Jacobian { #(#fields),* }))
    });
    let tokens = quote! {
        /// [`rhs`] and its exact Jacobian with respect to `q`, `q̇` and `τ`:
        /// `dq̈ = M⁻¹ (∂f − ∂M q̈, ∂f/∂q̇, B)`, sharing the factor of `M`.
        pub fn rhs_jacobian(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q], tau: &[f64; N_CASTERS]) -> ([f64; N_Q], Jacobian) {
            #(#stmts)* #ret
        }
    };
    (Func { tokens, ops }, pattern)
}

/// `contact(p, q, q̇) -> Contact`: slip velocities and friction forces of every wheel.
pub(crate) fn contact(model: &Model, prep: &mut Prepared) -> Func {
    let mut lw = setup_free(model);
    let contacts = &model.robot.contacts;
    let mut field = |pick: &dyn Fn(&crate::contact::WheelContact) -> ExprId| {
        contacts.iter().map(|c| lw.poly(pick(c))).collect::<Vec<Node>>()
    };
    let fields = [field(&|c| c.slip[0]), field(&|c| c.slip[1]), field(&|c| c.force[0]), field(&|c| c.force[1])];
    let outs: Vec<Node> = fields.iter().flatten().copied().collect();
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let [a, b, c, d] = [0, 1, 2, 3].map(|i| vector_tokens(r, &fields[i]));
        quote!(Contact { slip_long: #a, slip_lat: #b, force_long: #c, force_lat: #d })
    });
    Func {
        tokens: quote! {
            /// The wheels' slip velocities and friction forces (c3p-model.md §11).
            pub fn contact(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q]) -> Contact { #(#stmts)* #ret }
        },
        ops,
    }
}

/// `kinetic_energy(p, q, q̇)` and `dissipated_power(p, q, q̇)` over the free rates.
pub(crate) fn energy(model: &Model, prep: &mut Prepared) -> [Func; 2] {
    let mut lw = setup(model, Rates::Full);
    let t = lw.poly(model.t);
    let (stmts, ret, ops) = finish(&lw, prep, &[t], |r| r(t));
    let kinetic = Func {
        tokens: quote! {
            /// Kinetic energy `T(q, q̇)` (J), every rate free.
            pub fn kinetic_energy(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q]) -> f64 { #(#stmts)* #ret }
        },
        ops,
    };
    let mut lw = setup(model, Rates::Full);
    let d = lw.poly(model.robot.dissipated_power);
    let (stmts, ret, ops) = finish(&lw, prep, &[d], |r| r(d));
    let dissipated = Func {
        tokens: quote! {
            /// `P_diss = −Q_d·q̇` (W) of the §10.2 dissipation, every rate free.
            pub fn dissipated_power(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q]) -> f64 { #(#stmts)* #ret }
        },
        ops,
    };
    [kinetic, dissipated]
}

/// `output_partials(p, q, q̇) -> OutputPartials`: the partials of the contact quantities and of
/// `T` and `P_diss` in `q` and `q̇` (what the outputs' tangents chain).
pub(crate) fn output_partials(model: &Model, eq: &Equations, prep: &mut Prepared) -> Func {
    let mut lw = setup_free(model);
    let mut mat =
        |m: &Vec<Vec<ExprId>>| m.iter().map(|r| r.iter().map(|&e| lw.poly(e)).collect()).collect::<Vec<Vec<Node>>>();
    let dq: Vec<Vec<Vec<Node>>> = eq.contact_dq.iter().map(&mut mat).collect();
    let dv: Vec<Vec<Vec<Node>>> = eq.contact_dqdot.iter().map(&mut mat).collect();
    let energy: Vec<Vec<Node>> =
        eq.energy_dq.iter().chain(&eq.energy_dqdot).map(|v| v.iter().map(|&e| lw.poly(e)).collect()).collect();
    let mut outs: Vec<Node> = dq.iter().chain(&dv).flatten().flatten().copied().collect();
    outs.extend(energy.iter().flatten());
    let (stmts, ret, ops) = finish(&lw, prep, &outs, |r| {
        let m = |x: &Vec<Vec<Node>>| matrix_tokens(r, x);
        let [a, b, c, d] = [0, 1, 2, 3].map(|k| m(&dq[k]));
        let [e, f, g, h] = [0, 1, 2, 3].map(|k| m(&dv[k]));
        let [t_q, p_q, t_v, p_v] = [0, 1, 2, 3].map(|k| vector_tokens(r, &energy[k]));
        quote!(OutputPartials {
            d_slip_long_dq: #a, d_slip_lat_dq: #b, d_force_long_dq: #c, d_force_lat_dq: #d,
            d_slip_long_dqdot: #e, d_slip_lat_dqdot: #f, d_force_long_dqdot: #g, d_force_lat_dqdot: #h,
            d_kinetic_energy_dq: #t_q, d_power_dissipated_dq: #p_q,
            d_kinetic_energy_dqdot: #t_v, d_power_dissipated_dqdot: #p_v,
        })
    });
    Func {
        tokens: quote! {
            /// The partials in `q` and `q̇` of the contact quantities of [`contact`], of `T` and of
            /// `P_diss` (the tangents of the slip model's outputs chain them).
            pub fn output_partials(p: &PreparedParams, q: &[f64; N_Q], qdot: &[f64; N_Q]) -> OutputPartials { #(#stmts)* #ret }
        },
        ops,
    }
}

/// The output types of the module.
pub(crate) fn types() -> TokenStream {
    quote! {
        /// The exact Jacobian of [`rhs`], rows by acceleration `q̈_k`, columns by known.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Jacobian<T = f64> {
            /// `∂q̈/∂q`.
            pub d_qdd_dq: [[T; N_Q]; N_Q],
            /// `∂q̈/∂q̇`.
            pub d_qdd_dqdot: [[T; N_Q]; N_Q],
            /// `∂q̈/∂τ = M⁻¹ B`.
            pub d_qdd_dtau: [[T; N_CASTERS]; N_Q],
        }

        /// The partials of [`output_partials`], `[caster][coordinate]` and `[coordinate]`.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct OutputPartials {
            pub d_slip_long_dq: [[f64; N_Q]; N_CASTERS],
            pub d_slip_lat_dq: [[f64; N_Q]; N_CASTERS],
            pub d_force_long_dq: [[f64; N_Q]; N_CASTERS],
            pub d_force_lat_dq: [[f64; N_Q]; N_CASTERS],
            pub d_slip_long_dqdot: [[f64; N_Q]; N_CASTERS],
            pub d_slip_lat_dqdot: [[f64; N_Q]; N_CASTERS],
            pub d_force_long_dqdot: [[f64; N_Q]; N_CASTERS],
            pub d_force_lat_dqdot: [[f64; N_Q]; N_CASTERS],
            pub d_kinetic_energy_dq: [f64; N_Q],
            pub d_power_dissipated_dq: [f64; N_Q],
            pub d_kinetic_energy_dqdot: [f64; N_Q],
            pub d_power_dissipated_dqdot: [f64; N_Q],
        }

        /// The contact of every wheel (c3p-model.md §11), in the rolling direction `w_i` and
        /// along the axle `a_i` of its caster.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Contact {
            /// `s_l = v_NC·w − r θ̇x` (m/s).
            pub slip_long: [f64; N_CASTERS],
            /// `s_t = v_NC·a` (m/s).
            pub slip_lat: [f64; N_CASTERS],
            /// Friction force on the wheel along `w` (N).
            pub force_long: [f64; N_CASTERS],
            /// Friction force on the wheel along `a` (N).
            pub force_lat: [f64; N_CASTERS],
        }
    }
}
