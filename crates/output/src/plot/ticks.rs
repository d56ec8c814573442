//! Axis ranges, tick positions and tick labels.
//!
//! Ticks are placed at "nice" multiples (1, 2, 2.5 or 5 times a power of ten)
//! and all labels of one axis share the same number of decimals, which is what
//! readers of engineering figures expect. Very large or very small magnitudes
//! are shown with a common engineering exponent (a multiple of three, matching
//! SI prefixes) that is appended to the axis label, instead of repeating it in
//! every tick label.

/// One resolved axis.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub lo: f64,
    pub hi: f64,
    /// Tick positions in data units, ascending, all inside `[lo, hi]`.
    pub ticks: Vec<f64>,
    /// Formatted tick labels (already divided by `10^exponent`).
    pub labels: Vec<String>,
    /// Engineering exponent shown next to the axis label (0: none).
    pub exponent: i32,
}

impl Axis {
    /// The axis label with the exponent note: put into the unit brackets when
    /// the label ends with one (`"x (m)"` -> `"x (×10⁻⁶ m)"`), appended otherwise.
    pub fn decorate_label(&self, label: &str) -> String {
        if self.exponent == 0 {
            return label.to_string();
        }
        let factor = format!("×10{}", superscript(self.exponent));
        if label.is_empty() {
            return factor;
        }
        for (open, close) in [('(', ')'), ('[', ']')] {
            if label.ends_with(close) {
                if let Some(i) = label.rfind(open) {
                    let unit = &label[i + 1..label.len() - 1];
                    let sep = if unit.is_empty() { "" } else { " " };
                    return format!("{}{open}{factor}{sep}{unit}{close}", &label[..i]);
                }
            }
        }
        format!("{label} ({factor})")
    }
}

/// Resolves the range shown on an axis.
///
/// A valid user range wins (reversed bounds are sorted). Otherwise the finite
/// data extent is widened by `margin` (a fraction of the extent) on both sides.
/// A zero or numerically zero extent (a constant series) is widened around the
/// value so that the axis still has a span; no data at all gives `[0, 1]`.
pub(crate) fn resolve_range(user: Option<(f64, f64)>, data: Option<(f64, f64)>, margin: f64) -> (f64, f64) {
    if let Some((a, b)) = user {
        if a.is_finite() && b.is_finite() {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            return if is_degenerate(lo, hi) { widen_constant(0.5 * (lo + hi)) } else { (lo, hi) };
        }
    }
    match data {
        None => (0.0, 1.0),
        Some((lo, hi)) => {
            if is_degenerate(lo, hi) {
                return widen_constant(0.5 * lo + 0.5 * hi);
            }
            let d = hi - lo;
            if !d.is_finite() {
                // Extent overflows f64: no margin, the mapping still works on halves.
                return (lo, hi);
            }
            let (a, b) = (lo - margin * d, hi + margin * d);
            if a.is_finite() && b.is_finite() {
                (a, b)
            } else {
                (lo, hi)
            }
        }
    }
}

fn is_degenerate(lo: f64, hi: f64) -> bool {
    let scale = lo.abs().max(hi.abs());
    hi - lo <= 1e-12 * scale || hi - lo <= f64::MIN_POSITIVE
}

fn widen_constant(c: f64) -> (f64, f64) {
    let half = if c == 0.0 { 1.0 } else { 0.1 * c.abs() };
    (c - half, c + half)
}

