//! Tick labels. Linear axes: short numbers. Log axes: decades (`1e-3`), every 2nd, 3rd, …
//! when many are in range, so that labels never overlap; 2 and 5 (then every digit) only
//! when fewer than three decades are.

use std::ops::Range;

/// The smallest distance between two tick labels of a log axis, in pixels (labels are 14 px).
pub const LABEL_GAP: f64 = 24.0;

/// The most labels a linear axis `pixels` long gets (plotters picks round steps within it).
pub fn linear_count(pixels: f64) -> usize {
    ((pixels / 30.0) as usize).clamp(2, 10)
}

/// A tick label of a linear axis over `range`: plain, or scientific for the whole axis when
/// its largest magnitude is below 0.01 or from 1e4 on (one axis never mixes `0.001` and
/// `8e-4`); digits down to a tenth of the span's decade, so neighbouring ticks differ;
/// rounding noise (`-1.1e-16` for a zero tick) is zero.
pub fn linear(v: f64, range: &Range<f64>) -> String {
    let span = (range.end - range.start).abs();
    let magnitude = range.start.abs().max(range.end.abs());
    if v.abs() <= 1e-9 * span || v == 0.0 {
        return "0".to_string();
    }
    // The finest digit shown: 10^k at or below a tenth of the span.
    let digit =
        if span > 0.0 { (span / 10.0).log10().floor() } else { v.abs().log10().floor() - 3.0 };
    let trim = |s: String| {
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    };
    if (1e-2..1e4).contains(&magnitude) {
        trim(format!("{v:.*}", (-digit).max(0.0) as usize))
    } else {
        let e = v.abs().log10().floor();
        let s = format!("{v:.*e}", (e - digit).clamp(0.0, 15.0) as usize);
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exp}", trim(mantissa.to_string()))
    }
}

/// `v` in scientific notation with two digits: `1e-3`, `-1.2e4`.
pub fn scientific(v: f64) -> String {
    format!("{v:.1e}").replace(".0e", "e")
}

/// `m · 10^k`, correctly rounded.
fn value(m: u32, k: i32) -> f64 {
    format!("{m}e{k}").parse().unwrap_or(f64::NAN)
}

/// The ticks of a log axis over `range` (`0 < start < end`) drawn `pixels` long: no two closer
/// than [`LABEL_GAP`].
pub fn log_ticks(range: &Range<f64>, pixels: f64) -> Vec<f64> {
    let (lo, hi) = (range.start.log10(), range.end.log10());
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let per_decade = pixels / (hi - lo);
    let inside = |v: &f64| (lo - 1e-9..=hi + 1e-9).contains(&v.log10());
    let fits = |ticks: &[f64]| {
        ticks.windows(2).all(|w| (w[1] / w[0]).log10() * per_decade >= LABEL_GAP - 1e-9)
    };
    let (k0, k1) = ((lo - 1e-9).ceil() as i32, (hi + 1e-9).floor() as i32);
    // Decades, every `step`-th: the smallest step of 1, 2, 3, 4, 5, 10, 20, … that fits.
    let step = (0..)
        .flat_map(|e| [1, 2, 3, 4, 5].map(|m| m * 10_i32.saturating_pow(e)))
        .find(|&s| f64::from(s) * per_decade >= LABEL_GAP - 1e-9 || s >= 1 << 20)
        .unwrap_or(1);
    let mut decades: Vec<f64> =
        (k0..=k1).filter(|k| k.rem_euclid(step) == 0).map(|k| value(1, k)).collect();
    if decades.len() < 2 && k1 - k0 >= step {
        decades = (k0..=k1).step_by(step as usize).map(|k| value(1, k)).collect();
    }
    if decades.len() >= 3 {
        return decades;
    }
    // Fewer than three decades: more mantissas, while they fit.
    let mut best = decades;
    for mantissas in [&[1, 2, 5][..], &[1, 2, 3, 4, 5, 6, 7, 8, 9]] {
        let ticks: Vec<f64> = (k0 - 1..=k1)
            .flat_map(|k| mantissas.iter().map(move |&m| value(m, k)))
            .filter(inside)
            .collect();
        if !fits(&ticks) {
            break;
        }
        if ticks.len() > best.len() {
            best = ticks;
        }
        if best.len() >= 3 {
            break;
        }
    }
    best
}

