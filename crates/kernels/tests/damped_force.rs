//! The damped spring kernel against a plain scalar loop over the springs, to the bit.
use timestep_kernels::{
    add_damping_forces, add_damping_forces_plain, gather_recomputing, potential_energy,
    potential_energy_plain, scatter, DampedSpringKernel, SpringArrays, SpringIncidence,
    PARALLEL_MIN_SPRINGS,
};

/// A deterministic pseudo-random sequence in [0, 1) (xorshift), so the test needs no crate.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn index(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

/// `springs` random springs over `n` particles with random states, among them linear springs
/// (L = 0), undamped ones, and one with coincident ends.
fn problem(n: usize, springs: usize, seed: u64) -> (SpringArrays, Vec<f64>, Vec<f64>) {
    let mut r = Noise(seed);
    let mut a = SpringArrays::default();
    for s in 0..springs {
        let i = r.index(n);
        let j = (i + 1 + r.index(n - 1)) % n;
        let rest = if s % 7 == 0 { 0.0 } else { 0.1 + r.next() };
        let c = if s % 5 == 0 { 0.0 } else { r.next() };
        a.push(i, j, 1.0 + 5000.0 * r.next(), rest, c);
    }
    let mut x: Vec<f64> = (0..3 * n).map(|_| r.next() - 0.5).collect();
    let v: Vec<f64> = (0..3 * n).map(|_| r.next() - 0.5).collect();
    // Coincident ends on spring 1 (zero stiffness force, no damping).
    let (i, j) = (a.i[1] as usize, a.j[1] as usize);
    for c in 0..3 {
        x[3 * j + c] = x[3 * i + c];
    }
    (a, x, v)
}

/// The damped spring force spring after spring, written from its formulas: the reference.
fn plain_loop(a: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) -> (f64, f64) {
    let (mut u, mut power) = (0.0, 0.0);
    for s in 0..a.len() {
        let (i, j) = (a.i[s] as usize, a.j[s] as usize);
        let (k, rest, c) = (a.k[s], a.rest_length[s], a.c[s]);
        let d: Vec<f64> = (0..3).map(|m| x[3 * i + m] - x[3 * j + m]).collect();
        let vr: Vec<f64> = (0..3).map(|m| v[3 * i + m] - v[3 * j + m]).collect();
        let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let l = l2.sqrt();
        let inv = if l == 0.0 { 0.0 } else { 1.0 / l };
        let stiff = if rest == 0.0 {
            u += 0.5 * k * l2;
            -k
        } else {
            u += 0.5 * k * ((l - rest) * (l - rest));
            if l <= 1e-12 * rest {
                0.0
            } else {
                -k * (l - rest) * inv
            }
        };
        let speed = (vr[0] * d[0] + vr[1] * d[1] + vr[2] * d[2]) * inv;
        let scale = stiff - c * speed * inv;
        power -= c * speed * speed;
        for m in 0..3 {
            f[3 * i + m] += d[m] * scale;
            f[3 * j + m] -= d[m] * scale;
        }
    }
    (u, power)
}

/// The damping forces alone, spring after spring, written from their formula (the model's
/// `SpringDamping`): the reference.
fn damping_loop(a: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) {
    for s in 0..a.len() {
        let (i, j, c) = (a.i[s] as usize, a.j[s] as usize, a.c[s]);
        let d: Vec<f64> = (0..3).map(|m| x[3 * i + m] - x[3 * j + m]).collect();
        let vr: Vec<f64> = (0..3).map(|m| v[3 * i + m] - v[3 * j + m]).collect();
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if c == 0.0 || l == 0.0 {
            continue;
        }
        let scale = -c * ((vr[0] * d[0] + vr[1] * d[1] + vr[2] * d[2]) / l) / l;
        for m in 0..3 {
            f[3 * i + m] += d[m] * scale;
            f[3 * j + m] -= d[m] * scale;
        }
    }
}

fn bits(a: &[f64]) -> Vec<u64> {
    a.iter().map(|x| x.to_bits()).collect()
}

/// Forces on top of nonzero start values (another force's), as a system sums them.
fn start(n: usize) -> Vec<f64> {
    (0..3 * n).map(|p| (p as f64).sin()).collect()
}

