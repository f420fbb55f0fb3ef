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
    /// The finite limit, or NaN for `"inf"` / `"n/a"` (which [`TableFormat::of`] skips).
    pub fn value(self) -> f64 {
        match self {
            LimitValue::Value(v) => v,
            LimitValue::Text(_) => f64::NAN,
        }
    }

    /// Its text on the page.
    pub fn text(self) -> String {
        match self {
            LimitValue::Value(v) => format_number(v),
            LimitValue::Text(t) => t.to_string(),
        }
    }
}

/// The one number format of a table: plain decimals when every number of the table lies in
/// `timestep_charts::number_format`'s plain range (1e-3 to 1e4) and their magnitudes span at
/// most 1e3, scientific notation otherwise (`4.703e-4`, `3.455e-3`); 4 significant digits
/// either way, 0 as `0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    /// `0.003455`, `12.5`.
    Plain,
    /// `3.455e-3`, `1.25e1`.
    Scientific,
}

/// Widest ratio of largest to smallest magnitude a plain table holds.
const PLAIN_SPAN: f64 = 1e3;

impl TableFormat {
    /// The format of a table holding `values` (zeros and non-finite values do not count).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let (lo, hi) = values
            .into_iter()
            .map(|x| round4(x).abs())
            .filter(|a| a.is_finite() && *a > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), a| {
                (lo.min(a), hi.max(a))
            });
        if hi == 0.0 || (lo >= 1e-3 && hi < 1e4 && hi <= PLAIN_SPAN * lo) {
            TableFormat::Plain
        } else {
            TableFormat::Scientific
        }
    }

    /// The text of `x` in this format.
    pub fn text(self, x: f64) -> String {
        match self {
            TableFormat::Plain => timestep_charts::number_format::readable(x),
            TableFormat::Scientific if x == 0.0 || !x.is_finite() => {
                timestep_charts::number_format::readable(x)
            }
            TableFormat::Scientific => {
                let digits = timestep_charts::number_format::SIGNIFICANT_DIGITS - 1;
                let text = format!("{x:.digits$e}");
                let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
                let mantissa = if mantissa.contains('.') {
                    mantissa.trim_end_matches('0').trim_end_matches('.')
                } else {
                    mantissa
                };
                format!("{mantissa}e{exponent}")
            }
        }
    }

    /// The text of a limit in this format (`inf`, `n/a` as they are).
    pub fn limit(self, l: LimitValue) -> String {
        match l {
            LimitValue::Value(v) => self.text(v),
            LimitValue::Text(t) => t.to_string(),
        }
    }
}

/// Multiple of f64's epsilon, times a scene's energy scale, below which an energy is round-off.
pub const ROUND_OFF_EPSILONS: f64 = 64.0;

/// Energies of a table within round-off of zero: `ROUND_OFF_EPSILONS * f64::EPSILON *
/// energy scale` (J) of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundOff {
    /// The scene's energy scale (J).
    pub energy_scale: f64,
}

impl RoundOff {
    /// The bound (J).
    pub fn bound(self) -> f64 {
        ROUND_OFF_EPSILONS * f64::EPSILON * self.energy_scale
    }

    /// `x`, or 0 when it is within the bound of zero.
    pub fn apply(self, x: f64) -> f64 {
        if x.abs() <= self.bound() {
            0.0
        } else {
            x
        }
    }

    /// The table's caption sentence that states the bound.
    pub fn caption(self) -> String {
        format!(
            "Energies within {} J of zero print as 0: round-off, {} x f64 epsilon x the \
             scene's energy scale ({} J).",
            TableFormat::Scientific.text(self.bound()),
            ROUND_OFF_EPSILONS,
            format_number(self.energy_scale)
        )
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

    #[test]
    fn a_table_is_plain_only_when_its_numbers_are_near_one_another() {
        let stable_dt = [0.003455, 4.703e-4, 0.1];
        let f = TableFormat::of(stable_dt);
        assert_eq!(f, TableFormat::Scientific);
        let texts: Vec<String> = stable_dt.iter().map(|x| f.text(*x)).collect();
        assert_eq!(texts, ["3.455e-3", "4.703e-4", "1e-1"]);
        let f = TableFormat::of([0.5, 1.352, 0.0, -2.0, f64::INFINITY]);
        assert_eq!(f, TableFormat::Plain);
        assert_eq!(f.text(1.352), "1.352");
        assert_eq!(TableFormat::of([1e-5, 2e-5]), TableFormat::Scientific);
        assert_eq!(TableFormat::Scientific.text(0.0), "0");
        for x in [3.834e-27, -1.5e300, 123.45] {
            let t = TableFormat::Scientific.text(x);
            assert_eq!(t.parse::<f64>().unwrap(), round4(x), "{t}");
        }
    }
}
