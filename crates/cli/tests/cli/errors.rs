//! The catalogue of bad input (docs/errors.md): each class, its exact message, exit code 2.
use crate::util::*;

/// A valid two-particle scene; each case edits one line of it.
const BASE: &str = "name = \"two\"
t_end = 1.0
[[particles]]
position = [0.0, 0.0, 0.0]
mass = 1.0
pinned = true
[[particles]]
position = [1.0, 0.0, 0.0]
mass = 1.0
[[springs]]
particles = [0, 1]
k = 10.0
";

/// (class, replace this, with this) on BASE, then the message the user sees.
const FILE_CASES: &[(&str, &str, &str, &str)] = &[
    ("malformed TOML", "[[springs]]", "[[springs]", "bad.toml:10:11: unclosed array table, expected `]`"),
    ("unknown key", "k = 10.0", "k = 10.0\nstifness = 3", "unknown key `springs[0].stifness` (valid keys there: particles, k, rest_length, damping)"),
    ("missing field", "position = [1.0, 0.0, 0.0]\n", "", "bad.toml:7:1: missing field `position`"),
    ("wrong type", "k = 10.0", "k = \"stiff\"", "bad.toml:12:5: invalid type: string \"stiff\", expected f64"),
    ("non-finite number", "k = 10.0", "k = inf", "springs[0].k: must be a finite number >= 0 N/m, got inf"),
    ("non-finite mass", "position = [1.0, 0.0, 0.0]\nmass = 1.0", "position = [1.0, 0.0, 0.0]\nmass = nan", "particles[1].mass: must be a finite number > 0 kg, got NaN"),
    ("negative mass", "position = [1.0, 0.0, 0.0]\nmass = 1.0", "position = [1.0, 0.0, 0.0]\nmass = -2.0", "particles[1].mass: must be a finite number > 0 kg, got -2"),
    ("zero mass on a free particle", "position = [1.0, 0.0, 0.0]\nmass = 1.0", "position = [1.0, 0.0, 0.0]\nmass = 0.0", "particles[1].mass: must be a finite number > 0 kg, got 0"),
    ("negative stiffness", "k = 10.0", "k = -10.0", "springs[0].k: must be a finite number >= 0 N/m, got -10"),
    ("negative damping", "k = 10.0", "k = 10.0\ndamping = -0.5", "springs[0].damping: must be a finite number >= 0 kg/s, got -0.5"),
    ("dt <= 0 in a file", "t_end = 1.0", "t_end = 1.0\ndt = 0.0", "dt: must be a finite number > 0 s, got 0"),
    ("t_end <= 0 in a file", "t_end = 1.0", "t_end = -1.0", "t_end: must be a finite number > 0 s, got -1"),
    ("index out of range", "particles = [0, 1]", "particles = [0, 5]", "springs[0].particles: particle index 5 is out of range (the scene has 2 particles, indices 0..=1)"),
    ("spring from a particle to itself", "particles = [0, 1]", "particles = [1, 1]", "springs[0].particles: joins particle 1 to itself"),
    ("duplicate spring", "k = 10.0\n", "k = 10.0\n[[springs]]\nparticles = [1, 0]\nk = 3.0\n", "springs[1] joins particles 1 and 0, like springs[0]: each pair may have one spring"),
    ("all particles pinned", "position = [1.0, 0.0, 0.0]\nmass = 1.0", "position = [1.0, 0.0, 0.0]\nmass = 1.0\npinned = true", "all 2 particles are pinned: nothing can move"),
    ("unknown force kind", "k = 10.0\n", "k = 10.0\n[[forces]]\nkind = \"wind\"\n", "unknown force kind `wind`: valid kinds are drag, gravity"),
    ("dt too small to advance time in a file", "t_end = 1.0", "t_end = 1e300\ndt = 0.1", "dt: 1e-1 s is too small to advance time at t_end = 1e300 s (t_end + dt == t_end)"),
    ("face of fewer than 3 particles", "k = 10.0\n", "k = 10.0\n[[faces]]\nparticles = [0, 1]\n", "faces[0].particles: a face needs at least 3 particles, got 2"),
    ("face corner out of range", "k = 10.0\n", "k = 10.0\n[[faces]]\nparticles = [0, 1, 2]\n", "faces[0].particles: particle index 2 is out of range (the scene has 2 particles, indices 0..=1)"),
    ("face visiting a particle twice", "k = 10.0\n", "k = 10.0\n[[faces]]\nparticles = [0, 1, 0]\n", "faces[0].particles: particle 0 appears twice: a face visits each particle once"),
];

