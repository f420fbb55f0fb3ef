//! One XPBD Gauss-Seidel pass over compliant distance constraints (Macklin, Müller, Chentanez
//! 2016), in the constraints' own order or colour by colour. Formulas: `docs/methods.md`,
//! "XPBD", step 3.
use crate::shared::SharedPositions;
use crate::SpringArrays;
use std::ops::Range;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// Below this fraction of the rest length (or at exactly zero length for a constraint of rest
/// length 0) a constraint's ends count as coincident and the constraint is skipped.
pub const COINCIDENT: f64 = 1e-12;

/// Constraints a colour needs before the coloured pass splits it across two threads of the
/// current rayon pool (feature `parallel`): cloth-32's colours of about 490 gain
/// (docs/benchmarks.md, "Kernels: the second pass").
pub const XPBD_SPLIT_MIN_CONSTRAINTS: usize = 256;

/// Solved together: gathered, solved lanes at a time, then scattered. Eight (two AVX2
/// registers a value) measured faster than four on cloth-64 (docs/benchmarks.md, "Kernels").
const LANES: usize = 8;

/// XPBD's distance constraints in structure-of-arrays order: constraint `s` keeps particles
/// `i[s]` and `j[s]` at `rest_length[s]` with compliance `inv_k[s] / h^2` and damping
/// `c_over_k[s] / h`; `w_i`, `w_j` are the particles' inverse masses (1/kg).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct XpbdConstraints {
    i: Vec<u32>,
    j: Vec<u32>,
    rest_length: Vec<f64>,
    inv_k: Vec<f64>,
    c_over_k: Vec<f64>,
    w_i: Vec<f64>,
    w_j: Vec<f64>,
    w_sum: Vec<f64>,
    /// One more than the largest particle index (0 without constraints).
    particles: usize,
}

impl XpbdConstraints {
    /// The constraints of `springs`, in their order, leaving out every spring with `k <= 0`
    /// or `w_i + w_j <= 0` (`inverse_masses` per particle, 0 when pinned).
    ///
    /// # Panics
    /// If a spring names a particle that `inverse_masses` does not have.
    pub fn new(springs: &SpringArrays, inverse_masses: &[f64]) -> Self {
        let mut c = Self::default();
        for s in 0..springs.len() {
            let (i, j, k) = (springs.i[s], springs.j[s], springs.k[s]);
            let (wi, wj) = (inverse_masses[i as usize], inverse_masses[j as usize]);
            if k > 0.0 && wi + wj > 0.0 {
                c.i.push(i);
                c.j.push(j);
                c.rest_length.push(springs.rest_length[s]);
                c.inv_k.push(1.0 / k);
                c.c_over_k.push(springs.c[s] / k);
                c.w_i.push(wi);
                c.w_j.push(wj);
                c.w_sum.push(wi + wj);
                c.particles = c.particles.max(i.max(j) as usize + 1);
            }
        }
        c
    }

    /// The same constraints visited in `order` (indices into these constraints).
    ///
    /// # Panics
    /// If an index of `order` is out of range.
    pub fn permuted(&self, order: &[u32]) -> Self {
        let pick = |v: &[f64]| order.iter().map(|&s| v[s as usize]).collect();
        Self {
            i: order.iter().map(|&s| self.i[s as usize]).collect(),
            j: order.iter().map(|&s| self.j[s as usize]).collect(),
            rest_length: pick(&self.rest_length),
            inv_k: pick(&self.inv_k),
            c_over_k: pick(&self.c_over_k),
            w_i: pick(&self.w_i),
            w_j: pick(&self.w_j),
            w_sum: pick(&self.w_sum),
            particles: self.particles,
        }
    }

    /// Number of constraints.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// True when there are no constraints.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// First particles of the constraints, in their order.
    pub fn first_particles(&self) -> &[u32] {
        &self.i
    }

    /// Second particles of the constraints, in their order.
    pub fn second_particles(&self) -> &[u32] {
        &self.j
    }

    /// One Gauss-Seidel pass in the constraints' order over positions `x` (flat `3n`), with
    /// `x_prev` the positions at the start of the step, `lambda` one multiplier per constraint
    /// and `h` the step (s).
    ///
    /// # Panics
    /// If `x`, `x_prev` or `lambda` is shorter than the constraints need.
    pub fn pass_in_order(&self, x: &mut [f64], x_prev: &[f64], lambda: &mut [f64], h: f64) {
        self.check_lengths(x, x_prev, lambda);
        let step = StepCoefficients::new(h);
        let x = SharedPositions::new(x);
        for (s, lambda) in lambda.iter_mut().enumerate().take(self.len()) {
            self.project_one(s, x, x_prev, lambda, step);
        }
    }

