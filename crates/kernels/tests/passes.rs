//! The XPBD and tether passes equal plain scalar loops over the same order to the bit, the
//! coloured pass at one and two threads; the tethers' set-up picks the pins the issue says.
use timestep_kernels::{Colouring, SpringArrays, Tethers, XpbdConstraints};

/// A small deterministic generator (xorshift), for positions off the grid.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// An `n x n` cloth: structural, shear and bend springs (some of `k = 0`), the top corners
/// pinned, positions jittered off the rest pose, and a step's start `x_prev`.
struct Cloth {
    springs: SpringArrays,
    w: Vec<f64>,
    x: Vec<f64>,
    x_prev: Vec<f64>,
}

fn cloth(n: usize) -> Cloth {
    let mut springs = SpringArrays::default();
    let at = |r: usize, c: usize| r * n + c;
    let spacing = 1.0 / (n - 1) as f64;
    for r in 0..n {
        for c in 0..n {
            for (dr, dc, k) in [(0, 1, 5000.0), (1, 0, 5000.0), (1, 1, 500.0), (0, 2, 0.0)] {
                if r + dr < n && c + dc < n {
                    let rest = spacing * ((dr * dr + dc * dc) as f64).sqrt();
                    springs.push(at(r, c), at(r + dr, c + dc), k, rest, 0.5);
                }
            }
        }
    }
    let mut w = vec![1.0 / (n * n) as f64; n * n];
    w[0] = 0.0;
    w[n - 1] = 0.0;
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let mut x_prev = Vec::with_capacity(3 * n * n);
    for r in 0..n {
        for c in 0..n {
            x_prev.extend([c as f64 * spacing, 0.0, -(r as f64) * spacing]);
        }
    }
    let x = x_prev
        .iter()
        .map(|&p| p + 0.05 * spacing * noise.next())
        .collect();
    Cloth {
        springs,
        w,
        x,
        x_prev,
    }
}

/// XPBD's pass as docs/methods.md writes it, one constraint after another in `order`
/// (indices into `springs`), on the springs kept (k > 0, w_i + w_j > 0).
fn scalar_pass(c: &Cloth, order: &[usize], x: &mut [f64], lambda: &mut [f64], h: f64) {
    let s = &c.springs;
    for (slot, &t) in order.iter().enumerate() {
        let (i, j) = (s.i[t] as usize, s.j[t] as usize);
        let (a, b) = (3 * i, 3 * j);
        let d = [x[a] - x[b], x[a + 1] - x[b + 1], x[a + 2] - x[b + 2]];
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if l <= 1e-12 * s.rest_length[t] || l == 0.0 {
            continue;
        }
        let inv_l = 1.0 / l;
        let n = [d[0] * inv_l, d[1] * inv_l, d[2] * inv_l];
        let mut motion = 0.0;
        for k in 0..3 {
            motion += n[k] * ((x[a + k] - c.x_prev[a + k]) - (x[b + k] - c.x_prev[b + k]));
        }
        let alpha = (1.0 / s.k[t]) * (1.0 / (h * h));
        let gamma = (s.c[t] / s.k[t]) * (1.0 / h);
        let dlambda = -(l - s.rest_length[t] + alpha * lambda[slot] + gamma * motion)
            / ((1.0 + gamma) * (c.w[i] + c.w[j]) + alpha);
        lambda[slot] += dlambda;
        for k in 0..3 {
            x[a + k] += c.w[i] * dlambda * n[k];
            x[b + k] -= c.w[j] * dlambda * n[k];
        }
    }
}

/// Indices of the springs XPBD keeps, in scene order.
fn kept(c: &Cloth) -> Vec<usize> {
    let s = &c.springs;
    (0..s.len())
        .filter(|&t| s.k[t] > 0.0 && c.w[s.i[t] as usize] + c.w[s.j[t] as usize] > 0.0)
        .collect()
}

const H: f64 = 1.0 / 600.0;

#[test]
fn the_pass_in_scene_order_is_the_scalar_loop_to_the_bit() {
    let c = cloth(9);
    let constraints = XpbdConstraints::new(&c.springs, &c.w);
    let order = kept(&c);
    assert_eq!(constraints.len(), order.len());
    let (mut x, mut lambda) = (c.x.clone(), vec![0.0; order.len()]);
    let (mut y, mut mu) = (c.x.clone(), vec![0.0; order.len()]);
    for _ in 0..3 {
        constraints.pass_in_order(&mut x, &c.x_prev, &mut lambda, H);
        scalar_pass(&c, &order, &mut y, &mut mu, H);
    }
    assert_eq!(x, y);
    assert_eq!(lambda, mu);
    assert_ne!(x, c.x, "the pass moved nothing");
}

