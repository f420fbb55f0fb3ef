//! Tick labels: on linear axes as many decimals as the tick spacing needs, and never `-0.0`;
//! on log axes decades, with 2 and 5 (or every digit) only where they fit.

/// The label of tick `v` on an axis spanning `span`: decimals for about ten ticks, a zero
/// without a minus sign.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = (span.abs() / 10.0).max(f64::MIN_POSITIVE);
    let decimals = (-step.log10().floor()).clamp(0.0, 8.0) as usize;
    let text = format!("{v:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

/// Which ticks of a log axis get a label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LogLabels {
    /// Mantissas labelled (1 always).
    mantissas: &'static [u32],
    /// Every `stride`-th decade is labelled (1: every one).
    stride: i32,
}

impl LogLabels {
    /// The labels of an axis over `[lo, hi]` drawn `pixels` long, each label `extent`
    /// pixels along the axis (gap included): all nine digits, 1-2-5, every decade or every
    /// few decades, the richest that leaves no two labels closer than `extent`.
    pub(crate) fn fit(lo: f64, hi: f64, pixels: f64, extent: f64) -> Self {
        let decades = (hi / lo).log10().max(1e-9);
        let per_decade = pixels / decades;
        if per_decade * (10.0f64 / 9.0).log10() >= extent {
            Self {
                mantissas: &[1, 2, 3, 4, 5, 6, 7, 8, 9],
                stride: 1,
            }
        } else if per_decade * 2.0f64.log10() >= extent {
            Self {
                mantissas: &[1, 2, 5],
                stride: 1,
            }
        } else {
            let stride = (extent / per_decade).ceil().max(1.0) as i32;
            Self {
                mantissas: &[1],
                stride,
            }
        }
    }

    /// The label of tick `v` (`5e-2`), or an empty string when it gets none.
    pub(crate) fn label(&self, v: f64) -> String {
        if !(v.is_finite() && v > 0.0) {
            return String::new();
        }
        let mut e = (v.log10() + 1e-9).floor() as i32;
        let m = v / 10f64.powi(e);
        let mut digit = m.round();
        if (m - digit).abs() > 1e-6 * m {
            return String::new();
        }
        if digit >= 10.0 {
            digit = 1.0;
            e += 1;
        }
        let d = digit as u32;
        let shown = self.mantissas.contains(&d) && (d != 1 || e.rem_euclid(self.stride) == 0);
        if shown {
            format!("{d}e{e}")
        } else {
            String::new()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{tick_label, LogLabels};

    #[test]
    fn log_labels_thin_out_as_decades_crowd() {
        // 20 px per label: 700 px over 1 decade fits every digit, over 3 decades 1-2-5,
        // over 15 decades every decade, over 60 decades every second one.
        let digits = LogLabels::fit(1e-2, 1e-1, 700.0, 20.0);
        assert_eq!(digits.label(7e-2), "7e-2");
        let onetwofive = LogLabels::fit(1e-3, 1.0, 700.0, 20.0);
        assert_eq!(
            (onetwofive.label(5e-2), onetwofive.label(7e-2)),
            ("5e-2".into(), "".into())
        );
        let decades = LogLabels::fit(1e-15, 1.0, 700.0, 20.0);
        assert_eq!(
            (decades.label(1e-3), decades.label(2e-3)),
            ("1e-3".into(), "".into())
        );
        let sparse = LogLabels::fit(1e-60, 1.0, 700.0, 20.0);
        assert_eq!(
            (sparse.label(1e-4), sparse.label(1e-3)),
            ("1e-4".into(), "".into())
        );
        assert_eq!(decades.label(0.1 * 3.0), "");
        assert_eq!(decades.label(0.30000000000000004), "");
        assert_eq!(decades.label(1.0), "1e0");
    }

    #[test]
    fn zero_has_no_minus_sign_and_decimals_follow_the_span() {
        assert_eq!(tick_label(-0.0, 8.0), "0.0");
        assert_eq!(tick_label(-1e-17, 8.0), "0.0");
        assert_eq!(tick_label(-0.00004, 1.0), "0.0");
        assert_eq!(tick_label(-4.0, 8.0), "-4.0");
        assert_eq!(tick_label(0.25, 0.5), "0.25");
        assert_eq!(tick_label(1500.0, 4000.0), "1500");
        assert_eq!(tick_label(-0.003, 0.02), "-0.003");
    }
}
