//! What a run takes from its flags and its scene before any work: the scene, dt and t_end,
//! the frame writer; and the error of a run that could not start, naming what failed.
use super::args::RunArgs;
use super::flags::positive;
use crate::output::{
    Format, FrameWriter, Mesh, ObjSequence, OutFormat, PointCache, TrajectoryWriter,
};
use anyhow::Result;
use timestep_integrators::Integrator;
use timestep_precision::RunFailure;
use timestep_scenes::Scene;

/// A flag's value (checked when parsed), else the scene's default, checked here.
pub fn flag_or_scene(flag: &str, value: Option<f64>, default: Option<f64>) -> Result<Option<f64>> {
    match (value, default) {
        (Some(v), _) => Ok(Some(v)),
        (None, Some(d)) => positive(flag, d).map(Some),
        (None, None) => Ok(None),
    }
}

/// `--t-end`, else the scene's end time.
pub fn t_end(args: &RunArgs, scene: &Scene) -> Result<f64> {
    Ok(flag_or_scene("--t-end", args.t_end, Some(scene.t_end))?.unwrap_or(scene.t_end))
}

pub use crate::scene_name::load_scene;

/// The error of a run that could not start, with the context naming what failed.
pub fn run_error(e: RunFailure, integrator: &dyn Integrator, scene: &Scene) -> anyhow::Error {
    let method = integrator.info().name;
    match e {
        RunFailure::Setup(e) => {
            anyhow::Error::new(e).context(format!("setting up {method} for {}", scene.name))
        }
        RunFailure::Step(e) => e.into(),
        RunFailure::Adaptive(e) => {
            anyhow::Error::new(e).context(format!("running {method} on {}", scene.name))
        }
    }
}

/// `--spring-lines` only with an OBJ output (an OBJ sequence, or the OBJ beside a PC2 cache).
pub fn check_spring_lines(args: &RunArgs) -> Result<()> {
    if !args.spring_lines {
        return Ok(());
    }
    let format = args
        .out
        .as_deref()
        .map(|p| OutFormat::resolve(p, args.format));
    match format {
        Some(Some(OutFormat::Obj | OutFormat::Pc2)) => Ok(()),
        Some(_) => anyhow::bail!(
            "--spring-lines: applies to OBJ output (--out *.obj, *.pc2, or --format obj|pc2), not to --out {}",
            args.out.as_deref().map_or(String::new(), |p| p.display().to_string())
        ),
        None => anyhow::bail!("--spring-lines: applies to OBJ output, and there is no --out"),
    }
}

/// The writer `--out`, `--format` and `--spring-lines` ask for (fails before any work on a
/// bad path).
pub fn frame_writer(path: &std::path::Path, args: &RunArgs, scene: &Scene) -> Result<FrameWriter> {
    let particles = scene.system.particle_count();
    let mesh = || Mesh::of_scene(scene, args.spring_lines);
    Ok(match OutFormat::resolve(path, args.format) {
        Some(OutFormat::Obj) => FrameWriter::Obj(ObjSequence::create(path, mesh())?),
        Some(OutFormat::Pc2) => FrameWriter::Pc2(PointCache::create(path, mesh(), particles)?),
        Some(OutFormat::Csv) => {
            FrameWriter::Trajectory(TrajectoryWriter::create_as(path, particles, Format::Csv)?)
        }
        Some(OutFormat::Jsonl) => FrameWriter::Trajectory(TrajectoryWriter::create_as(
            path,
            particles,
            Format::JsonLines,
        )?),
        Some(OutFormat::Json) => {
            FrameWriter::Trajectory(TrajectoryWriter::create_as(path, particles, Format::Json)?)
        }
        None => FrameWriter::Trajectory(TrajectoryWriter::create(path, particles)?),
    })
}
