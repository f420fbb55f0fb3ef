//! Numbers a person reads, in one form everywhere timestep prints text (tables, summaries, the
//! frame-budget table, OBJ comments): [`readable`], at most [`SIGNIFICANT_DIGITS`] significant
//! digits, plain decimals from 1e-3 up to 1e4 and scientific notation outside (`0.4891`,
//! `1235`, `1.235e4` for 12346, `6.268e35`, `1.5e-7`), trailing zeros dropped, `0` for either zero. A
//! diverged run's 1e150 prints as `1e150`, never as 150 digits.
//!
//! Numbers a program reads back (OBJ vertex coordinates, trajectory files) take the shortest
//! digits that parse back to the same bits: [`shortest_f64`], [`shortest_f32`] (Rust's
//! shortest round-trip digits, plain from 1e-5 up to 1e16 and scientific outside, so no such
//! number is longer than 24 characters). JSON keeps full precision through serde.

/// Most significant digits [`readable`] prints.
pub const SIGNIFICANT_DIGITS: usize = 4;

/// Magnitudes from this one up (after rounding) print in scientific notation.
const LARGE: i32 = 4;
/// Magnitudes below 10^SMALL (after rounding) print in scientific notation.
const SMALL: i32 = -3;

/// `x` for a person: at most [`SIGNIFICANT_DIGITS`] significant digits, plain decimals for
/// 1e-3 <= |x| < 1e4, scientific notation (`1.235e4`, `-2.5e-7`) outside; `0` for 0 and -0,
/// `NaN`, `inf`, `-inf` as Rust prints them.
pub fn readable(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    // Round first, then decide the notation on the rounded exponent (9999.7 is 1e4).
    let scientific = format!("{x:.*e}", SIGNIFICANT_DIGITS - 1);
    let (mantissa, exponent) = scientific
        .split_once('e')
        .expect("`{:e}` output has an exponent");
    let exponent: i32 = exponent.parse().expect("`{:e}` exponent is an integer");
    if (SMALL..LARGE).contains(&exponent) {
        let decimals = (SIGNIFICANT_DIGITS as i32 - 1 - exponent).max(0) as usize;
        trim_zeros(&format!("{x:.decimals$}")).to_string()
    } else {
        format!("{}e{exponent}", trim_zeros(mantissa))
    }
}

/// [`readable`] with its sign always shown for a positive number (`+6.268e35`; zero: `0`).
pub fn readable_signed(x: f64) -> String {
    let text = readable(x);
    if x > 0.0 {
        format!("+{text}")
    } else {
        text
    }
}

/// The shortest decimal that parses back to the same `f64`: plain for 1e-5 <= |x| < 1e16
/// (`0.1`, `1`, `0.00001`) as Rust's `{}` prints it, scientific outside (`1e300`, `-2.5e-7`).
pub fn shortest_f64(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The shortest decimal that parses back to the same `f32`, in the notation of
/// [`shortest_f64`].
pub fn shortest_f32(x: f32) -> String {
    if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `text` without the trailing zeros of its decimals (and without a bare trailing `.`).
fn trim_zeros(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::{readable, readable_signed, shortest_f32, shortest_f64, SIGNIFICANT_DIGITS};

    /// Significant digits of a plain or scientific decimal (leading zeros not counted).
    fn digits(text: &str) -> usize {
        let mantissa = text.split('e').next().unwrap();
        let d: String = mantissa.chars().filter(char::is_ascii_digit).collect();
        d.trim_start_matches('0').len().max(1)
    }

    #[test]
    fn readable_numbers_have_four_digits_and_switch_notation_at_the_bounds() {
        let cases = [
            (0.0, "0"),
            (-0.0, "0"),
            (1.0, "1"),
            (0.48907420000001, "0.4891"),
            (-0.0109258, "-0.01093"),
            (123.4567891, "123.5"),
            (1234.56, "1235"),
            (9999.7, "1e4"),
            (12346.0, "1.235e4"),
            (0.001, "0.001"),
            (0.00099996, "0.001"),
            (0.000999, "9.99e-4"),
            (6.267839e35, "6.268e35"),
            (-2.5e-7, "-2.5e-7"),
            (1e150, "1e150"),
            (f64::MAX, "1.798e308"),
            (f64::MIN_POSITIVE, "2.225e-308"),
            (5e-324, "4.941e-324"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (x, want) in cases {
            assert_eq!(readable(x), want, "readable({x:e})");
        }
        assert_eq!(readable_signed(6.267839e35), "+6.268e35");
        assert_eq!(readable_signed(-0.5), "-0.5");
        assert_eq!(readable_signed(0.0), "0");
    }

    #[test]
    fn readable_numbers_read_back_within_half_a_unit_of_the_fourth_digit() {
        // Across 600 orders of magnitude: short, at most four digits, and close.
        let mut x = 3.3e-300_f64;
        while x < 1e300 {
            for v in [x, -x, x * 1.0005, x * 9.9996] {
                let text = readable(v);
                assert!(text.len() <= 11, "{v:e} -> {text}");
                assert!(digits(&text) <= SIGNIFICANT_DIGITS, "{v:e} -> {text}");
                let back: f64 = text.parse().unwrap();
                assert!(
                    (back - v).abs() <= 5.0001e-4 * v.abs(),
                    "{v:e} -> {text} -> {back:e}"
                );
            }
            x *= 7.3;
        }
    }

    #[test]
    fn shortest_forms_read_back_to_the_same_bits_and_stay_short() {
        let mut x = 1.234_567_890_123_46e-310_f64;
        while x.is_finite() {
            for v in [x, -x, x / 3.0] {
                let text = shortest_f64(v);
                assert!(text.len() <= 25, "{text}");
                assert_eq!(
                    text.parse::<f64>().unwrap().to_bits(),
                    v.to_bits(),
                    "{text}"
                );
                let w = v as f32;
                let text = shortest_f32(w);
                assert!(text.len() <= 25, "{text}");
                assert_eq!(
                    text.parse::<f32>().unwrap().to_bits(),
                    w.to_bits(),
                    "{text}"
                );
            }
            x *= 13.7;
        }
        assert_eq!(shortest_f64(0.1), "0.1");
        assert_eq!(shortest_f64(1.0), "1");
        assert_eq!(shortest_f64(3.3e-29), "3.3e-29");
        assert_eq!(shortest_f64(1e300), "1e300");
    }
}