#[test]
fn kernel_equals_the_plain_loop_to_the_bit() {
    let n = 300;
    let (a, x, v) = problem(n, 1501, 7);
    let mut expected = start(n);
    let (u, power) = plain_loop(&a, &x, &v, &mut expected);
    let kernel = DampedSpringKernel::new(a.clone(), n);

    let mut f = start(n);
    let (ku, kp) = kernel.add_forces_energy_and_power(&x, &v, &mut f);
    assert_eq!(bits(&f), bits(&expected));
    assert_eq!((ku.to_bits(), kp.to_bits()), (u.to_bits(), power.to_bits()));

    let mut f = start(n);
    kernel.add_forces(&x, &v, &mut f);
    assert_eq!(bits(&f), bits(&expected));

    let mut f = start(n);
    let (su, sp) = scatter(&a, &x, &v, &mut f);
    assert_eq!(bits(&f), bits(&expected));
    assert_eq!((su.to_bits(), sp.to_bits()), (u.to_bits(), power.to_bits()));

    let mut f = start(n);
    gather_recomputing(&a, &SpringIncidence::new(&a, n), &x, &v, &mut f);
    assert_eq!(bits(&f), bits(&expected));

    // The damping forces alone (the energy ledger's) against their formula.
    let mut expected = start(n);
    damping_loop(&a, &x, &v, &mut expected);
    for damping in [add_damping_forces, add_damping_forces_plain] {
        let mut f = start(n);
        damping(&a, &x, &v, &mut f);
        assert_eq!(bits(&f), bits(&expected));
    }
    let mut f = start(n);
    kernel.add_damping_forces(&x, &v, &mut f);
    assert_eq!(bits(&f), bits(&expected));

    // The energy pass alone (the energy test's) gives the ledger's energy.
    assert_eq!(kernel.potential_energy(&x).to_bits(), u.to_bits());
    assert_eq!(potential_energy(&a, &x).to_bits(), u.to_bits());
    assert_eq!(potential_energy_plain(&a, &x).to_bits(), u.to_bits());
}

/// Above the parallel threshold, in pools of 1 and 2 threads (at 2 the particle split of
/// `SpringPartition`): the plain loop's bits in both, for the forces alone and with the
/// ledger.
#[test]
fn kernel_has_the_same_bits_at_one_and_two_threads() {
    let n = 2000;
    let (a, x, v) = problem(n, 3 * PARALLEL_MIN_SPRINGS / 2, 11);
    let mut expected = start(n);
    let (u, power) = plain_loop(&a, &x, &v, &mut expected);
    let kernel = DampedSpringKernel::new(a, n);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut f = start(n);
        pool.install(|| kernel.add_forces(&x, &v, &mut f));
        assert_eq!(bits(&f), bits(&expected), "{threads} threads, forces");
        let mut f = start(n);
        let (ku, kp) = pool.install(|| kernel.add_forces_energy_and_power(&x, &v, &mut f));
        assert_eq!(bits(&f), bits(&expected), "{threads} threads, ledger");
        assert_eq!((ku.to_bits(), kp.to_bits()), (u.to_bits(), power.to_bits()));
    }
}

/// A spring with an end beyond the particles is refused when the kernel is built, by name.
#[test]
#[should_panic(expected = "every spring's ends below 3")]
fn a_spring_past_the_particles_is_refused() {
    let mut a = SpringArrays::default();
    a.push(0, 3, 1.0, 1.0, 0.0);
    DampedSpringKernel::new(a, 3);
}

/// The two-thread split on its own, over a chain in scene order and over random springs:
/// each particle gets its springs in scene order, so the plain loop's bits, and the halves
/// share only the springs across the split.
#[cfg(feature = "parallel")]
#[test]
fn the_particle_split_gives_the_plain_loop_bits() {
    use timestep_kernels::SpringPartition;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for (n, springs, seed) in [(50, 400, 3), (2000, 9000, 5), (7, 30, 9)] {
        let (a, x, v) = problem(n, springs, seed);
        let mut expected = start(n);
        let (u, power) = plain_loop(&a, &x, &v, &mut expected);
        let part = SpringPartition::new(&a, n);
        let mut f = start(n);
        pool.install(|| part.add_forces(&x, &v, &mut f));
        assert_eq!(bits(&f), bits(&expected), "{n} particles");
        // With the ledger: the same forces, and every spring's terms at its index (NaN
        // where a spring went unrecorded), summed in scene order to the plain loop's sums.
        let (mut e, mut p) = (vec![f64::NAN; a.len()], vec![f64::NAN; a.len()]);
        let mut f = start(n);
        pool.install(|| part.add_forces_energy_and_power(&x, &v, &mut f, (&mut e, &mut p)));
        assert_eq!(bits(&f), bits(&expected), "{n} particles, ledger");
        let (mut su, mut sp) = (0.0, 0.0);
        for (e, p) in e.iter().zip(&p) {
            su += e;
            sp += p;
        }
        assert_eq!((su.to_bits(), sp.to_bits()), (u.to_bits(), power.to_bits()));
        let split = part.split();
        let across = (0..a.len())
            .filter(|&s| ((a.i[s] as usize) < split) != ((a.j[s] as usize) < split))
            .count();
        let [low, high] = part.springs_per_half();
        assert_eq!(low + high, a.len() + across);
    }
}
