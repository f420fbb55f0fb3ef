//! `--scene` as a person types it, like `--method` ([`crate::method_name`]): a built-in name in
//! any case, `_` for `-` (`Cloth-16`, `damped_oscillator`), and a near miss refused with the
//! name it was probably meant to be (`clth-16` -> "did you mean cloth-16?"). A path (any name
//! with `/` or `.`) is taken as it is.
use crate::method_name::{nearest, normalise};
use anyhow::{anyhow, Context, Result};
use timestep_scenes::{Scene, SceneError};

/// The built-in names a typed name is compared with: the fixed ones, and `chain-D`,
/// `cloth-D` for the size `D` it gives (else `chain-N`, `cloth-N`).
fn candidates(typed: &str) -> Vec<String> {
    let size = typed
        .rsplit_once('-')
        .map(|(_, d)| d)
        .filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        .unwrap_or("N");
    ["oscillator", "damped-oscillator", "pendulum"]
        .into_iter()
        .map(str::to_string)
        .chain(["chain", "cloth"].map(|kind| format!("{kind}-{size}")))
        .collect()
}

/// Load the scene `--scene NAME` names, with the context naming the flag; an unknown name
/// gets "did you mean" when a built-in one is near.
pub fn load_scene(name: &str) -> Result<Scene> {
    let looks_like_a_name = !name.contains(['/', '.', '\\']);
    let typed = normalise(name);
    let unknown = match timestep_scenes::load(name) {
        Err(e @ SceneError::UnknownScene { .. }) => e,
        other => return other.with_context(|| format!("--scene {name}")),
    };
    if looks_like_a_name && typed != name {
        match timestep_scenes::load(&typed) {
            Err(SceneError::UnknownScene { .. }) => {}
            other => return other.with_context(|| format!("--scene {name}")),
        }
    }
    let names = candidates(&typed);
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let hint = match nearest(&typed, &names) {
        Some(n) if looks_like_a_name => format!("; did you mean {n}?"),
        _ => String::new(),
    };
    Err(anyhow!("--scene {name}: {unknown}{hint}"))
}

#[cfg(test)]
mod tests {
    use super::load_scene;

    #[test]
    fn case_underscores_and_near_misses() {
        assert_eq!(load_scene("Cloth-8").unwrap().name, "cloth-8");
        assert_eq!(
            load_scene("DAMPED_OSCILLATOR").unwrap().name,
            "damped-oscillator"
        );
        let near = |typed: &str| format!("{:#}", load_scene(typed).unwrap_err());
        assert!(
            near("clth-16").ends_with("; did you mean cloth-16?"),
            "{}",
            near("clth-16")
        );
        assert!(
            near("Chian-4").ends_with("; did you mean chain-4?"),
            "{}",
            near("Chian-4")
        );
        assert!(near("pendulm").ends_with("; did you mean pendulum?"));
        assert!(near("oscilator").ends_with("; did you mean oscillator?"));
        assert!(
            !near("spaghetti").contains("did you mean"),
            "{}",
            near("spaghetti")
        );
        assert!(!near("no/such.toml").contains("did you mean"));
    }
}
