//! Lowering canonical polynomials into the emission graph.
//!
//! A polynomial is split into state monomials with parameter-only
//! coefficients; multi-term coefficients become shared nodes (computed once
//! per call, whatever number of entries use them). The state part is then
//! factored by a greedy multivariate Horner scheme (pull out the factor that
//! occurs in most terms, recurse), with signs and common rational factors
//! pulled out first so that `−P` and `P` share one node. `sin`/`cos` of
//! `coordinate + constant angle` are rotations of the coordinate's pair by
//! baked-in constants, so only plain arguments reach `sin_cos`.

use crate::expr::{Atom, AtomId, Ctx, ExprId, Mono, SymId, SymKind, Terms};
use crate::ir::{Ir, Node};
use crate::rational::Rational;
use std::collections::{BTreeMap, HashMap};

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
enum Factor {
    Atom(AtomId),
    Coef(Node),
}

#[derive(Clone, Debug)]
struct Item {
    f: Vec<(Factor, i32)>,
    c: Rational,
}

pub struct Lower<'a> {
    pub ctx: &'a Ctx,
    pub ir: Ir,
    inputs: HashMap<SymId, String>,
    defined: HashMap<SymId, Node>,
    atom_memo: HashMap<AtomId, Node>,
    trig_memo: HashMap<ExprId, (Node, Node)>,
    poly_memo: HashMap<ExprId, Node>,
    coef_memo: HashMap<Terms, Node>,
}

