//! Frames a 3D package can render (issue 22): OBJ faces, the PC2 point cache beside its OBJ,
//! `--out` into a folder of an earlier run's frames, and `.json` as one JSON document.
use crate::export::read_obj;
use crate::util::*;
use std::path::Path;

/// `run` of cloth-4 with symplectic Euler at dt 1 ms to `t_end`, every `every` steps, into
/// `out`, with `extra` flags.
fn cloth4(t_end: &str, every: &str, out: &Path, extra: &[&str]) -> Run {
    let mut args = vec![
        "run",
        "--scene",
        "cloth-4",
        "--method",
        "symplectic-euler",
        "--dt",
        "0.001",
        "--t-end",
        t_end,
        "--every",
        every,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    timestep(&args)
}

#[test]
fn cloth_frames_carry_faces_and_springs_are_lines_only_without_faces_or_when_asked() {
    let dir = temp_dir("render-faces");
    cloth4("0.002", "1", &dir.join("c.obj"), &[]).ok();
    let obj = read_obj(&std::fs::read_to_string(dir.join("c_0001.obj")).unwrap());
    assert_eq!((obj.vertices.len(), obj.faces.len()), (16, 9));
    assert!(
        obj.lines.is_empty(),
        "springs beside faces without --spring-lines"
    );
    // A quad per cell over 1-based indices: every particle is a corner of some face.
    let mut corners: Vec<usize> = obj.faces.concat();
    corners.sort_unstable();
    corners.dedup();
    assert_eq!(corners, (1..=16).collect::<Vec<_>>());
    // A chain has no faces: its springs are the lines.
    let out = dir.join("chain.obj");
    timestep(&[
        "run",
        "--scene",
        "chain-4",
        "--method",
        "rk4",
        "--dt",
        "0.001",
        "--t-end",
        "0.001",
        "--out",
        out.to_str().unwrap(),
    ])
    .ok();
    let chain = read_obj(&std::fs::read_to_string(dir.join("chain_0001.obj")).unwrap());
    assert!(chain.faces.is_empty());
    assert_eq!(chain.lines, [(1, 2), (2, 3), (3, 4)]);
}

/// A PC2 file as its format describes it: the header fields, then samples x points x 3 f32.
struct Pc2 {
    version: i32,
    points: i32,
    start_frame: f32,
    sample_rate: f32,
    samples: Vec<Vec<[f32; 3]>>,
}

/// Read a PC2 file: char[12] "POINTCACHE2\0", int32 version, int32 numPoints, float32
/// startFrame, float32 sampleRate, int32 numSamples, then the positions, little-endian; the
/// file must end exactly after them.
fn read_pc2(bytes: &[u8]) -> Pc2 {
    assert!(bytes.len() >= 32, "{} bytes: no header", bytes.len());
    assert_eq!(&bytes[..12], b"POINTCACHE2\0");
    let word = |at: usize| <[u8; 4]>::try_from(&bytes[at..at + 4]).unwrap();
    let (version, points) = (i32::from_le_bytes(word(12)), i32::from_le_bytes(word(16)));
    let (start_frame, sample_rate) = (f32::from_le_bytes(word(20)), f32::from_le_bytes(word(24)));
    let count = i32::from_le_bytes(word(28));
    let (n, k) = (points as usize, count as usize);
    assert_eq!(
        bytes.len(),
        32 + k * n * 12,
        "file size of {k} samples of {n} points"
    );
    let samples = (0..k)
        .map(|s| {
            (0..n)
                .map(|p| {
                    let at = 32 + (s * n + p) * 12;
                    [0, 4, 8].map(|c| f32::from_le_bytes(word(at + c)))
                })
                .collect()
        })
        .collect();
    Pc2 {
        version,
        points,
        start_frame,
        sample_rate,
        samples,
    }
}

#[test]
fn pc2_point_cache_round_trips_every_frame_beside_an_obj_of_the_first() {
    let dir = temp_dir("render-pc2");
    // The same run written as JSON lines, for the positions of each frame in f64.
    cloth4("0.01", "3", &dir.join("c.jsonl"), &[]).ok();
    let text = std::fs::read_to_string(dir.join("c.jsonl")).unwrap();
    let frames: Vec<Vec<f64>> = text
        .lines()
        .map(|l| {
            let row: serde_json::Value = serde_json::from_str(l).unwrap();
            let x = row["x"].as_array().unwrap();
            x.iter().map(|a| a.as_f64().unwrap()).collect()
        })
        .collect();
    // Steps 0, 3, 6, 9 and the last, 10.
    assert_eq!(frames.len(), 5);
    let stdout = cloth4("0.01", "3", &dir.join("c.pc2"), &[]).ok();
    let pc2 = read_pc2(&std::fs::read(dir.join("c.pc2")).unwrap());
    assert_eq!((pc2.version, pc2.points), (1, 16));
    assert_eq!((pc2.start_frame, pc2.sample_rate), (1.0, 1.0));
    assert_eq!(pc2.samples.len(), frames.len());
    for (sample, x) in pc2.samples.iter().zip(&frames) {
        let want: Vec<[f32; 3]> = x
            .chunks_exact(3)
            .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect();
        assert_eq!(sample, &want);
    }
    // The OBJ beside it: the first frame, with the faces.
    let obj = read_obj(&std::fs::read_to_string(dir.join("c.obj")).unwrap());
    assert_eq!(obj.faces.len(), 9);
    let first: Vec<f64> = obj.vertices.concat();
    assert_eq!(first, frames[0]);
    assert!(
        stdout.contains("wrote ") && stdout.contains("c.pc2 and ") && stdout.contains("c.obj"),
        "{stdout}"
    );
    // `--format pc2` names the format whatever the extension.
    cloth4("0.002", "1", &dir.join("cache.bin"), &["--format", "pc2"]).ok();
    assert_eq!(
        read_pc2(&std::fs::read(dir.join("cache.bin")).unwrap())
            .samples
            .len(),
        3
    );
    assert!(dir.join("cache.obj").exists());
}

/// The names of the files in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn out_into_a_folder_of_an_earlier_runs_frames_removes_them_and_a_rerun_works() {
    let dir = temp_dir("render-rerun");
    let pattern = dir.join("frame_###.obj");
    // Four frames (steps 0, 3, 6, 9), then a shorter run of two (steps 0 and 3).
    cloth4("0.009", "3", &pattern, &[]).ok();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("frame_final.obj"), "not a frame").unwrap();
    std::fs::write(dir.join("frame_0042.obj"), "a frame, wider").unwrap();
    // Stale temporary files of frames (an interrupted run's): removed too (docs/report.md).
    std::fs::write(dir.join("frame_003.obj.tmp"), "half a frame").unwrap();
    std::fs::write(dir.join("frame_0007.obj.tmp"), "half a wider frame").unwrap();
    let short = cloth4("0.003", "3", &pattern, &["--json"]).json();
    let kept = [
        "frame_001.obj",
        "frame_002.obj",
        "frame_final.obj",
        "notes.txt",
    ];
    assert_eq!(names(&dir), kept);
    let listed = |key: &str| -> Vec<String> {
        let paths = short["out"][key].as_array().unwrap();
        paths
            .iter()
            .map(|p| {
                Path::new(p.as_str().unwrap())
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect()
    };
    assert_eq!(listed("files"), ["frame_001.obj", "frame_002.obj"]);
    assert_eq!(
        listed("removed"),
        [
            "frame_0007.obj.tmp",
            "frame_001.obj",
            "frame_002.obj",
            "frame_003.obj",
            "frame_003.obj.tmp",
            "frame_004.obj",
            "frame_0042.obj"
        ]
    );
    // The same command again: the same files, the same bytes; the summary says what it did.
    let before = std::fs::read(dir.join("frame_002.obj")).unwrap();
    let stdout = cloth4("0.003", "3", &pattern, &[]).ok();
    assert_eq!(names(&dir), kept);
    assert_eq!(std::fs::read(dir.join("frame_002.obj")).unwrap(), before);
    let (a, b) = (dir.join("frame_001.obj"), dir.join("frame_002.obj"));
    let pair = format!("{} and {}", a.display(), b.display());
    assert_eq!(
        stdout.lines().last().unwrap(),
        format!("wrote {pair}; removed 2 frames of an earlier run first: {pair}")
    );
}

#[test]
fn out_json_is_one_json_array_of_the_json_lines_rows() {
    let dir = temp_dir("render-json");
    cloth4("0.004", "2", &dir.join("t.jsonl"), &[]).ok();
    let stdout = cloth4("0.004", "2", &dir.join("t.json"), &[]).ok();
    assert!(
        stdout.contains("wrote ") && stdout.contains("t.json"),
        "{stdout}"
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("t.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let text = std::fs::read_to_string(dir.join("t.json")).unwrap();
    let array: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(array, serde_json::Value::Array(lines));
    assert_eq!(array.as_array().unwrap().len(), 3);
}
