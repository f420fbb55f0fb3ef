//! `stable-dt.json` is reused while its key matches and measured again when it does not, so
//! `cargo bench --bench at_stable_dt -- --list` names its benchmarks without bisecting.
use timestep_benches::groups::at_stable_dt::{self, StableDtFile, StableDtKey};

const SCENE: &str = "cloth-4";

fn read(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("stable-dt.json written");
    serde_json::from_str(&text).expect("valid JSON")
}

fn write(path: &std::path::Path, file: &serde_json::Value) {
    std::fs::write(path, serde_json::to_string_pretty(file).unwrap()).unwrap();
}

#[test]
fn the_limits_file_is_reused_while_its_key_matches_and_remeasured_when_not() {
    let dir = std::env::temp_dir().join(format!("timestep-stable-dt-cache-{}", std::process::id()));
    let json = dir.join("stable-dt.json");
    let measured = at_stable_dt::limits(&[SCENE], &json);
    let file: StableDtFile = serde_json::from_value(read(&json)).expect("a StableDtFile");
    assert_eq!(file.key, StableDtKey::of(&[SCENE]));
    assert_eq!(file.limits, measured);

    // A limit no bisection gives: reused as written while the key matches.
    let mut edited = read(&json);
    edited["limits"][0]["dt"] = serde_json::json!(1.25e-3);
    write(&json, &edited);
    let group = at_stable_dt::group(&[SCENE], &json);
    let id = format!("{}/{SCENE}/dt={:.4e}", measured[0].method, 1.25e-3);
    assert!(
        group.cases.iter().any(|c| c.id == id),
        "{id} not among {:?}",
        group.cases.iter().map(|c| &c.id).collect::<Vec<_>>()
    );

    // Another scene content under the same name: measured again, the file rewritten.
    edited["key"]["scenes"][0]["hash"] = serde_json::json!("0000000000000000");
    write(&json, &edited);
    assert_eq!(at_stable_dt::limits(&[SCENE], &json), measured);
    assert_eq!(
        read(&json)["key"]["scenes"][0]["hash"],
        file.key.scenes[0].hash.as_str()
    );

    // Another search code or options: no reuse either.
    let mut key = StableDtKey::of(&[SCENE]);
    assert!(at_stable_dt::cached_limits(&json, &key).is_some());
    key.search_code.push('x');
    assert!(at_stable_dt::cached_limits(&json, &key).is_none());
    let mut key = StableDtKey::of(&[SCENE]);
    key.measure.push(' ');
    assert!(at_stable_dt::cached_limits(&json, &key).is_none());
    std::fs::remove_dir_all(&dir).ok();
}