/// Builds ticks for `[lo, hi]` with roughly `target` intervals.
pub(crate) fn make_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let mut axis = Axis { lo, hi, ticks: Vec::new(), labels: Vec::new(), exponent: 0 };
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return axis;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    if !(mag.is_finite() && mag > 0.0) {
        return axis;
    }
    // The nice step whose interval count is closest (in ratio) to the target.
    let r = raw / mag;
    let mantissa = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .min_by(|a: &f64, b: &f64| (r / a).ln().abs().total_cmp(&(r / b).ln().abs()))
        .unwrap_or(1.0);
    let step = mantissa * mag;
    let k0 = (lo / step - 1e-9).ceil();
    let k1 = (hi / step + 1e-9).floor();
    if !(k0.is_finite() && k1.is_finite()) || k1 - k0 > 200.0 {
        return axis;
    }
    let mut k = k0;
    while k <= k1 {
        let mut t = k * step;
        if t.abs() < 1e-9 * step {
            t = 0.0;
        }
        axis.ticks.push(t.clamp(lo, hi));
        k += 1.0;
    }

    let biggest = lo.abs().max(hi.abs());
    let exponent = if !(1e-2..1e5).contains(&biggest) { (3.0 * (biggest.log10() / 3.0).floor()) as i32 } else { 0 };
    axis.exponent = exponent;
    let scale = 10f64.powi(exponent);
    let scaled_step = step / scale;
    let mut decimals = (-(scaled_step.log10() + 1e-9).floor()).max(0.0) as usize;
    // A step of 2.5·10^k needs one more decimal than 10^k, unless it is a whole number
    // (25, 250, …: "25", not "25.0").
    if mantissa == 2.5 && scaled_step < 10.0 {
        decimals += 1;
    }
    let decimals = decimals.min(15);
    axis.labels = axis.ticks.iter().map(|&t| format_tick(t / scale, decimals)).collect();
    axis
}

/// Ticks of a logarithmic axis whose range `[lo, hi]` is given in decades
/// (log10 of the data): at powers of ten, every `k`-th one so that about
/// `target` intervals remain, labelled `10ⁿ`; a range with fewer than two whole
/// decades in it gets ticks at 1, 2 and 5 (or, if even those are too few, 1…9)
/// times the powers of ten, labelled `2×10ⁿ`.
pub(crate) fn make_log_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let mut axis = Axis { lo, hi, ticks: Vec::new(), labels: Vec::new(), exponent: 0 };
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || hi - lo > 600.0 {
        return axis;
    }
    let (d0, d1) = ((lo - 1e-9).ceil() as i32, (hi + 1e-9).floor() as i32);
    if d1 - d0 >= 1 {
        let every = ((d1 - d0) as f64 / target.max(1) as f64).ceil().max(1.0) as i32;
        for d in (d0..=d1).filter(|d| d.rem_euclid(every) == 0) {
            axis.ticks.push(f64::from(d).clamp(lo, hi));
            axis.labels.push(format!("10{}", superscript(d)));
        }
        if axis.ticks.len() >= 2 {
            return axis;
        }
        axis.ticks.clear();
        axis.labels.clear();
    }
    for mantissas in [&[1.0, 2.0, 5.0][..], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0][..]] {
        axis.ticks.clear();
        axis.labels.clear();
        for d in (lo.floor() as i32)..=(hi.ceil() as i32) {
            for &m in mantissas {
                let t = f64::from(d) + f64::log10(m);
                if t >= lo - 1e-9 && t <= hi + 1e-9 {
                    axis.ticks.push(t.clamp(lo, hi));
                    let power = format!("10{}", superscript(d));
                    axis.labels.push(if m == 1.0 { power } else { format!("{m}×{power}") });
                }
            }
        }
        if axis.ticks.len() >= 2 {
            break;
        }
    }
    axis
}

/// Formats a tick value with a typographic minus and without "-0".
fn format_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let negative_zero = s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.');
    if negative_zero {
        s[1..].to_string()
    } else if let Some(rest) = s.strip_prefix('-') {
        format!("\u{2212}{rest}")
    } else {
        s
    }
}

fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut out = String::new();
    if e < 0 {
        out.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        out.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_and_decimals() {
        let a = make_axis(0.0, 10.0, 5);
        assert_eq!(a.labels, ["0", "2", "4", "6", "8", "10"]);
        let a = make_axis(-1.0, 1.0, 4);
        assert_eq!(a.labels, ["\u{2212}1.0", "\u{2212}0.5", "0.0", "0.5", "1.0"]);
        let a = make_axis(0.0, 1.0, 4);
        assert_eq!(a.labels, ["0.00", "0.25", "0.50", "0.75", "1.00"]);
        // Whole steps of 2.5·10^k print without decimals.
        let a = make_axis(0.0, 100.0, 4);
        assert_eq!(a.labels, ["0", "25", "50", "75", "100"]);
        let a = make_axis(0.0, 10.0, 4);
        assert_eq!(a.labels, ["0.0", "2.5", "5.0", "7.5", "10.0"]);
    }

    #[test]
    fn engineering_exponent() {
        let a = make_axis(0.0, 3e-5, 3);
        assert_eq!(a.exponent, -6);
        assert_eq!(a.labels, ["0", "10", "20", "30"]);
        assert_eq!(a.decorate_label("x (m)"), "x (×10⁻⁶ m)");
        assert_eq!(a.decorate_label("x [m]"), "x [×10⁻⁶ m]");
        assert_eq!(a.decorate_label("x"), "x (×10⁻⁶)");
        let a = make_axis(0.0, 2.0e5, 4);
        assert_eq!(a.exponent, 3);
        assert_eq!(a.labels[1], "50");
        assert_eq!(make_axis(0.0, 12000.0, 6).exponent, 0);
    }

    #[test]
    fn ranges() {
        assert_eq!(resolve_range(None, None, 0.05), (0.0, 1.0));
        assert_eq!(resolve_range(None, Some((2.0, 2.0)), 0.05), (1.8, 2.2));
        assert_eq!(resolve_range(None, Some((0.0, 0.0)), 0.05), (-1.0, 1.0));
        assert_eq!(resolve_range(Some((3.0, 1.0)), None, 0.05), (1.0, 3.0));
        assert_eq!(resolve_range(Some((f64::NAN, 1.0)), Some((0.0, 10.0)), 0.0), (0.0, 10.0));
        let (lo, hi) = resolve_range(None, Some((0.0, 10.0)), 0.05);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
    }

    #[test]
    fn log_ticks_sit_at_decades_or_their_multiples() {
        // 1e-12 … 1e-5: eight decades, about four intervals: every second one.
        let a = make_log_axis(-12.2, -4.8, 4);
        assert_eq!(a.ticks, vec![-12.0, -10.0, -8.0, -6.0]);
        assert_eq!(a.labels, vec!["10⁻¹²", "10⁻¹⁰", "10⁻⁸", "10⁻⁶"]);
        assert_eq!(a.exponent, 0);
        let a = make_log_axis(-7.1, -4.9, 8);
        assert_eq!(a.labels, vec!["10⁻⁷", "10⁻⁶", "10⁻⁵"]);
        // Less than two decades: 1, 2, 5 times them.
        let a = make_log_axis(2.0f64.log10() - 7.0, 3.0f64.log10() - 6.0, 5);
        assert_eq!(a.labels, vec!["2×10⁻⁷", "5×10⁻⁷", "10⁻⁶", "2×10⁻⁶"]);
        for (t, v) in a.ticks.iter().zip([2e-7, 5e-7, 1e-6, 2e-6]) {
            assert!((10f64.powf(*t) / v - 1.0).abs() < 1e-12);
        }
        assert!(make_log_axis(f64::NAN, 1.0, 4).ticks.is_empty());
        assert!(make_log_axis(1.0, 1.0, 4).ticks.is_empty());
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        for (lo, hi) in [(0.0, 0.0), (1.0, f64::INFINITY), (-f64::MAX, f64::MAX), (1.0, 1.0 + 1e-15), (5e-324, 1e-323)]
        {
            let a = make_axis(lo, hi, 5);
            assert!(a.ticks.len() <= 201);
            assert_eq!(a.ticks.len(), a.labels.len());
        }
    }
}
