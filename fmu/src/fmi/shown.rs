//! A number as the log shows it. Formatting a NaN with the standard library's `{:?}` or `{:e}`
//! compares it in an ordered way, which raises the invalid-operation trap of an importer that
//! runs with floating-point exceptions enabled (issue 29): the messages that name a refused
//! non-finite value write it through [`Shown`], which tests NaN and infinity by unordered
//! comparisons and formats only finite values.

use std::fmt;

/// `x` for a log message: `NaN`, `inf`, `-inf`, or the finite value as `{:?}` / `{:e}` write it.
#[derive(Clone, Copy)]
pub struct Shown(pub f64);

impl Shown {
    fn non_finite(self) -> Option<&'static str> {
        let x = self.0;
        if x.is_nan() {
            Some("NaN")
        } else if x == f64::INFINITY {
            Some("inf")
        } else if x == f64::NEG_INFINITY {
            Some("-inf")
        } else {
            None
        }
    }
}

impl fmt::Debug for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.non_finite() {
            Some(s) => f.write_str(s),
            None => fmt::Debug::fmt(&self.0, f),
        }
    }
}

impl fmt::LowerExp for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.non_finite() {
            Some(s) => f.write_str(s),
            None => fmt::LowerExp::fmt(&self.0, f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Shown;

    #[test]
    fn non_finite_values_are_named_and_finite_ones_as_the_standard_writes_them() {
        assert_eq!(
            format!("{:?} {:?} {:?}", Shown(f64::NAN), Shown(f64::INFINITY), Shown(-f64::INFINITY)),
            "NaN inf -inf"
        );
        assert_eq!(format!("{:?} {:e}", Shown(0.1), Shown(1.5e-9)), format!("{:?} {:e}", 0.1, 1.5e-9));
    }
}
