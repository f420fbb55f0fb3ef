use crate::SceneError;
use timestep_model::{
    DampedPair, DampedSpringForce, Drag, Gravity, Particles, Spring, SpringDamping, SpringForce,
    State, System,
};

/// A ready-to-run scene: the system, its initial state and how long to run it.
#[derive(Debug)]
pub struct Scene {
    /// Name, e.g. `cloth-16`, or the file's `name` (else the file stem).
    pub name: String,
    /// Particles and forces.
    pub system: System,
    /// Initial positions and velocities at t = 0.
    pub initial: State,
    /// End time (s).
    pub t_end: f64,
    /// A default time step (s), if the scene file gives one.
    pub dt: Option<f64>,
    /// The closed-form solution, for scenes that have one.
    pub known_answer: Option<KnownAnswer>,
    /// All springs of the scene in force order; the index is the spring index used in reports.
    pub springs: Vec<Spring>,
    /// The forces of `system` in the same order, as plain data (for comparison and rebuilding).
    pub forces: Vec<ForceSpec>,
    /// The surface for rendering: polygons of at least 3 distinct particle indices, counter-
    /// clockwise seen from the side their normal points to (`cloth-N`: one quad per grid
    /// cell; a file's `[[faces]]`); empty for scenes without a surface.
    pub faces: Vec<Vec<usize>>,
}

/// One force of a scene as plain data, in the order of [`System::force_list`].
#[derive(Debug, Clone, PartialEq)]
pub enum ForceSpec {
    /// A [`SpringForce`] made of [`Scene::springs`].
    Springs,
    /// A [`SpringDamping`] with these dampers (kg/s).
    SpringDamping(Vec<DampedPair>),
    /// One [`DampedSpringForce`]: [`Scene::springs`] with these dampers (kg/s), each on the
    /// pair of its own spring in the springs' order, evaluated in one pass per pair. The same
    /// physics as [`ForceSpec::Springs`] followed by [`ForceSpec::SpringDamping`] of these
    /// dampers (which a system gets instead if the dampers do not sit on the springs).
    DampedSprings(Vec<DampedPair>),
    /// [`Drag`] on every free particle, coefficient `c` (kg/s).
    Drag {
        /// Coefficient (kg/s).
        c: f64,
    },
    /// Uniform [`Gravity`], acceleration `g` (m/s^2).
    Gravity {
        /// Acceleration (m/s^2).
        g: [f64; 3],
    },
}

/// Closed-form solutions for scenes that have one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KnownAnswer {
    /// `oscillator`: x1 = (cos t, 0, 0), v1 = (-sin t, 0, 0); p0 stays at the origin.
    Oscillator,
    /// `damped-oscillator`: x1 = e^(-t/20) (cos wt + sin wt / (20 w)), v1 = -e^(-t/20) sin(wt) / w,
    /// w = sqrt(1 - 1/400).
    DampedOscillator,
}

impl KnownAnswer {
    /// The builtin scene this answer belongs to (`oscillator` or `damped-oscillator`).
    pub fn scene_name(&self) -> &'static str {
        match self {
            KnownAnswer::Oscillator => "oscillator",
            KnownAnswer::DampedOscillator => "damped-oscillator",
        }
    }

    /// The answer whose scene has this name, if any.
    pub fn from_scene_name(name: &str) -> Option<Self> {
        match name {
            "oscillator" => Some(KnownAnswer::Oscillator),
            "damped-oscillator" => Some(KnownAnswer::DampedOscillator),
            _ => None,
        }
    }

    /// x coordinate (m) and x velocity (m/s) of particle 1 at time `t` (s).
    fn x_and_v(&self, t: f64) -> (f64, f64) {
        match self {
            KnownAnswer::Oscillator => (t.cos(), -t.sin()),
            KnownAnswer::DampedOscillator => {
                let w = (1.0 - 1.0 / 400.0_f64).sqrt();
                let decay = (-t / 20.0).exp();
                let (s, c) = (w * t).sin_cos();
                (decay * (c + s / (20.0 * w)), -decay * s / w)
            }
        }
    }

    /// Positions (m) at time `t` (s), flat `3n` for the whole scene (pinned p0 at the origin).
    pub fn positions(&self, t: f64) -> Vec<f64> {
        vec![0.0, 0.0, 0.0, self.x_and_v(t).0, 0.0, 0.0]
    }

    /// Velocities (m/s) at time `t` (s), flat `3n` for the whole scene.
    pub fn velocities(&self, t: f64) -> Vec<f64> {
        vec![0.0, 0.0, 0.0, self.x_and_v(t).1, 0.0, 0.0]
    }

    /// The exact state at time `t` (s).
    pub fn state(&self, t: f64) -> State {
        State {
            x: self.positions(t),
            v: self.velocities(t),
            t,
        }
    }
}

