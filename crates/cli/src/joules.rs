//! Energies as the summary prints them: the one readable form of every printed number
//! ([`timestep_charts::number_format::readable`]: at most 4 significant digits, scientific
//! notation outside 1e-3 .. 1e4 J: `0.4891 J`, `6.268e35 J`), and `0 J` for zero (no
//! `-0.000000e0 J`) and for what is round-off against the scene's energy scale: below
//! [`ROUNDOFF`] times it (`1.464e-27 J` on cloth-8, whose scale is 13.4 J). The JSON keeps
//! every value exactly.
use timestep_charts::number_format::readable;

/// Energies below this fraction of the scene's energy scale print as `0 J` (f64 round-off of
/// sums of terms the size of the scale is about 1e-16 of it per term).
pub const ROUNDOFF: f64 = 1e-14;

/// True when `value` is zero or round-off against `scale` (J).
fn is_roundoff(value: f64, scale: Option<f64>) -> bool {
    value == 0.0 || scale.is_some_and(|s| s > 0.0 && value.abs() < ROUNDOFF * s)
}

/// `value` (J) as the summary prints it, against the scene's energy `scale` (J) if known.
pub fn joules(value: f64, scale: Option<f64>) -> String {
    if !value.is_finite() {
        return format!("{value} J");
    }
    if is_roundoff(value, scale) {
        return "0 J".into();
    }
    format!("{} J", readable(value))
}

/// [`joules`] with its sign always shown (`+6.268e35 J`, `-0.01093 J`; zero: `0 J`).
pub fn signed_joules(value: f64, scale: Option<f64>) -> String {
    let text = joules(value, scale);
    if value > 0.0 && text != "0 J" {
        format!("+{text}")
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::{joules, signed_joules};

    #[test]
    fn energies_read_as_numbers() {
        assert_eq!(joules(-0.0, None), "0 J");
        assert_eq!(joules(0.0, Some(0.5)), "0 J");
        assert_eq!(joules(1.4637067577342992e-27, Some(13.44)), "0 J");
        assert_eq!(joules(1.4637067577342992e-27, None), "1.464e-27 J");
        assert_eq!(joules(3.131914690451172e-10, Some(13.44)), "3.132e-10 J");
        assert_eq!(joules(0.5, Some(0.5)), "0.5 J");
        assert_eq!(joules(0.48907420000001, Some(0.5)), "0.4891 J");
        assert_eq!(joules(123.4567891, None), "123.5 J");
        assert_eq!(joules(6.267839e35, None), "6.268e35 J");
        assert_eq!(joules(2e6, None), "2e6 J");
        assert_eq!(signed_joules(6.267839e35, None), "+6.268e35 J");
        assert_eq!(signed_joules(-0.0109258, Some(0.5)), "-0.01093 J");
        assert_eq!(signed_joules(3e-16, Some(9.81)), "0 J");
    }
}
