//! The `[[faces]]` of a scene file: polygons over the particles, for rendering.

use super::{Checker, RawFace};
use crate::SceneError;

/// The `[[faces]]`, each checked in file order: at least 3 particles, each in range and
/// visited once.
pub(super) fn convert_faces(
    raw: &[RawFace],
    particles: usize,
    ck: &Checker,
) -> Result<Vec<Vec<usize>>, SceneError> {
    raw.iter()
        .enumerate()
        .map(|(f, face)| check_face(f, &face.particles, particles, ck))
        .collect()
}

/// Face `f`: its particle indices, once checked.
fn check_face(
    f: usize,
    indices: &[usize],
    particles: usize,
    ck: &Checker,
) -> Result<Vec<usize>, SceneError> {
    if indices.len() < 3 {
        return Err(SceneError::FaceTooSmall {
            file: ck.file.to_string(),
            face: f,
            count: indices.len(),
        });
    }
    for (k, &index) in indices.iter().enumerate() {
        if index >= particles {
            return Err(SceneError::IndexOutOfRange {
                file: ck.file.to_string(),
                field: format!("faces[{f}].particles"),
                index,
                count: particles,
            });
        }
        if indices[..k].contains(&index) {
            return Err(SceneError::RepeatedFaceParticle {
                file: ck.file.to_string(),
                face: f,
                particle: index,
            });
        }
    }
    Ok(indices.to_vec())
}
