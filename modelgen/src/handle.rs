//! `Copy` expression handles with `std::ops`, so the mechanics reads like the maths:
//! `p_NH - d * w_L` instead of five `ctx.mul`/`ctx.sub` statements.
//!
//! # Design
//! An [`Expr<'c>`] is an [`ExprId`] plus a shared reference to the context it lives in, a
//! `RefCell<Ctx>` owned by a [`Scope`]. Each operator borrows the context mutably for the one
//! canonicalising constructor it calls ([`Ctx::add`], [`Ctx::mul`], …) and releases it before
//! returning, so borrows never overlap and the `RefCell` can never panic from inside an operator.
//! The handle is two words and `Copy`. Its lifetime `'c` ties it to the scope: [`Ctx::scoped`]
//! lends the context to a closure that is generic over `'c`, so no handle can outlive the scope
//! (only plain [`ExprId`]s come out). No `unsafe`, no thread-local, no global state; two handles
//! of different scopes in one operation are a bug, caught by an assertion.
//!
//! The handles change nothing in the engine: each operator is exactly one call of the
//! corresponding constructor, so an expression built with operators is the same node, with the
//! same atom numbering, as the same sequence of `ctx` calls.
//!
//! ```
//! use modelgen::expr::{Ctx, SymKind};
//! let mut ctx = Ctx::new();
//! let one = ctx.scoped(|s| {
//!     let x = s.var("x", SymKind::Coordinate);
//!     (x.sin() * x.sin() + x.cos() * x.cos()).id()
//! });
//! assert_eq!(ctx.to_string(one), "1");
//! ```

use crate::expr::{Ctx, ExprId, SymId, SymKind};
use crate::planar::V2;
use crate::rational::Rational;
use crate::scalar::Scalar;
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

/// The context lent to [`Ctx::scoped`]; makes handles.
#[derive(Clone, Copy)]
pub struct Scope<'c> {
    cell: &'c RefCell<Ctx>,
}

/// A symbolic expression: a canonical [`ExprId`] in the [`Scope`] `'c`. Equal expressions are
/// equal handles (the form is canonical).
#[derive(Clone, Copy)]
pub struct Expr<'c> {
    id: ExprId,
    scope: Scope<'c>,
}

impl Ctx {
    /// Runs `f` with a [`Scope`] over this context, in which expressions are `Copy` handles with
    /// operators. The context is moved into the scope for the call and moved back afterwards.
    pub fn scoped<R>(&mut self, f: impl for<'c> FnOnce(Scope<'c>) -> R) -> R {
        let cell = RefCell::new(std::mem::take(self));
        let r = f(Scope { cell: &cell });
        *self = cell.into_inner();
        r
    }
}

impl<'c> Scope<'c> {
    /// Direct access to the context, for what has no operator (differentiation, substitution).
    pub fn with<R>(self, f: impl FnOnce(&mut Ctx) -> R) -> R {
        f(&mut self.cell.borrow_mut())
    }

    /// The handle of an existing expression.
    pub fn of(self, id: ExprId) -> Expr<'c> {
        Expr { id, scope: self }
    }

    /// The symbol called `name`, created with `kind` on first use.
    pub fn symbol(self, name: &str, kind: SymKind) -> SymId {
        self.with(|c| c.symbol(name, kind))
    }

    /// Symbol `s` as an expression.
    pub fn sym(self, s: SymId) -> Expr<'c> {
        let id = self.with(|c| c.sym(s));
        self.of(id)
    }

    /// The symbol called `name` as an expression.
    pub fn var(self, name: &str, kind: SymKind) -> Expr<'c> {
        let s = self.symbol(name, kind);
        self.sym(s)
    }

    /// A constant baked in at generation time, printed as its value.
    pub fn constant(self, name: &str, value: f64) -> Expr<'c> {
        self.var(name, SymKind::Constant(value))
    }

    pub fn int(self, n: i128) -> Expr<'c> {
        let id = self.with(|c| c.int(n));
        self.of(id)
    }

    pub fn num(self, r: Rational) -> Expr<'c> {
        let id = self.with(|c| c.num(r));
        self.of(id)
    }

    /// `Σ items` in one canonicalisation.
    pub fn sum(self, items: impl IntoIterator<Item = Expr<'c>>) -> Expr<'c> {
        let ids: Vec<ExprId> = items.into_iter().map(|e| self.own(e)).collect();
        let id = self.with(|c| c.sum(ids));
        self.of(id)
    }

    fn own(self, e: Expr<'c>) -> ExprId {
        assert!(std::ptr::eq(self.cell, e.scope.cell), "expression handles of two different scopes");
        e.id
    }
}

impl<'c> Expr<'c> {
    /// The expression's id in its context (what outlives the scope).
    pub fn id(self) -> ExprId {
        self.id
    }

