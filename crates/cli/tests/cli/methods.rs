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
    // `timestep methods --json | head -c 1` with the reader surely gone first: a shell
    // ignores SIGPIPE and writes until its own write fails (then no process holds the read
    // end: the pipe is the shell's, not this test process's, so no sibling test's fork can
    // keep it open), then runs timestep, which restores SIGPIPE's default action and must be
    // killed by it: status 141 in the shell (docs/errors.md, row 46), no panic, nothing on
    // stderr but the status line.
    #[cfg(unix)]
    {
        let out = std::process::Command::new("sh")
            .arg("-c")
            .arg(concat!(
                r#"trap "" PIPE; { while printf x 2>/dev/null; do :; done; "$0" methods --json; "#,
                r#"echo "status $?" >&2; } | head -c 1 >/dev/null"#
            ))
            .arg(env!("CARGO_BIN_EXE_timestep"))
            .output()
            .expect("run sh");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr, "status 141\n", "{out:?}");
    }
}
