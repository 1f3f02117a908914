//! A small parser for expressions, so that engine identities read in one line:
//!
//! ```
//! modelgen::assert_canon!("sin(x)^2 + cos(x)^2" => "1");
//! modelgen::assert_canon!("diff(x*sin(x), x)" => "sin(x) + x*cos(x)");
//! ```
//!
//! Grammar: sums and differences of products and quotients of powers (`^` with an integer
//! exponent, negative for monomials) of numbers, symbols, `sin(e)`, `cos(e)`, `diff(e, x)` and
//! parenthesised expressions. A symbol that does not exist yet is created as a coordinate.
//! Every step goes through the canonicalising constructors of [`Ctx`], so the parsed expression is
//! what the same operations in code would build.

use crate::expr::{Ctx, ExprId, SymId, SymKind};
use crate::rational::Rational;

impl Ctx {
    /// Parses `src` into a canonical expression.
    pub fn parse(&mut self, src: &str) -> Result<ExprId, String> {
        let mut p = Parser { ctx: self, s: src.as_bytes(), i: 0 };
        let e = p.sum()?;
        p.skip();
        if p.i != p.s.len() {
            return Err(format!("unexpected `{}` at {} in `{src}`", p.s[p.i] as char, p.i));
        }
        Ok(e)
    }

    fn parse_symbol(&mut self, name: &str) -> SymId {
        self.symbol_named(name).unwrap_or_else(|| self.symbol(name, SymKind::Coordinate))
    }
}

/// Asserts that two expressions, parsed in one fresh context, canonicalise to the same node.
#[macro_export]
macro_rules! assert_canon {
    ($lhs:expr => $rhs:expr) => {{
        let mut ctx = $crate::expr::Ctx::new();
        let a = ctx.parse($lhs).unwrap();
        let b = ctx.parse($rhs).unwrap();
        assert!(a == b, "`{}` is `{}`, not `{}`", $lhs, ctx.to_string(a), ctx.to_string(b));
    }};
}

struct Parser<'a> {
    ctx: &'a mut Ctx,
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn skip(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        self.skip();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected `{}` at {}", c as char, self.i))
        }
    }

    fn sum(&mut self) -> Result<ExprId, String> {
        let mut acc = self.product()?;
        loop {
            if self.eat(b'+') {
                let t = self.product()?;
                acc = self.ctx.add(acc, t);
            } else if self.eat(b'-') {
                let t = self.product()?;
                acc = self.ctx.sub(acc, t);
            } else {
                return Ok(acc);
            }
        }
    }

    fn product(&mut self) -> Result<ExprId, String> {
        let mut acc = self.unary()?;
        loop {
            if self.eat(b'*') {
                let f = self.unary()?;
                acc = self.ctx.mul(acc, f);
            } else if self.eat(b'/') {
                let f = self.unary()?;
                let inv = self.recip(f)?;
                acc = self.ctx.mul(acc, inv);
            } else {
                return Ok(acc);
            }
        }
    }

    fn recip(&mut self, e: ExprId) -> Result<ExprId, String> {
        match self.ctx.as_const(e) {
            Some(c) if c.is_zero() => Err("division by zero".into()),
            Some(c) => Ok(self.ctx.num(c.recip())),
            None => self.ctx.recip(e).ok_or_else(|| format!("cannot divide by `{}`", self.ctx.to_string(e))),
        }
    }

    fn unary(&mut self) -> Result<ExprId, String> {
        if self.eat(b'-') {
            let e = self.unary()?;
            return Ok(self.ctx.neg(e));
        }
        let base = self.atom()?;
        if !self.eat(b'^') {
            return Ok(base);
        }
        let negative = self.eat(b'-');
        let k = self.integer()?;
        let k = u32::try_from(k).map_err(|_| "exponent too large".to_string())?;
        if negative {
            let inv = self.recip(base)?;
            Ok(self.ctx.pow(inv, k))
        } else {
            Ok(self.ctx.pow(base, k))
        }
    }

    fn integer(&mut self) -> Result<i128, String> {
        self.skip();
        let start = self.i;
        while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
            self.i += 1;
        }
        let digits = std::str::from_utf8(&self.s[start..self.i]).unwrap();
        digits.parse().map_err(|_| format!("expected a number at {start}"))
    }

    fn name(&mut self) -> String {
        let start = self.i;
        while self.i < self.s.len() && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_') {
            self.i += 1;
        }
        String::from_utf8(self.s[start..self.i].to_vec()).unwrap()
    }

    fn atom(&mut self) -> Result<ExprId, String> {
        self.skip();
        match self.s.get(self.i) {
            Some(b'(') => {
                self.i += 1;
                let e = self.sum()?;
                self.expect(b')')?;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() => {
                let n = self.integer()?;
                Ok(self.ctx.num(Rational::int(n)))
            }
            Some(c) if c.is_ascii_alphabetic() || *c == b'_' => {
                let name = self.name();
                if !self.eat(b'(') {
                    let s = self.ctx.parse_symbol(&name);
                    return Ok(self.ctx.sym(s));
                }
                let arg = self.sum()?;
                let e = match name.as_str() {
                    "sin" => self.ctx.sin(arg),
                    "cos" => self.ctx.cos(arg),
                    "rsqrt" => self.ctx.rsqrt(arg),
                    "diff" => {
                        self.expect(b',')?;
                        self.skip();
                        let var = self.name();
                        let s = self.ctx.parse_symbol(&var);
                        self.ctx.diff(arg, s)
                    }
                    _ => return Err(format!("unknown function `{name}`")),
                };
                self.expect(b')')?;
                Ok(e)
            }
            _ => Err(format!("expected an expression at {}", self.i)),
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn parse_errors_say_where() {
        let mut ctx = crate::expr::Ctx::new();
        assert!(ctx.parse("x +").unwrap_err().contains("expected an expression"));
        assert!(ctx.parse("x / (x + 1)").unwrap_err().contains("cannot divide"));
        assert!(ctx.parse("tan(x)").unwrap_err().contains("unknown function"));
        assert!(ctx.parse("x )").unwrap_err().contains("unexpected `)`"));
    }
}
