//! Emits `generated/src/c3p.rs`: the functions of the model as straight-line
//! Rust, formatted by prettyplease, with a header giving the description's
//! hash and the operation counts. Byte-for-byte deterministic.
//!
//! Every function takes the prepared parameters (`p: &PreparedParams`, see [`crate::prepare`]):
//! its parameter-only work is done once in `Params::prepare`, and its operation count is the
//! work per state evaluation, with the hoisted part counted apart.
//!
//! The emitters: `model_functions` (Jacobians of the casters, `M_r` and `h_r`, the right-hand
//! side, the inverse-dynamics terms, the energy), [`jacobian`] (the exact Jacobians of the
//! right-hand side and the terms, the parameter dependencies), [`loop_jacobian`] (that of the
//! velocity loop), [`function`] (what they share); this module assembles the file.

mod extensions;
pub mod function;
pub mod jacobian;
pub mod loop_jacobian;
mod model_functions;
mod unconstrained;

use crate::description::{Contact, Description};
use crate::emit;
use crate::model::Model;
use crate::partials::Partials;
use crate::prepare::Prepared;
use crate::robot::{Variant, EXTENSIONS};
use function::{param_inputs, Func};
use model_functions::*;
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
    /// The file name in `generated/src/`: `c3p.rs` for a no-slip description, `c3p_slip.rs`
    /// for a friction-contact one (whose file holds the no-slip model too).
    pub file: &'static str,
    pub source: String,
    pub ops: OpCounts,
    pub description_hash: String,
    pub model_hash: String,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Derives the model of `desc` and emits the Rust source of `c3p.rs`.
///
/// Errors (never panics) for a description that [`Description::validate`] refuses.
pub fn generate(desc: &Description, desc_bytes: &[u8], source_name: &str) -> Result<Generated, String> {
    desc.validate()?;
    // The two models of the description (robot.rs, `Variant`): the ideal one, what the FMU
    // evaluates while the §10 parameters are at their defaults, and the real one.
    let mut model = Model::derive_variant(desc, Variant::Ideal)?;
    let mut real = Model::derive_variant(desc, Variant::Real)?;
    let expanded = plain_projection_ops(&mut model);
    let parts = model.partials();
    let real_parts = real.partials();
    // The functions in the order of the file; the prepared fields are numbered in this order.
    let prep = &mut Prepared::new(param_inputs(desc));
    let (funcs, _) = emit_functions(&mut model, &parts, prep);
    let real_prep = &mut Prepared::new(param_inputs(desc));
    // the real model's patterns: they hold the ideal one's (its terms are the real ones' at zero)
    let (mut real_funcs, patterns) = emit_functions(&mut real, &real_parts, real_prep);
    let dispatch: Vec<TokenStream> = funcs.iter().map(|(_, f)| dispatcher(&f.tokens)).collect();
    real_funcs.extend([
        ("normal_loads", extensions::normal_loads(&real, real_prep)),
        ("dissipated_power", extensions::dissipated_power(&mut real, real_prep)),
    ]);
    let ops = op_counts(&funcs, prep, expanded);
    let real_ops = op_counts(&real_funcs, real_prep, 0);
    let (slip_module, slip_ops) = match desc.contact {
        Contact::Friction => {
            let (module, ops) = unconstrained::module(desc, &mut real);
            (module, Some(ops))
        }
        Contact::NoSlip => (TokenStream::new(), None),
    };
    let bodies = funcs.iter().map(|(_, f)| emit::checked_trig(f.tokens.clone()));
    let real_bodies = real_funcs.iter().map(|(_, f)| emit::checked_trig(f.tokens.clone()));
    let (prepared, real_prepared) = (prep.tokens("prepare_ideal"), real_prep.tokens("prepare_real"));
    let top = prepared_items(desc);
    let functions = quote! {
        /// The ideal model (c3p-model.md §1–§8): the functions while every §10 parameter is at its default.
        pub mod ideal {
            use super::*;
            #prepared
            #(#bodies)*
        }
        /// The real model (c3p-model.md §10): the platform's centre of mass off its centre, friction
        /// and rolling resistance.
        pub mod real {
            use super::*;
            #real_prepared
            #(#real_bodies)*
        }
        #top
        #(#dispatch)*
        #slip_module
    };
    let hashes = Hashes {
        model: hex(&Sha256::digest(functions.to_string().as_bytes())),
        description: hex(&Sha256::digest(desc_bytes)),
    };
    let items = [
        constants(desc, &model, &ops, &real_ops, &hashes),
        parameter_items(desc),
        output_types(),
        jacobian::types(),
        loop_jacobian::types(),
        crate::sin_cos::kernel(),
    ];
    let file = quote! {
        #![allow(unused_variables, clippy::all)]
        #(#items)*
        #(#patterns)*
        #functions
    };
    let syntax: syn::File = syn::parse2(file).map_err(|e| format!("internal: emitted code does not parse: {e}"))?;
    let body = prettyplease::unparse(&syntax);
    let mut header = file_header(desc, source_name, &hashes.description, &ops, &real_ops, expanded);
    if let Some(slip_ops) = &slip_ops {
        header = header.replacen("// generator wall time", &unconstrained::header(slip_ops), 1);
    }
    let file = match desc.contact {
        Contact::NoSlip => "c3p.rs",
        Contact::Friction => "c3p_slip.rs",
    };
    Ok(Generated { file, source: header + &body, ops, description_hash: hashes.description, model_hash: hashes.model })
}

