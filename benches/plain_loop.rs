//! The baseline a Rust user would write by hand for the scene's data: symplectic Euler over
//! flat arrays, one pass per damped spring (per-spring k, L, c; the direction computed once
//! for stiffness and damping), then the kick and the drift with per-particle 1/m; no trait
//! objects, no model layer. `baseline/plain-loop/*` times it beside `step/symplectic-euler/*`;
//! `tests/plain_loop.rs` checks it computes the physics timestep does (to round-off).
use timestep_model::{DampedPair, State};
use timestep_scenes::{ForceSpec, Scene};

/// One damped spring as plain numbers: ends, stiffness (N/m), rest length (m), damping
/// along the spring (kg/s, 0 without damper).
#[derive(Debug, Clone, Copy)]
struct PlainSpring {
    i: usize,
    j: usize,
    k: f64,
    rest: f64,
    c: f64,
}

/// A scene's damped springs and gravity as flat arrays, with a force buffer.
#[derive(Debug, Clone)]
pub struct PlainLoop {
    springs: Vec<PlainSpring>,
    /// Gravity (m/s^2), zero if the scene has none.
    gravity: [f64; 3],
    /// Inverse masses per particle, 0 for pinned ones.
    inv_mass: Vec<f64>,
    /// Force buffer (N), flat `3n`.
    f: Vec<f64>,
}

impl PlainLoop {
    /// Flat arrays of `scene`'s forces; `Err` names a force the plain loop lacks (drag, or
    /// a damper that does not sit on a spring's pair in the springs' order).
    pub fn new(scene: &Scene) -> Result<Self, String> {
        let mut springs: Vec<PlainSpring> = scene
            .springs
            .iter()
            .map(|s| PlainSpring {
                i: s.i,
                j: s.j,
                k: s.k,
                rest: s.rest_length,
                c: 0.0,
            })
            .collect();
        let mut gravity = [0.0; 3];
        for spec in &scene.forces {
            match spec {
                ForceSpec::Springs => {}
                ForceSpec::SpringDamping(d) | ForceSpec::DampedSprings(d) => {
                    put_dampers(&mut springs, d)?
                }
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
            let vr = [v[a] - v[b], v[a + 1] - v[b + 1], v[a + 2] - v[b + 2]];
            let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let l = l2.sqrt();
            let inv = if l == 0.0 { 0.0 } else { 1.0 / l };
            // Spring: f_i = -k (|d| - L) d / |d| (-k d for L = 0, 0 for coincident ends).
            let stiff = if s.rest == 0.0 {
                -s.k
            } else if l <= 1e-12 * s.rest {
                0.0
            } else {
                -s.k * (l - s.rest) * inv
            };
            // Damper: f_i = -c ((v_i - v_j) . u) u with u = d / |d|.
            let speed = (vr[0] * d[0] + vr[1] * d[1] + vr[2] * d[2]) * inv;
            let scale = stiff - s.c * speed * inv;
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

/// Give each damper's coefficient to its spring: the next spring on its pair (either order),
/// walking the springs in order.
fn put_dampers(springs: &mut [PlainSpring], dampers: &[DampedPair]) -> Result<(), String> {
    let mut next = 0;
    for p in dampers {
        let on = |s: &PlainSpring| (s.i, s.j) == (p.i, p.j) || (s.j, s.i) == (p.i, p.j);
        match springs[next..].iter().position(on) {
            Some(offset) => {
                springs[next + offset].c += p.c;
                next += offset + 1;
            }
            None => {
                return Err(format!(
                    "the plain loop has no damper off the springs: {p:?}"
                ))
            }
        }
    }
    Ok(())
}
