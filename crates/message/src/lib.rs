//! One-line, bounded error messages (see the README).
//!
//! Every softgrasp error that shows user input goes through these helpers: a message is one
//! line, has a bounded length, shows no raw control characters, and prints numbers briefly.

use std::fmt;

/// Longest message [`one_line`] returns, in characters (an ellipsis replaces the rest).
pub const MAX_MESSAGE: usize = 400;
/// Longest name or input line [`quoted`] shows, in characters.
pub const MAX_NAME: usize = 120;
/// Most names [`quoted_list`] shows.
pub const MAX_LISTED: usize = 3;

/// `s` with every run of whitespace replaced by one space, control characters escaped, and cut
/// at [`MAX_MESSAGE`] characters.
pub fn one_line(s: &str) -> String {
    let collapsed = s.split_whitespace().collect::<Vec<_>>().join(" ");
    cut(&escape(&collapsed), MAX_MESSAGE)
}

/// A name or input line for a message: escaped, cut at [`MAX_NAME`] characters, in single
/// quotes.
pub fn quoted(s: &str) -> String {
    format!("'{}'", cut(&escape(s), MAX_NAME))
}

/// The first [`MAX_LISTED`] names, each [`quoted`], comma-separated, then `… and N more` for
/// the rest: a list of any length in a bounded message.
pub fn quoted_list<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    let mut names = names.into_iter();
    let shown: Vec<String> = names.by_ref().take(MAX_LISTED).map(quoted).collect();
    match names.count() {
        0 => shown.join(", "),
        more => format!("{}, … and {more} more", shown.join(", ")),
    }
}

/// Control characters as `\u{..}` escapes, `\n` and `\t` as themselves escaped.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&c.escape_unicode().to_string()),
            c => out.push(c),
        }
    }
    out
}

/// The first `max` characters of `s`, with `…` in place of the rest.
fn cut(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// A number for a message: shortest round-trip digits, scientific notation outside
/// `[1e-4, 1e15)` so that `1e300` does not print as 301 digits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl Num {
    /// The magnitudes written positionally; others (zero and non-finite numbers aside) are
    /// written in scientific notation.
    pub const POSITIONAL: std::ops::Range<f64> = 1e-4..1e15;
}

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || Self::POSITIONAL.contains(&a) || !a.is_finite() {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_one_bounded_line() {
        assert_eq!(one_line("  x \r\n y  "), "x y");
        let long = "a".repeat(1000);
        let m = one_line(&long);
        assert_eq!(m.chars().count(), MAX_MESSAGE + 1);
        assert!(m.ends_with('…'));
        let q = quoted(&"é".repeat(200));
        assert_eq!(q.chars().count(), MAX_NAME + 3);
        assert_eq!(quoted("a\u{1b}[31mb"), "'a\\u{1b}[31mb'");
        assert_eq!(quoted("two\nlines"), "'two\\nlines'");
    }

    #[test]
    fn lists_show_a_few_names_and_count_the_rest() {
        assert_eq!(quoted_list(std::iter::empty()), "");
        assert_eq!(quoted_list(["a", "b\n", "c"]), "'a', 'b\\n', 'c'");
        let many: Vec<String> = (0..1000).map(|i| format!("j{i}")).collect();
        assert_eq!(
            quoted_list(many.iter().map(String::as_str)),
            "'j0', 'j1', 'j2', … and 997 more"
        );
    }

    #[test]
    fn numbers_are_short() {
        let shown = |x: f64| Num(x).to_string();
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(-2.5e-17), "-2.5e-17");
        assert_eq!(shown(0.07000600948193984), "0.07000600948193984");
        assert_eq!(shown(1e15), "1e15");
        assert_eq!(shown(123.0), "123");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
    }
}

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctest;
