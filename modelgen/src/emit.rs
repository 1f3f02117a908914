//! Printing the emission graph as straight-line Rust with `quote`.
//!
//! One `let` per scheduled node, operands by name; `sin`/`cos` of the same argument become one
//! call of the emitted `sin_cos_batch` kernel (modelgen's `sin_cos.rs`: plain `f64` arithmetic,
//! so the result does not depend on the platform's libm). The pairs come first in the function,
//! one call each: evaluating all pairs of a function in one batch (one vectorised kernel)
//! measured slower again with the prepared parameters (`rhs` 88 ns against 72 ns, and 89 ns with
//! the batch kept out of line in a micro-benchmark), probably because everything then waits for
//! the whole batch.

use crate::ir::{Ir, Node, Op};
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

/// The statements of a function. With [`Trig::Checked`] the statement `near_check!(args);`
/// marks where the range check goes, before the first pair (see [`checked_trig`]).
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
        match ir.ops[n.index()] {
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

/// `order` with, in front, the arguments of the `sin`/`cos` nodes (and what they need), then
/// the `sin`/`cos` nodes, then the rest in its order: the pairs' latency, the longest in the
/// function, overlaps the work that does not wait for them, and every argument is known before
/// the first pair (for the range check, see [`Trig`]).
fn trigonometry_first(ir: &Ir, order: &[Node], given: &HashMap<Node, TokenStream>) -> Vec<Node> {
    let trig: Vec<Node> =
        order.iter().copied().filter(|&n| matches!(ir.ops[n.index()], Op::Sin(_) | Op::Cos(_))).collect();
    let args: Vec<Node> = trig.iter().flat_map(|&n| ir.children(n)).collect();
    let mut first = ir.schedule_to(&args, &|n| given.contains_key(&n));
    first.extend(&trig);
    let early: std::collections::HashSet<Node> = first.iter().copied().collect();
    first.extend(order.iter().copied().filter(|n| !early.contains(n)));
    first
}

/// How the emitted code evaluates `sin`/`cos`.
#[derive(Clone, Copy, PartialEq)]
pub enum Trig {
    /// `sin_cos_batch`, which hands the lanes beyond the kernel's range to libm one by one.
    Batch,
    /// In a function generic over `const FAR: bool` (made by [`checked_trig`]) that first checks
    /// that every argument is within the kernel's range (`near`) and else runs again as `FAR`:
    /// `sin_cos_in::<FAR, 1>`, the bare kernel when not `FAR`. The same values as with
    /// [`Trig::Batch`], without a libm call (which clobbers every register) in the hot path:
    /// `rhs` 67 → 64 ns.
    Checked,
}

/// Statements computing every node that `outputs` reach, except the nodes in `given` (values
/// computed elsewhere, referred to by the tokens given; see `prepare.rs`) and their operands.
pub fn body(ir: &Ir, outputs: &[Node], given: &HashMap<Node, TokenStream>, trig: Trig) -> Body {
    let order = trigonometry_first(ir, &ir.schedule_to(outputs, &|n| given.contains_key(&n)), given);
    let mut b = Body { stmts: Vec::new(), names: given.clone() };
    let mut checked = false;
    // Partners for sin_cos pairing.
    let mut sin_of: HashMap<Node, Node> = HashMap::new();
    let mut cos_of: HashMap<Node, Node> = HashMap::new();
    let mut args: Vec<Node> = Vec::new();
    for &n in order.iter().filter(|n| !given.contains_key(n)) {
        match ir.ops[n.index()] {
            Op::Sin(x) => {
                sin_of.insert(x, n);
            }
            Op::Cos(x) => {
                cos_of.insert(x, n);
            }
            _ => continue,
        }
        if !args.contains(&(ir.children(n)[0])) {
            args.push(ir.children(n)[0]);
        }
    }
    let kernel = match trig {
        Trig::Batch => quote!(sin_cos_batch),
        Trig::Checked => quote!(sin_cos_in::<FAR, 1>),
    };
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
        let op = ir.ops[n.index()];
        if matches!(op, Op::Sin(_) | Op::Cos(_)) && trig == Trig::Checked && !checked {
            let xs: Vec<TokenStream> = args.iter().map(|&x| b.refer(ir, x)).collect();
            b.stmts.push(quote!(near_check!([#(#xs),*]);));
            checked = true;
        }
        match op {
            Op::Const(_) | Op::Input(_) => continue,
            Op::Sin(x) | Op::Cos(x) if sin_of.contains_key(&x) && cos_of.contains_key(&x) => {
                let (s, c) = (sin_of[&x], cos_of[&x]);
                let (sn, cn) = (fresh(), fresh());
                let xr = b.refer(ir, x);
                b.stmts.push(quote!(let [(#sn, #cn)] = #kernel([#xr]);));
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
                quote!(#kernel([#x])[0].0)
            }
            Op::Cos(x) => {
                let x = b.refer(ir, x);
                quote!(#kernel([#x])[0].1)
            }
            Op::Sqrt(x) => {
                let x = b.refer(ir, x);
                quote!(#x.sqrt())
            }
            Op::Const(_) | Op::Input(_) => unreachable!(),
        };
        b.stmts.push(quote!(let #name: f64 = #expr;));
        b.names.insert(n, quote!(#name));
    }
    b
}

/// An emitted function as tokens: its signature parsed, its body left as tokens (parsing the
/// thousands of statements again would double the generator's time).
pub(crate) struct RawFn {
    pub attrs: Vec<syn::Attribute>,
    pub vis: syn::Visibility,
    pub sig: syn::Signature,
    pub body: proc_macro2::Group,
}

impl syn::parse::Parse for RawFn {
    fn parse(input: syn::parse::ParseStream) -> syn::Result<RawFn> {
        Ok(RawFn {
            attrs: input.call(syn::Attribute::parse_outer)?,
            vis: input.parse()?,
            sig: input.parse()?,
            body: input.parse()?,
        })
    }
}

/// Rewrites an emitted function whose body has the range-check marker (`near_check!(args);`, see
/// [`Trig::Checked`]) into the public function and its body generic over `const FAR: bool`:
///
/// ```text
/// pub fn f(p: &P, q: &Q) -> R { f_body::<false>(p, q) }
/// #[inline(always)]
/// fn f_body<const FAR: bool>(p: &P, q: &Q) -> R {
///     …arguments of the pairs…
///     if !FAR && !near(args) { return far(|| f_body::<true>(p, q)); }
///     …
/// }
/// ```
/// A function without the marker is returned unchanged.
pub fn checked_trig(f: TokenStream) -> TokenStream {
    let RawFn { attrs, vis, sig, body } =
        syn::parse2(f).unwrap_or_else(|e| panic!("internal: an emitted function does not parse: {e}"));
    let tokens: Vec<proc_macro2::TokenTree> = body.stream().into_iter().collect();
    // `near_check ! ( … ) ;`
    let at = tokens.windows(4).position(|w| match w {
        [proc_macro2::TokenTree::Ident(i), proc_macro2::TokenTree::Punct(b), proc_macro2::TokenTree::Group(_), proc_macro2::TokenTree::Punct(s)] => {
            i == "near_check" && b.as_char() == '!' && s.as_char() == ';'
        }
        _ => false,
    });
    let Some(at) = at else { return quote!(#(#attrs)* #vis #sig #body) };
    let proc_macro2::TokenTree::Group(args) = &tokens[at + 2] else { unreachable!() };
    let args = args.stream();
    let pre: TokenStream = tokens[..at].iter().cloned().collect();
    let post: TokenStream = tokens[at + 4..].iter().cloned().collect();
    let name = &sig.ident;
    let body_name = format_ident!("{}_body", name);
    let params: Vec<&syn::Pat> = sig
        .inputs
        .iter()
        .map(|a| match a {
            syn::FnArg::Typed(t) => &*t.pat,
            syn::FnArg::Receiver(_) => panic!("emitted functions take no self"),
        })
        .collect();
    let (inputs, output) = (&sig.inputs, &sig.output);
    quote! {
        #(#attrs)*
        #vis fn #name(#inputs) #output { #body_name::<false>(#(#params),*) }

        #[inline(always)]
        fn #body_name<const FAR: bool>(#inputs) #output {
            #pre
            if !FAR && !near(#args) {
                return far(|| #body_name::<true>(#(#params),*));
            }
            #post
        }
    }
}
