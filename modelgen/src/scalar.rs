//! The scalar of the mechanics: what the kinematics needs from a number.
//!
//! The robot's geometry is written once, generic over [`Scalar`] (the way Pinocchio and Drake write
//! their algorithms over the scalar type). Run on the symbolic handle [`Expr`](crate::handle::Expr)
//! it builds the expressions the generator derives from; run on `f64` it evaluates the description
//! numerically, without the generator (see `tests/description.rs`).

use crate::planar::V2;
use std::ops::{Add, Mul, Neg, Sub};

/// A commutative ring with `sin` and `cos`: `f64`, the symbolic [`Expr`](crate::handle::Expr),
/// or any number type a test brings (dual numbers give velocities).
///
/// `Mul<V2<Self>>` lets a scalar scale a planar vector from the left, `d * w_L`, as in the maths.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Mul<V2<Self>, Output = V2<Self>>
{
    fn sin(self) -> Self;
    fn cos(self) -> Self;
}

impl Scalar for f64 {
    fn sin(self) -> f64 {
        f64::sin(self)
    }

    fn cos(self) -> f64 {
        f64::cos(self)
    }
}

impl Mul<V2<f64>> for f64 {
    type Output = V2<f64>;

    fn mul(self, v: V2<f64>) -> V2<f64> {
        v * self
    }
}