#[test]
fn every_bad_scene_file_gets_its_message() {
    let dir = temp_dir("errors");
    for &(class, from, to, message) in FILE_CASES {
        assert!(BASE.contains(from), "{class}: fixture does not apply");
        let path = dir.join("bad.toml");
        std::fs::write(&path, BASE.replacen(from, to, 1)).unwrap();
        let run = timestep_in(
            &dir,
            &[
                "run", "--scene", "bad.toml", "--method", "rk4", "--dt", "0.1",
            ],
        );
        assert_eq!(run.output.status.code(), Some(2), "{class}");
        run.fails_with(&["error: --scene bad.toml: ", message]);
    }
}

#[test]
fn the_coincident_spring_case_names_both_ends() {
    // BASE's spring has rest length = initial distance; make it explicit and overlap the ends.
    let dir = temp_dir("coincident");
    let text = BASE
        .replace("k = 10.0", "k = 10.0\nrest_length = 1.0")
        .replace("[1.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]");
    std::fs::write(dir.join("c.toml"), text).unwrap();
    timestep_in(&dir, &["run", "--scene", "c.toml", "--method", "rk4", "--dt", "0.1"]).fails_with(&[
        "springs[0].rest_length: is 1 m > 0 but the ends, particles 0 and 1, coincide at [0, 0, 0] m",
    ]);
}

#[test]
fn empty_scenes_generators_and_names() {
    let dir = temp_dir("empty");
    std::fs::write(
        dir.join("e.toml"),
        "name = \"e\"\nt_end = 1.0\nparticles = []\n",
    )
    .unwrap();
    timestep_in(
        &dir,
        &["run", "--scene", "e.toml", "--method", "rk4", "--dt", "0.1"],
    )
    .fails_with(&["the scene has no particles (`particles` is empty)"]);
    timestep(&[
        "run", "--scene", "chain-1", "--method", "rk4", "--dt", "0.1",
    ])
    .fails_with(&["chain-1: n must be at least 2, got 1"]);
    timestep(&[
        "run", "--scene", "cloth-2", "--method", "rk4", "--dt", "0.1",
    ])
    .fails_with(&["cloth-2: n must be at least 3, got 2"]);
    timestep(&[
        "run",
        "--scene",
        "cloth-100000",
        "--method",
        "rk4",
        "--dt",
        "0.1",
    ])
    .fails_with(&[
        "the scene would need about 8959872000256 bytes, more than the limit of 4294967296 bytes",
    ]);
    timestep(&["run", "--scene", "spaghetti", "--method", "rk4", "--dt", "0.1"])
        .fails_with(&["unknown scene `spaghetti`: valid scenes are oscillator, damped-oscillator, pendulum, chain-N (N >= 2), cloth-N (N >= 3)"]);
    timestep(&[
        "run",
        "--scene",
        "missing.toml",
        "--method",
        "rk4",
        "--dt",
        "0.1",
    ])
    .fails_with(&["missing.toml"]);
}

#[test]
fn bad_tangents() {
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--tangent",
        "exact",
    ])
    .fails_with(&[
        "--method: method 'rk4' is explicit: a tangent applies to the implicit methods only",
    ]);
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "bdf2",
        "--dt",
        "0.1",
        "--tangent",
        "soft",
    ])
    .fails_with(&[
        "invalid value 'soft' for '--tangent <TANGENT>'",
        "exact, symmetric, definite",
    ]);
}

