//! Symbolic differentiation on the expression store, memoised per (expression, symbol).

use crate::expr::{Atom, Ctx, ExprId, SymId};
use crate::rational::Rational;

impl Ctx {
    /// `∂e/∂s`, treating every other symbol as independent of `s`.
    pub fn diff(&mut self, e: ExprId, s: SymId) -> ExprId {
        if let Some(&d) = self.diff_memo.get(&(e, s)) {
            return d;
        }
        let terms = self.terms(e).clone();
        let mut parts = Vec::new();
        for (m, c) in &terms {
            for (k, &(a, p)) in m.iter().enumerate() {
                if !self.atom_depends_on(a, s) {
                    continue;
                }
                // d(aᵖ) = p·aᵖ⁻¹·da, times the rest of the monomial.
                let mut rest = m.clone();
                if p == 1 {
                    rest.remove(k);
                } else {
                    rest[k].1 = p - 1;
                }
                let coeff = *c * Rational::int(p as i128);
                let rest_e = self.from_terms(vec![(rest, coeff)]);
                let da = self.diff_atom(a, s);
                parts.push(self.mul(rest_e, da));
            }
        }
        let d = self.sum(parts);
        self.diff_memo.insert((e, s), d);
        d
    }

    fn diff_atom(&mut self, a: crate::expr::AtomId, s: SymId) -> ExprId {
        match self.atom(a) {
            Atom::Sym(x) => {
                if x == s {
                    self.int(1)
                } else {
                    ExprId::ZERO
                }
            }
            Atom::Sin(u) => {
                let du = self.diff(u, s);
                let cu = self.cos(u);
                self.mul(cu, du)
            }
            Atom::Cos(u) => {
                let du = self.diff(u, s);
                let su = self.sin(u);
                let nsu = self.neg(su);
                self.mul(nsu, du)
            }
            Atom::Rsqrt(u) => {
                // d(u^(−1/2)) = −½ u^(−3/2) du
                let du = self.diff(u, s);
                let r3 = self.rsqrt_pow(u, 3);
                let half = self.scale(r3, Rational::new(-1, 2));
                self.mul(half, du)
            }
        }
    }

    /// Total time derivative `Σ_k ∂e/∂q_k · q̇_k` for coordinates `q` with rate expressions `qdot`.
    pub fn time_derivative(&mut self, e: ExprId, q: &[SymId], qdot: &[ExprId]) -> ExprId {
        let mut parts = Vec::new();
        for (&qk, &vk) in q.iter().zip(qdot) {
            let d = self.diff(e, qk);
            if !d.is_zero() {
                parts.push(self.mul(d, vk));
            }
        }
        self.sum(parts)
    }
}

#[cfg(test)]
mod tests {
    use crate::assert_canon;

    #[test]
    fn chain_and_product_rules() {
        assert_canon!("diff(x*sin(x), x)" => "sin(x) + x*cos(x)");
        assert_canon!("diff(cos(2*x), x)" => "-2*sin(2*x)");
        assert_canon!("diff(sin(x)^2 + cos(x)^2, x)" => "0");
        assert_canon!("diff(x^-2, x)" => "-2*x^-3");
        assert_canon!("diff(y*x^2, y)" => "x^2");
        assert_canon!("diff(sin(x + 2*y), y)" => "2*cos(x + 2*y)");
        assert_canon!("diff(rsqrt(1 + x^2), x)" => "-1*x*rsqrt(1 + x^2)^3");
        assert_canon!("diff(x*rsqrt(1 + x^2), x)" => "rsqrt(1 + x^2) - x^2*rsqrt(1 + x^2)^3");
    }
}