/// The coloured pass of `c`'s constraints, three passes, from `c.x`.
fn coloured_passes(c: &Cloth) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    coloured_passes_in(c, false)
}

/// [`coloured_passes`], each colour in scene order or (`by_particle`) by particle.
fn coloured_passes_in(c: &Cloth, by_particle: bool) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    let scene = XpbdConstraints::new(&c.springs, &c.w);
    let (i, j) = (scene.first_particles(), scene.second_particles());
    let colouring = Colouring::greedy(i, j);
    let colouring = if by_particle {
        colouring.by_particle(i, j)
    } else {
        colouring
    };
    let coloured = scene.permuted(&colouring.order);
    let (mut x, mut lambda) = (c.x.clone(), vec![0.0; coloured.len()]);
    for _ in 0..3 {
        coloured.pass_coloured(&colouring.starts, &mut x, &c.x_prev, &mut lambda, H);
    }
    let order = kept(c);
    let visited = colouring.order.iter().map(|&s| order[s as usize]).collect();
    (x, lambda, visited)
}

#[test]
fn the_coloured_pass_is_the_scalar_loop_over_the_coloured_order_to_the_bit() {
    // 40 x 40: colours of a few hundred constraints, many full lanes and a tail each.
    let c = cloth(40);
    let (x, lambda, visited) = coloured_passes(&c);
    let (mut y, mut mu) = (c.x.clone(), vec![0.0; visited.len()]);
    for _ in 0..3 {
        scalar_pass(&c, &visited, &mut y, &mut mu, H);
    }
    assert_eq!(x, y);
    assert_eq!(lambda, mu);
}

#[test]
fn each_colour_by_particle_gives_the_bits_of_scene_order() {
    // A colour's constraints share no particle: the order inside a colour cannot matter.
    // The springs last to first, so that a colour's scene order is not by particle.
    let mut c = cloth(40);
    let s = &mut c.springs;
    s.i.reverse();
    s.j.reverse();
    s.k.reverse();
    s.rest_length.reverse();
    s.c.reverse();
    let (scene_order, by_particle) = (coloured_passes_in(&c, false), coloured_passes_in(&c, true));
    assert_ne!(
        scene_order.2, by_particle.2,
        "the two visit the constraints alike"
    );
    assert_eq!(scene_order.0, by_particle.0);
}

#[cfg(feature = "parallel")]
#[test]
fn the_coloured_pass_gives_the_same_bits_on_one_and_two_threads() {
    // 64 x 64: colours above the split threshold.
    let c = cloth(64);
    let in_pool = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| coloured_passes_in(&c, true))
    };
    let (one, two) = (in_pool(1), in_pool(2));
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
    // And both are the scalar loop.
    let (mut y, mut mu) = (c.x.clone(), vec![0.0; one.2.len()]);
    for _ in 0..3 {
        scalar_pass(&c, &one.2, &mut y, &mut mu, H);
    }
    assert_eq!(two.0, y);
}

/// The tether pass as the issue writes it: each free particle in index order, each of its
/// tethers in order.
fn scalar_tethers(tethers: &Tethers, w: &[f64], x: &mut [f64]) {
    for i in (0..w.len()).filter(|&i| w[i] != 0.0) {
        for (p, rest) in tethers.of_particle(i) {
            let d = [
                x[3 * i] - x[3 * p],
                x[3 * i + 1] - x[3 * p + 1],
                x[3 * i + 2] - x[3 * p + 2],
            ];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if l > rest {
                for k in 0..3 {
                    x[3 * i + k] = x[3 * p + k] + (rest / l) * d[k];
                }
            }
        }
    }
}

/// A cloth with `pins` pinned particles along the top row, stretched down by 30%.
fn stretched(n: usize, pins: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let c = cloth(n);
    let mut w = vec![1.0; n * n];
    for p in 0..pins {
        w[p * (n - 1) / (pins - 1).max(1)] = 0.0;
    }
    let x: Vec<f64> =
        c.x.chunks_exact(3)
            .flat_map(|p| [p[0], p[1], 1.3 * p[2]])
            .collect();
    (c.x_prev, w, x)
}