    /// One Gauss-Seidel pass colour by colour: the constraints `starts[c]..starts[c + 1]`
    /// form colour `c` and share no particle (a [`Colouring`](crate::Colouring) of these
    /// constraints, permuted by its order, gives both). The result is the bits of
    /// [`XpbdConstraints::pass_in_order`]; a colour of [`XPBD_SPLIT_MIN_CONSTRAINTS`] or more
    /// is split across two threads of the current rayon pool (feature `parallel`).
    ///
    /// # Panics
    /// If `starts` does not run from 0 to the number of constraints without decreasing, or a
    /// slice is too short. A colour whose constraints share a particle gives wrong results.
    pub fn pass_coloured(
        &self,
        starts: &[usize],
        x: &mut [f64],
        x_prev: &[f64],
        lambda: &mut [f64],
        h: f64,
    ) {
        self.check_lengths(x, x_prev, lambda);
        assert!(
            starts.first().map_or(true, |&s| s == 0)
                && starts.windows(2).all(|w| w[0] <= w[1])
                && starts.last().copied().unwrap_or(0) == self.len(),
            "colour starts run from 0 to the number of constraints"
        );
        let step = StepCoefficients::new(h);
        let x = SharedPositions::new(x);
        #[cfg(feature = "parallel")]
        if starts.windows(2).any(|w| Self::split(w[0]..w[1]).is_some())
            && crate::shared::two_threads_available()
        {
            return self.pass_coloured_on_two(starts, x, x_prev, lambda, step);
        }
        for w in starts.windows(2) {
            let range = w[0]..w[1];
            self.project_independent(range.clone(), x, x_prev, &mut lambda[range], step);
        }
    }

    /// The halves of a colour large enough to split (at a multiple of `LANES`).
    #[cfg(feature = "parallel")]
    fn split(range: Range<usize>) -> Option<[Range<usize>; 2]> {
        (range.len() >= XPBD_SPLIT_MIN_CONSTRAINTS).then(|| {
            let mid = range.start + (range.len() / 2).next_multiple_of(LANES);
            [range.start..mid, mid..range.end]
        })
    }

    /// [`XpbdConstraints::pass_coloured`] on two threads: colour after colour, a large one
    /// in two halves ([`crate::shared::run_groups_in_order`]).
    #[cfg(feature = "parallel")]
    fn pass_coloured_on_two(
        &self,
        starts: &[usize],
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut [f64],
        step: StepCoefficients,
    ) {
        let lambda = SharedPositions::new(lambda);
        let range = |c: usize, part: usize| {
            let colour = starts[c]..starts[c + 1];
            Self::split(colour.clone()).map_or(colour, |halves| halves[part].clone())
        };
        crate::shared::run_groups_in_order(
            starts.len() - 1,
            |c| Self::split(starts[c]..starts[c + 1]).map_or(1, |_| 2),
            |c, part| {
                let r = range(c, part);
                // SAFETY: `check_lengths` bounds `r` in `lambda`; parts running at once are
                // the halves of one colour (disjoint multipliers, no shared particle).
                let lambda = unsafe { lambda.slice_mut(r.clone()) };
                self.project_independent(r, x, x_prev, lambda, step);
            },
        );
    }

    fn check_lengths(&self, x: &[f64], x_prev: &[f64], lambda: &[f64]) {
        assert!(
            x.len() >= 3 * self.particles
                && x_prev.len() >= 3 * self.particles
                && lambda.len() >= self.len(),
            "positions of {} particles and {} multipliers",
            self.particles,
            self.len()
        );
    }

