//! `timestep methods`.
use crate::util::*;

#[test]
fn every_method_is_listed_with_order_and_kind() {
    let j = timestep(&["methods", "--json"]).json();
    let list = j.as_array().unwrap();
    let expect = [
        ("forward-euler", 1, "explicit"),
        ("symplectic-euler", 1, "symplectic"),
        ("heun", 2, "explicit"),
        ("midpoint", 2, "explicit"),
        ("rk4", 4, "explicit"),
        ("velocity-verlet", 2, "symplectic"),
        ("backward-euler", 1, "implicit"),
        ("linearized-backward-euler", 1, "implicit"),
        ("implicit-midpoint", 2, "implicit"),
        ("bdf2", 2, "implicit"),
        ("xpbd", 1, "implicit"),
        ("projective-dynamics", 1, "implicit"),
        ("bs3", 3, "explicit"),
        ("dopri5", 5, "explicit"),
        ("tsit5", 5, "explicit"),
    ];
    assert_eq!(list.len(), expect.len());
    for (name, order, kind) in expect {
        let m = list
            .iter()
            .find(|m| m["name"] == name)
            .unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(m["order"], order, "{name}");
        assert_eq!(m["kind"], kind, "{name}");
        assert!(!m["description"].as_str().unwrap().is_empty());
        let pair = ["bs3", "dopri5", "tsit5"].contains(&name);
        assert_eq!(m["error_controlled"], pair, "{name}");
    }
    let table = timestep(&["methods"]).ok();
    assert!(table.contains("linearized-backward-euler"));
}

#[test]
fn a_closed_stdout_ends_the_run_quietly_not_with_a_panic() {
    // `timestep methods --json | head -c 1`: the reader is gone before timestep writes.
    use std::io::Read;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(["methods", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn timestep");
    drop(child.stdout.take());
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(status.code(), Some(101), "{stderr}");
    // Killed by SIGPIPE, or (rarely) a clean exit when a child forked by a parallel test held
    // the pipe open for an instant and the write went through.
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        const SIGPIPE: i32 = 13;
        assert!(
            status.signal() == Some(SIGPIPE) || status.success(),
            "{status:?} {stderr}"
        );
    }
}