/// The cost of M_r + h_r as the plain projection SᵀMS, Sᵀ(MṠṗ + G) would evaluate it,
/// term by term: what factoring and CSE start from.
fn plain_projection_ops(model: &mut Model) -> usize {
    let (mr_plain, hr_plain) = model.reduced_plain();
    mr_plain.iter().flatten().chain(&hr_plain).map(|&e| model.ctx.naive_ops(e)).sum()
}

/// Every emitted function in the order of the file, with its name; and the structural-zero
/// patterns of the Jacobians.
fn emit_functions(
    model: &mut Model,
    parts: &Partials,
    prep: &mut Prepared,
) -> (Vec<(&'static str, Func)>, [TokenStream; 4]) {
    let ts = model.robot.theta_s.clone();
    let tx = model.robot.theta_x.clone();
    let j_inx_doc = "Wheel Jacobian `J_inx(q)` of eq. (2), world frame: `θ̇x = J_inx ṗ`.";
    let j_ins_doc = "Steering Jacobian `J_ins(q)` of eq. (3), world frame: `θ̇s = J_ins ṗ`.";
    let mut funcs: Vec<(&str, Func)> = vec![
        ("j_inx", jacobian_rows(model, prep, &tx, j_inx_doc, "j_inx")),
        ("j_ins", jacobian_rows(model, prep, &ts, j_ins_doc, "j_ins")),
        ("mr_hr", mr_hr(model, prep)),
        ("rhs", rhs(model, prep)),
        ("dynamics_terms", dynamics_terms(model, prep)),
        ("g_cs", g_cs(model, prep)),
    ];
    let rhs_jac = jacobian::rhs_jacobian(model, parts, prep);
    let terms_jac = jacobian::terms_jacobian(model, parts, prep);
    let loop_jac = loop_jacobian::loop_jacobian(model, parts, prep);
    let param_deps = jacobian::parameter_dependencies(model, parts);
    let patterns = [rhs_jac.pattern, terms_jac.pattern, loop_jac.pattern, param_deps];
    funcs.extend([
        ("rhs_jacobian", rhs_jac.func),
        ("terms_jacobian", terms_jac.func),
        ("loop_jacobian", loop_jac.func),
        ("kinetic_energy", kinetic_energy(model, prep)),
        ("mass_matrix", mass_matrix(model, prep)),
        ("coriolis", coriolis(model, prep)),
    ]);
    (funcs, patterns)
}

/// The operation counts of `funcs`, of `prep`, and the plain projection's (`mr_hr_expanded`).
fn op_counts(funcs: &[(&str, Func)], prep: &Prepared, expanded: usize) -> OpCounts {
    let mut ops = OpCounts {
        rows: funcs.iter().map(|(n, f)| (n.to_string(), f.ops.per_state)).collect(),
        prepare_rows: funcs.iter().map(|(n, f)| (n.to_string(), f.ops.prepare)).collect(),
        prepare: prep.op_count(),
    };
    ops.rows.push(("mr_hr_expanded".to_string(), expanded));
    ops
}

/// SHA-256 of the emitted equations and of the robot description.
struct Hashes {
    model: String,
    description: String,
}

fn usize_literal(n: usize) -> proc_macro2::Literal {
    proc_macro2::Literal::usize_unsuffixed(n)
}

/// The sizes, hip angles, name, hashes and operation counts as constants.
fn constants(desc: &Description, model: &Model, ops: &OpCounts, real_ops: &OpCounts, hashes: &Hashes) -> TokenStream {
    let real_rhs_ops = usize_literal(real_ops.get("rhs"));
    let real_rhs_jac_ops = usize_literal(real_ops.get("rhs_jacobian"));
    let real_terms_ops = usize_literal(real_ops.get("dynamics_terms"));
    let real_loop_jac_ops = usize_literal(real_ops.get("loop_jacobian"));
    let terms_ops = usize_literal(ops.get("dynamics_terms"));
    let n = model.n_casters();
    let alpha: Vec<TokenStream> = model.robot.alpha.iter().map(|&a| emit::float_literal(a)).collect();
    let n_q = usize_literal(3 + 2 * n);
    let mr_hr_ops = usize_literal(ops.get("mr_hr"));
    let rhs_ops = usize_literal(ops.get("rhs"));
    let mr_hr_prepare_ops = usize_literal(ops.prepare_of("mr_hr"));
    let rhs_prepare_ops = usize_literal(ops.prepare_of("rhs"));
    let rhs_jac_ops = usize_literal(ops.get("rhs_jacobian"));
    let terms_jac_ops = usize_literal(ops.get("terms_jacobian"));
    let loop_jac_ops = usize_literal(ops.get("loop_jacobian"));
    let n_lit = usize_literal(n);
    let name = &desc.name;
    let (description_hash, model_hash) = (&hashes.description, &hashes.model);
    quote! {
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
        /// Floating-point operations of `dynamics_terms` per state evaluation, after CSE.
        pub const DYNAMICS_TERMS_OPS: usize = #terms_ops;
        /// The same counts for the real model (c3p-model.md §10, [`real`]).
        pub const REAL_RHS_OPS: usize = #real_rhs_ops;
        pub const REAL_RHS_JACOBIAN_OPS: usize = #real_rhs_jac_ops;
        pub const REAL_DYNAMICS_TERMS_OPS: usize = #real_terms_ops;
        pub const REAL_LOOP_JACOBIAN_OPS: usize = #real_loop_jac_ops;

    }
}

/// `Params` (with its defaults and array conversions), `ParamInfo`, the tables `PARAMS` and
/// `RUNTIME_PARAMS`, and `runtime_param`.
fn parameter_items(desc: &Description) -> TokenStream {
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
    let table: Vec<_> = physical.iter().map(param_info).collect();
    let n_params = usize_literal(physical.len());
    let runtime_table: Vec<_> = desc.parameters.runtime.iter().map(param_info).collect();
    let n_runtime = usize_literal(runtime_table.len());
    let index = (0..physical.len()).map(usize_literal);
    quote! {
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

        /// One parameter of the robot description.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ParamInfo {
            /// FMU name.
            pub name: &'static str,
            pub unit: &'static str,
            /// The description's value (for a physical parameter, that in [`Params::DEFAULT`]).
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

        /// Number of controller and solver settings in the robot description.
        pub const N_RUNTIME_PARAMS: usize = #n_runtime;

        /// The controller and solver settings of the robot description (`[parameters.runtime]`):
        /// parameters of the FMU, not symbols of the equations; see [`runtime_param`].
        pub const RUNTIME_PARAMS: [ParamInfo; N_RUNTIME_PARAMS] = [#(#runtime_table),*];

        /// The entry of [`RUNTIME_PARAMS`] called `name`; in a const context, a name the
        /// description lacks is a compile error.
        pub const fn runtime_param(name: &str) -> &'static ParamInfo {
            let mut i = 0;
            while i < N_RUNTIME_PARAMS {
                if str_eq(RUNTIME_PARAMS[i].name, name) {
                    return &RUNTIME_PARAMS[i];
                }
                i += 1;
            }
            panic!("no such parameter in [parameters.runtime] of the robot description")
        }

        /// The entry of [`PARAMS`] called `name` (its FMU name); in a const context, a name the
        /// description lacks is a compile error.
        pub const fn param(name: &str) -> &'static ParamInfo {
            let mut i = 0;
            while i < N_PARAMS {
                if str_eq(PARAMS[i].name, name) {
                    return &PARAMS[i];
                }
                i += 1;
            }
            panic!("no such parameter in [parameters.physical] of the robot description")
        }

        const fn str_eq(a: &str, b: &str) -> bool {
            let (a, b) = (a.as_bytes(), b.as_bytes());
            if a.len() != b.len() {
                return false;
            }
            let mut i = 0;
            while i < a.len() {
                if a[i] != b[i] {
                    return false;
                }
                i += 1;
            }
            true
        }

    }
}