    /// Constraints `range`, which share no particle, `LANES` at a time (the remainder one at
    /// a time, by the same operations): gather every constraint's ends, solve them all, then
    /// scatter (the bits of one at a time, since no constraint reads what another writes).
    fn project_independent(
        &self,
        range: Range<usize>,
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut [f64],
        step: StepCoefficients,
    ) {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::has_avx2() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.project_lanes_avx2(range, x, x_prev, lambda, step) };
        }
        self.project_lanes(range, x, x_prev, lambda, step);
    }

    /// [`XpbdConstraints::project_lanes`]'s AVX2 form, in intrinsics (`avx2.rs`; the same
    /// bits: `crate::simd`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn project_lanes_avx2(
        &self,
        range: Range<usize>,
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut [f64],
        step: StepCoefficients,
    ) {
        // SAFETY: the caller's (AVX2, bounds, no other thread on these particles).
        unsafe { self.project_quads(range, x, x_prev, lambda, step) };
    }

    #[inline(always)]
    fn project_lanes(
        &self,
        range: Range<usize>,
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut [f64],
        step: StepCoefficients,
    ) {
        let mut start = range.start;
        let mut chunks = lambda.chunks_exact_mut(LANES);
        for lambda in chunks.by_ref() {
            let lambda: &mut [f64; LANES] = lambda.try_into().expect("LANES multipliers");
            self.project_chunk(start, x, x_prev, lambda, step);
            start += LANES;
        }
        for (t, lambda) in chunks.into_remainder().iter_mut().enumerate() {
            self.project_one(start + t, x, x_prev, lambda, step);
        }
    }

    /// Constraints `start..start + LANES` (sharing no particle): their ends gathered into
    /// lanes in structure-of-arrays order, solved in one loop over the lanes (packed square
    /// roots and divisions), then scattered.
    #[inline(always)]
    fn project_chunk(
        &self,
        start: usize,
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut [f64; LANES],
        step: StepCoefficients,
    ) {
        let end = start + LANES;
        let (ci, cj) = (&self.i[start..end], &self.j[start..end]);
        let mut d = [[0.0; LANES]; 3];
        let mut r = [[0.0; LANES]; 3];
        for t in 0..LANES {
            let (a, b) = (3 * ci[t] as usize, 3 * cj[t] as usize);
            for k in 0..3 {
                // SAFETY: `check_lengths` bounds every index; a colour's constraints share
                // no particle, so no other thread touches a or b.
                let (xa, xb) = unsafe { (x.get(a + k), x.get(b + k)) };
                // SAFETY: `check_lengths` bounds `x_prev` as `x`.
                let (pa, pb) =
                    unsafe { (*x_prev.get_unchecked(a + k), *x_prev.get_unchecked(b + k)) };
                d[k][t] = xa - xb;
                r[k][t] = (xa - pa) - (xb - pb);
            }
        }
        let (rest, inv_k) = (&self.rest_length[start..end], &self.inv_k[start..end]);
        let (c_over_k, w_sum) = (&self.c_over_k[start..end], &self.w_sum[start..end]);
        let mut l = [0.0; LANES];
        let mut n = [[0.0; LANES]; 3];
        let mut dlambda = [0.0; LANES];
        for t in 0..LANES {
            // The operations of `solve_one`, in its order.
            l[t] = (d[0][t] * d[0][t] + d[1][t] * d[1][t] + d[2][t] * d[2][t]).sqrt();
            let inv_l = 1.0 / l[t];
            for (nk, dk) in n.iter_mut().zip(&d) {
                nk[t] = dk[t] * inv_l;
            }
            let mut motion = 0.0;
            for (nk, rk) in n.iter().zip(&r) {
                motion += nk[t] * rk[t];
            }
            let alpha = inv_k[t] * step.inv_h2;
            let gamma = c_over_k[t] * step.inv_h;
            dlambda[t] = -(l[t] - rest[t] + alpha * lambda[t] + gamma * motion)
                / ((1.0 + gamma) * w_sum[t] + alpha);
        }
        let (w_i, w_j) = (&self.w_i[start..end], &self.w_j[start..end]);
        for t in 0..LANES {
            if skipped(l[t], rest[t]) {
                continue;
            }
            lambda[t] += dlambda[t];
            let (a, b) = (3 * ci[t] as usize, 3 * cj[t] as usize);
            let (si, sj) = (w_i[t] * dlambda[t], w_j[t] * dlambda[t]);
            for (k, nk) in n.iter().enumerate() {
                // SAFETY: as above.
                unsafe {
                    x.set(a + k, x.get(a + k) + si * nk[t]);
                    x.set(b + k, x.get(b + k) - sj * nk[t]);
                }
            }
        }
    }

    /// Constraint `s` alone: its ends, `solve_one`, then the update of `lambda` and both ends
    /// (the scene-order pass, and the remainder of a coloured chunk).
    #[inline(always)]
    fn project_one(
        &self,
        s: usize,
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut f64,
        step: StepCoefficients,
    ) {
        let (a, b) = (3 * self.i[s] as usize, 3 * self.j[s] as usize);
        // SAFETY: `check_lengths` bounds every index; in a coloured chunk no other thread
        // touches a or b (a colour shares no particle).
        let xa: [f64; 3] = std::array::from_fn(|k| unsafe { x.get(a + k) });
        let xb: [f64; 3] = std::array::from_fn(|k| unsafe { x.get(b + k) });
        let d = [xa[0] - xb[0], xa[1] - xb[1], xa[2] - xb[2]];
        let r: [f64; 3] =
            std::array::from_fn(|k| (xa[k] - x_prev[a + k]) - (xb[k] - x_prev[b + k]));
        let (l, n, dlambda) = self.solve_one(s, d, r, *lambda, step);
        if skipped(l, self.rest_length[s]) {
            return;
        }
        *lambda += dlambda;
        let (si, sj) = (self.w_i[s] * dlambda, self.w_j[s] * dlambda);
        for k in 0..3 {
            // SAFETY: as above.
            unsafe {
                x.set(a + k, xa[k] + si * n[k]);
                x.set(b + k, xb[k] - sj * n[k]);
            }
        }
    }

    /// Constraint `s` with ends `d = x_i - x_j`, relative motion `r` this step and multiplier
    /// `lambda`: its length, direction and `dlambda`.
    #[inline(always)]
    fn solve_one(
        &self,
        s: usize,
        d: [f64; 3],
        r: [f64; 3],
        lambda: f64,
        step: StepCoefficients,
    ) -> (f64, [f64; 3], f64) {
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let inv_l = 1.0 / l;
        let n = [d[0] * inv_l, d[1] * inv_l, d[2] * inv_l];
        // n . ((x_i - x_prev_i) - (x_j - x_prev_j)): the pair's relative motion this step.
        let mut motion = 0.0;
        for k in 0..3 {
            motion += n[k] * r[k];
        }
        let alpha = self.inv_k[s] * step.inv_h2;
        let gamma = self.c_over_k[s] * step.inv_h;
        let dlambda = -(l - self.rest_length[s] + alpha * lambda + gamma * motion)
            / ((1.0 + gamma) * self.w_sum[s] + alpha);
        (l, n, dlambda)
    }
}