    pub fn scope(self) -> Scope<'c> {
        self.scope
    }

    fn unary(self, f: impl FnOnce(&mut Ctx, ExprId) -> ExprId) -> Expr<'c> {
        let id = self.scope.with(|c| f(c, self.id));
        self.scope.of(id)
    }

    fn binary(self, o: Expr<'c>, f: impl FnOnce(&mut Ctx, ExprId, ExprId) -> ExprId) -> Expr<'c> {
        let b = self.scope.own(o);
        let id = self.scope.with(|c| f(c, self.id, b));
        self.scope.of(id)
    }

    /// `1/√self`.
    pub fn rsqrt(self) -> Expr<'c> {
        self.unary(Ctx::rsqrt)
    }

    pub fn sin(self) -> Expr<'c> {
        self.unary(Ctx::sin)
    }

    pub fn cos(self) -> Expr<'c> {
        self.unary(Ctx::cos)
    }

    /// `∂self/∂s`.
    pub fn diff(self, s: SymId) -> Expr<'c> {
        self.unary(|c, e| c.diff(e, s))
    }

    /// `self` with the symbols of `map` replaced by their expressions.
    pub fn subst(self, map: &HashMap<SymId, ExprId>) -> Expr<'c> {
        self.unary(|c, e| c.subst(e, map))
    }

    pub fn is_zero(self) -> bool {
        self.id.is_zero()
    }
}

impl<'c> PartialEq for Expr<'c> {
    fn eq(&self, o: &Expr<'c>) -> bool {
        self.scope.own(*o) == self.id
    }
}

impl fmt::Display for Expr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.scope.with(|c| c.to_string(self.id));
        f.write_str(&s)
    }
}

impl fmt::Debug for Expr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({:?}: {self})", self.id)
    }
}

/// `a + b`, `a - b`, `a * b` on handles: the context's canonicalising constructor.
macro_rules! binary_op {
    ($($trait:ident, $method:ident => $ctor:path;)*) => {$(
        impl<'c> $trait for Expr<'c> {
            type Output = Expr<'c>;

            fn $method(self, o: Expr<'c>) -> Expr<'c> {
                self.binary(o, $ctor)
            }
        }
    )*};
}

binary_op! {
    Add, add => Ctx::add;
    Sub, sub => Ctx::sub;
    Mul, mul => Ctx::mul;
}

impl<'c> Neg for Expr<'c> {
    type Output = Expr<'c>;

    fn neg(self) -> Expr<'c> {
        self.unary(Ctx::neg)
    }
}

/// `k · e` for an exact rational `k`.
impl<'c> Mul<Expr<'c>> for Rational {
    type Output = Expr<'c>;

    fn mul(self, e: Expr<'c>) -> Expr<'c> {
        e.unary(|c, x| c.scale(x, self))
    }
}

impl<'c> Mul<V2<Expr<'c>>> for Expr<'c> {
    type Output = V2<Expr<'c>>;

    fn mul(self, v: V2<Expr<'c>>) -> V2<Expr<'c>> {
        v * self
    }
}

impl<'c> Scalar for Expr<'c> {
    fn sin(self) -> Expr<'c> {
        Expr::sin(self)
    }

    fn cos(self) -> Expr<'c> {
        Expr::cos(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operators_build_the_same_nodes_as_context_calls() {
        let mut ctx = Ctx::new();
        let (by_ops, by_calls) = ctx.scoped(|s| {
            let x = s.var("x", SymKind::Coordinate);
            let h = s.var("h", SymKind::Param);
            let by_ops = (h * x.cos() - x * x).id();
            let by_calls = s.with(|c| {
                let (xs, hs) = (c.symbol("x", SymKind::Coordinate), c.symbol("h", SymKind::Param));
                let (x, h) = (c.sym(xs), c.sym(hs));
                let cx = c.cos(x);
                let a = c.mul(h, cx);
                let b = c.mul(x, x);
                c.sub(a, b)
            });
            (by_ops, by_calls)
        });
        assert_eq!(by_ops, by_calls);
        assert_eq!(ctx.to_string(by_ops), "-1*x^2 + 1*h*cos(1*x)");
    }

    #[test]
    fn vectors_of_handles_cancel_like_the_maths() {
        let mut ctx = Ctx::new();
        ctx.scoped(|s| {
            let beta = s.var("beta", SymKind::Coordinate);
            let a = V2::unit(beta);
            assert!(a.dot(a.perp()).is_zero(), "a ⟂ w");
            assert_eq!(a.dot(a), s.int(1), "|a| = 1");
            let half = Rational::new(1, 2);
            assert_eq!(half * (beta + beta), beta);
        });
    }
}
