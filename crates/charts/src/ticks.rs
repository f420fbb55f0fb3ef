//! Tick labels on linear axes: as many decimals as the tick spacing needs, and never `-0.0`.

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

#[cfg(test)]
mod tests {
    use super::tick_label;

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
