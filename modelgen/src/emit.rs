//! Printing the emission graph as straight-line Rust with `quote`.
//!
//! One `let` per scheduled node, operands by name; `sin`/`cos` of the same argument become one
//! call of the emitted `sin_cos_batch` kernel (modelgen's `sin_cos.rs`: plain `f64` arithmetic,
//! so the result does not depend on the platform's libm). Each pair is evaluated where the
//! schedule puts it: evaluating all pairs of a function in one batch measured slower (95 ns
//! against 76 ns for `rhs`), as it holds every argument and result live at once.

use crate::ir::{Ir, Node, Op};
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

pub struct Body {
    pub stmts: Vec<TokenStream>,
    names: HashMap<Node, TokenStream>,
}

pub fn float_literal(v: f64) -> TokenStream {
    assert!(v.is_finite(), "non-finite constant in generated code");
    let lit = syn::LitFloat::new(&format!("{:?}", v.abs()), Span::call_site());
    if v < 0.0 {
        quote!((-#lit))
    } else {
        quote!(#lit)
    }
}

impl Body {
    /// How to refer to node `n` in the generated code.
    pub fn refer(&self, ir: &Ir, n: Node) -> TokenStream {
        match ir.ops[n as usize] {
            Op::Const(b) => float_literal(f64::from_bits(b)),
            Op::Input(i) => input_tokens(&ir.inputs[i as usize]),
            _ => self.names[&n].clone(),
        }
    }
}

fn input_tokens(src: &str) -> TokenStream {
    let e: syn::Expr = syn::parse_str(src).unwrap_or_else(|e| panic!("bad input source {src}: {e}"));
    quote!(#e)
}

/// Statements computing every node that `outputs` reach, except the nodes in `given` (values
/// computed elsewhere, referred to by the tokens given; see `prepare.rs`) and their operands.
pub fn body(ir: &Ir, outputs: &[Node], given: &HashMap<Node, TokenStream>) -> Body {
    let order = ir.schedule_to(outputs, &|n| given.contains_key(&n));
    let mut b = Body { stmts: Vec::new(), names: given.clone() };
    // Partners for sin_cos pairing.
    let mut sin_of: HashMap<Node, Node> = HashMap::new();
    let mut cos_of: HashMap<Node, Node> = HashMap::new();
    for &n in order.iter().filter(|n| !given.contains_key(n)) {
        match ir.ops[n as usize] {
            Op::Sin(x) => {
                sin_of.insert(x, n);
            }
            Op::Cos(x) => {
                cos_of.insert(x, n);
            }
            _ => {}
        }
    }
    let mut next = 0usize;
    let mut fresh = || {
        let id = format_ident!("t{}", next);
        next += 1;
        id
    };
    for &n in &order {
        if b.names.contains_key(&n) {
            continue;
        }
        let op = ir.ops[n as usize];
        match op {
            Op::Const(_) | Op::Input(_) => continue,
            Op::Sin(x) | Op::Cos(x) if sin_of.contains_key(&x) && cos_of.contains_key(&x) => {
                let (s, c) = (sin_of[&x], cos_of[&x]);
                let (sn, cn) = (fresh(), fresh());
                let xr = b.refer(ir, x);
                b.stmts.push(quote!(let [(#sn, #cn)] = sin_cos_batch([#xr]);));
                b.names.insert(s, quote!(#sn));
                b.names.insert(c, quote!(#cn));
                continue;
            }
            _ => {}
        }
        let name = fresh();
        let expr = match op {
            Op::Add(x, y) => {
                let (x, y) = (b.refer(ir, x), b.refer(ir, y));
                quote!(#x + #y)
            }
            Op::Sub(x, y) => {
                let (x, y) = (b.refer(ir, x), b.refer(ir, y));
                quote!(#x - #y)
            }
            Op::Mul(x, y) => {
                let (x, y) = (b.refer(ir, x), b.refer(ir, y));
                quote!(#x * #y)
            }
            Op::Div(x, y) => {
                let (x, y) = (b.refer(ir, x), b.refer(ir, y));
                quote!(#x / #y)
            }
            Op::Neg(x) => {
                let x = b.refer(ir, x);
                quote!(-#x)
            }
            Op::Sin(x) => {
                let x = b.refer(ir, x);
                quote!(sin_cos_batch([#x])[0].0)
            }
            Op::Cos(x) => {
                let x = b.refer(ir, x);
                quote!(sin_cos_batch([#x])[0].1)
            }
            Op::Const(_) | Op::Input(_) => unreachable!(),
        };
        b.stmts.push(quote!(let #name: f64 = #expr;));
        b.names.insert(n, quote!(#name));
    }
    b
}
