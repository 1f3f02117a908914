//! The expression engine: a hash-consed store of expressions in canonical form.
//!
//! Every expression is kept as an expanded sum of monomials with exact rational
//! coefficients (`Σ c·Π aᵏ`), built only through canonicalising constructors:
//! terms sorted, like terms merged, zero terms dropped, constants folded. The
//! atoms are symbols (coordinates, rates, parameters, named intermediates),
//! `sin`/`cos` of an argument expression, and `rsqrt u = 1/√u` (the smooth sign of the
//! Coulomb laws, `σ(z) = z·rsqrt(1 + z²)`). `sin u` and `cos u` of the same
//! argument form a pair, and `sin²u = 1 − cos²u` is applied as a fixed
//! reduction, so a monomial never holds `sin u` to a power above one.
//!
//! Because the form is canonical for algebraically independent atoms, two
//! equal expressions are the same `ExprId`: cancellations such as
//! `a·w = 0` or `sin² + cos² = 1` happen at construction. Differentiation is
//! memoised per (expression, symbol) in [`crate::diff`]. Building canonical expressions is this
//! file; what reads them (queries, substitution, `f64` evaluation, operation counts, printing) is
//! `inspect.rs`.

use crate::rational::Rational;
use std::collections::{BTreeMap, HashMap};

/// Queries, substitution, evaluation and printing (`inspect.rs`).
mod inspect;

/// Defines an index newtype into one of the arenas of [`Ctx`], so that an expression id can
/// never be passed where a symbol or atom id is meant.
macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
        pub struct $name(u32);

        impl $name {
            /// The position in its arena (for indexing tables built alongside it).
            pub fn index(self) -> usize {
                self.0 as usize
            }

            fn from_index(i: usize) -> $name {
                $name(u32::try_from(i).expect("arena larger than u32"))
            }
        }
    };
}

id_type!(
    /// An expression in canonical form; equal expressions have equal ids.
    ExprId
);
id_type!(
    /// A symbol (coordinate, rate, parameter, constant, intermediate).
    SymId
);
id_type!(
    /// A factor of a monomial: a symbol, or `sin`/`cos` of an expression.
    AtomId
);

impl ExprId {
    /// The expression `0` (interned first, so every context has it at the same id).
    pub const ZERO: ExprId = ExprId(0);

    pub fn is_zero(self) -> bool {
        self == ExprId::ZERO
    }
}

/// What a symbol stands for; decides how code generation treats it.
#[derive(Clone, Debug, PartialEq)]
pub enum SymKind {
    /// A generalized coordinate `q_k`.
    Coordinate,
    /// A velocity: a generalized speed or a coordinate rate `q̇_k`.
    Rate,
    /// A runtime parameter (mass, length, …).
    Param,
    /// A constant baked in at generation time (a hip angle), with its value.
    Constant(f64),
    /// A named intermediate quantity with its own definition.
    Intermediate,
}

#[derive(Clone, Debug)]
pub struct Symbol {
    pub name: String,
    pub kind: SymKind,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub enum Atom {
    Sym(SymId),
    Sin(ExprId),
    Cos(ExprId),
    /// `1/√u` (the caller keeps `u > 0`; the Coulomb laws use `1 + z²`).
    Rsqrt(ExprId),
}

/// A monomial: atoms with non-zero exponents, sorted by atom id.
pub type Mono = Vec<(AtomId, i32)>;
/// A canonical polynomial: monomials with non-zero coefficients, sorted.
pub type Terms = Vec<(Mono, Rational)>;

#[derive(Default)]
pub struct Ctx {
    syms: Vec<Symbol>,
    sym_by_name: HashMap<String, SymId>,
    atoms: Vec<Atom>,
    atom_ids: HashMap<Atom, AtomId>,
    exprs: Vec<Terms>,
    expr_ids: HashMap<Terms, ExprId>,
    pub(crate) diff_memo: HashMap<(ExprId, SymId), ExprId>,
}

impl Ctx {
    pub fn new() -> Ctx {
        let mut c = Ctx::default();
        let z = c.intern(Vec::new());
        debug_assert_eq!(z, ExprId::ZERO);
        c
    }

    // ----- symbols and atoms -------------------------------------------------------------------

    /// The symbol called `name`, created with `kind` on first use.
    pub fn symbol(&mut self, name: &str, kind: SymKind) -> SymId {
        if let Some(&s) = self.sym_by_name.get(name) {
            assert_eq!(self.syms[s.index()].kind, kind, "symbol {name} redeclared with another kind");
            return s;
        }
        let id = SymId::from_index(self.syms.len());
        self.syms.push(Symbol { name: name.to_string(), kind });
        self.sym_by_name.insert(name.to_string(), id);
        id
    }

    /// The symbol called `name`, if there is one.
    pub fn symbol_named(&self, name: &str) -> Option<SymId> {
        self.sym_by_name.get(name).copied()
    }

    pub fn sym_info(&self, s: SymId) -> &Symbol {
        &self.syms[s.index()]
    }

