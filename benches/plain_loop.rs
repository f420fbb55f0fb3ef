//! The baseline a Rust user would write by hand: symplectic Euler over flat arrays of
//! springs, dampers and masses, no trait objects, no model layer. `baseline/plain-loop/*`
//! times it beside `step/symplectic-euler/*`; `tests/plain_loop.rs` checks it computes the
//! physics timestep does (to round-off).
use timestep_model::State;
use timestep_scenes::{ForceSpec, Scene};

/// One spring as plain numbers: ends, stiffness (N/m), rest length (m).
#[derive(Debug, Clone, Copy)]
struct PlainSpring {
    i: usize,
    j: usize,
    k: f64,
    rest: f64,
}

/// One damper along the line of its ends: coefficient (kg/s).
#[derive(Debug, Clone, Copy)]
struct PlainDamper {
    i: usize,
    j: usize,
    c: f64,
}

/// A scene's springs, spring damping and gravity as flat arrays, with a force buffer.
#[derive(Debug, Clone)]
pub struct PlainLoop {
    springs: Vec<PlainSpring>,
    dampers: Vec<PlainDamper>,
    /// Gravity (m/s^2), zero if the scene has none.
    gravity: [f64; 3],
    /// Inverse masses per particle, 0 for pinned ones.
    inv_mass: Vec<f64>,
    /// Force buffer (N), flat `3n`.
    f: Vec<f64>,
}

impl PlainLoop {
    /// Flat arrays of `scene`'s forces; `Err` names a force kind the plain loop lacks.
    pub fn new(scene: &Scene) -> Result<Self, String> {
        let springs = scene
            .springs
            .iter()
            .map(|s| PlainSpring {
                i: s.i,
                j: s.j,
                k: s.k,
                rest: s.rest_length,
            })
            .collect();
        let mut dampers = Vec::new();
        let mut gravity = [0.0; 3];
        for spec in &scene.forces {
            match spec {
                ForceSpec::Springs => {}
                ForceSpec::SpringDamping(d) => dampers.extend(d.iter().map(|p| PlainDamper {
                    i: p.i,
                    j: p.j,
                    c: p.c,
                })),
                ForceSpec::Gravity { g } => {
                    for k in 0..3 {
                        gravity[k] += g[k];
                    }
                }
                other => return Err(format!("the plain loop has no {other:?}")),
            }
        }
        let inv_mass = scene.system.particles().inverse_masses().to_vec();
        let f = vec![0.0; 3 * inv_mass.len()];
        Ok(Self {
            springs,
            dampers,
            gravity,
            inv_mass,
            f,
        })
    }

    /// One symplectic Euler step: `v += dt F(x, v) / m`, then `x += dt v`. No allocation.
    pub fn step(&mut self, state: &mut State, dt: f64) {
        let (x, v, f) = (&mut state.x, &mut state.v, &mut self.f);
        f.fill(0.0);
        for s in &self.springs {
            let (a, b) = (3 * s.i, 3 * s.j);
            let d = [x[a] - x[b], x[a + 1] - x[b + 1], x[a + 2] - x[b + 2]];
            let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            // f_i = -k (|d| - L) d / |d|; for L = 0 simply -k d.
            let scale = if s.rest == 0.0 {
                -s.k
            } else {
                let l = l2.sqrt();
                if l <= 1e-12 * s.rest {
                    0.0
                } else {
                    -s.k * (l - s.rest) / l
                }
            };
            for c in 0..3 {
                f[a + c] += scale * d[c];
                f[b + c] -= scale * d[c];
            }
        }
        for p in &self.dampers {
            let (a, b) = (3 * p.i, 3 * p.j);
            let d = [x[a] - x[b], x[a + 1] - x[b + 1], x[a + 2] - x[b + 2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if l == 0.0 {
                continue;
            }
            let vr = [v[a] - v[b], v[a + 1] - v[b + 1], v[a + 2] - v[b + 2]];
            // f_i = -c ((v_i - v_j) . u) u with u = d / |d|.
            let scale = -p.c * (vr[0] * d[0] + vr[1] * d[1] + vr[2] * d[2]) / (l * l);
            for c in 0..3 {
                f[a + c] += scale * d[c];
                f[b + c] -= scale * d[c];
            }
        }
        for (i, &w) in self.inv_mass.iter().enumerate() {
            if w == 0.0 {
                continue; // pinned
            }
            for c in 0..3 {
                let k = 3 * i + c;
                // F / m + g: gravity m g divided by m.
                v[k] += dt * (f[k] * w + self.gravity[c]);
                x[k] += dt * v[k];
            }
        }
        state.t += dt;
    }
}
