//! `timestep run --out` OBJ sequences and the energy-ledger fields of `run --json`.
use crate::util::*;

/// One OBJ file: its vertices, faces and line elements (1-based indices).
pub struct Obj {
    pub vertices: Vec<[f64; 3]>,
    pub faces: Vec<Vec<usize>>,
    pub lines: Vec<(usize, usize)>,
}

/// Parse one OBJ file (the elements timestep writes; any other is a failure).
pub fn read_obj(text: &str) -> Obj {
    let (mut vertices, mut faces, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines() {
        let mut parts = line.split_whitespace();
        match parts.next() {
            Some("v") => {
                let c: Vec<f64> = parts.map(|p| p.parse().unwrap()).collect();
                assert_eq!(c.len(), 3, "{line}");
                vertices.push([c[0], c[1], c[2]]);
            }
            Some("f") => faces.push(parts.map(|p| p.parse().unwrap()).collect()),
            Some("l") => {
                let c: Vec<usize> = parts.map(|p| p.parse().unwrap()).collect();
                assert_eq!(c.len(), 2, "{line}");
                lines.push((c[0], c[1]));
            }
            Some("#") | Some("o") | None => {}
            Some(other) => panic!("unexpected OBJ element {other:?} in {line}"),
        }
    }
    Obj {
        vertices,
        faces,
        lines,
    }
}

/// Parse one OBJ frame: its vertices and its line elements (1-based indices).
fn parse_obj(text: &str) -> (Vec<[f64; 3]>, Vec<(usize, usize)>) {
    let obj = read_obj(text);
    (obj.vertices, obj.lines)
}

#[test]
fn obj_pattern_writes_one_frame_per_written_step_with_faces_and_springs_as_lines() {
    let dir = temp_dir("obj-pattern");
    let pattern = dir.join("frame.obj");
    timestep(&[
        "run",
        "--scene",
        "cloth-4",
        "--method",
        "symplectic-euler",
        "--dt",
        "0.001",
        "--t-end",
        "0.01",
        "--every",
        "5",
        "--out",
        pattern.to_str().unwrap(),
        "--spring-lines",
    ])
    .ok();
    let scene = timestep_scenes::builtin("cloth-4").unwrap();
    // Steps 0, 5 and 10: frame_0001 is the initial state.
    for n in 1..=3 {
        let path = dir.join(format!("frame_{n:04}.obj"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        let obj = read_obj(&text);
        let (vertices, lines) = (obj.vertices, obj.lines);
        assert_eq!(vertices.len(), 16);
        // One quad per cell, the scene's faces, 1-based.
        let faces: Vec<Vec<usize>> = scene
            .faces
            .iter()
            .map(|f| f.iter().map(|i| i + 1).collect())
            .collect();
        assert_eq!((obj.faces.len(), &obj.faces), (9, &faces));
        // cloth-4: 2N(N-1) + 2(N-1)^2 + 2N(N-2) = 24 + 18 + 16 springs (scenes.md).
        assert_eq!(lines.len(), 58);
        assert!(lines
            .iter()
            .all(|&(i, j)| (1..=16).contains(&i) && (1..=16).contains(&j)));
        if n == 1 {
            // Particle p = i + N j at (i h, 0, j h), h = 1/3.
            let h = 1.0 / 3.0;
            for (p, v) in vertices.iter().enumerate() {
                let (i, j) = ((p % 4) as f64, (p / 4) as f64);
                assert!(
                    (v[0] - i * h).abs() < 1e-12 && v[1] == 0.0 && (v[2] - j * h).abs() < 1e-12
                );
            }
        } else {
            // The cloth falls under gravity; the pinned corners p0 and p3 stay.
            assert!(vertices[5][1] < 0.0, "{:?}", vertices[5]);
            assert_eq!(vertices[0], [0.0, 0.0, 0.0]);
        }
    }
    assert!(!dir.join("frame_0004.obj").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn format_obj_into_a_directory_and_hash_patterns() {
    let dir = temp_dir("obj-format");
    let frames = dir.join("frames");
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.5",
        "--t-end",
        "1",
        "--out",
        frames.to_str().unwrap(),
        "--format",
        "obj",
    ])
    .ok();
    let (v, l) = parse_obj(&std::fs::read_to_string(frames.join("frame_0003.obj")).unwrap());
    assert_eq!((v.len(), l), (2, vec![(1, 2)]));
    // x1(1) ~ cos 1 (rk4 at dt 0.5 is within 1e-3).
    assert!((v[1][0] - 1f64.cos()).abs() < 1e-3, "{:?}", v[1]);
    let hashes = dir.join("osc_###_x.obj");
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.5",
        "--t-end",
        "1",
        "--out",
        hashes.to_str().unwrap(),
    ])
    .ok();
    assert!(dir.join("osc_003_x.obj").exists());
}

#[test]
fn unwritable_obj_pattern_is_an_error_before_the_run() {
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.5",
        "--out",
        "/proc/nonexistent/frame.obj",
    ])
    .fails_with(&["--out /proc/nonexistent/frame.obj"]);
}

#[test]
fn run_json_splits_the_energy_change_into_physical_and_numerical() {
    // Forward Euler on the undamped oscillator: no physical part, E0 ((1 + dt^2)^N - 1) numerical.
    let j = timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "forward-euler",
        "--dt",
        "0.125",
        "--json",
    ])
    .json();
    assert_eq!(j["energy_physical_loss"], 0.0);
    let expected = 0.5 * ((1.0f64 + 0.125 * 0.125).powi(80) - 1.0);
    let numerical = j["energy_numerical_change"].as_f64().unwrap();
    assert!(
        (numerical - expected).abs() < 1e-9 * expected,
        "{numerical} vs {expected}"
    );
    // On a damped chain both parts add up to the change of total energy.
    let j = timestep(&[
        "run",
        "--scene",
        "chain-8",
        "--method",
        "backward-euler",
        "--dt",
        "0.01",
        "--t-end",
        "0.5",
        "--json",
    ])
    .json();
    let f = |k: &str| j[k].as_f64().unwrap();
    let change = f("energy_final") - f("energy_initial");
    assert!(f("energy_physical_loss") > 0.0);
    assert!(
        (change - (f("energy_numerical_change") - f("energy_physical_loss"))).abs()
            < 1e-9 * f("energy_initial").abs().max(1.0),
        "{j}"
    );
}