#[test]
fn bad_flags() {
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk5",
        "--dt",
        "0.1",
    ])
    .fails_with(&[
        "--method: unknown method 'rk5'; valid methods: forward-euler, symplectic-euler",
    ]);
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0",
    ])
    .fails_with(&["--dt must be a positive finite number of seconds, got 0"]);
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--every",
        "0",
    ])
    .fails_with(&["--every must be a whole number >= 1, got 0"]);
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--out",
        "/nonexistent-dir/x.csv",
    ])
    .fails_with(&["--out /nonexistent-dir/x.csv: the directory /nonexistent-dir does not exist"]);
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--out",
        "x.parquet",
    ])
    .fails_with(&["--out x.parquet: unknown extension \"parquet\"; valid: .csv, .jsonl, .json, .obj, .pc2 (or --format)"]);
    timestep(&[
        "run", "--scene", "cloth-4", "--method", "rk4", "--dt", "0.1", "--out", "x.obj", "--format",
        "pc2",
    ])
    .fails_with(&["--out x.obj: a PC2 cache cannot be named .obj (the OBJ of the first frame goes beside it): name it .pc2"]);
    timestep(&[
        "run", "--scene", "cloth-4", "--method", "rk4", "--dt", "0.1", "--out", "x.csv",
        "--spring-lines",
    ])
    .fails_with(&["--spring-lines: applies to OBJ output (--out *.obj, *.pc2, or --format obj|pc2), not to --out x.csv"]);
    timestep(&[
        "run",
        "--scene",
        "cloth-4",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--spring-lines",
    ])
    .fails_with(&["--spring-lines: applies to OBJ output, and there is no --out"]);
}

#[test]
fn non_finite_and_non_positive_numbers_on_the_command_line() {
    // Class 24: NaN and inf parse as f64, so clap accepts them; `run` must refuse each.
    let base = ["run", "--scene", "oscillator", "--method", "rk4"];
    for (extra, message) in [
        (
            ["--dt", "nan"],
            "--dt must be a positive finite number of seconds, got NaN",
        ),
        (
            ["--dt", "inf"],
            "--dt must be a positive finite number of seconds, got inf",
        ),
        (
            ["--dt", "-0.1"],
            "--dt must be a positive finite number of seconds, got -0.1",
        ),
        (
            ["--t-end", "nan"],
            "--t-end must be a positive finite number of seconds, got NaN",
        ),
        (
            ["--t-end", "inf"],
            "--t-end must be a positive finite number of seconds, got inf",
        ),
        (
            ["--t-end", "-1e400"],
            "--t-end must be a positive finite number of seconds, got -inf",
        ),
        (
            ["--t-end", "0"],
            "--t-end must be a positive finite number of seconds, got 0",
        ),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        if extra[0] == "--t-end" {
            args.extend(["--dt", "0.1"]);
        }
        args.extend(extra);
        let err = timestep(&args).fails_with(&[message]);
        assert_eq!(err, format!("error: {message}\n"));
    }
}

#[test]
fn parse_errors_from_clap_are_one_line_too() {
    // Classes 25 and 30 are refused by clap itself; a missing flag likewise.
    let base = [
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
    ];
    for (extra, needles) in [
        (
            &["--every", "x"][..],
            &["--every must be a whole number >= 1, got x"][..],
        ),
        (&["--every=-3"][..], &["--every"][..]),
        (
            &["--tangent", "soft"][..],
            &[
                "invalid value 'soft' for '--tangent <TANGENT>'",
                "[possible values: exact, symmetric, definite]",
            ][..],
        ),
        (
            &["--speed", "2"][..],
            &["unexpected argument '--speed'"][..],
        ),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra);
        timestep(&args).fails_with(needles);
    }
    timestep(&["run", "--scene", "oscillator"]).fails_with(&["--method <METHOD>"]);
    timestep(&["fly"]).fails_with(&["unrecognized subcommand 'fly'"]);
    // Help is not an error: it goes to stdout with exit code 0.
    let help = timestep(&["run", "--help"]);
    assert!(help.ok().contains("--t-end"));
}

