//! Settings of [`solve_care`](super::solve_care), and their validation.

use super::error::RiccatiError;

/// Solver settings. [`validate`](Self::validate) says whether they make sense;
/// [`solve_care`](super::solve_care) refuses settings that do not.
#[derive(Clone, Copy, Debug)]
pub struct RiccatiParams {
    /// Budget of SDA doubling steps for a cold solve (each squares the contraction).
    pub max_iterations: usize,
    /// Largest accepted relative residual, in `(0, 1)`. The iterations aim at a tenth of it
    /// and stop early when they stagnate at the rounding floor (~1e-16 times the
    /// conditioning, which grows like `1 / (rho - rho_min)` near `rho_min`).
    pub tolerance: f64,
    /// Start from the workspace's previous solution (chord steps) before solving cold.
    pub warm_start: bool,
    /// Budget of Newton / chord correction steps (warm path and cold refinement each).
    pub max_refinements: usize,
    /// SDA Cayley shift `g > 0`; `None` picks it from the previous closed loop's eigenvalues
    /// or, cold, from `|det Ham|^(1/2N)` (the geometric mean of the eigenvalue moduli).
    pub shift: Option<f64>,
    /// A solution is rejected unless `spectral_abscissa < -axis_tolerance * max(1, ||A - SP||)`;
    /// the same relative margin flags Hamiltonian eigenvalues as "on the imaginary axis".
    /// Non-negative.
    pub axis_tolerance: f64,
    /// Relative Cholesky pivot below which `P` counts as not positive definite (positive).
    pub definiteness_tolerance: f64,
}

impl Default for RiccatiParams {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            tolerance: 1e-12,
            warm_start: true,
            max_refinements: 8,
            shift: None,
            axis_tolerance: 1e-10,
            definiteness_tolerance: 1e-15,
        }
    }
}

impl RiccatiParams {
    /// Checks every field: `tolerance` in `(0, 1)`, `definiteness_tolerance` positive and
    /// finite, `axis_tolerance` non-negative and finite, both iteration budgets at least 1,
    /// a given `shift` positive and finite. The first offending field is named in
    /// [`RiccatiError::InvalidParams`].
    pub fn validate(&self) -> Result<(), RiccatiError> {
        let invalid = |what| Err(RiccatiError::InvalidParams { what });
        // `!(x > 0)` also rejects NaN.
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return invalid("tolerance must be a number in (0, 1)");
        }
        if !(self.definiteness_tolerance > 0.0 && self.definiteness_tolerance.is_finite()) {
            return invalid("definiteness_tolerance must be positive and finite");
        }
        if !(self.axis_tolerance >= 0.0 && self.axis_tolerance.is_finite()) {
            return invalid("axis_tolerance must be non-negative and finite");
        }
        if self.max_iterations == 0 {
            return invalid("max_iterations must be at least 1");
        }
        if self.max_refinements == 0 {
            return invalid("max_refinements must be at least 1");
        }
        if let Some(g) = self.shift {
            if !(g > 0.0 && g.is_finite()) {
                return invalid("shift must be positive and finite");
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rejected(p: RiccatiParams, field: &str) {
        match p.validate() {
            Err(RiccatiError::InvalidParams { what }) => {
                assert!(what.starts_with(field), "{what}")
            }
            other => panic!("{field}: expected InvalidParams, got {other:?}"),
        }
    }

    #[test]
    fn default_is_valid_and_each_bad_field_is_named() {
        let d = RiccatiParams::default();
        assert_eq!(d.validate(), Ok(()));
        assert!(d.warm_start && d.tolerance <= 1e-12 && d.max_iterations > 10);
        for t in [0.0, -1e-12, f64::NAN, 1.0, f64::INFINITY] {
            rejected(RiccatiParams { tolerance: t, ..d }, "tolerance");
        }
        for t in [0.0, -1e-15, f64::NAN, f64::INFINITY] {
            rejected(
                RiccatiParams {
                    definiteness_tolerance: t,
                    ..d
                },
                "definiteness_tolerance",
            );
        }
        for t in [-1e-10, f64::NAN, f64::INFINITY] {
            rejected(
                RiccatiParams {
                    axis_tolerance: t,
                    ..d
                },
                "axis_tolerance",
            );
        }
        let zero_axis = RiccatiParams {
            axis_tolerance: 0.0,
            ..d
        };
        assert_eq!(zero_axis.validate(), Ok(()));
        rejected(
            RiccatiParams {
                max_iterations: 0,
                ..d
            },
            "max_iterations",
        );
        rejected(
            RiccatiParams {
                max_refinements: 0,
                ..d
            },
            "max_refinements",
        );
        for g in [0.0, -2.0, f64::NAN, f64::INFINITY] {
            rejected(
                RiccatiParams {
                    shift: Some(g),
                    ..d
                },
                "shift",
            );
        }
        let shifted = RiccatiParams {
            shift: Some(2.0),
            ..d
        };
        assert_eq!(shifted.validate(), Ok(()));
    }
}
