//! Planar vectors over any [`Scalar`].
//!
//! Names follow Drake's monogram notation: `p_NH` is the position of point H in frame N,
//! `v_NC` the velocity of C in N, `a_L` and `w_L` directions fixed in link frame L (expressed in
//! N). Everything here is in the horizontal plane of the world frame N.

use crate::scalar::Scalar;
use std::ops::{Add, Mul, Neg, Sub};

/// A vector `(x, y)` in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V2<S> {
    pub x: S,
    pub y: S,
}

impl<S: Scalar> V2<S> {
    pub fn new(x: S, y: S) -> V2<S> {
        V2 { x, y }
    }

    /// `r (cos θ, sin θ)`.
    pub fn polar(r: S, theta: S) -> V2<S> {
        r * V2::unit(theta)
    }

    /// The unit vector at angle `θ` from the x axis: `(cos θ, sin θ)`.
    pub fn unit(theta: S) -> V2<S> {
        let c = theta.cos();
        V2 { x: c, y: theta.sin() }
    }

    /// The vector turned by +90°: `(−y, x)`.
    pub fn perp(self) -> V2<S> {
        V2 { x: -self.y, y: self.x }
    }

    pub fn dot(self, o: V2<S>) -> S {
        self.x * o.x + self.y * o.y
    }
}

impl<S> V2<S> {
    /// Applies `f` to both components (`x` first).
    pub fn map<T>(self, mut f: impl FnMut(S) -> T) -> V2<T> {
        V2 { x: f(self.x), y: f(self.y) }
    }
}

impl<S: Scalar> Add for V2<S> {
    type Output = V2<S>;

    fn add(self, o: V2<S>) -> V2<S> {
        V2 { x: self.x + o.x, y: self.y + o.y }
    }
}

impl<S: Scalar> Sub for V2<S> {
    type Output = V2<S>;

    fn sub(self, o: V2<S>) -> V2<S> {
        V2 { x: self.x - o.x, y: self.y - o.y }
    }
}

impl<S: Scalar> Neg for V2<S> {
    type Output = V2<S>;

    fn neg(self) -> V2<S> {
        V2 { x: -self.x, y: -self.y }
    }
}

/// `v * k`; `k * v` is [`Scalar`]'s `Mul<V2<Self>>`.
impl<S: Scalar> Mul<S> for V2<S> {
    type Output = V2<S>;

    fn mul(self, k: S) -> V2<S> {
        V2 { x: self.x * k, y: self.y * k }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axle_turned_by_90_degrees_is_the_rolling_direction() {
        let beta = 0.7f64;
        let a = V2::unit(beta);
        let w = a.perp();
        assert_eq!(w, V2::new(-beta.sin(), beta.cos()));
        assert!(a.dot(w).abs() < 1e-16);
        let p = V2::polar(2.0, beta);
        assert!((p.dot(p) - 4.0).abs() < 1e-15);
        assert_eq!(2.0 * a - a, a);
    }
}
