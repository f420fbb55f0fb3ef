//! Redraw the charts and `cheapest.md` of a saved sweep from its `points.json`, without
//! running anything: `cargo run -p timestep-precision --example redraw -- docs/work-precision/cloth-16`.
use timestep_precision::{write_outputs_from, PointsFile};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for dir in std::env::args().skip(1) {
        let dir = std::path::PathBuf::from(dir);
        let file = PointsFile::from_json(&std::fs::read_to_string(dir.join("points.json"))?)?;
        for path in write_outputs_from(&file, &dir)? {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
