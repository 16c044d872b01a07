//! Numbers as the tool writes them for people: rounded to significant digits, plain or with
//! an exponent, and durations with their unit; and a value quoted in a message, shortened. Every message, table, legend and tick label
//! formats its floats here, so one value reads the same wherever it appears. (JSON, CSV and
//! Parquet carry full precision and do not come here.)

/// `v` rounded to `digits` significant digits, as a number: (0.81234, 3) → 0.812.
pub fn round_sig(v: f64, digits: usize) -> f64 {
    format!("{:.*e}", digits.saturating_sub(1), v)
        .parse()
        .unwrap_or(v)
}

/// `v` rounded to `digits` significant digits, printed plainly (never with an exponent):
/// (0.81234, 3) → "0.812", (1960.612, 4) → "1961".
pub fn sig(v: f64, digits: usize) -> String {
    round_sig(v, digits).to_string()
}

/// `v` rounded to `digits` significant digits and written briefly: plain between 0.001 and
/// 100 000, else as 1.25e6 (no trailing zeros): what a legend, a title or a tick shows.
pub fn short(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let rounded = round_sig(v, digits);
    if (1e-3..1e5).contains(&rounded.abs()) {
        rounded.to_string()
    } else {
        exponent(rounded, digits)
    }
}

/// `v` as mantissa and exponent with up to `digits` significant digits, no trailing zeros:
/// 2.5e4, 1e5.
pub fn exponent(v: f64, digits: usize) -> String {
    let s = sci(v, digits.saturating_sub(1));
    let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
    let mantissa = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.')
    } else {
        mantissa
    };
    format!("{mantissa}e{exponent}")
}

/// `v` with `decimals` digits after the mantissa's point: (12345.6, 4) → "1.2346e4".
pub fn sci(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$e}")
}

/// `v` with `decimals` decimals, then trailing zeros (and a bare point) dropped:
/// (0.250, 6) → "0.25", (3.0, 6) → "3".
pub fn trimmed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `v` exactly (the shortest text that reads back to it), plain between 0.001 and 100 000,
/// else with an exponent (1.2e6): a number as a person writes it in a model file.
pub fn plain(v: f64) -> String {
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `v` to two decimals, or to two significant digits with an exponent below 0.01, so that a
/// small share is not shown as 0.00.
pub fn hundredths(v: f64) -> String {
    if v >= 0.01 || v == 0.0 {
        format!("{v:.2}")
    } else {
        sci(v, 1)
    }
}

/// A duration given in seconds, in the unit that keeps it short: "95.0 s", "12.5 min",
/// "3.2 h".
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// `text` as a message quotes it: whole up to 200 characters (a list of twelve positions
/// fits), else its first 40 and how long it is, so that a 300-digit value does not fill the
/// screen.
pub fn shortened(text: &str) -> String {
    let chars = text.chars().count();
    if chars <= 200 {
        return text.to_string();
    }
    let head: String = text.chars().take(40).collect();
    format!("{head}… ({chars} characters)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_form_as_documented() {
        assert_eq!(sig(0.81234, 3), "0.812");
        assert_eq!(sig(1960.612, 4), "1961");
        assert_eq!(short(1960.6121493043952, 4), "1961");
        assert_eq!(short(6199.999999999994, 4), "6200");
        assert_eq!(short(800000.0, 4), "8e5");
        assert_eq!(short(1.25e-5, 3), "1.25e-5");
        assert_eq!(exponent(25000.0, 3), "2.5e4");
        assert_eq!(sci(12345.6, 4), "1.2346e4");
        assert_eq!(trimmed(0.25, 6), "0.25");
        assert_eq!(trimmed(3.0, 6), "3");
        assert_eq!(plain(1.2e6), "1.2e6");
        assert_eq!(plain(0.5), "0.5");
        assert_eq!(hundredths(0.5), "0.50");
        assert_eq!(hundredths(0.0012), "1.2e-3");
        assert_eq!(duration(95.0), "95.0 s");
        assert_eq!(duration(750.0), "12.5 min");
    }

    #[test]
    fn a_long_value_is_quoted_by_its_head_and_length() {
        let digits = "9".repeat(300);
        assert_eq!(
            shortened(&digits),
            format!("{}… (300 characters)", "9".repeat(40))
        );
        let list = "x".repeat(200);
        assert_eq!(shortened(&list), list);
    }
}