#[test]
fn the_tether_pass_is_the_scalar_loop_to_the_bit() {
    for pins in [1, 2, 5] {
        let (x0, w, x) = stretched(20, pins);
        let tethers = Tethers::new(&x0, &w, 1.05);
        assert_eq!(tethers.len(), (w.len() - pins) * pins.min(4));
        let mut kernel = x.clone();
        tethers.project(&mut kernel);
        let mut scalar = x.clone();
        scalar_tethers(&tethers, &w, &mut scalar);
        assert_eq!(kernel, scalar, "{pins} pins");
        assert_ne!(kernel, x, "{pins} pins: no tether was taut");
    }
}

#[cfg(feature = "parallel")]
#[test]
fn the_tether_pass_gives_the_same_bits_on_one_and_two_threads() {
    let (x0, w, x) = stretched(100, 2);
    let tethers = Tethers::new(&x0, &w, 1.0);
    let in_pool = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut y = x.clone();
        pool.install(|| tethers.project(&mut y));
        y
    };
    let mut scalar = x.clone();
    scalar_tethers(&tethers, &w, &mut scalar);
    assert_eq!(in_pool(1), scalar);
    assert_eq!(in_pool(2), scalar);
}

fn distance(x: &[f64], i: usize, p: usize) -> f64 {
    (0..3)
        .map(|k| (x[3 * i + k] - x[3 * p + k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_tether_projection_only_ever_shortens() {
    // One pin: one tether per particle, so each particle sees one projection.
    let (x0, w, x) = stretched(20, 1);
    let tethers = Tethers::new(&x0, &w, 1.0);
    let mut y = x.clone();
    tethers.project(&mut y);
    let mut moved = 0;
    for i in (0..w.len()).filter(|&i| w[i] != 0.0) {
        let [(p, rest)] = tethers.of_particle(i)[..] else {
            panic!("particle {i}: one tether");
        };
        let (before, after) = (distance(&x, i, p), distance(&y, i, p));
        if before <= rest {
            assert_eq!(&y[3 * i..3 * i + 3], &x[3 * i..3 * i + 3], "particle {i}");
        } else {
            moved += 1;
            assert!(after < before, "particle {i}: {after} >= {before}");
            assert!(
                (after - rest).abs() <= 1e-12 * rest,
                "particle {i}: {after} != {rest}"
            );
        }
    }
    assert!(moved > 0, "no tether was taut");
    // Three pins: after the pass, each particle is within D of the pin of its last tether.
    let (x0, w, x) = stretched(20, 3);
    let tethers = Tethers::new(&x0, &w, 1.0);
    let mut y = x.clone();
    tethers.project(&mut y);
    for i in (0..w.len()).filter(|&i| w[i] != 0.0) {
        let (p, rest) = *tethers.of_particle(i).last().unwrap();
        let l = distance(&y, i, p);
        assert!(l <= rest * (1.0 + 1e-12), "particle {i}: {l} > {rest}");
    }
}

#[test]
fn each_free_particle_is_tied_to_its_four_nearest_pins_ties_by_lower_index() {
    // Pins 0, 1, 2, 3, 4 on a line at x = 0, 1, 2, 3, 4; pin 6 at x = -1 (as far from the free
    // particle 5 at x = 1 as pin 3 is): the nearest four of particle 5 are pins 1 (0 m), 0 and
    // 2 (1 m each), then 3 and 6 tie at 2 m and the lower index, 3, wins.
    let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 1.0, -1.0];
    let x0: Vec<f64> = xs.iter().flat_map(|&x| [x, 0.0, 0.0]).collect();
    let w = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let tethers = Tethers::new(&x0, &w, 1.5);
    assert_eq!(
        tethers.of_particle(5),
        vec![(1, 0.0), (0, 1.5), (2, 1.5), (3, 3.0)]
    );
    assert!(tethers.of_particle(0).is_empty());
    // Fewer than four pins: every pin.
    let w = [0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0];
    let tethers = Tethers::new(&x0, &w, 1.0);
    assert_eq!(tethers.of_particle(5), vec![(0, 1.0), (6, 2.0)]);
    assert_eq!(tethers.len(), 5 * 2);
}
