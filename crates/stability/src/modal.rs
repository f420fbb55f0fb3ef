//! The linearization of a scene at its initial state: extreme modes by Lanczos on sparse
//! matrices, a Gershgorin-style bound, and the springs and particles that carry the mode.
use crate::StabilityError;
use nalgebra::{DMatrix, SymmetricEigen};
use sprs::{CsMat, TriMat};
use timestep_model::{JacobianSink, Matrix3, Vector3, Wrt};
use timestep_scenes::{ForceSpec, Scene};

/// `K = -dF/dx` and `C = -dF/dv` on the free degrees of freedom (symmetric parts), with the masses.
#[derive(Debug, Clone)]
pub struct Linearization {
    /// Particle of each free particle slot.
    pub free_particles: Vec<usize>,
    /// Mass (kg) of each free unknown (3 per free particle).
    pub mass: Vec<f64>,
    /// Stiffness `-dF/dx` (N/m), symmetric part, CSR.
    pub stiffness: CsMat<f64>,
    /// Damping `-dF/dv` (kg/s), symmetric part, CSR.
    pub damping: CsMat<f64>,
}

struct Collect {
    free_of: Vec<Option<usize>>,
    k: TriMat<f64>,
    c: TriMat<f64>,
}

impl JacobianSink for Collect {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        let (Some(fi), Some(fj)) = (self.free_of[i], self.free_of[j]) else {
            return;
        };
        let m = match wrt {
            Wrt::Position => &mut self.k,
            Wrt::Velocity => &mut self.c,
        };
        for r in 0..3 {
            for c in 0..3 {
                let v = block[(r, c)];
                if v != 0.0 {
                    m.add_triplet(3 * fi + r, 3 * fj + c, -v);
                }
            }
        }
    }
}

fn symmetric_part(a: &CsMat<f64>) -> CsMat<f64> {
    let at: CsMat<f64> = a.transpose_view().to_csr();
    let sum = a + &at;
    sum.map(|v| 0.5 * v)
}

impl Linearization {
    /// Linearize `scene` at its initial state.
    pub fn at_initial_state(scene: &Scene) -> Result<Self, StabilityError> {
        let particles = scene.system.particles();
        let mut free_of = vec![None; particles.len()];
        let mut free_particles = Vec::new();
        for (i, slot) in free_of.iter_mut().enumerate() {
            if !particles.is_pinned(i) {
                *slot = Some(free_particles.len());
                free_particles.push(i);
            }
        }
        if free_particles.is_empty() {
            return Err(StabilityError::NothingFree {
                scene: scene.name.clone(),
            });
        }
        let n = 3 * free_particles.len();
        let mut sink = Collect {
            free_of,
            k: TriMat::new((n, n)),
            c: TriMat::new((n, n)),
        };
        let s = &scene.initial;
        scene.system.jacobian_at(&s.x, &s.v, s.t, &mut sink);
        let mass = free_particles
            .iter()
            .flat_map(|&p| [particles.masses()[p]; 3])
            .collect();
        Ok(Self {
            free_particles,
            mass,
            stiffness: symmetric_part(&sink.k.to_csr()),
            damping: symmetric_part(&sink.c.to_csr()),
        })
    }

    /// Number of free unknowns.
    pub fn dim(&self) -> usize {
        self.mass.len()
    }

    /// `out = M^-1/2 A M^-1/2 y` for `A` the stiffness or damping matrix.
    fn mass_normalized_product(&self, a: &CsMat<f64>, y: &[f64], out: &mut [f64]) {
        for (row, vec) in a.outer_iterator().enumerate() {
            let mut acc = 0.0;
            for (col, &v) in vec.iter() {
                acc += v * y[col] / self.mass[col].sqrt();
            }
            out[row] = acc / self.mass[row].sqrt();
        }
    }
}

/// An extreme eigenpair of `M^-1/2 A M^-1/2` found by Lanczos.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpair {
    /// Eigenvalue (1/s^2 for stiffness, 1/s for damping).
    pub value: f64,
    /// Unit eigenvector in mass-normalized coordinates (`y = M^1/2 u`).
    pub vector: Vec<f64>,
    /// Ritz residual norm `|A y - value y|`.
    pub residual: f64,
    /// Lanczos steps used.
    pub steps: usize,
}

