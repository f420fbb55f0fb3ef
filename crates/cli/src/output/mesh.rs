//! What an OBJ file draws of a scene: its vertices (the particles), its faces and, where it has
//! no faces or when asked, its springs as line elements.
use std::fmt::Write as _;
use timestep_charts::number_format::shortest_f64;
use timestep_scenes::Scene;

/// The scene's surface as an OBJ file gives it: faces and line elements, 0-based here.
pub struct Mesh {
    /// The OBJ object name (the scene's name).
    pub object: String,
    /// Polygons of particle indices ([`Scene::faces`]).
    pub faces: Vec<Vec<usize>>,
    /// Line elements: the springs when the scene has no faces or `spring_lines` asks.
    pub lines: Vec<(usize, usize)>,
}

impl Mesh {
    /// The mesh of `scene`: its faces; its springs as lines only where there are no faces,
    /// or beside the faces with `spring_lines` (`run --spring-lines`).
    pub fn of_scene(scene: &Scene, spring_lines: bool) -> Self {
        let lines = if scene.faces.is_empty() || spring_lines {
            scene.springs.iter().map(|s| (s.i, s.j)).collect()
        } else {
            Vec::new()
        };
        Mesh {
            object: scene.name.clone(),
            faces: scene.faces.clone(),
            lines,
        }
    }

    /// Replace `text` with the OBJ file of positions `x` (m, flat 3n): the comment line,
    /// `o NAME`, one `v` per particle (coordinates in the shortest form that reads back to the
    /// same f64, [`shortest_f64`]), one `f` per face, one `l` per line (1-based indices).
    pub fn write_obj(&self, text: &mut String, comment: &str, x: &[f64]) {
        text.clear();
        // Writing into a String cannot fail.
        let _ = writeln!(text, "# timestep: {} {comment}", self.object);
        let _ = writeln!(text, "o {}", self.object);
        for p in x.chunks_exact(3) {
            let (x, y, z) = (shortest_f64(p[0]), shortest_f64(p[1]), shortest_f64(p[2]));
            let _ = writeln!(text, "v {x} {y} {z}");
        }
        for face in &self.faces {
            text.push('f');
            for &i in face {
                let _ = write!(text, " {}", i + 1);
            }
            text.push('\n');
        }
        for &(i, j) in &self.lines {
            let _ = writeln!(text, "l {} {}", i + 1, j + 1);
        }
    }
}
