//! Prepared parameters: the parameter-only work of every emitted function, hoisted out of the
//! per-state evaluation and computed once, by `Params::prepare`, when the parameters change.
//!
//! A node of a function's emission graph is parameter-only when every input it reaches is a
//! physical parameter (`1/r`, `h (I_wx/r² + m_w + m_l)`, `e_l (2 − e_l) − 1`, …). The largest such
//! nodes that the per-state work reads (the operands of nodes that also depend on the state, and
//! outputs) are hoisted: copied into one graph shared by all functions, so a value several
//! functions need is one field, computed once, and read by the functions as `p.k…`.
//!
//! Invariant: the copy is made by the same constructors from copies of the same operands, so it
//! performs the same operations in the same order (checked per node); the hoisted code computes
//! the same bits as the code it replaces. Only where a value is computed moves.

use crate::emit;
use crate::ir::{Ir, Node, Op};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::HashMap;

/// A physical parameter: field `h` of `Params`, read as `state_source` (`p.params.h`) by the
/// per-state functions and as `self.h` by `Params::prepare`.
pub struct ParamInput {
    pub field: String,
    pub state_source: String,
    /// Name in the field documentation (the FMU name, `I_wx`).
    pub name: String,
}

/// The shared graph of the hoisted values and the fields they are stored in.
pub struct Prepared {
    ir: Ir,
    /// The prepared-graph node of each field, in field order (the order of first use).
    fields: Vec<Node>,
    field_of: HashMap<Node, usize>,
    prepare_source: HashMap<String, String>,
    names: HashMap<String, String>,
    params: Vec<String>,
}

/// What a function reads from the prepared parameters: node of its graph → `p.k…`.
pub type Hoisted = HashMap<Node, TokenStream>;

fn field_ident(i: usize) -> proc_macro2::Ident {
    format_ident!("k{}", i)
}

impl Prepared {
    pub fn new(params: impl IntoIterator<Item = ParamInput>) -> Prepared {
        let (mut prepare_source, mut names, mut fields) = (HashMap::new(), HashMap::new(), Vec::new());
        for p in params {
            let src = format!("self.{}", p.field);
            names.insert(src.clone(), p.name);
            prepare_source.insert(p.state_source, src);
            fields.push(p.field);
        }
        Prepared { ir: Ir::new(), fields: Vec::new(), field_of: HashMap::new(), prepare_source, names, params: fields }
    }

