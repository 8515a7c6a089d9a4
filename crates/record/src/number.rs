//! Numbers as the record writes them: shortest round-trip digits, in `softgrasp_message::Num`'s
//! layout.

use std::io::Write;

/// A number as the CSV writes it: shortest round-trip digits (ryu's), scientific
/// notation outside `[1e-4, 1e15)`.
pub fn format_number(x: f64) -> String {
    let mut text = String::new();
    push_number(x, &mut text);
    text
}

/// Writes `row` as one CSV record, each number by [`push_number`], through the text buffer
/// `buf` (reused: no allocation per number).
pub fn write_number_row<W: Write>(
    writer: &mut csv::Writer<W>,
    row: &[f64],
    buf: &mut String,
) -> csv::Result<()> {
    for &x in row {
        buf.clear();
        push_number(x, buf);
        writer.write_field(buf.as_bytes())?;
    }
    writer.write_record(None::<&[u8]>)
}

/// Appends the text of `x` to `out`: the shortest digits that read back as `x` (ryu's),
/// laid out as [`softgrasp_message::Num`] lays them out, positional for `|x|` in
/// [`Num::POSITIONAL`](softgrasp_message::Num::POSITIONAL), else `d.ddde-k` or `d.dddek`.
/// That is `Num`'s text (std's formatting), but where `x` lies exactly halfway between two
/// shortest digit strings (ryu takes the even one, std the upper; the tests check that these
/// ties are the only difference). Faster than std's formatting, the largest cost of a
/// streamed record.
pub fn push_number(x: f64, out: &mut String) {
    use std::fmt::Write as _;
    let a = x.abs();
    // std's text for zero and non-finite numbers.
    if a == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !a.is_finite() {
        out.push_str(if a.is_nan() {
            "NaN"
        } else if x < 0.0 {
            "-inf"
        } else {
            "inf"
        });
        return;
    }
    let mut ryu = ryu::Buffer::new();
    // Where ryu's layout is Num's already: positional but for ryu's ".0" on whole numbers,
    // and scientific outside ryu's positional range [1e-5, 1e16).
    if softgrasp_message::Num::POSITIONAL.contains(&a) {
        let text = ryu.format_finite(x);
        out.push_str(text.strip_suffix(".0").unwrap_or(text));
        return;
    }
    if !(1e-5..1e16).contains(&a) {
        out.push_str(ryu.format_finite(x));
        return;
    }
    // In between, |x| in [1e-5, 1e-4) or [1e15, 1e16), ryu writes "0.0000123" or
    // "1234567890123456.0" where Num writes "1.23e-5" or "1.234567890123456e15": its digits,
    // x = digits × 10^k, rewritten.
    let text = ryu.format_finite(a);
    let (int_part, frac_part) = text.split_once('.').unwrap_or((text, ""));
    let digits = int_part.bytes().chain(frac_part.bytes());
    // At most 17 significant digits (ryu's whole text is at most 24 bytes).
    let mut sig = [0u8; 24];
    let mut len = 0;
    for d in digits.skip_while(|&d| d == b'0') {
        sig[len] = d;
        len += 1;
    }
    let mut k = -(frac_part.len() as i32);
    while len > 1 && sig[len - 1] == b'0' {
        len -= 1;
        k += 1;
    }
    // ASCII digits only.
    let sig = std::str::from_utf8(&sig[..len]).unwrap_or("0");
    if x < 0.0 {
        out.push('-');
    }
    let (first, rest) = sig.split_at(1);
    out.push_str(first);
    if !rest.is_empty() {
        out.push('.');
        out.push_str(rest);
    }
    // Formatting into a String cannot fail.
    let _ = write!(out, "e{}", k + len as i32 - 1);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `push_number` reads back to the same number, and writes what `Num` (std's formatting)
    /// writes, the same shortest digits in the same layout, except where two digit
    /// strings of that length are equally close (then ryu rounds to even, std up: `1e15 +
    /// 0.25` is `1.0000000000000002e15` here, `…03e15` there). Checked on special values, on
    /// both sides of the layout's thresholds, on powers and short decimals, and on random bit
    /// patterns and random numbers of everyday magnitudes.
    #[test]
    fn number_text_is_std_text_but_at_ties() {
        let mut values = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.0,
            0.1,
            1.0 / 3.0,
            0.1 + 0.2,
            100.0,
            12345.678,
            123456789012345.6,
            999999999999999.9,
            1.5e-5,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::EPSILON,
        ];
        // Num's layout thresholds and ryu's.
        for threshold in [1e-5, 1e-4, 1e15, 1e16] {
            let (mut below, mut above) = (threshold, threshold);
            for _ in 0..50 {
                values.extend([below, above]);
                below = f64::from_bits(below.to_bits() - 1);
                above = f64::from_bits(above.to_bits() + 1);
            }
        }
        for i in -30..30 {
            values.extend([10f64.powi(i), 1.5 * 10f64.powi(i), 2f64.powi(3 * i)]);
        }
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            values.extend([f64::from_bits(state), unit * 10f64.powi((state % 40) as i32 - 20)]);
        }
        let (mut out, mut ties) = (String::new(), 0);
        for x in values.iter().flat_map(|&x| [x, -x]) {
            out.clear();
            push_number(x, &mut out);
            let expected = softgrasp_message::Num(x).to_string();
            let back = out.parse::<f64>().map(f64::to_bits);
            assert!(x.is_nan() || back == Ok(x.to_bits()), "{out} does not read back as {x:e}");
            if out != expected {
                // A tie: as short, and x exactly halfway between the two (its exact decimal
                // expansion is the lower digit string, then 5).
                let (a, b) = (significant(&out), significant(&expected));
                let exact = significant(&format!("{:.60e}", x.abs()));
                let halfway = format!("{}5", a.min(b));
                let is_tie = out.len() == expected.len()
                    && exact.trim_end_matches('0') == halfway.trim_end_matches('0');
                assert!(is_tie, "{out} against {expected} for {x:e}");
                ties += 1;
            }
        }
        // The checks above met ties (around 1e15, where ulps are short binary fractions).
        assert!(ties > 0);
    }

    /// The significant digits of a number's text, without sign, point, exponent or leading
    /// zeros.
    fn significant(text: &str) -> String {
        let mantissa = text.split('e').next().unwrap_or(text);
        let digits = mantissa.chars().filter(char::is_ascii_digit);
        digits.skip_while(|&d| d == '0').collect()
    }
}