/// The largest eigenpair of the symmetric operator `apply` on `dim` unknowns: Lanczos with
/// full re-orthogonalization, restarted from the Ritz vector until the residual is below
/// `1e-10` of the eigenvalue (at most `max_restarts` restarts). Only the small tridiagonal
/// matrix is decomposed densely.
pub fn lanczos_largest(
    dim: usize,
    apply: &dyn Fn(&[f64], &mut [f64]),
    krylov: usize,
    max_restarts: usize,
) -> Eigenpair {
    let m = krylov.min(dim).max(1);
    // Deterministic start vector with weight on every unknown.
    let mut start: Vec<f64> = (0..dim)
        .map(|i| 1.0 + 0.5 * ((i as f64 + 1.0) * 0.754_877_666).sin())
        .collect();
    let mut best = Eigenpair {
        value: 0.0,
        vector: vec![0.0; dim],
        residual: f64::INFINITY,
        steps: 0,
    };
    let mut total_steps = 0;
    for _ in 0..=max_restarts {
        let norm = dot(&start, &start).sqrt();
        if norm == 0.0 {
            break;
        }
        let mut w = vec![0.0; dim];
        let basis = LanczosBasis::build(apply, &start, norm, m, &mut w);
        total_steps += basis.alpha.len();
        let k = basis.alpha.len();
        let (value, vector) = basis.top_ritz_pair(dim);
        apply(&vector, &mut w);
        let residual = w
            .iter()
            .zip(&vector)
            .map(|(a, v)| (a - value * v).powi(2))
            .sum::<f64>()
            .sqrt();
        best = Eigenpair {
            value,
            vector: vector.clone(),
            residual,
            steps: total_steps,
        };
        if residual <= 1e-10 * value.abs().max(f64::MIN_POSITIVE) || k < m || m == dim {
            break;
        }
        start = vector;
    }
    best
}

/// One Lanczos run: an orthonormal Krylov basis `q` and the tridiagonal `T = Q^T A Q`
/// (diagonal `alpha`, off-diagonal `beta`), fully re-orthogonalized.
struct LanczosBasis {
    q: Vec<Vec<f64>>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
}

impl LanczosBasis {
    /// Up to `m` steps from `start` (of norm `norm`), stopping early on an invariant
    /// subspace; `w` is the scratch vector of the products.
    fn build(
        apply: &dyn Fn(&[f64], &mut [f64]),
        start: &[f64],
        norm: f64,
        m: usize,
        w: &mut [f64],
    ) -> Self {
        let mut q: Vec<Vec<f64>> = vec![start.iter().map(|v| v / norm).collect()];
        let (mut alpha, mut beta) = (Vec::new(), Vec::new());
        for j in 0..m {
            apply(&q[j], w);
            let a = dot(&q[j], w);
            alpha.push(a);
            for (wi, qi) in w.iter_mut().zip(&q[j]) {
                *wi -= a * qi;
            }
            if j > 0 {
                let b: f64 = beta[j - 1];
                for (wi, qi) in w.iter_mut().zip(&q[j - 1]) {
                    *wi -= b * qi;
                }
            }
            for _ in 0..2 {
                for qk in &q {
                    let c = dot(qk, w);
                    for (wi, qi) in w.iter_mut().zip(qk) {
                        *wi -= c * qi;
                    }
                }
            }
            let b = dot(w, w).sqrt();
            let scale = alpha.iter().fold(0.0f64, |s, a| s.max(a.abs()));
            if j + 1 == m || b <= 1e-13 * scale.max(f64::MIN_POSITIVE) {
                beta.push(b);
                break;
            }
            beta.push(b);
            q.push(w.iter().map(|v| v / b).collect());
        }
        Self { q, alpha, beta }
    }

