//! Reading expressions: queries, substitution, `f64` evaluation, operation counts and printing.

use super::*;
use std::fmt::Write as _;

impl Ctx {
    pub fn is_zero(&self, e: ExprId) -> bool {
        e.is_zero()
    }

    /// The rational value if `e` is a constant.
    pub fn as_const(&self, e: ExprId) -> Option<Rational> {
        let t = self.terms(e);
        match t.len() {
            0 => Some(Rational::ZERO),
            1 if t[0].0.is_empty() => Some(t[0].1),
            _ => None,
        }
    }

    pub fn from_terms(&mut self, t: Terms) -> ExprId {
        let mut acc = BTreeMap::new();
        for (m, c) in t {
            self.add_reduced(&mut acc, m, c);
        }
        self.build(acc)
    }

    /// Number of terms (a size measure used to choose representations).
    pub fn n_terms(&self, e: ExprId) -> usize {
        self.terms(e).len()
    }

    // ----- queries ------------------------------------------------------------------------------

    /// True when `e` contains symbol `s`, also inside trigonometric arguments.
    pub fn depends_on(&self, e: ExprId, s: SymId) -> bool {
        self.terms(e).iter().any(|(m, _)| m.iter().any(|&(a, _)| self.atom_depends_on(a, s)))
    }

    pub fn atom_depends_on(&self, a: AtomId, s: SymId) -> bool {
        match self.atoms[a.index()] {
            Atom::Sym(x) => x == s,
            Atom::Sin(u) | Atom::Cos(u) | Atom::Rsqrt(u) => self.depends_on(u, s),
        }
    }

    /// True when every atom of `a` is a parameter or a baked-in constant.
    pub fn atom_is_parametric(&self, a: AtomId) -> bool {
        match self.atoms[a.index()] {
            Atom::Sym(x) => matches!(self.syms[x.index()].kind, SymKind::Param | SymKind::Constant(_)),
            Atom::Sin(u) | Atom::Cos(u) | Atom::Rsqrt(u) => {
                self.terms(u).iter().all(|(m, _)| m.iter().all(|&(b, _)| self.atom_is_parametric(b)))
            }
        }
    }

    // ----- substitution and evaluation ----------------------------------------------------------

    /// Replaces symbols by expressions (also inside trigonometric arguments) and re-canonicalises.
    pub fn subst(&mut self, e: ExprId, map: &HashMap<SymId, ExprId>) -> ExprId {
        let mut memo = HashMap::new();
        self.subst_memo(e, map, &mut memo)
    }

    fn subst_memo(&mut self, e: ExprId, map: &HashMap<SymId, ExprId>, memo: &mut HashMap<ExprId, ExprId>) -> ExprId {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let terms = self.terms(e).clone();
        let mut parts = Vec::with_capacity(terms.len());
        for (m, c) in terms {
            let mut t = self.num(c);
            for (a, k) in m {
                if let Atom::Rsqrt(u) = self.atoms[a.index()] {
                    // any power, negative ones too: one atom
                    let u2 = self.subst_memo(u, map, memo);
                    let f = self.rsqrt_pow(u2, k);
                    t = self.mul(t, f);
                    continue;
                }
                let base = match self.atoms[a.index()] {
                    Atom::Sym(s) => match map.get(&s) {
                        Some(&x) => x,
                        None => self.sym(s),
                    },
                    Atom::Sin(u) => {
                        let u2 = self.subst_memo(u, map, memo);
                        self.sin(u2)
                    }
                    Atom::Cos(u) => {
                        let u2 = self.subst_memo(u, map, memo);
                        self.cos(u2)
                    }
                    Atom::Rsqrt(_) => unreachable!("handled above"),
                };
                let f = if k >= 0 {
                    self.pow(base, k as u32)
                } else {
                    let inv =
                        self.recip(base).unwrap_or_else(|| panic!("substitution makes a non-monomial denominator"));
                    self.pow(inv, (-k) as u32)
                };
                t = self.mul(t, f);
            }
            parts.push(t);
        }
        let r = self.sum(parts);
        memo.insert(e, r);
        r
    }

    /// Evaluates `e` with symbol values `env` (indexed by `SymId`; constants use their value).
    pub fn eval(&self, e: ExprId, env: &[f64]) -> f64 {
        let mut memo = HashMap::new();
        self.eval_memo(e, env, &mut memo)
    }

    fn eval_memo(&self, e: ExprId, env: &[f64], memo: &mut HashMap<ExprId, f64>) -> f64 {
        if let Some(&v) = memo.get(&e) {
            return v;
        }
        let mut total = 0.0;
        for (m, c) in self.terms(e) {
            let mut t = c.to_f64();
            for &(a, k) in m {
                let v = match self.atoms[a.index()] {
                    Atom::Sym(s) => match self.syms[s.index()].kind {
                        SymKind::Constant(x) => x,
                        _ => env[s.index()],
                    },
                    Atom::Sin(u) => self.eval_memo(u, env, memo).sin(),
                    Atom::Cos(u) => self.eval_memo(u, env, memo).cos(),
                    Atom::Rsqrt(u) => 1.0 / self.eval_memo(u, env, memo).sqrt(),
                };
                t *= v.powi(k);
            }
            total += t;
        }
        memo.insert(e, total);
        total
    }

    /// Floating-point operations of the expanded form, evaluated term by term
    /// (the cost before any factoring or common-subexpression elimination).
    pub fn naive_ops(&self, e: ExprId) -> usize {
        let t = self.terms(e);
        let mut ops = t.len().saturating_sub(1);
        for (m, c) in t {
            let factors: i32 = m.iter().map(|&(_, k)| k.abs()).sum();
            ops += factors.max(1) as usize - 1 + usize::from(!c.abs().is_one() && !m.is_empty());
        }
        ops
    }

    pub fn to_string(&self, e: ExprId) -> String {
        let t = self.terms(e);
        if t.is_empty() {
            return "0".into();
        }
        let mut s = String::new();
        for (i, (m, c)) in t.iter().enumerate() {
            if i > 0 {
                s.push_str(" + ");
            }
            write!(s, "{c}").unwrap();
            for &(a, k) in m {
                s.push('*');
                s.push_str(&self.atom_to_string(a));
                if k != 1 {
                    write!(s, "^{k}").unwrap();
                }
            }
        }
        s
    }

    pub fn atom_to_string(&self, a: AtomId) -> String {
        match self.atoms[a.index()] {
            Atom::Sym(x) => self.syms[x.index()].name.clone(),
            Atom::Sin(u) => format!("sin({})", self.to_string(u)),
            Atom::Cos(u) => format!("cos({})", self.to_string(u)),
            Atom::Rsqrt(u) => format!("rsqrt({})", self.to_string(u)),
        }
    }
}
