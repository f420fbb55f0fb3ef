//! `--method` as a person types it: case does not matter, `_` stands for `-` (`RK4`,
//! `backward_euler`), and a near miss is refused with the name it was probably meant to be
//! (`dopri` -> "did you mean dopri5?"). Parsed once, so every command sees the registry's name.
use clap::builder::TypedValueParser;
use clap::error::ErrorKind;
use timestep_integrators::{method_names, pair_names};

/// Every name `--method` takes: the registry's, then the embedded pairs'.
fn known_names() -> Vec<&'static str> {
    method_names().into_iter().chain(pair_names()).collect()
}

/// `text` lower-cased with `_` read as `-`.
pub(crate) fn normalise(text: &str) -> String {
    text.trim().to_lowercase().replace('_', "-")
}

/// Edit distance (insertions, deletions, substitutions) between `a` and `b`.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (diagonal + usize::from(ca != cb))
                .min(above + 1)
                .min(row[j] + 1);
            diagonal = above;
        }
    }
    row[b.len()]
}

/// The known name `typed` (normalised) was most likely meant to be: the nearest within two
/// edits, else one that contains it or that it contains (at least 3 characters).
pub(crate) fn nearest<'a>(typed: &str, names: &[&'a str]) -> Option<&'a str> {
    let close = names
        .iter()
        .map(|n| (edit_distance(typed, n), *n))
        .filter(|(d, _)| *d <= 2)
        .min_by_key(|(d, _)| *d)
        .map(|(_, n)| n);
    close.or_else(|| {
        let long_enough = typed.len() >= 3;
        names
            .iter()
            .find(|n| long_enough && (n.contains(typed) || typed.contains(**n)))
            .copied()
    })
}

/// The registry's name for `text`, or the message (`flag` first, every valid name, and the
/// near miss). `all`, when `all` is set, is kept as it is.
pub fn canonical(flag: &str, text: &str, all: bool) -> Result<String, String> {
    let typed = normalise(text);
    let names = known_names();
    if names.contains(&typed.as_str()) || (all && typed == "all") {
        return Ok(typed);
    }
    let hint = nearest(&typed, &names)
        .map(|n| format!("; did you mean {n}?"))
        .unwrap_or_default();
    Err(format!(
        "{flag}: unknown method '{text}'; valid methods: {}{hint}",
        names.join(", ")
    ))
}

/// The value parser of `--method`: [`canonical`]; `all` also taken when `.0` is set.
#[derive(Clone, Copy, Debug)]
pub struct MethodName(pub bool);

impl TypedValueParser for MethodName {
    type Value = String;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        _arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<String, clap::Error> {
        let flag = if self.0 {
            "--method (or `all`)"
        } else {
            "--method"
        };
        canonical(flag, &value.to_string_lossy(), self.0)
            .map_err(|m| clap::Error::raw(ErrorKind::ValueValidation, m).with_cmd(cmd))
    }
}

#[cfg(test)]
mod tests {
    use super::{canonical, edit_distance};

    #[test]
    fn case_underscores_and_near_misses() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "rk4"), 3);
        assert_eq!(canonical("--method", "RK4", false).unwrap(), "rk4");
        assert_eq!(
            canonical("--method", "Backward_Euler", false).unwrap(),
            "backward-euler"
        );
        assert_eq!(canonical("--method", "DOPRI5", false).unwrap(), "dopri5");
        assert_eq!(canonical("--method", "ALL", true).unwrap(), "all");
        let near = |typed: &str| canonical("--method", typed, false).unwrap_err();
        assert!(
            near("dopri").ends_with("; did you mean dopri5?"),
            "{}",
            near("dopri")
        );
        assert!(near("backward-eular").ends_with("did you mean backward-euler?"));
        assert!(near("verlet").ends_with("did you mean velocity-verlet?"));
        assert!(near("all").starts_with("--method: unknown method 'all'; valid methods: "));
        assert!(!near("spaghetti").contains("did you mean"));
    }
}
