//! A scene's springs seen as constraints, for XPBD and projective dynamics: each spring with the
//! damping of the dampers on its own pair, and the forces that stay forces.
use std::collections::HashMap;
use timestep_model::{DampedPair, DampedSpring, Force, ForceKind, Spring, SpringDamping, System};

/// A system split into its damped springs and everything else.
pub(crate) struct SpringConstraints {
    /// Every spring of the system, in the order the system lists them (force by force).
    pub springs: Vec<DampedSpring>,
    /// Sum of the coefficients (kg/s) of the system's drag forces.
    pub drag: f64,
    /// Indices into `System::force_list` of the forces that are neither springs, nor dampers,
    /// nor drag.
    pub other_forces: Vec<usize>,
    /// Indices of the drag forces.
    pub drag_forces: Vec<usize>,
    /// Dampers on pairs that have no spring of positive stiffness: a force like the others.
    pub loose_dampers: Option<SpringDamping>,
}

/// A spring with no damping yet.
fn undamped(s: &Spring) -> DampedSpring {
    DampedSpring { spring: *s, c: 0.0 }
}

impl SpringConstraints {
    /// Split `system`. A damper joins the first spring of positive stiffness on its pair (in
    /// either order); dampers on other pairs stay a force.
    pub fn new(system: &System) -> Self {
        let mut springs = Vec::new();
        let mut dampers: Vec<DampedPair> = Vec::new();
        let mut other_forces = Vec::new();
        let mut drag_forces = Vec::new();
        let mut drag = 0.0;
        for (index, force) in system.force_list().iter().enumerate() {
            match force.kind() {
                ForceKind::Springs(list) => springs.extend(list.iter().map(undamped)),
                ForceKind::Dampers(list) => dampers.extend(list),
                ForceKind::DampedSprings {
                    springs: list,
                    dampers: on_them,
                } => {
                    springs.extend(list.iter().map(undamped));
                    dampers.extend(on_them);
                }
                ForceKind::Drag { c } => {
                    drag += c;
                    drag_forces.push(index);
                }
                _ => other_forces.push(index),
            }
        }
        let mut by_pair = HashMap::new();
        for (index, s) in springs.iter().enumerate() {
            let s = &s.spring;
            if s.k > 0.0 {
                by_pair.entry((s.i.min(s.j), s.i.max(s.j))).or_insert(index);
            }
        }
        let mut loose = Vec::new();
        for d in dampers {
            match by_pair.get(&(d.i.min(d.j), d.i.max(d.j))) {
                Some(&index) => springs[index].c += d.c,
                None => loose.push(d),
            }
        }
        Self {
            springs,
            drag,
            other_forces,
            drag_forces,
            loose_dampers: (!loose.is_empty()).then(|| SpringDamping::new(loose)),
        }
    }

    /// Add the forces that are not springs, spring damping or (unless `with_drag`) drag to
    /// `f` at `(x, v, t)`.
    pub fn add_other_forces(
        &self,
        system: &System,
        x: &[f64],
        v: &[f64],
        t: f64,
        with_drag: bool,
        f: &mut [f64],
    ) {
        let snapshot = system.snapshot_of(x, v, t);
        let forces = system.force_list();
        for &index in &self.other_forces {
            forces[index].add_forces(&snapshot, f);
        }
        if with_drag {
            for &index in &self.drag_forces {
                forces[index].add_forces(&snapshot, f);
            }
        }
        if let Some(loose) = &self.loose_dampers {
            loose.add_forces(&snapshot, f);
        }
    }

    /// True when there is some force besides the springs and their damping (and drag, unless
    /// `with_drag`).
    pub fn has_other_forces(&self, with_drag: bool) -> bool {
        !self.other_forces.is_empty()
            || self.loose_dampers.is_some()
            || (with_drag && !self.drag_forces.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use timestep_model::{DampedSpringForce, Drag, Gravity, Particles, SpringForce};

    #[test]
    fn dampers_join_their_springs_and_the_rest_stay_forces() {
        let mut system = System::new(Particles::new(vec![1.0; 4], &[0]).unwrap());
        system
            .add_force(SpringForce::new(vec![
                Spring::new(0, 1, 10.0, 1.0),
                Spring::new(1, 2, 0.0, 1.0),
                Spring::new(2, 3, 20.0, 1.0),
            ]))
            .unwrap();
        system.add_force(Gravity::standard()).unwrap();
        system
            .add_force(SpringDamping::new(vec![
                DampedPair::new(1, 0, 0.5),
                DampedPair::new(1, 2, 0.25),
                DampedPair::new(0, 3, 0.125),
                DampedPair::new(3, 2, 2.0),
            ]))
            .unwrap();
        system.add_force(Drag::new(0.1)).unwrap();
        let split = SpringConstraints::new(&system);
        let c: Vec<f64> = split.springs.iter().map(|s| s.c).collect();
        // (1, 0) joins spring 0 reversed; (1, 2) has a spring of k = 0 only: loose.
        assert_eq!(c, vec![0.5, 0.0, 2.0]);
        assert_eq!(split.other_forces, vec![1]);
        assert_eq!(split.drag_forces, vec![3]);
        assert_eq!(split.drag, 0.1);
        let loose = split.loose_dampers.expect("loose dampers");
        assert_eq!(
            loose.dampers,
            vec![DampedPair::new(1, 2, 0.25), DampedPair::new(0, 3, 0.125)]
        );
    }

    #[test]
    fn a_damped_spring_force_splits_as_its_two_forces() {
        let springs = vec![
            Spring::new(0, 1, 10.0, 1.0),
            Spring::new(1, 2, 0.0, 1.0),
            Spring::new(2, 3, 20.0, 1.0),
        ];
        let dampers = vec![DampedPair::new(1, 0, 0.5), DampedPair::new(2, 3, 2.0)];
        let fused = DampedSpringForce::fuse(&springs, &dampers).expect("dampers on springs");
        let mut system = System::new(Particles::new(vec![1.0; 4], &[0]).unwrap());
        system.add_force(fused).unwrap();
        system.add_force(Gravity::standard()).unwrap();
        system
            .add_force(SpringDamping::new(vec![DampedPair::new(0, 3, 0.125)]))
            .unwrap();
        let split = SpringConstraints::new(&system);
        let c: Vec<f64> = split.springs.iter().map(|s| s.c).collect();
        assert_eq!(c, vec![0.5, 0.0, 2.0]);
        let k: Vec<f64> = split.springs.iter().map(|s| s.spring.k).collect();
        assert_eq!(k, vec![10.0, 0.0, 20.0]);
        assert_eq!(split.other_forces, vec![1]);
        assert!(split.drag_forces.is_empty());
        let loose = split.loose_dampers.expect("loose dampers");
        assert_eq!(loose.dampers, vec![DampedPair::new(0, 3, 0.125)]);
    }
}
