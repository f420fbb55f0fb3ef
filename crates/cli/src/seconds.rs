//! A number of seconds on the command line: a decimal (`0.01`, `1e-3`) or a fraction `a/b` of
//! two positive finite decimals (`1/60`, `1001/30000`), parsed once for every flag that means a
//! time (`--dt`, `--t-end`, `--frame`, `--dt-max`, ...). `a/b` is `a / b` in `f64`, one
//! correctly rounded division: `--dt 1/60` is the same bits as `--dt 0.016666666666666666`.
use clap::builder::TypedValueParser;
use clap::error::ErrorKind;

/// `text` as `a/b` (both positive finite decimals), or the message naming `flag` and what
/// its number counts (`unit`: "seconds").
pub fn fraction_of(flag: &str, text: &str, unit: &str) -> Result<f64, String> {
    let bad = || {
        format!("{flag}: {text} is not a number of {unit} (a fraction a/b needs a and b positive finite decimals, e.g. 1/60)")
    };
    let (a, b) = text.split_once('/').ok_or_else(bad)?;
    let part = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    match (part(a), part(b)) {
        (Some(a), Some(b)) if (a / b).is_finite() && a / b > 0.0 => Ok(a / b),
        _ => Err(bad()),
    }
}

/// The value parser of a time flag: `a/b` by [`fraction_of`], anything else as clap parses an
/// `f64` (same message for text that is no number). Range checks are the flag's own.
#[derive(Clone, Copy, Debug)]
pub struct Seconds(pub &'static str);

impl TypedValueParser for Seconds {
    type Value = f64;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<f64, clap::Error> {
        PerSecond(self.0, "seconds").parse_ref(cmd, arg, value)
    }
}

/// The value parser of a flag whose number counts `.1` (`--fps`: frames per second): a
/// decimal or a fraction (`30000/1001`), as [`Seconds`] parses a time.
#[derive(Clone, Copy, Debug)]
pub struct PerSecond(pub &'static str, pub &'static str);

impl TypedValueParser for PerSecond {
    type Value = f64;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<f64, clap::Error> {
        match value.to_str() {
            Some(text) if text.contains('/') => fraction_of(self.0, text, self.1)
                .map_err(|m| clap::Error::raw(ErrorKind::ValueValidation, m).with_cmd(cmd)),
            _ => {
                let parse: fn(&str) -> Result<f64, std::num::ParseFloatError> = str::parse;
                parse.parse_ref(cmd, arg, value)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fraction_of;

    #[test]
    fn a_fraction_is_one_correctly_rounded_division() {
        assert_eq!(
            fraction_of("--dt", "1/60", "seconds").unwrap().to_bits(),
            (1.0f64 / 60.0).to_bits()
        );
        assert_eq!(
            fraction_of("--dt", "1/60", "seconds").unwrap(),
            0.016666666666666666
        );
        assert_eq!(fraction_of("--dt", "1e-2/4", "seconds").unwrap(), 0.0025);
        for bad in [
            "1/0", "0/1", "-1/60", "1/-60", "1/inf", "nan/2", "1/2/3", "a/b", "/2", "1/",
        ] {
            let e = fraction_of("--dt", bad, "seconds").unwrap_err();
            assert!(
                e.starts_with(&format!("--dt: {bad} is not a number of seconds")),
                "{e}"
            );
        }
    }
}
