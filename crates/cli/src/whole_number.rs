//! The one value parser of every count flag (`--iterations`, `--threads`, `--every`,
//! `--substeps`, `--halvings`, `--repeats`, `--max-steps`): a whole number >= 1 in plain or
//! scientific notation (`100`, `1e9`), and for anything else, a negative number, a fraction
//! or text alike, the one message `--FLAG must be a whole number >= 1, got VALUE`. Each flag
//! takes values that start with a hyphen, so `-3` reaches this check instead of clap's
//! "unexpected argument".
use clap::builder::TypedValueParser;
use clap::error::ErrorKind;

/// `text` as a whole number >= 1 (`1e9` taken), or the message naming `flag`.
pub fn whole_number(flag: &str, text: &str) -> Result<usize, String> {
    let refuse = || format!("{flag} must be a whole number >= 1, got {text}");
    if let Ok(n) = text.trim().parse::<usize>() {
        return if n >= 1 { Ok(n) } else { Err(refuse()) };
    }
    let v: f64 = text.trim().parse().map_err(|_| refuse())?;
    if v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v < usize::MAX as f64 {
        Ok(v as usize)
    } else {
        Err(refuse())
    }
}

/// The value parser of a count flag named `.0` ([`whole_number`]).
#[derive(Clone, Copy, Debug)]
pub struct WholeNumber(pub &'static str);

impl TypedValueParser for WholeNumber {
    type Value = usize;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        _arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<usize, clap::Error> {
        whole_number(self.0, &value.to_string_lossy())
            .map_err(|m| clap::Error::raw(ErrorKind::ValueValidation, m).with_cmd(cmd))
    }
}

#[cfg(test)]
mod tests {
    use super::whole_number;

    #[test]
    fn every_notation_of_a_count_and_one_message_for_the_rest() {
        assert_eq!(whole_number("--iterations", "100"), Ok(100));
        assert_eq!(whole_number("--iterations", "1e9"), Ok(1_000_000_000));
        assert_eq!(whole_number("--max-steps", "1E10"), Ok(10_000_000_000));
        assert_eq!(
            whole_number("--max-steps", "18446744073709551615"),
            Ok(usize::MAX)
        );
        for bad in ["0", "-3", "-1e9", "1.5", "1e-3", "nan", "inf", "ten", ""] {
            assert_eq!(
                whole_number("--iterations", bad),
                Err(format!(
                    "--iterations must be a whole number >= 1, got {bad}"
                )),
                "{bad}"
            );
        }
    }
}
