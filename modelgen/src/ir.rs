//! The emission graph: straight-line floating-point code as a hash-consed DAG.
//!
//! Nodes are `f64` operations. Constructors fold constants (`0·x`, `1·x`,
//! `x + 0`, `−(−x)`), turn `a + (−b)` into `a − b` and sort the operands of
//! commutative operations, so equal subcomputations are one node: this is the
//! common-subexpression elimination. The operation count of a function is the
//! number of arithmetic and trigonometric nodes its outputs reach.

use std::collections::HashMap;

/// A node of the emission graph: its index in the graph's operations. A newtype, so that a
/// node can never be passed where an expression id ([`crate::expr::ExprId`]) is meant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Node(u32);

impl Node {
    /// The position in the graph's operations.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    pub(crate) fn at(i: usize) -> Node {
        Node(u32::try_from(i).expect("fewer than 2³² nodes"))
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Op {
    /// A constant, by its bits (so that `Op` is `Eq + Hash`).
    Const(u64),
    /// An input read from the function's arguments (index into `Ir::inputs`).
    Input(u32),
    Add(Node, Node),
    Sub(Node, Node),
    Mul(Node, Node),
    Div(Node, Node),
    Neg(Node),
    Sin(Node),
    Cos(Node),
    /// `√x` (correctly rounded in IEEE 754, so the same bits on every platform).
    Sqrt(Node),
}

#[derive(Default)]
pub struct Ir {
    pub ops: Vec<Op>,
    ids: HashMap<Op, Node>,
    /// Rust source of each input (`q[3]`, `p.h`, …).
    pub inputs: Vec<String>,
    input_ids: HashMap<String, u32>,
}

impl Ir {
    pub fn new() -> Ir {
        Ir::default()
    }

    fn node(&mut self, op: Op) -> Node {
        if let Some(&n) = self.ids.get(&op) {
            return n;
        }
        let n = Node::at(self.ops.len());
        self.ops.push(op);
        self.ids.insert(op, n);
        n
    }

    pub fn constant(&mut self, x: f64) -> Node {
        // One zero: −0.0 and 0.0 are the same constant here.
        let x = if x == 0.0 { 0.0 } else { x };
        self.node(Op::Const(x.to_bits()))
    }

    pub fn input(&mut self, src: &str) -> Node {
        let idx = match self.input_ids.get(src) {
            Some(&i) => i,
            None => {
                let i = self.inputs.len() as u32;
                self.inputs.push(src.to_string());
                self.input_ids.insert(src.to_string(), i);
                i
            }
        };
        self.node(Op::Input(idx))
    }