    /// The largest eigenvalue of `T` and its Ritz vector `Q s` (unit, in `dim` unknowns); only
    /// the small tridiagonal matrix is decomposed densely.
    fn top_ritz_pair(&self, dim: usize) -> (f64, Vec<f64>) {
        let k = self.alpha.len();
        let mut t = DMatrix::zeros(k, k);
        for i in 0..k {
            t[(i, i)] = self.alpha[i];
            if i + 1 < k {
                t[(i, i + 1)] = self.beta[i];
                t[(i + 1, i)] = self.beta[i];
            }
        }
        let eig = SymmetricEigen::new(t);
        let (top, &value) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("at least one Lanczos step");
        let s = eig.eigenvectors.column(top);
        let mut vector = vec![0.0; dim];
        for (i, qi) in self.q.iter().take(k).enumerate() {
            for (v, x) in vector.iter_mut().zip(qi) {
                *v += s[i] * x;
            }
        }
        let vn = dot(&vector, &vector).sqrt();
        vector.iter_mut().for_each(|v| *v /= vn);
        (value, vector)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// One spring's or particle's share of the extreme mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Share {
    /// Index into `Scene::springs`, or particle index.
    pub index: usize,
    /// Fraction of the mode's strain (springs) or kinetic (particles) energy.
    pub share: f64,
}

/// What limits the step of a scene: its fastest mode and the cheap bounds beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeAnalysis {
    /// Free unknowns.
    pub dim: usize,
    /// Largest `w` (rad/s) of `K u = w^2 M u`.
    pub omega_max: f64,
    /// Damping ratio of that mode, `u^T C u / (2 w u^T M u)`.
    pub zeta: f64,
    /// Largest eigenvalue (1/s) of `C u = d M u`.
    pub damping_max: f64,
    /// The Lanczos result for the stiffness.
    pub stiffness_mode: Eigenpair,
    /// Gershgorin bound on `w_max` (rad/s): `sqrt(max_i sum_s k_s (1/m_i + 1/sqrt(m_i m_j)))`.
    pub gershgorin_omega: f64,
    /// Damping ratio from the same row sums of `c` at the particle that attains the bound.
    pub gershgorin_zeta: f64,
    /// Particle attaining the Gershgorin bound.
    pub gershgorin_particle: Option<usize>,
    /// The stiffest spring's own two-particle axial mode `sqrt(k (1/m_i + 1/m_j))` (rad/s), a
    /// lower bound on `w_max`, and its index.
    pub stiffest_spring: Option<(usize, f64)>,
    /// Springs carrying the extreme mode's strain energy, largest share first.
    pub springs: Vec<Share>,
    /// Particles carrying its kinetic energy, largest share first.
    pub particles: Vec<Share>,
}

impl ModeAnalysis {
    /// The first `n` spring indices, most important first.
    pub fn limiting_springs(&self, n: usize) -> Vec<usize> {
        self.springs.iter().take(n).map(|s| s.index).collect()
    }

    /// The first `n` particle indices, most important first.
    pub fn limiting_particles(&self, n: usize) -> Vec<usize> {
        self.particles.iter().take(n).map(|s| s.index).collect()
    }
}

/// Analyse `scene` at its initial state (see [`ModeAnalysis`]).
pub fn analyse(scene: &Scene) -> Result<ModeAnalysis, StabilityError> {
    let lin = Linearization::at_initial_state(scene)?;
    let n = lin.dim();
    let krylov = 120;
    let stiff = lanczos_largest(
        n,
        &|y, out| lin.mass_normalized_product(&lin.stiffness, y, out),
        krylov,
        8,
    );
    let damp = lanczos_largest(
        n,
        &|y, out| lin.mass_normalized_product(&lin.damping, y, out),
        krylov,
        2,
    );
    let omega2 = stiff.value.max(0.0);
    let omega_max = omega2.sqrt();
    let mut cy = vec![0.0; n];
    lin.mass_normalized_product(&lin.damping, &stiff.vector, &mut cy);
    let rayleigh_c = dot(&stiff.vector, &cy);
    let zeta = if omega_max > 0.0 {
        rayleigh_c / (2.0 * omega_max)
    } else {
        0.0
    };
    let bound = GershgorinBound::of(scene);
    let (springs, particles) = mode_shares(scene, &lin, &stiff.vector);
    Ok(ModeAnalysis {
        dim: n,
        omega_max,
        zeta,
        damping_max: damp.value.max(0.0),
        stiffness_mode: stiff,
        gershgorin_omega: bound.omega,
        gershgorin_zeta: bound.zeta,
        gershgorin_particle: bound.particle,
        stiffest_spring: stiffest_spring(scene),
        springs,
        particles,
    })
}