/// True when a constraint of length `l` and rest length `rest` has coincident ends.
#[inline(always)]
fn skipped(l: f64, rest: f64) -> bool {
    l <= COINCIDENT * rest || l == 0.0
}

/// `1/h` and `1/h^2` of a step.
#[derive(Debug, Clone, Copy)]
struct StepCoefficients {
    inv_h: f64,
    inv_h2: f64,
}

impl StepCoefficients {
    fn new(h: f64) -> Self {
        Self {
            inv_h: 1.0 / h,
            inv_h2: 1.0 / (h * h),
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// 21 springs that share no particle, stretched, one with coincident ends: the lane pass
    /// compiled for the baseline and the AVX2 intrinsics give the same bits (full chunks of
    /// each and a remainder).
    #[test]
    fn the_avx2_copy_gives_the_baseline_bits() {
        if !crate::simd::has_avx2() {
            return;
        }
        let mut springs = SpringArrays::default();
        for s in (0..42).step_by(2) {
            springs.push(s, s + 1, 1000.0 + s as f64, 0.1, 0.3);
        }
        let w: Vec<f64> = (0..43)
            .map(|p| if p == 0 { 0.0 } else { 1.0 + 0.1 * p as f64 })
            .collect();
        let c = XpbdConstraints::new(&springs, &w);
        let x_prev: Vec<f64> = (0..3 * 43).map(|k| (k as f64 * 0.7).cos()).collect();
        let mut x: Vec<f64> = x_prev
            .iter()
            .enumerate()
            .map(|(k, p)| p + 0.01 * (k % 5) as f64)
            .collect();
        // Constraint 5 (particles 10 and 11) with coincident ends: its group of four runs
        // one at a time in the AVX2 copy; a zero of each sign beside it.
        for k in 0..3 {
            x[33 + k] = x[30 + k];
        }
        (x[36], x[39]) = (-0.0, 0.0);
        let step = StepCoefficients::new(1.0 / 600.0);
        let (mut xb, mut xa) = (x.clone(), x.clone());
        let (mut lb, mut la) = (vec![0.5; c.len()], vec![0.5; c.len()]);
        c.project_lanes(
            0..c.len(),
            SharedPositions::new(&mut xb),
            &x_prev,
            &mut lb,
            step,
        );
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe {
            c.project_lanes_avx2(
                0..c.len(),
                SharedPositions::new(&mut xa),
                &x_prev,
                &mut la,
                step,
            )
        };
        assert_ne!(xb, x, "the pass moved something");
        let bits = crate::simd::bits;
        assert_eq!((bits(&xb), bits(&lb)), (bits(&xa), bits(&la)));
    }
}
