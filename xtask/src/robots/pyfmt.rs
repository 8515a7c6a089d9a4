//! Numbers as the robot files write them: Python's `repr(float)` (the shortest text that reads
//! back to the same `f64`), with integers and round-off zeros written bare.

/// Python's `repr` of a float: the shortest round-trip digits, positional for decimal exponents
/// `-4 ≤ e < 16` (with `.0` on integers), otherwise `d.ddde±XX` with at least two exponent
/// digits.
pub fn repr(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    if x == 0.0 {
        return if x.is_sign_negative() { "-0.0" } else { "0.0" }.into();
    }
    // Rust's `{:e}` has the same shortest round-trip digits: `d[.ddd]e[-]E`.
    let sci = format!("{:e}", x.abs());
    let (mantissa, exponent) = sci.split_once('e').expect("`{:e}` writes an exponent");
    let exponent: i32 = exponent.parse().expect("`{:e}` writes an integer exponent");
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    let sign = if x < 0.0 { "-" } else { "" };
    let body = if !(-4..16).contains(&exponent) {
        let mantissa =
            if digits.len() == 1 { digits } else { format!("{}.{}", &digits[..1], &digits[1..]) };
        let exp_sign = if exponent < 0 { '-' } else { '+' };
        format!("{mantissa}e{exp_sign}{:02}", exponent.unsigned_abs())
    } else if exponent < 0 {
        format!("0.{}{digits}", "0".repeat(exponent.unsigned_abs() as usize - 1))
    } else {
        let point = exponent as usize + 1;
        if digits.len() <= point {
            format!("{digits}{}.0", "0".repeat(point - digits.len()))
        } else {
            format!("{}.{}", &digits[..point], &digits[point..])
        }
    };
    format!("{sign}{body}")
}

/// Below this magnitude a computed number is the round-off of a zero.
const ROUND_OFF: f64 = 5e-16;

/// `x`, or `0` if it is the round-off of a zero (below 5e-16 in magnitude).
pub fn snap_zero(x: f64) -> f64 {
    if x.abs() < ROUND_OFF { 0.0 } else { x }
}

/// One number of a robot file: `0` below 5e-16 in magnitude (round-off of a zero), integers
/// below 1e15 without a point, everything else as [`repr`] (exact round-trip).
pub fn fmt(x: f64) -> String {
    if x.abs() < ROUND_OFF {
        "0".into()
    } else if x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        repr(x)
    }
}

/// Numbers separated by single spaces, each as [`fmt`].
pub fn vec(v: &[f64]) -> String {
    v.iter().map(|&x| fmt(x)).collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Expected texts are what `python3 -c 'print(repr(x))'` prints.
    #[test]
    fn repr_matches_python() {
        for (x, want) in [
            (1e-05, "1e-05"),
            (1e16, "1e+16"),
            (0.1, "0.1"),
            (-0.0, "-0.0"),
            (0.0, "0.0"),
            (5e-17, "5e-17"),
            (3.0, "3.0"),
            (-2.0, "-2.0"),
            (1e15, "1000000000000000.0"),
            (1.5e-07, "1.5e-07"),
            (0.0001, "0.0001"),
            (0.00011, "0.00011"),
            (123456.789, "123456.789"),
            (1.0 / 3.0, "0.3333333333333333"),
            (-1.2345e-5, "-1.2345e-05"),
            (2.5e16, "2.5e+16"),
            (1234567890123456.7, "1234567890123456.8"),
            (-1e22, "-1e+22"),
            (f64::MAX, "1.7976931348623157e+308"),
            (5e-324, "5e-324"),
            (std::f64::consts::PI / 2.0, "1.5707963267948966"),
            (0.107 + 0.1034, "0.2104"),
        ] {
            assert_eq!(repr(x), want, "repr({x:e})");
        }
    }

    #[test]
    fn fmt_writes_integers_and_round_off_zeros_bare() {
        for (x, want) in [
            (-0.0, "0"),
            (5e-17, "0"),
            (-4.9e-16, "0"),
            (5e-16, "5e-16"),
            (1e-05, "1e-05"),
            (1e16, "1e+16"),
            (1e15, "1000000000000000.0"),
            (999999999999999.0, "999999999999999"),
            (0.1, "0.1"),
            (3.0, "3"),
            (-2.0, "-2"),
            (300.0, "300"),
            (-0.3, "-0.3"),
            (7.725e-3, "0.007725"),
            (0.031e-3, "3.1e-05"),
        ] {
            assert_eq!(fmt(x), want, "fmt({x:e})");
        }
        assert_eq!(vec(&[0.0, -0.3, 0.175]), "0 -0.3 0.175");
    }
}