    pub fn const_value(&self, n: Node) -> Option<f64> {
        match self.ops[n.index()] {
            Op::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    fn neg_inner(&self, n: Node) -> Option<Node> {
        match self.ops[n.index()] {
            Op::Neg(x) => Some(x),
            _ => None,
        }
    }

    pub fn neg(&mut self, a: Node) -> Node {
        if let Some(v) = self.const_value(a) {
            return self.constant(-v);
        }
        if let Some(x) = self.neg_inner(a) {
            return x;
        }
        if let Op::Sub(x, y) = self.ops[a.index()] {
            return self.sub(y, x);
        }
        self.node(Op::Neg(a))
    }

    pub fn add(&mut self, a: Node, b: Node) -> Node {
        match (self.const_value(a), self.const_value(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(x), _) if x == 0.0 => return b,
            (_, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if let Some(y) = self.neg_inner(b) {
            return self.sub(a, y);
        }
        if let Some(x) = self.neg_inner(a) {
            return self.sub(b, x);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.node(Op::Add(a, b))
    }

    pub fn sub(&mut self, a: Node, b: Node) -> Node {
        if a == b {
            return self.constant(0.0);
        }
        match (self.const_value(a), self.const_value(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (Some(x), _) if x == 0.0 => return self.neg(b),
            (_, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if let Some(y) = self.neg_inner(b) {
            return self.add(a, y);
        }
        if let Some(x) = self.neg_inner(a) {
            // −x − b = −(x + b)
            let s = self.add(x, b);
            return self.neg(s);
        }
        self.node(Op::Sub(a, b))
    }

    pub fn mul(&mut self, a: Node, b: Node) -> Node {
        match (self.const_value(a), self.const_value(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (Some(x), _) | (_, Some(x)) if x == 0.0 => return self.constant(0.0),
            (Some(x), _) if x == 1.0 => return b,
            (_, Some(y)) if y == 1.0 => return a,
            (Some(x), _) if x == -1.0 => return self.neg(b),
            (_, Some(y)) if y == -1.0 => return self.neg(a),
            _ => {}
        }
        if let Some(x) = self.neg_inner(a) {
            let m = self.mul(x, b);
            return self.neg(m);
        }
        if let Some(y) = self.neg_inner(b) {
            let m = self.mul(a, y);
            return self.neg(m);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.node(Op::Mul(a, b))
    }

    pub fn div(&mut self, a: Node, b: Node) -> Node {
        match (self.const_value(a), self.const_value(b)) {
            (Some(x), Some(y)) => return self.constant(x / y),
            (Some(x), _) if x == 0.0 => return self.constant(0.0),
            (_, Some(y)) if y == 1.0 => return a,
            _ => {}
        }
        if let Some(x) = self.neg_inner(a) {
            let d = self.div(x, b);
            return self.neg(d);
        }
        self.node(Op::Div(a, b))
    }

    /// `Σ xs` as a balanced tree of additions (a chain of dependent additions only
    /// log₂ `xs.len()` long).
    pub fn sum(&mut self, xs: &[Node]) -> Node {
        match xs.len() {
            0 => self.constant(0.0),
            1 => xs[0],
            n => {
                let a = self.sum(&xs[..n / 2]);
                let b = self.sum(&xs[n / 2..]);
                self.add(a, b)
            }
        }
    }

    pub fn recip(&mut self, a: Node) -> Node {
        let one = self.constant(1.0);
        self.div(one, a)
    }

    pub fn sin(&mut self, a: Node) -> Node {
        if let Some(x) = self.const_value(a) {
            return self.constant(x.sin());
        }
        self.node(Op::Sin(a))
    }

    pub fn cos(&mut self, a: Node) -> Node {
        if let Some(x) = self.const_value(a) {
            return self.constant(x.cos());
        }
        self.node(Op::Cos(a))
    }

    pub fn sqrt(&mut self, a: Node) -> Node {
        if let Some(x) = self.const_value(a) {
            return self.constant(x.sqrt());
        }
        self.node(Op::Sqrt(a))
    }

    /// Nodes reachable from `outputs`, in dependency order (depth-first, outputs in order).
    pub fn schedule(&self, outputs: &[Node]) -> Vec<Node> {
        self.schedule_to(outputs, &|_| false)
    }

    /// Like [`Ir::schedule`], but the nodes for which `given` holds are leaves: they are listed
    /// when reached, their operands are not (values computed elsewhere, e.g. prepared parameters).
    pub fn schedule_to(&self, outputs: &[Node], given: &dyn Fn(Node) -> bool) -> Vec<Node> {
        let mut seen = vec![false; self.ops.len()];
        let mut order = Vec::new();
        for &o in outputs {
            // Iterative post-order so deep graphs cannot overflow the stack.
            let mut stack = vec![(o, false)];
            while let Some((n, expanded)) = stack.pop() {
                if seen[n.index()] {
                    continue;
                }
                if expanded {
                    seen[n.index()] = true;
                    order.push(n);
                    continue;
                }
                stack.push((n, true));
                if given(n) {
                    continue;
                }
                let kids = self.children(n);
                for &k in kids.iter().rev() {
                    if !seen[k.index()] {
                        stack.push((k, false));
                    }
                }
            }
        }
        order
    }

    pub fn children(&self, n: Node) -> Vec<Node> {
        match self.ops[n.index()] {
            Op::Const(_) | Op::Input(_) => vec![],
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => vec![a, b],
            Op::Neg(a) | Op::Sin(a) | Op::Cos(a) | Op::Sqrt(a) => vec![a],
        }
    }

    /// Floating-point operations (+, −, ×, ÷, negation, sin, cos, √) reachable from `outputs`.
    pub fn op_count(&self, outputs: &[Node]) -> usize {
        self.op_count_to(outputs, &|_| false)
    }

    /// The operations reachable from `outputs` that are not `given` and not behind a `given` node.
    pub fn op_count_to(&self, outputs: &[Node], given: &dyn Fn(Node) -> bool) -> usize {
        self.schedule_to(outputs, given)
            .into_iter()
            .filter(|&n| !given(n) && !matches!(self.ops[n.index()], Op::Const(_) | Op::Input(_)))
            .count()
    }

    /// The values of `outputs` with input values `input(source)`, the nodes of `given` taking the
    /// values given (an interpreter of the graph, `f64` and libm's `sin`/`cos`, for checks).
    pub fn eval(&self, outputs: &[Node], input: &dyn Fn(&str) -> f64, given: &HashMap<Node, f64>) -> Vec<f64> {
        let mut v = vec![f64::NAN; self.ops.len()];
        for n in self.schedule_to(outputs, &|n| given.contains_key(&n)) {
            let x = |k: Node| v[k.index()];
            v[n.index()] = match (given.get(&n), self.ops[n.index()]) {
                (Some(&g), _) => g,
                (_, Op::Const(b)) => f64::from_bits(b),
                (_, Op::Input(i)) => input(&self.inputs[i as usize]),
                (_, Op::Add(a, b)) => x(a) + x(b),
                (_, Op::Sub(a, b)) => x(a) - x(b),
                (_, Op::Mul(a, b)) => x(a) * x(b),
                (_, Op::Div(a, b)) => x(a) / x(b),
                (_, Op::Neg(a)) => -x(a),
                (_, Op::Sin(a)) => x(a).sin(),
                (_, Op::Cos(a)) => x(a).cos(),
                (_, Op::Sqrt(a)) => x(a).sqrt(),
            };
        }
        outputs.iter().map(|&o| v[o.index()]).collect()
    }

    /// Per node: does it depend on no input for which `allowed` is false? (Constants do not
    /// depend on any input.) Nodes are created after their operands, so one pass in order does.
    pub fn depends_only_on(&self, allowed: &dyn Fn(&str) -> bool) -> Vec<bool> {
        let mut only = vec![false; self.ops.len()];
        for n in 0..self.ops.len() {
            only[n] = match self.ops[n] {
                Op::Const(_) => true,
                Op::Input(i) => allowed(&self.inputs[i as usize]),
                _ => self.children(Node::at(n)).iter().all(|&k| only[k.index()]),
            };
        }
        only
    }
}

/// The method code of [`crate::mech`] runs on the emission graph.
impl crate::mech::Arith for Ir {
    type V = Node;
    fn add(&mut self, a: Node, b: Node) -> Node {
        Ir::add(self, a, b)
    }
    fn sub(&mut self, a: Node, b: Node) -> Node {
        Ir::sub(self, a, b)
    }
    fn mul(&mut self, a: Node, b: Node) -> Node {
        Ir::mul(self, a, b)
    }
    fn recip(&mut self, a: Node) -> Node {
        Ir::recip(self, a)
    }
    fn sum(&mut self, xs: &[Node]) -> Node {
        Ir::sum(self, xs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folding_and_sharing() {
        let mut ir = Ir::new();
        let x = ir.input("x");
        let y = ir.input("y");
        let zero = ir.constant(0.0);
        let one = ir.constant(1.0);
        let a = ir.mul(x, one);
        assert_eq!(a, x);
        let b = ir.add(x, zero);
        assert_eq!(b, x);
        let xy = ir.mul(x, y);
        let yx = ir.mul(y, x);
        assert_eq!(xy, yx);
        let ny = ir.neg(y);
        let d = ir.add(x, ny);
        assert_eq!(ir.ops[d.index()], Op::Sub(x, y));
        assert_eq!(ir.op_count(&[xy, d]), 2);
    }
}