    /// Hoists the parameter-only work of the function of graph `ir` computing `outputs`.
    pub fn hoist(&mut self, ir: &Ir, outputs: &[Node]) -> Hoisted {
        let param_only = ir.depends_only_on(&|src| self.prepare_source.contains_key(src));
        let is_work = |n: Node| param_only[n.index()] && !matches!(ir.ops[n.index()], Op::Const(_) | Op::Input(_));
        let mut roots: Vec<Node> = Vec::new();
        for n in ir.schedule(outputs) {
            if !param_only[n.index()] {
                roots.extend(ir.children(n).into_iter().filter(|&k| is_work(k)));
            }
        }
        roots.extend(outputs.iter().copied().filter(|&o| is_work(o)));
        let mut memo: HashMap<Node, Node> = HashMap::new();
        let mut field_of_root: HashMap<Node, usize> = HashMap::new();
        for r in roots {
            if field_of_root.contains_key(&r) {
                continue;
            }
            let copy = self.copy(ir, r, &mut memo);
            let next = self.fields.len();
            let field = *self.field_of.entry(copy).or_insert(next);
            if field == next {
                self.fields.push(copy);
            }
            field_of_root.insert(r, field);
        }
        if cfg!(debug_assertions) {
            self.check_same_bits(ir, outputs, &field_of_root);
        }
        field_of_root
            .into_iter()
            .map(|(r, f)| {
                let id = field_ident(f);
                (r, quote!(p.#id))
            })
            .collect()
    }

    /// The invariant of the module, at one point: the function's outputs computed whole and
    /// computed from the prepared fields are the same bits.
    fn check_same_bits(&self, ir: &Ir, outputs: &[Node], field_of_root: &HashMap<Node, usize>) {
        // Inputs in [0.5, 1.5), the parameter the same value under both of its names.
        let value = |key: &str| {
            let h = key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3));
            0.5 + (h % 1000) as f64 / 1000.0
        };
        let state_input = |src: &str| value(self.prepare_source.get(src).map_or(src, String::as_str));
        let fields = self.ir.eval(&self.fields, &value, &HashMap::new());
        let given: HashMap<Node, f64> = field_of_root.iter().map(|(&r, &f)| (r, fields[f])).collect();
        let whole = ir.eval(outputs, &state_input, &HashMap::new());
        let split = ir.eval(outputs, &state_input, &given);
        for (k, (a, b)) in whole.iter().zip(&split).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "output {k}: {a:e} computed whole, {b:e} from the prepared parameters"
            );
        }
    }

    /// Node `n` of `ir` rebuilt in the prepared graph.
    fn copy(&mut self, ir: &Ir, n: Node, memo: &mut HashMap<Node, Node>) -> Node {
        for m in ir.schedule(&[n]) {
            if memo.contains_key(&m) {
                continue;
            }
            let c = |k: Node| memo[&k];
            let p = &mut self.ir;
            let copy = match ir.ops[m.index()] {
                Op::Const(b) => p.constant(f64::from_bits(b)),
                Op::Input(i) => p.input(&self.prepare_source[&ir.inputs[i as usize]]),
                Op::Add(a, b) => p.add(c(a), c(b)),
                Op::Sub(a, b) => p.sub(c(a), c(b)),
                Op::Mul(a, b) => p.mul(c(a), c(b)),
                Op::Div(a, b) => p.div(c(a), c(b)),
                Op::Neg(a) => p.neg(c(a)),
                Op::Sin(a) => p.sin(c(a)),
                Op::Cos(a) => p.cos(c(a)),
                Op::Sqrt(a) => p.sqrt(c(a)),
            };
            assert_eq!(
                std::mem::discriminant(&p.ops[copy.index()]),
                std::mem::discriminant(&ir.ops[m.index()]),
                "hoisting changed an operation"
            );
            memo.insert(m, copy);
        }
        memo[&n]
    }

    /// Operations of `Params::prepare`.
    pub fn op_count(&self) -> usize {
        self.ir.op_count(&self.fields)
    }

    pub fn len(&self) -> usize {
        self.fields.len()
    }

    pub fn is_empty(&self) -> bool {
        self.fields.is_empty()
    }

    /// A formula of node `n` for the documentation, `None` when longer than a line.
    fn formula(&self, n: Node) -> Option<String> {
        let s = self.print(n).0;
        (s.chars().count() <= 72).then_some(s)
    }

    /// Node `n` in infix with its precedence (sums 1, products 2, negation 3, atoms 4).
    fn print(&self, n: Node) -> (String, u8) {
        let num = |v: f64| if v == v.trunc() && v.abs() < 1e6 { format!("{}", v as i64) } else { format!("{v:?}") };
        let wrap = |(s, p): (String, u8), min: u8| if p < min { format!("({s})") } else { s };
        match self.ir.ops[n.index()] {
            Op::Const(b) => (num(f64::from_bits(b)), if f64::from_bits(b) < 0.0 { 3 } else { 4 }),
            Op::Input(i) => (self.names[&self.ir.inputs[i as usize]].clone(), 4),
            Op::Add(a, b) => match (self.ir.const_value(a), self.ir.const_value(b)) {
                (_, Some(c)) if c < 0.0 => (format!("{} − {}", self.print(a).0, num(-c)), 1),
                (Some(c), _) if c < 0.0 => (format!("{} − {}", self.print(b).0, num(-c)), 1),
                _ => (format!("{} + {}", self.print(a).0, self.print(b).0), 1),
            },
            Op::Sub(a, b) => (format!("{} − {}", self.print(a).0, wrap(self.print(b), 2)), 1),
            Op::Mul(a, b) => (format!("{} · {}", wrap(self.print(a), 2), wrap(self.print(b), 2)), 2),
            Op::Div(a, b) if self.ir.const_value(a) == Some(1.0) => (format!("1/{}", wrap(self.print(b), 4)), 4),
            Op::Div(a, b) => (format!("{} / {}", wrap(self.print(a), 2), wrap(self.print(b), 3)), 2),
            Op::Neg(a) => (format!("−{}", wrap(self.print(a), 3)), 3),
            Op::Sin(a) => (format!("sin {}", wrap(self.print(a), 4)), 4),
            Op::Cos(a) => (format!("cos {}", wrap(self.print(a), 4)), 4),
            Op::Sqrt(a) => (format!("√{}", wrap(self.print(a), 4)), 4),
        }
    }

    /// The `PreparedParams` struct and `Params::prepare`.
    /// The items of the prepared parameters, `Params::#method` computing them (`prepare_ideal`,
    /// `prepare_real`: one set per model of the description, each in its own module).
    pub fn tokens(&self, method: &str) -> TokenStream {
        let method = format_ident!("{}", method);
        let fields = self.fields.iter().enumerate().map(|(i, &n)| {
            let id = field_ident(i);
            let doc = match self.formula(n) {
                Some(f) => format!("`{f}`"),
                None => "A longer parameter-only subexpression (see [`Params::prepare`]).".to_string(),
            };
            quote!(#[doc = #doc] pub #id: f64,)
        });
        let body = emit::body(&self.ir, &self.fields, &Hoisted::new(), emit::Trig::Batch);
        let stmts = &body.stmts;
        let values = self.fields.iter().enumerate().map(|(i, &n)| {
            let id = field_ident(i);
            let v = body.refer(&self.ir, n);
            quote!(#id: #v,)
        });
        let same = self.params.iter().map(|f| {
            let id = format_ident!("{}", f);
            quote!(self.params.#id.to_bits() == p.#id.to_bits())
        });
        let count = proc_macro2::Literal::usize_unsuffixed(self.op_count());
        let n_fields = proc_macro2::Literal::usize_unsuffixed(self.len());
        quote! {
            /// Operations of `Params::prepare` for this model (the parameter-only work of all its functions).
            pub const PREPARE_OPS: usize = #count;
            /// Number of values in [`PreparedParams`] besides the parameters.
            pub const N_PREPARED: usize = #n_fields;

            /// The parameters with the parameter-only subexpressions of every model function,
            /// computed once by `Params::prepare` whenever the parameters change; the functions
            /// read them instead of recomputing them at each state.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct PreparedParams {
                /// The parameters the values below were computed from.
                pub params: Params,
                #(#fields)*
            }

            impl Params {
                /// The prepared parameters of this model ([`PREPARE_OPS`] operations): compute
                /// them when the parameters change, not per state.
                pub fn #method(&self) -> PreparedParams {
                    #(#stmts)*
                    PreparedParams { params: *self, #(#values)* }
                }
            }

            impl PreparedParams {
                /// Were these prepared from `p`, bit for bit (so that they are its prepared
                /// parameters)?
                pub fn is_of(&self, p: &Params) -> bool {
                    #(#same)&&*
                }
            }

            impl Default for PreparedParams {
                fn default() -> PreparedParams { Params::DEFAULT.#method() }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_only_work_is_hoisted_once_and_gives_the_same_bits() {
        let params = ["h", "r"].map(|f| ParamInput {
            field: f.to_string(),
            state_source: format!("p.params.{f}"),
            name: f.to_string(),
        });
        let mut prep = Prepared::new(params);
        // f(q) = sin q · h/r + (h/r + 3) · q², g(q) = q · h/r
        let mut ir = Ir::new();
        let (h, r, q) = (ir.input("p.params.h"), ir.input("p.params.r"), ir.input("q[0]"));
        let hr = ir.div(h, r);
        let s = ir.sin(q);
        let a = ir.mul(s, hr);
        let three = ir.constant(3.0);
        let hr3 = ir.add(hr, three);
        let q2 = ir.mul(q, q);
        let b = ir.mul(hr3, q2);
        let f = ir.add(a, b);
        let g = ir.mul(q, hr);
        let hoisted = prep.hoist(&ir, &[f]);
        assert_eq!(hoisted.len(), 2, "h/r and h/r + 3");
        assert_eq!(hoisted[&hr].to_string(), "p . k0");
        assert_eq!(ir.op_count(&[f]), 7);
        assert_eq!(ir.op_count_to(&[f], &|n| hoisted.contains_key(&n)), 5);
        // A second function reads the same field for h/r, and nothing new is prepared.
        let hoisted_g = prep.hoist(&ir, &[g]);
        assert_eq!(hoisted_g[&hr].to_string(), "p . k0");
        assert_eq!((prep.len(), prep.op_count()), (2, 2));
        // The values: the same bits computed whole and from the fields.
        let value = |src: &str| match src {
            "p.params.h" | "self.h" => 0.343,
            "p.params.r" | "self.r" => 0.04,
            _ => 1.234,
        };
        let fields = prep.ir.eval(&prep.fields, &value, &HashMap::new());
        let given: HashMap<Node, f64> = [(hr, fields[0]), (hr3, fields[1])].into();
        let whole = ir.eval(&[f], &value, &HashMap::new())[0];
        let split = ir.eval(&[f], &value, &given)[0];
        assert_eq!(whole.to_bits(), split.to_bits());
        assert_eq!(prep.formula(prep.fields[1]).as_deref(), Some("h / r + 3"));
    }
}
