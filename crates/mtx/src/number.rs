//! The one text form of a number in every CSV file gearvib writes (tables of gearvib-output,
//! node tables here): the shortest decimal that parses back to the identical `f64`, plain
//! where that stays short (`1234.5`, `0.00125`, `-0`), in exponent form outside
//! 1e-5 ≤ |x| < 1e16 (`5.8607e-33`, not 33 zeros; `1.7976931348623157e308`, not 309 digits).
//! numpy, pandas, MATLAB, spreadsheets and Rust read both forms. Non-finite values are
//! `NaN`, `Inf` and `-Inf`, spellings those readers accept.

/// Appends `x` in the form of the module docs.
pub fn push_number(out: &mut String, x: f64) {
    use std::fmt::Write;
    if x.is_nan() {
        out.push_str("NaN");
    } else if x.is_infinite() {
        out.push_str(if x > 0.0 { "Inf" } else { "-Inf" });
    } else if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        // `Display` is the shortest round-trip form, never with an exponent.
        let _ = write!(out, "{x}");
    } else {
        // `LowerExp` is the shortest round-trip mantissa with its exponent.
        let _ = write!(out, "{x:e}");
    }
}

/// `x` in the form of the module docs.
pub fn format_number(x: f64) -> String {
    let mut s = String::new();
    push_number(&mut s, x);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parsing the text back gives the identical double (bit for bit, so -0.0 stays -0.0),
    /// for values where a fixed number of digits or a plain form would fail.
    #[test]
    fn every_value_reads_back_to_the_same_double() {
        let awkward = [
            0.1 + 0.2,
            -0.0,
            0.0,
            1.0 / 3.0,
            5e-324,                                // smallest subnormal
            f64::from_bits(0x000F_FFFF_FFFF_FFFF), // largest subnormal
            f64::MIN_POSITIVE,
            1e-300,
            -5.8607e-33,
            9.99999999999999e-6, // just below the plain range
            1e-5,
            123456789.123,
            9007199254740993.0, // 2^53 + 1 rounds to 2^53
            1e16,
            f64::MAX,
            f64::MIN,
            1234.5,
        ];
        for x in awkward {
            let s = format_number(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x:?} written as {s}");
        }
        // Round trips of neighbouring doubles: the text must tell them apart.
        for x in [1e-300_f64, 0.3, 1e22, 4.35e-7] {
            let next = f64::from_bits(x.to_bits() + 1);
            assert_ne!(format_number(x), format_number(next));
            assert_eq!(format_number(next).parse::<f64>().unwrap(), next);
        }
    }

    #[test]
    fn plain_where_short_exponent_where_long() {
        assert_eq!(format_number(1234.5), "1234.5");
        assert_eq!(format_number(2300.0), "2300");
        assert_eq!(format_number(0.00125), "0.00125");
        assert_eq!(format_number(-0.0), "-0");
        assert_eq!(format_number(5.8607e-33), "5.8607e-33");
        assert_eq!(format_number(1e-300), "1e-300");
        assert_eq!(format_number(5e-324), "5e-324");
        assert_eq!(format_number(f64::MAX), "1.7976931348623157e308");
        assert_eq!(format_number(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(format_number(f64::NAN), "NaN");
        assert_eq!(format_number(f64::NEG_INFINITY), "-Inf");
        // No text longer than the 24 characters of the longest exponent form.
        for x in [1.2345678901234567e-5, 9.876543210987654e15, -2.2250738585072014e-308] {
            assert!(format_number(x).len() <= 24, "{}", format_number(x));
        }
    }
}