    pub fn n_syms(&self) -> usize {
        self.syms.len()
    }

    pub fn atom(&self, a: AtomId) -> Atom {
        self.atoms[a.index()]
    }

    fn atom_id(&mut self, a: Atom) -> AtomId {
        if let Some(&id) = self.atom_ids.get(&a) {
            return id;
        }
        let id = AtomId::from_index(self.atoms.len());
        self.atoms.push(a);
        self.atom_ids.insert(a, id);
        id
    }

    fn intern(&mut self, t: Terms) -> ExprId {
        if let Some(&id) = self.expr_ids.get(&t) {
            return id;
        }
        let id = ExprId::from_index(self.exprs.len());
        self.expr_ids.insert(t.clone(), id);
        self.exprs.push(t);
        id
    }

    pub fn terms(&self, e: ExprId) -> &Terms {
        &self.exprs[e.index()]
    }

    // ----- constructors ------------------------------------------------------------------------

    pub fn zero(&self) -> ExprId {
        ExprId::ZERO
    }

    pub fn num(&mut self, r: Rational) -> ExprId {
        if r.is_zero() {
            return ExprId::ZERO;
        }
        self.intern(vec![(Vec::new(), r)])
    }

    pub fn int(&mut self, n: i128) -> ExprId {
        self.num(Rational::int(n))
    }

    pub fn sym(&mut self, s: SymId) -> ExprId {
        let a = self.atom_id(Atom::Sym(s));
        self.intern(vec![(vec![(a, 1)], Rational::ONE)])
    }

    /// `sin(arg)`, with `sin 0 = 0` and `sin(−u) = −sin u` (the argument's leading
    /// coefficient is made positive).
    pub fn sin(&mut self, arg: ExprId) -> ExprId {
        if arg.is_zero() {
            return ExprId::ZERO;
        }
        let (arg, flip) = self.positive_arg(arg);
        let a = self.atom_id(Atom::Sin(arg));
        let s = self.intern(vec![(vec![(a, 1)], Rational::ONE)]);
        if flip {
            self.neg(s)
        } else {
            s
        }
    }

    /// `cos(arg)`, with `cos 0 = 1` and `cos(−u) = cos u`.
    pub fn cos(&mut self, arg: ExprId) -> ExprId {
        if arg.is_zero() {
            return self.int(1);
        }
        let (arg, _) = self.positive_arg(arg);
        let a = self.atom_id(Atom::Cos(arg));
        self.intern(vec![(vec![(a, 1)], Rational::ONE)])
    }

    /// `rsqrt(arg) = 1/√arg`, with `rsqrt 1 = 1`.
    pub fn rsqrt(&mut self, arg: ExprId) -> ExprId {
        self.rsqrt_pow(arg, 1)
    }

    /// `rsqrt(arg)^k` for any integer `k` (one atom with exponent `k`; `k = −2` is `arg` itself
    /// in value but stays this atom: the engine has no rule for it).
    pub fn rsqrt_pow(&mut self, arg: ExprId, k: i32) -> ExprId {
        if k == 0 || self.as_const(arg) == Some(Rational::ONE) {
            return self.int(1);
        }
        let a = self.atom_id(Atom::Rsqrt(arg));
        self.intern(vec![(vec![(a, k)], Rational::ONE)])
    }

    fn positive_arg(&mut self, arg: ExprId) -> (ExprId, bool) {
        let lead_negative = self.terms(arg).first().map(|(_, c)| c.is_negative()).unwrap_or(false);
        if lead_negative {
            (self.neg(arg), true)
        } else {
            (arg, false)
        }
    }

    fn build(&mut self, acc: BTreeMap<Mono, Rational>) -> ExprId {
        let t: Terms = acc.into_iter().filter(|(_, c)| !c.is_zero()).collect();
        self.intern(t)
    }

    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a.is_zero() {
            return b;
        }
        if b.is_zero() {
            return a;
        }
        let mut acc: BTreeMap<Mono, Rational> = BTreeMap::new();
        for (m, c) in self.terms(a).iter().chain(self.terms(b).iter()) {
            let e = acc.entry(m.clone()).or_insert(Rational::ZERO);
            *e = *e + *c;
        }
        self.build(acc)
    }

    pub fn sum<I: IntoIterator<Item = ExprId>>(&mut self, items: I) -> ExprId {
        let mut acc: BTreeMap<Mono, Rational> = BTreeMap::new();
        for x in items {
            for (m, c) in self.terms(x).iter() {
                let e = acc.entry(m.clone()).or_insert(Rational::ZERO);
                *e = *e + *c;
            }
        }
        self.build(acc)
    }