/// Every work-bound case is refused before any work: well within this.
const WORK_BOUND_LIMIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Run `args`, expecting exit code 2 and exactly one stderr line containing `message`.
fn refused_at_once(args: &[&str], message: &str) {
    let run = timestep_within(WORK_BOUND_LIMIT, args);
    assert_eq!(run.output.status.code(), Some(2), "{args:?}");
    let err = run.fails_with(&["error: ", message]);
    assert_eq!(err.lines().count(), 1, "one line on stderr: {err}");
}

#[test]
fn a_dt_that_cannot_advance_time_is_refused_at_once() {
    let run = ["run", "--scene", "oscillator", "--method", "rk4"];
    for (extra, message) in [
        (&["--dt", "1e-300"][..], "--dt: time step dt = 1e-300 s is too small to advance time at t = 10 s (t + dt == t in f64)"),
        (&["--dt", "0.1", "--t-end", "1e300"][..], "--dt: time step dt = 0.1 s is too small to advance time at t = 1e300 s"),
        (&["--dt", "5e-324"][..], "--dt: time step dt = 5e-324 s is too small to advance time at t = 10 s"),
    ] {
        refused_at_once(&[&run[..], extra].concat(), message);
    }
}

#[test]
fn work_over_max_steps_is_refused_at_once_naming_count_and_flag() {
    let run = ["run", "--scene", "oscillator", "--method", "rk4"];
    refused_at_once(
        &[&run[..], &["--dt", "1e-9"]].concat(),
        "the run needs 10000000000 steps (dt = 1e-9 s to t_end = 10 s), more than --max-steps 1000000000; raise --max-steps or use a larger --dt",
    );
    refused_at_once(
        &[&run[..], &["--dt", "0.01", "--max-steps", "999"]].concat(),
        "the run needs 1000 steps (dt = 0.01 s to t_end = 10 s), more than --max-steps 999",
    );
    // At the limit, in either notation, the run goes ahead.
    for limit in ["1000", "1e3"] {
        let j = timestep_within(
            WORK_BOUND_LIMIT,
            &[&run[..], &["--dt", "0.01", "--max-steps", limit, "--json"]].concat(),
        )
        .json();
        assert_eq!(j["steps"], 1000);
    }
    // A bad limit is refused by the one whole-number parser (crate whole_number), naming the flag.
    for bad in ["0", "1.5", "1e400", "lots"] {
        let r = timestep_within(
            WORK_BOUND_LIMIT,
            &[&run[..], &["--dt", "0.01", "--max-steps", bad]].concat(),
        );
        assert_eq!(r.output.status.code(), Some(2), "{bad}");
        r.fails_with(&[&format!(
            "error: --max-steps must be a whole number >= 1, got {bad}\n"
        )]);
    }
    // A sweep counts all its runs: 160 + 320 + 640 + 1280 + 2560 = 4960 steps on oscillator.
    refused_at_once(
        &["convergence", "--scene", "oscillator", "--method", "rk4", "--max-steps", "4000"],
        "the sweep needs 4960 steps in all (5 runs to t_end = 10 s), more than --max-steps 4000; raise --max-steps",
    );
    // A dt-limit search counts its most runs at its smallest dt before the first run.
    // At least one run of 1e9 periods at w dt = 1/8 (the floor): 1e9 * 2 pi * 8 = 5e10 steps.
    let args = ["dt-limit", "--scene", "chain-16", "--periods", "1e9"];
    refused_at_once(
        &args,
        "more than --max-steps 1000000000; lower --periods or raise --max-steps",
    );
    let err = timestep_within(WORK_BOUND_LIMIT, &args).stderr();
    let count: f64 = err
        .strip_prefix("error: dt limits of chain-16: the search may take up to ")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no step count in {err}"));
    assert!(count > 5e10, "{err}");
}