impl Scene {
    /// The scene's gravity (m/s^2), if it has a gravity force.
    pub fn gravity(&self) -> Option<[f64; 3]> {
        self.forces.iter().find_map(|f| match f {
            ForceSpec::Gravity { g } => Some(*g),
            _ => None,
        })
    }

    /// Energy scale (J) for relative energy errors:
    /// `max(|E0|, total weight of the free particles * bounding-box diagonal of the initial positions)`.
    pub fn energy_scale(&self) -> f64 {
        let e0 = self.system.total_energy(&self.initial).abs();
        let g = self
            .gravity()
            .map_or(0.0, |g| (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt());
        let weight: f64 = self
            .system
            .particles()
            .masses()
            .iter()
            .filter(|m| m.is_finite())
            .map(|m| m * g)
            .sum();
        e0.max(weight * bounding_box_diagonal(&self.initial.x))
    }

    /// Number of particles.
    pub fn particle_count(&self) -> usize {
        self.system.particle_count()
    }

    /// Degrees of freedom of the free particles (3 per free particle).
    pub fn free_dof(&self) -> usize {
        3 * self.system.particles().free_count()
    }

    /// A fresh [`System`] built from the particles, [`Scene::springs`] and [`Scene::forces`].
    pub fn build_system(&self) -> Result<System, SceneError> {
        build_system(self.system.particles().clone(), &self.springs, &self.forces)
    }

    /// A copy of the scene with a freshly built system (a `System` holds boxed forces, so it is not `Clone`).
    pub fn try_clone(&self) -> Result<Scene, SceneError> {
        Ok(Scene {
            name: self.name.clone(),
            system: self.build_system()?,
            initial: self.initial.clone(),
            t_end: self.t_end,
            dt: self.dt,
            known_answer: self.known_answer,
            springs: self.springs.clone(),
            forces: self.forces.clone(),
            faces: self.faces.clone(),
        })
    }
}

/// Length (m) of the diagonal of the axis-aligned box around the points of flat `x`.
fn bounding_box_diagonal(x: &[f64]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in x.chunks_exact(3) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if x.is_empty() {
        return 0.0;
    }
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// Add the forces `specs` lists, in order, to a system of `particles`.
pub(crate) fn build_system(
    particles: Particles,
    springs: &[Spring],
    specs: &[ForceSpec],
) -> Result<System, SceneError> {
    let mut system = System::new(particles);
    for spec in specs {
        match spec {
            ForceSpec::Springs => system.add_force(SpringForce::new(springs.to_vec()))?,
            ForceSpec::SpringDamping(d) => system.add_force(SpringDamping::new(d.clone()))?,
            ForceSpec::DampedSprings(d) => match DampedSpringForce::fuse(springs, d) {
                Some(fused) => system.add_force(fused)?,
                None => {
                    system.add_force(SpringForce::new(springs.to_vec()))?;
                    system.add_force(SpringDamping::new(d.clone()))?;
                }
            },
            ForceSpec::Drag { c } => system.add_force(Drag::new(*c))?,
            ForceSpec::Gravity { g } => system.add_force(Gravity::new(*g))?,
        }
    }
    Ok(system)
}

/// Everything a scene is made of, before the model objects are built.
pub(crate) struct Parts {
    pub name: String,
    pub masses: Vec<f64>,
    pub pinned: Vec<usize>,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub springs: Vec<Spring>,
    pub faces: Vec<Vec<usize>>,
    pub dampers: Vec<DampedPair>,
    pub drag: Option<f64>,
    pub gravity: Option<[f64; 3]>,
    pub t_end: f64,
    pub dt: Option<f64>,
    pub known_answer: Option<KnownAnswer>,
}

impl Parts {
    /// Build the system (forces in the order springs, spring damping, drag, gravity; only those
    /// the scene uses; springs and dampers as one damped-spring force when every damper sits
    /// on its own spring's pair) and check the initial state against it.
    pub fn assemble(self) -> Result<Scene, SceneError> {
        let mut forces = Vec::new();
        let fused = !self.springs.is_empty()
            && !self.dampers.is_empty()
            && DampedSpringForce::fuse(&self.springs, &self.dampers).is_some();
        if fused {
            forces.push(ForceSpec::DampedSprings(self.dampers));
        } else {
            if !self.springs.is_empty() {
                forces.push(ForceSpec::Springs);
            }
            if !self.dampers.is_empty() {
                forces.push(ForceSpec::SpringDamping(self.dampers));
            }
        }
        if let Some(c) = self.drag.filter(|&c| c != 0.0) {
            forces.push(ForceSpec::Drag { c });
        }
        if let Some(g) = self.gravity.filter(|g| g.iter().any(|&a| a != 0.0)) {
            forces.push(ForceSpec::Gravity { g });
        }
        let particles = Particles::new(self.masses, &self.pinned)?;
        let system = build_system(particles, &self.springs, &forces)?;
        let initial = State::new(self.x, self.v)?;
        system.validate_state(&initial)?;
        Ok(Scene {
            name: self.name,
            system,
            initial,
            t_end: self.t_end,
            dt: self.dt,
            known_answer: self.known_answer,
            springs: self.springs,
            forces,
            faces: self.faces,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three particles in a row, p0 pinned, springs 0-1 and 1-2, with these dampers.
    fn row(dampers: Vec<DampedPair>) -> Scene {
        Parts {
            name: "row".to_string(),
            masses: vec![1.0; 3],
            pinned: vec![0],
            x: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0],
            v: vec![0.0; 9],
            springs: vec![Spring::new(0, 1, 10.0, 1.0), Spring::new(1, 2, 10.0, 1.0)],
            faces: Vec::new(),
            dampers,
            drag: None,
            gravity: None,
            t_end: 1.0,
            dt: None,
            known_answer: None,
        }
        .assemble()
        .unwrap()
    }

    fn names(s: &Scene) -> Vec<&'static str> {
        s.system.force_list().iter().map(|f| f.name()).collect()
    }

    #[test]
    fn dampers_on_the_springs_pairs_make_one_damped_spring_force() {
        // Either order of the ends, and a spring without damper.
        let dampers = vec![DampedPair::new(2, 1, 0.5)];
        let s = row(dampers.clone());
        assert_eq!(s.forces, [ForceSpec::DampedSprings(dampers)]);
        assert_eq!(names(&s), ["damped-spring"]);
        assert_eq!(names(&s.try_clone().unwrap()), ["damped-spring"]);
    }

    #[test]
    fn dampers_on_other_pairs_keep_the_separate_forces() {
        for dampers in [
            // Off the springs.
            vec![DampedPair::new(0, 2, 0.5)],
            // Two on one spring.
            vec![DampedPair::new(0, 1, 0.5), DampedPair::new(0, 1, 0.25)],
            // Not in the springs' order.
            vec![DampedPair::new(1, 2, 0.5), DampedPair::new(0, 1, 0.5)],
        ] {
            let s = row(dampers.clone());
            assert_eq!(
                s.forces,
                [ForceSpec::Springs, ForceSpec::SpringDamping(dampers)]
            );
            assert_eq!(names(&s), ["spring", "spring-damping"]);
        }
        // No dampers: the spring force alone.
        assert_eq!(names(&row(Vec::new())), ["spring"]);
    }

    #[test]
    fn a_damped_springs_spec_off_the_springs_builds_the_two_forces() {
        let springs = [Spring::new(0, 1, 10.0, 1.0)];
        let particles = Particles::new(vec![1.0; 3], &[0]).unwrap();
        let spec = [ForceSpec::DampedSprings(vec![DampedPair::new(0, 2, 0.5)])];
        let system = build_system(particles, &springs, &spec).unwrap();
        let names: Vec<_> = system.force_list().iter().map(|f| f.name()).collect();
        assert_eq!(names, ["spring", "spring-damping"]);
    }
}