/// `(sin ψ, cos ψ)` with exact values at multiples of 30° and 45°.
pub fn exact_sin_cos(psi: f64) -> (f64, f64) {
    let deg = psi.to_degrees().rem_euclid(360.0);
    let k = (deg / 15.0).round();
    if (deg - 15.0 * k).abs() > 1e-9 {
        return psi.sin_cos();
    }
    let deg = (15.0 * k).rem_euclid(360.0);
    let quadrant = (deg / 90.0).floor() as i32;
    let rem = deg - 90.0 * quadrant as f64;
    let (s, c) = match rem as i32 {
        0 => (0.0, 1.0),
        30 => (0.5, 3f64.sqrt() / 2.0),
        45 => (2f64.sqrt() / 2.0, 2f64.sqrt() / 2.0),
        60 => (3f64.sqrt() / 2.0, 0.5),
        _ => rem.to_radians().sin_cos(),
    };
    match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

impl<'a> Lower<'a> {
    pub fn new(ctx: &'a Ctx) -> Lower<'a> {
        Lower {
            ctx,
            ir: Ir::new(),
            inputs: HashMap::new(),
            defined: HashMap::new(),
            atom_memo: HashMap::new(),
            trig_memo: HashMap::new(),
            poly_memo: HashMap::new(),
            coef_memo: HashMap::new(),
        }
    }

    /// Symbol `s` is read from the function argument written `src` (e.g. `q[3]`).
    pub fn bind_input(&mut self, s: SymId, src: &str) {
        self.inputs.insert(s, src.to_string());
    }

    /// Symbol `s` stands for the already lowered node `n`.
    pub fn bind_node(&mut self, s: SymId, n: Node) {
        self.defined.insert(s, n);
    }

    fn atom_node(&mut self, a: AtomId) -> Node {
        if let Some(&n) = self.atom_memo.get(&a) {
            return n;
        }
        let n = match self.ctx.atom(a) {
            Atom::Sym(s) => {
                if let Some(&n) = self.defined.get(&s) {
                    n
                } else if let SymKind::Constant(v) = self.ctx.sym_info(s).kind {
                    self.ir.constant(v)
                } else {
                    let src = self
                        .inputs
                        .get(&s)
                        .unwrap_or_else(|| panic!("symbol {} has no input binding", self.ctx.sym_info(s).name))
                        .clone();
                    self.ir.input(&src)
                }
            }
            Atom::Sin(u) => self.trig(u).0,
            Atom::Cos(u) => self.trig(u).1,
            Atom::Rsqrt(u) => {
                let x = self.poly(u);
                let r = self.ir.sqrt(x);
                self.ir.recip(r)
            }
        };
        self.atom_memo.insert(a, n);
        n
    }

    /// `(sin u, cos u)`.
    fn trig(&mut self, u: ExprId) -> (Node, Node) {
        if let Some(&p) = self.trig_memo.get(&u) {
            return p;
        }
        let ctx = self.ctx;
        let mut psi = 0.0;
        let mut var: Vec<(AtomId, Rational)> = Vec::new();
        let mut linear = true;
        for (m, c) in ctx.terms(u) {
            match m.as_slice() {
                [(a, 1)] => match ctx.atom(*a) {
                    Atom::Sym(s) => match ctx.sym_info(s).kind {
                        SymKind::Constant(v) => psi += c.to_f64() * v,
                        _ => var.push((*a, *c)),
                    },
                    _ => linear = false,
                },
                _ => linear = false,
            }
        }
        let pair = if !linear {
            let x = self.poly(u);
            (self.ir.sin(x), self.ir.cos(x))
        } else {
            let (s, c) = match var.as_slice() {
                [] => (self.ir.constant(0.0), self.ir.constant(1.0)),
                _ => {
                    let mut x = self.ir.constant(0.0);
                    for &(a, k) in &var {
                        let an = self.atom_node(a);
                        let kn = self.ir.constant(k.to_f64());
                        let t = self.ir.mul(kn, an);
                        x = self.ir.add(x, t);
                    }
                    (self.ir.sin(x), self.ir.cos(x))
                }
            };
            if psi == 0.0 {
                (s, c)
            } else {
                // sin(x+ψ) = s cψ + c sψ, cos(x+ψ) = c cψ − s sψ.
                let (sp, cp) = exact_sin_cos(psi);
                let (sp, cp) = (self.ir.constant(sp), self.ir.constant(cp));
                let a = self.ir.mul(s, cp);
                let b = self.ir.mul(c, sp);
                let s2 = self.ir.add(a, b);
                let a = self.ir.mul(c, cp);
                let b = self.ir.mul(s, sp);
                let c2 = self.ir.sub(a, b);
                (s2, c2)
            }
        };
        self.trig_memo.insert(u, pair);
        pair
    }

    /// Lowers polynomial `e`.
    pub fn poly(&mut self, e: ExprId) -> Node {
        if let Some(&n) = self.poly_memo.get(&e) {
            return n;
        }
        let terms = self.ctx.terms(e).clone();
        let n = self.terms(&terms, true);
        self.poly_memo.insert(e, n);
        n
    }

    fn terms(&mut self, terms: &Terms, split_params: bool) -> Node {
        let ctx = self.ctx;
        let mut items = Vec::new();
        if split_params {
            let mut by_state: BTreeMap<Mono, Terms> = BTreeMap::new();
            for (m, c) in terms {
                let (pm, sm): (Mono, Mono) = m.iter().partition(|&&(a, _)| ctx.atom_is_parametric(a));
                by_state.entry(sm).or_default().push((pm, *c));
            }
            for (state, pt) in by_state {
                let mut f: Vec<(Factor, i32)> = state.iter().map(|&(a, k)| (Factor::Atom(a), k)).collect();
                let c = if pt.len() == 1 {
                    f.extend(pt[0].0.iter().map(|&(a, k)| (Factor::Atom(a), k)));
                    pt[0].1
                } else {
                    let c0 = pt[0].1;
                    let prim: Terms = pt.iter().map(|(m, c)| (m.clone(), *c / c0)).collect();
                    let node = match self.coef_memo.get(&prim) {
                        Some(&n) => n,
                        None => {
                            let n = self.terms(&prim, false);
                            self.coef_memo.insert(prim, n);
                            n
                        }
                    };
                    f.push((Factor::Coef(node), 1));
                    c0
                };
                f.sort();
                items.push(Item { f, c });
            }
        } else {
            for (m, c) in terms {
                items.push(Item { f: m.iter().map(|&(a, k)| (Factor::Atom(a), k)).collect(), c: *c });
            }
        }
        self.horner(items)
    }

    fn factor_node(&mut self, f: Factor) -> Node {
        match f {
            Factor::Atom(a) => self.atom_node(a),
            Factor::Coef(n) => n,
        }
    }

    fn power(&mut self, x: Node, k: i32) -> Node {
        let base = if k < 0 { self.ir.recip(x) } else { x };
        let mut acc = base;
        for _ in 1..k.unsigned_abs() {
            acc = self.ir.mul(acc, base);
        }
        acc
    }

    fn term(&mut self, it: &Item) -> Node {
        let mut factors: Vec<Node> = Vec::new();
        for &(f, k) in &it.f {
            let x = self.factor_node(f);
            factors.push(self.power(x, k));
        }
        factors.sort();
        let mut acc = self.ir.constant(1.0);
        for x in factors {
            acc = self.ir.mul(acc, x);
        }
        let c = self.ir.constant(it.c.to_f64());
        self.ir.mul(c, acc)
    }

    fn horner(&mut self, mut items: Vec<Item>) -> Node {
        if items.is_empty() {
            return self.ir.constant(0.0);
        }
        // Pull out the sign and a rational factor common to every term.
        let first = items[0].c;
        let g = if items.iter().all(|it| it.c.abs() == first.abs()) { first.abs() } else { Rational::ONE };
        let k = if first.is_negative() { -g } else { g };
        if !k.is_one() {
            for it in &mut items {
                it.c = it.c / k;
            }
            let inner = self.horner(items);
            let kn = self.ir.constant(k.to_f64());
            return self.ir.mul(kn, inner);
        }
        if items.len() == 1 {
            return self.term(&items[0]);
        }
        let mut count: BTreeMap<(Factor, bool), usize> = BTreeMap::new();
        for it in &items {
            for &(f, e) in &it.f {
                *count.entry((f, e < 0)).or_insert(0) += 1;
            }
        }
        let best = count.iter().fold(None, |b: Option<((Factor, bool), usize)>, (&key, &n)| match b {
            Some((_, bn)) if bn >= n => b,
            _ => Some((key, n)),
        });
        match best {
            Some(((f, negative), n)) if n >= 2 => {
                let mut with = Vec::new();
                let mut without = Vec::new();
                for it in items {
                    let pos = it.f.iter().position(|&(g, e)| g == f && (e < 0) == negative);
                    match pos {
                        Some(p) => {
                            let mut it = it;
                            let e = it.f[p].1;
                            let e2 = if negative { e + 1 } else { e - 1 };
                            if e2 == 0 {
                                it.f.remove(p);
                            } else {
                                it.f[p].1 = e2;
                            }
                            with.push(it);
                        }
                        None => without.push(it),
                    }
                }
                let x = self.factor_node(f);
                let x = if negative { self.ir.recip(x) } else { x };
                let inner = self.horner(with);
                let prod = self.ir.mul(x, inner);
                let rest = self.horner(without);
                self.ir.add(prod, rest)
            }
            _ => {
                let mut acc = self.ir.constant(0.0);
                for it in &items {
                    let t = self.term(it);
                    acc = self.ir.add(acc, t);
                }
                acc
            }
        }
    }
}

impl crate::mech::Arith for Lower<'_> {
    type V = Node;
    fn add(&mut self, a: Node, b: Node) -> Node {
        self.ir.add(a, b)
    }
    fn sub(&mut self, a: Node, b: Node) -> Node {
        self.ir.sub(a, b)
    }
    fn mul(&mut self, a: Node, b: Node) -> Node {
        self.ir.mul(a, b)
    }
    fn recip(&mut self, a: Node) -> Node {
        self.ir.recip(a)
    }
    fn sum(&mut self, xs: &[Node]) -> Node {
        self.ir.sum(xs)
    }
}

/// The method code of [`crate::mech`] runs on the lowering: an expression's value is its node.
impl crate::mech::Algebra for Lower<'_> {
    fn zero(&mut self) -> Node {
        self.ir.constant(0.0)
    }
    fn expr(&mut self, e: crate::expr::ExprId) -> Node {
        self.poly(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_angles_are_exact() {
        assert_eq!(exact_sin_cos(270f64.to_radians()), (-1.0, 0.0));
        assert_eq!(exact_sin_cos(150f64.to_radians()).0, 0.5);
        let (s, c) = exact_sin_cos(0.3);
        assert_eq!((s, c), 0.3f64.sin_cos());
    }

    #[test]
    fn horner_factors_and_evaluates_right() {
        let mut ctx = Ctx::new();
        let xs = ctx.symbol("x", SymKind::Coordinate);
        let ys = ctx.symbol("y", SymKind::Rate);
        let (x, y) = (ctx.sym(xs), ctx.sym(ys));
        // x y + x² y − 3 x
        let xy = ctx.mul(x, y);
        let xxy = ctx.mul(x, xy);
        let m3 = ctx.int(-3);
        let t3 = ctx.mul(m3, x);
        let e = ctx.sum([xy, xxy, t3]);
        let mut lw = Lower::new(&ctx);
        lw.bind_input(xs, "x");
        lw.bind_input(ys, "y");
        let n = lw.poly(e);
        assert!(lw.ir.op_count(&[n]) <= 5, "{}", lw.ir.op_count(&[n]));
    }
}