    pub fn scale(&mut self, a: ExprId, r: Rational) -> ExprId {
        if r.is_zero() || a.is_zero() {
            return ExprId::ZERO;
        }
        let t: Terms = self.terms(a).iter().map(|(m, c)| (m.clone(), *c * r)).collect();
        self.intern(t)
    }

    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.scale(a, -Rational::ONE)
    }

    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    fn mono_mul(a: &Mono, b: &Mono) -> Mono {
        let mut out = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            if a[i].0 < b[j].0 {
                out.push(a[i]);
                i += 1;
            } else if a[i].0 > b[j].0 {
                out.push(b[j]);
                j += 1;
            } else {
                let e = a[i].1 + b[j].1;
                if e != 0 {
                    out.push((a[i].0, e));
                }
                i += 1;
                j += 1;
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend_from_slice(&b[j..]);
        out
    }

    /// Adds `c·m` to `acc`, applying `sin²u = 1 − cos²u` until no sine has a power above one.
    fn add_reduced(&mut self, acc: &mut BTreeMap<Mono, Rational>, m: Mono, c: Rational) {
        let hit = m.iter().position(|&(a, e)| matches!(self.atoms[a.index()], Atom::Sin(_)) && e >= 2);
        match hit {
            None => {
                let e = acc.entry(m).or_insert(Rational::ZERO);
                *e = *e + c;
            }
            Some(k) => {
                let (sa, e) = m[k];
                assert!(e > 0, "negative power of a sine");
                let arg = match self.atoms[sa.index()] {
                    Atom::Sin(u) => u,
                    _ => unreachable!(),
                };
                let ca = self.atom_id(Atom::Cos(arg));
                let mut m1 = m.clone();
                if e == 2 {
                    m1.remove(k);
                } else {
                    m1[k].1 = e - 2;
                }
                let m2 = Ctx::mono_mul(&m1, &vec![(ca, 2)]);
                self.add_reduced(acc, m1, c);
                self.add_reduced(acc, m2, -c);
            }
        }
    }

    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a.is_zero() || b.is_zero() {
            return ExprId::ZERO;
        }
        let ta = self.terms(a).clone();
        let tb = self.terms(b).clone();
        let mut acc: BTreeMap<Mono, Rational> = BTreeMap::new();
        for (ma, ca) in &ta {
            for (mb, cb) in &tb {
                let m = Ctx::mono_mul(ma, mb);
                self.add_reduced(&mut acc, m, *ca * *cb);
            }
        }
        self.build(acc)
    }

    pub fn product<I: IntoIterator<Item = ExprId>>(&mut self, items: I) -> ExprId {
        let mut acc = self.int(1);
        for x in items {
            acc = self.mul(acc, x);
        }
        acc
    }

    pub fn pow(&mut self, a: ExprId, k: u32) -> ExprId {
        let mut acc = self.int(1);
        for _ in 0..k {
            acc = self.mul(acc, a);
        }
        acc
    }

    /// `1/a` for a single-term `a` whose atoms are symbols (a Laurent monomial);
    /// `None` for anything else (the engine has no rational functions).
    pub fn recip(&mut self, a: ExprId) -> Option<ExprId> {
        let t = self.terms(a);
        if t.len() != 1 {
            return None;
        }
        let (m, c) = &t[0];
        if m.iter().any(|&(x, _)| !matches!(self.atoms[x.index()], Atom::Sym(_))) {
            return None;
        }
        let inv: Mono = m.iter().map(|&(x, e)| (x, -e)).collect();
        let c = c.recip();
        Some(self.intern(vec![(inv, c)]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assert_canon;

    #[test]
    fn canonical_forms_cancel_at_construction() {
        assert_canon!("x + y" => "y + x");
        assert_canon!("x - x" => "0");
        assert_canon!("x/2 + x/2" => "x");
        assert_canon!("x^-1 * x" => "1");
        assert_canon!("(x + y)^2" => "y^2 + 2*x*y + x^2");
        assert_canon!("(x + y)*(x - y)" => "x^2 - y^2");
        assert_canon!("sin(x)^2 + cos(x)^2" => "1");
        assert_canon!("sin(x)^3" => "sin(x) - sin(x)*cos(x)^2");
        assert_canon!("sin(-x)" => "-sin(x)");
        assert_canon!("cos(y - x)" => "cos(x - y)");
        assert_canon!("sin(0) + cos(0)" => "1");
        assert_canon!("sin(x + y) - sin(y + x)" => "0");
    }

    #[test]
    fn substitution_and_evaluation_agree() {
        let mut c = Ctx::new();
        let xs = c.symbol("x", SymKind::Coordinate);
        let ps = c.symbol("p", SymKind::Param);
        let (x, p) = (c.sym(xs), c.sym(ps));
        let sx = c.sin(x);
        let e = c.mul(p, sx);
        let two = c.int(2);
        let x2 = c.mul(two, x);
        let mut map = HashMap::new();
        map.insert(xs, x2);
        let e2 = c.subst(e, &map);
        let mut env = vec![0.0; c.n_syms()];
        env[xs.index()] = 0.3;
        env[ps.index()] = 1.5;
        assert!((c.eval(e2, &env) - 1.5 * (0.6f64).sin()).abs() < 1e-15);
        let inv = c.recip(p).unwrap();
        let one = c.mul(inv, p);
        assert_eq!(c.as_const(one), Some(Rational::ONE));
    }
}