/// The `ParamInfo` row of one parameter.
fn param_info(p: &crate::description::Param) -> TokenStream {
    let (name, unit, about) = (&p.name, &p.unit, &p.description);
    let v = emit::float_literal(p.value);
    let [lo, hi] = p.admissible().map(emit::float_literal);
    quote!(ParamInfo { name: #name, unit: #unit, default: #v, min: #lo, max: #hi, description: #about })
}

/// The output structs of `rhs` and `dynamics_terms`.
fn output_types() -> TokenStream {
    quote! {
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
    }
}

/// The comment block at the top of the file: source, robot, operation counts.
fn file_header(
    desc: &Description,
    source_name: &str,
    description_hash: &str,
    ops: &OpCounts,
    real_ops: &OpCounts,
    expanded: usize,
) -> String {
    let (name, n) = (&desc.name, desc.casters.len());
    let mut header = String::new();
    header.push_str("// @generated by modelgen — do not edit. Regenerate with `cargo xtask regen`.\n");
    header.push_str(&format!("// robot description: {source_name} (sha256 {description_hash})\n"));
    header.push_str(&format!(
        "// robot: {name}, {n} casters, hip angles [deg]: {}\n",
        desc.casters.iter().map(|c| format!("{}", c.alpha_deg)).collect::<Vec<_>>().join(", ")
    ));
    header.push_str("// ops after CSE (+ - * / neg sin cos sqrt) per state evaluation, and the parameter-only\n");
    header.push_str("// work of each function, done once in `Params::prepare` when the parameters change:\n");
    for (f, k) in ops.rows.iter().filter(|r| r.0 != "mr_hr_expanded") {
        header.push_str(&format!("// ops: {f} = {k} per state evaluation, {} in prepare\n", ops.prepare_of(f)));
    }
    header.push_str(&format!("// ops: prepare = {} (all functions, shared values once)\n", ops.prepare));
    header.push_str(
        "// the real model (c3p-model.md §10, module `real`; used when a §10 parameter is not at its default):\n",
    );
    for (f, k) in real_ops.rows.iter().filter(|r| r.0 != "mr_hr_expanded") {
        header
            .push_str(&format!("// ops: real {f} = {k} per state evaluation, {} in prepare\n", real_ops.prepare_of(f)));
    }
    header.push_str(&format!("// ops: real prepare = {}\n", real_ops.prepare));
    header.push_str(&format!(
        "// (M_r + h_r as the expanded plain projection SᵀMS, Sᵀ(MṠṗ + G), term by term: {expanded} ops)\n"
    ));
    header.push_str("// generator wall time: printed by modelgen and written to target/modelgen-report.txt by\n");
    header.push_str("// `cargo xtask regen` (kept out of this file so that regeneration is byte-for-byte identical)\n");
    header.push('\n');
    header
}

/// The public function of `f` (an emitted function of the ideal model, whose first argument is
/// `p: &PreparedParams`): the same signature on the top-level prepared parameters, calling the
/// real model's function when a §10 parameter is off its default, the ideal one's otherwise.
fn dispatcher(f: &TokenStream) -> TokenStream {
    let emit::RawFn { attrs, vis, sig, .. } =
        syn::parse2(f.clone()).unwrap_or_else(|e| panic!("internal: an emitted function does not parse: {e}"));
    let name = &sig.ident;
    let rest: Vec<&syn::Pat> = sig
        .inputs
        .iter()
        .skip(1)
        .map(|a| match a {
            syn::FnArg::Typed(t) => &*t.pat,
            syn::FnArg::Receiver(_) => panic!("emitted functions take no self"),
        })
        .collect();
    quote! {
        #(#attrs)*
        #[inline]
        #vis #sig {
            if p.extended { real::#name(&p.real, #(#rest),*) } else { ideal::#name(&p.ideal, #(#rest),*) }
        }
    }
}

/// The prepared parameters of both models and the switch between them; the real model's
/// normal loads and dissipated power, for either.
fn prepared_items(desc: &Description) -> TokenStream {
    let ext: Vec<_> = desc
        .parameters
        .physical
        .iter()
        .filter(|p| EXTENSIONS.contains(&p.field().as_str()))
        .map(|p| format_ident!("{}", p.field()))
        .collect();
    let names = EXTENSIONS.join(", ");
    let doc =
        format!("Are the §10 parameters ({names}) at their defaults (zero), so that the ideal model is the model?");
    quote! {
        /// Operations of [`Params::prepare`]: the prepared parameters of both models.
        pub const PREPARE_OPS: usize = ideal::PREPARE_OPS + real::PREPARE_OPS;

        /// The parameters prepared for both models, and which of the two the functions
        /// evaluate; computed once by [`Params::prepare`] whenever the parameters change.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct PreparedParams {
            /// The parameters these were prepared from.
            pub params: Params,
            /// A §10 parameter is off its default: the functions evaluate the [`real`] model.
            pub extended: bool,
            pub ideal: ideal::PreparedParams,
            pub real: real::PreparedParams,
        }

        impl Params {
            #[doc = #doc]
            pub fn extensions_off(&self) -> bool {
                #(self.#ext == 0.0)&&*
            }

            /// The prepared parameters ([`PREPARE_OPS`] operations): compute them when the
            /// parameters change, not per state.
            pub fn prepare(&self) -> PreparedParams {
                PreparedParams {
                    params: *self,
                    extended: !self.extensions_off(),
                    ideal: self.prepare_ideal(),
                    real: self.prepare_real(),
                }
            }
        }

        impl PreparedParams {
            /// Were these prepared from `p`, bit for bit?
            pub fn is_of(&self, p: &Params) -> bool {
                self.real.is_of(p)
            }
        }

        impl Default for PreparedParams {
            fn default() -> PreparedParams { Params::DEFAULT.prepare() }
        }

        /// The static normal loads `N_i` (N) of c3p-model.md §10.2, either model.
        #[inline]
        pub fn normal_loads(p: &PreparedParams) -> [f64; N_CASTERS] {
            real::normal_loads(&p.real)
        }

        /// `P_diss = −Q·q̇` (W) and its partials in `q` and `ṗ`; zero for the ideal model.
        #[inline]
        pub fn dissipated_power(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> (f64, [f64; N_Q], [f64; 3]) {
            if p.extended { real::dissipated_power(&p.real, q, pdot) } else { (0.0, [0.0; N_Q], [0.0; 3]) }
        }
    }
}
