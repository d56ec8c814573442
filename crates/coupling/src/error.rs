//! Typed errors of the coupling constructors and the static bearing solver.
//!
//! Evaluation functions never fail (they are called in the right-hand side of the ODE); every
//! check happens once, when a coupling is built.

use thiserror::Error;

/// An invalid coupling parameter or a failed static solution.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CouplingError {
    /// A parameter is outside its physical range.
    #[error("{name} = {} is invalid: expected {expected}", exact(*.value))]
    InvalidParameter {
        /// Name of the parameter as the API spells it (e.g. `"normal_module"`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// What was expected, as a phrase (e.g. `"a positive length in m"`).
        expected: &'static str,
    },
    /// The gear pair cannot mesh with the given data (e.g. the centre distance is too small
    /// for the base circles, or the tip circles leave no path of contact).
    #[error("the gears cannot mesh: {reason}")]
    NoMesh {
        /// Why, as a sentence fragment with the numbers involved.
        reason: String,
    },
    /// The rolling-element bearing cannot carry the given static load.
    #[error(
        "the bearing finds no static equilibrium under the load [{}, {}, {}] N: {reason}",
        short(*.load_x),
        short(*.load_y),
        short(*.load_z)
    )]
    NoEquilibrium {
        /// Load component along x, N.
        load_x: f64,
        /// Load component along y, N.
        load_y: f64,
        /// Load component along z, N.
        load_z: f64,
        /// Why, e.g. "an axial load on a bearing with zero contact angle".
        reason: String,
    },
}

/// A number exactly as given, readable in a message: the shortest text that reads back as `x`,
/// in exponent form outside [1e-4, 1e6) (`1e308`, not the 309 digits of `{}`). The rule of
/// `gearvib_model::error::exact`, repeated here because this crate depends on no model crate.
pub fn exact(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number in short form for messages: rounded to 6 significant digits, plain for magnitudes
/// in [1e-4, 1e6), `1.5e-7` or `1e308` otherwise. The rule of `gearvib_model::error::short`.
pub fn short(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let sci = format!("{x:.5e}");
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let mantissa = if mantissa.contains('.') { mantissa.trim_end_matches('0').trim_end_matches('.') } else { mantissa };
    if (-4..6).contains(&exponent) {
        let rounded: f64 = format!("{mantissa}e{exponent}").parse().unwrap_or(x);
        format!("{rounded}")
    } else {
        format!("{mantissa}e{exponent}")
    }
}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CouplingError::InvalidParameter { name, value, expected: "a finite positive number" })
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CouplingError::InvalidParameter { name, value, expected: "a finite number >= 0" })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CouplingError::InvalidParameter { name, value, expected: "a finite number" })
    }
}

/// Checks that `value` is `+1` or `-1`.
pub(crate) fn unit_sign(name: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value == 1.0 || value == -1.0 {
        Ok(value)
    } else {
        Err(CouplingError::InvalidParameter { name, value, expected: "+1 or -1" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(exact(1e308), "1e308");
        assert_eq!(exact(-2.5e-300), "-2.5e-300");
        assert_eq!(exact(1.0000001), "1.0000001");
        assert_eq!(exact(1234567.0), "1.234567e6");
        for x in [1e308, 3.3e-7, 0.1 + 0.2, -9.87654321e12] {
            assert_eq!(exact(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(short(1e308), "1e308");
        assert_eq!(short(-1e-300), "-1e-300");
        assert_eq!(short(1.0 / 3.0), "0.333333");
        assert_eq!(short(123456789.0), "1.23457e8");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::NAN), "nan");
    }

    #[test]
    fn errors_print_huge_and_tiny_values_short() {
        let e = positive("contact_stiffness", -1e308).unwrap_err().to_string();
        assert_eq!(e, "contact_stiffness = -1e308 is invalid: expected a finite positive number");
        let e = CouplingError::NoEquilibrium { load_x: 1e308, load_y: 1e-300, load_z: 0.0, reason: "r".into() };
        assert_eq!(e.to_string(), "the bearing finds no static equilibrium under the load [1e308, 1e-300, 0] N: r");
    }
}