/// The light grid lines of a log axis: every decade, and every digit when few decades are in
/// range.
pub fn log_grid(range: &Range<f64>) -> Vec<f64> {
    let (lo, hi) = (range.start.log10(), range.end.log10());
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let digits: &[u32] = if hi - lo <= 3.0 { &[1, 2, 3, 4, 5, 6, 7, 8, 9] } else { &[1] };
    (lo.floor() as i32..=hi.ceil() as i32)
        .flat_map(|k| digits.iter().map(move |&m| value(m, k)))
        .filter(|v| (range.start..=range.end).contains(v))
        .collect()
}

/// The label of a log tick `m · 10^k`: `1e-3`, `2e-1`, `1`, `5`.
pub fn log_label(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let mut k = v.log10().floor() as i32;
    let mut m = (v / value(1, k)).round() as u32;
    if m >= 10 {
        (k, m) = (k + 1, 1);
    }
    match k {
        0 => m.to_string(),
        _ => format!("{m}e{k}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_short_and_distinct() {
        let t = |v: f64, lo: f64, hi: f64| linear(v, &(lo..hi));
        assert_eq!(t(0.0, 0.0, 1.0), "0");
        assert_eq!(t(-1.1e-16, -0.8, 0.8), "0");
        assert_eq!(t(0.2, 0.0, 1.0), "0.2");
        assert_eq!(t(0.25, 0.0, 0.5), "0.25");
        assert_eq!(t(2.0, 0.0, 3.0), "2");
        assert_eq!(t(-1e4, -2e4, 8e4), "-1e4");
        assert_eq!(t(-12345.0, -2e4, -1e4), "-1.2e4");
        // An axis below 0.01: scientific throughout, as many digits as its ticks need.
        assert_eq!(t(0.0012, -6e-4, 0.0014), "1.2e-3");
        assert_eq!(t(8e-4, -6e-4, 0.0014), "8e-4");
        assert_eq!(t(-2.5e-3, -2.8e-3, 6e-4), "-2.5e-3");
        assert_eq!(t(1e-6, 0.0, 1e-5), "1e-6");
        assert_eq!(t(0.03, -0.07, 0.03), "0.03");
        // A narrow range far from zero: enough digits to tell ticks apart.
        assert_eq!(t(0.33905, 0.3389, 0.3392), "0.33905");
        assert_eq!(t(0.339, 0.3389, 0.3392), "0.339");
        assert_eq!(t(12005.0, 12000.0, 12010.0), "1.2005e4");
        assert_eq!(t(0.5, 0.5, 0.5), "0.5");
        assert_eq!((linear_count(60.0), linear_count(170.0), linear_count(900.0)), (2, 5, 10));
    }

    /// On the ticks plotters picks, neighbouring labels differ, whatever the range.
    #[test]
    fn linear_labels_of_plotters_ticks_are_distinct() {
        use plotters::coord::ranged1d::Ranged;
        use plotters::coord::types::RangedCoordf64;
        let ranges = [
            (0.3389, 0.3392),
            (-2.8e-3, 6e-4),
            (0.0, 1.0),
            (-0.07, 0.03),
            (12000.0, 12010.0),
            (-1e-9, 1e-9),
            (1e5, 3e5),
            (0.0, 30.0),
            (-1.5e-12, 7e-11),
        ];
        for (lo, hi) in ranges {
            for count in [2, 5, 10] {
                let coord: RangedCoordf64 = (lo..hi).into();
                let labels: Vec<String> =
                    coord.key_points(count).iter().map(|v| linear(*v, &(lo..hi))).collect();
                let mut distinct = labels.clone();
                distinct.dedup();
                assert!(
                    !labels.is_empty() && distinct == labels,
                    "{lo}..{hi}, {count}: {labels:?}"
                );
            }
        }
    }

    #[test]
    fn log_labels() {
        assert_eq!(log_label(1e-3), "1e-3");
        assert_eq!(log_label(value(1, -16)), "1e-16");
        assert_eq!(log_label(1.0), "1");
        assert_eq!(log_label(0.5), "5e-1");
        assert_eq!(log_label(2.0), "2");
        assert_eq!(log_label(1e5), "1e5");
        assert_eq!(log_label(0.09999999999999999), "1e-1");
    }

    /// Every range from sixteen decades to a factor of four, on short and tall axes: labels in
    /// range, increasing, distinct, never closer than the gap; decades only when there are
    /// three or more; at least two labels (one for a range narrower than a factor of two).
    #[test]
    fn log_ticks_never_overlap() {
        let ranges = [
            (1e-16, 1.0),
            (3e-17, 2.0),
            (1e-300, 1e300),
            (1e-9, 1e-3),
            (1e-6, 1e3),
            (1e-3, 10.0),
            (0.002, 0.5),
            (0.3, 1.2),
            (0.5, 2.0),
            (0.55, 0.9),
        ];
        for (lo, hi) in ranges {
            for pixels in [120.0, 260.0, 600.0] {
                let ticks = log_ticks(&(lo..hi), pixels);
                let case = format!("{lo:e}..{hi:e} on {pixels} px: {ticks:?}");
                assert!(ticks.iter().all(|t| (lo..=hi).contains(t)), "{case}");
                assert!(ticks.windows(2).all(|w| w[0] < w[1]), "{case}");
                let gap =
                    |a: f64, b: f64| (b.log10() - a.log10()) / (hi.log10() - lo.log10()) * pixels;
                assert!(ticks.windows(2).all(|w| gap(w[0], w[1]) >= LABEL_GAP - 1e-6), "{case}");
                let labels: Vec<String> = ticks.iter().map(|t| log_label(*t)).collect();
                let mut distinct = labels.clone();
                distinct.dedup();
                assert_eq!(distinct, labels, "{case}");
                let decades_in_range = (hi.log10().floor() - lo.log10().ceil()) as i32 + 1;
                if decades_in_range >= 3 {
                    assert!(labels.iter().all(|l| l == "1" || l.starts_with("1e")), "{case}");
                }
                let wanted = if hi / lo >= 2.0 { 2 } else { 1 };
                assert!(ticks.len() >= wanted, "{case}");
            }
        }
        // Sixteen decades: every 2nd decade on a tall axis, every 5th on a short one.
        let ticks: Vec<String> =
            log_ticks(&(1e-16..1.0), 260.0).iter().map(|t| log_label(*t)).collect();
        let every_2nd: Vec<String> = (0..=8).rev().map(|k| log_label(value(1, -2 * k))).collect();
        assert_eq!(ticks, every_2nd);
        let ticks: Vec<String> =
            log_ticks(&(1e-16..1.0), 120.0).iter().map(|t| log_label(*t)).collect();
        assert_eq!(ticks, ["1e-16", "1e-12", "1e-8", "1e-4", "1"]);
        let ticks: Vec<String> =
            log_ticks(&(0.5..2.0), 260.0).iter().map(|t| log_label(*t)).collect();
        assert_eq!(ticks, ["5e-1", "1", "2"]);
    }

    #[test]
    fn log_grid_is_decades_or_digits() {
        assert_eq!(log_grid(&(1e-16..1.0)).len(), 17);
        assert_eq!(log_grid(&(0.15..2.5)).len(), 10);
    }
}