/// The Gershgorin-style bound on `w_max` from k, c and the masses at the springs' ends.
struct GershgorinBound {
    /// The bound (rad/s).
    omega: f64,
    /// Damping ratio from the row sums of `c` at the particle attaining it.
    zeta: f64,
    /// That particle.
    particle: Option<usize>,
}

impl GershgorinBound {
    /// The bound of `scene`: row sums over every spring and damper, and the drag.
    fn of(scene: &Scene) -> Self {
        let particles = scene.system.particles();
        let masses = particles.masses();
        let np = particles.len();
        let (mut gk, mut gc) = (vec![0.0; np], vec![0.0; np]);
        let row = |g: &mut Vec<f64>, i: usize, j: usize, k: f64| {
            for (a, b) in [(i, j), (j, i)] {
                if masses[a].is_finite() {
                    let coupling = if masses[b].is_finite() {
                        1.0 / (masses[a] * masses[b]).sqrt()
                    } else {
                        0.0
                    };
                    g[a] += k * (1.0 / masses[a] + coupling);
                }
            }
        };
        for force in scene.system.force_list() {
            for (i, j, k) in force.spring_stiffnesses() {
                row(&mut gk, i, j, k);
            }
            for (i, j, c) in force.damper_coefficients() {
                row(&mut gc, i, j, c);
            }
        }
        for spec in &scene.forces {
            if let ForceSpec::Drag { c } = spec {
                for (i, g) in gc.iter_mut().enumerate() {
                    if masses[i].is_finite() {
                        *g += c / masses[i];
                    }
                }
            }
        }
        let particle = (0..np)
            .filter(|&i| masses[i].is_finite())
            .max_by(|&a, &b| gk[a].total_cmp(&gk[b]));
        let omega = particle.map_or(0.0, |i| gk[i].sqrt());
        let zeta = match particle {
            Some(i) if omega > 0.0 => gc[i] / (2.0 * omega),
            _ => 0.0,
        };
        Self {
            omega,
            zeta,
            particle,
        }
    }
}

/// The stiffest spring's own two-particle axial mode `sqrt(k (1/m_i + 1/m_j))` (rad/s), and
/// its index.
fn stiffest_spring(scene: &Scene) -> Option<(usize, f64)> {
    let masses = scene.system.particles().masses();
    let inv = |m: f64| if m.is_finite() { 1.0 / m } else { 0.0 };
    scene
        .springs
        .iter()
        .enumerate()
        .map(|(idx, s)| (idx, (s.k * (inv(masses[s.i]) + inv(masses[s.j]))).sqrt()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// Shares of the extreme mode `y` (mass-normalized) by spring (strain energy) and by particle
/// (kinetic energy), largest first: physical displacement `u = M^-1/2 y` on the free particles.
fn mode_shares(scene: &Scene, lin: &Linearization, y: &[f64]) -> (Vec<Share>, Vec<Share>) {
    let np = scene.system.particles().len();
    let mut u = vec![Vector3::zeros(); np];
    for (f, &p) in lin.free_particles.iter().enumerate() {
        u[p] = Vector3::from_fn(|k, _| y[3 * f + k] / lin.mass[3 * f + k].sqrt());
    }
    let x = &scene.initial.x;
    let pos = |i: usize| Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    let mut springs: Vec<Share> = scene
        .springs
        .iter()
        .enumerate()
        .map(|(index, s)| {
            let (_, block) = s.force_and_block(&(pos(s.i) - pos(s.j)));
            let du = u[s.i] - u[s.j];
            Share {
                index,
                share: -(du.transpose() * block * du)[(0, 0)],
            }
        })
        .collect();
    normalize_and_sort(&mut springs);
    let mut parts: Vec<Share> = lin
        .free_particles
        .iter()
        .enumerate()
        .map(|(f, &p)| Share {
            index: p,
            share: (0..3).map(|k| y[3 * f + k].powi(2)).sum(),
        })
        .collect();
    normalize_and_sort(&mut parts);
    (springs, parts)
}

fn normalize_and_sort(v: &mut [Share]) {
    let total: f64 = v.iter().map(|s| s.share.max(0.0)).sum();
    if total > 0.0 {
        v.iter_mut()
            .for_each(|s| s.share = s.share.max(0.0) / total);
    }
    v.sort_by(|a, b| b.share.total_cmp(&a.share).then(a.index.cmp(&b.index)));
}
