//! Every number the page shows goes through here: the JSON summary keeps each number at full
//! f64 precision, the page rounds it to 4 significant digits.
use serde::Serialize;
use timestep_stability::Limit;

/// Round to 4 significant digits (the precision the report shows).
pub fn round4(x: f64) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    format!("{x:.3e}").parse().unwrap_or(x)
}

/// The text of a number on the page: `x` rounded to 4 significant digits ([`round4`]), in
/// Rust's shortest form for 1e-3 <= |x| < 1e6 (and 0), exponent form (`1.234e-7`) otherwise.
/// The JSON summary holds the unrounded value.
pub fn format_number(x: f64) -> String {
    let x = round4(x);
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A limit as it appears in the summary: a number, or `"inf"` / `"n/a"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum LimitValue {
    /// A finite limit (0: unstable at every dt), at full precision.
    Value(f64),
    /// `"inf"` or `"n/a"`.
    Text(&'static str),
}

impl From<Limit> for LimitValue {
    fn from(l: Limit) -> Self {
        match l {
            Limit::Finite(v) => LimitValue::Value(v),
            Limit::Infinite => LimitValue::Text("inf"),
            Limit::NotApplicable => LimitValue::Text("n/a"),
        }
    }
}

impl LimitValue {
    /// Its text on the page.
    pub fn text(self) -> String {
        match self {
            LimitValue::Value(v) => format_number(v),
            LimitValue::Text(t) => t.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formatted_numbers_read_back_as_the_rounded_value() {
        for x in [
            0.0,
            1.0,
            -2.5,
            1234.5678,
            1.23456e-7,
            6.02e23,
            0.016666666,
            1e-3,
            999999.0,
        ] {
            let r = round4(x);
            let text = format_number(x);
            assert_eq!(format_number(r), text, "{x}: the page rounds");
            assert_eq!(text.parse::<f64>().unwrap(), r, "{x} -> {text}");
            // serde_json writes the same value, which parses back to the same text.
            let json: f64 = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
            assert_eq!(format_number(json), text);
        }
        assert_eq!(format_number(1.23456e-7), "1.235e-7");
        assert_eq!(format_number(0.016666666), "0.01667");
        assert_eq!(format_number(-2.785293563), "-2.785");
    }
}
