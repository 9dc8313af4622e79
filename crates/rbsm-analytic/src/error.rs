//! Errors of the constructors and of the checked evaluations.

/// Why a reference solution could not be built or evaluated.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum AnalyticError {
    /// A parameter that must be strictly positive (a length, a load, a pressure) is not.
    #[error("{name} must be positive, got {value}")]
    NonPositive {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter or a coordinate is NaN or infinite.
    #[error("{name} must be finite, got {value}")]
    NonFinite {
        /// Name of the parameter or coordinate.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The point is outside the domain where the solution holds.
    #[error("point ({x}, {y}) is outside the domain of the solution: {why}")]
    OutsideDomain {
        /// $x$ coordinate of the point (mm).
        x: f64,
        /// $y$ coordinate of the point (mm).
        y: f64,
        /// Which part of the domain condition fails.
        why: &'static str,
    },
    /// The half-angle of the loaded arcs of a Hondros disc is not in $(0, \pi/2)$.
    #[error("the half-angle of the loaded arcs must be in (0, pi/2) rad, got {alpha}")]
    HalfAngleOutOfRange {
        /// The half-angle given (rad).
        alpha: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_carry_the_values() {
        let e = AnalyticError::NonPositive {
            name: "radius",
            value: -2.5,
        };
        assert_eq!(e.to_string(), "radius must be positive, got -2.5");
        let e = AnalyticError::OutsideDomain {
            x: 1.0,
            y: 2.0,
            why: "inside the hole",
        };
        assert!(e.to_string().contains("(1, 2)"));
        assert!(e.to_string().contains("inside the hole"));
        let e = AnalyticError::HalfAngleOutOfRange { alpha: 2.0 };
        assert!(e.to_string().contains('2'));
    }
}
