//! What this CPU's packed square root and division cost, the two operations a spring kernel
//! cannot avoid (docs/benchmarks.md, "Kernels: the fifth pass"): the throughput of `vsqrtpd`
//! and `vdivpd` on four doubles (eight independent chains, so latency hides) and their
//! latency (one chain), in ns, least of five rounds; and the two scene-order sums of 23,938
//! energies and powers (cloth-64's springs) that the two-thread ledger makes after its join.
//!
//! `cargo run --release -p timestep-benches --example machine_bound`
use std::time::Instant;

/// Operations per chain per round.
const ROUNDS: usize = 4_000_000;

fn main() {
    println!(
        "scene-order sums of 23,938 energies and powers: {:.1} us (least of 2,000)",
        ledger_sums(23_938, 2_000) * 1e6
    );
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { avx2::report() };
        return;
    }
    println!("machine_bound: the packed operations need an x86-64 CPU with AVX2");
}

/// Least seconds, over `rounds` timings, of summing `n` energies and `n` powers one after
/// another (`u += e; p += w`, the kernel's ledger after its two-thread join).
fn ledger_sums(n: usize, rounds: usize) -> f64 {
    let energy: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
    let power: Vec<f64> = (0..n).map(|k| (k as f64 * 0.11).cos()).collect();
    (0..rounds)
        .map(|_| {
            let t = Instant::now();
            let (mut u, mut p) = (0.0, 0.0);
            for (e, w) in std::hint::black_box(&energy).iter().zip(&power) {
                u += e;
                p += w;
            }
            std::hint::black_box((u, p));
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Instant, ROUNDS};
    use std::arch::x86_64::*;

    /// Least ns per operation of `run` (which performs `ops` of them), over five rounds.
    fn least(ops: usize, run: impl Fn() -> f64) -> f64 {
        (0..5)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(run());
                t.elapsed().as_secs_f64() * 1e9 / ops as f64
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Eight independent chains of `x = sqrt(x + 1.25)` (the fixed point is about 1.77, not
    /// a special value); the adds ride along on another port.
    #[target_feature(enable = "avx2")]
    unsafe fn sqrt_chains(rounds: usize) -> f64 {
        let c = _mm256_set1_pd(1.25);
        let mut a = [_mm256_set1_pd(2.0); 8];
        for _ in 0..rounds {
            for v in a.iter_mut() {
                *v = _mm256_sqrt_pd(_mm256_add_pd(*v, c));
            }
        }
        sum(a)
    }

    /// Eight independent chains of `x = 1.0000001 / x`.
    #[target_feature(enable = "avx2")]
    unsafe fn div_chains(rounds: usize) -> f64 {
        let c = _mm256_set1_pd(1.0000001);
        let mut a = [_mm256_set1_pd(1.5); 8];
        for _ in 0..rounds {
            for v in a.iter_mut() {
                *v = _mm256_div_pd(c, *v);
            }
        }
        sum(a)
    }

    /// Four chains of each: what one square root and one division per four springs cost.
    #[target_feature(enable = "avx2")]
    unsafe fn pair_chains(rounds: usize) -> f64 {
        let (c, one) = (_mm256_set1_pd(1.25), _mm256_set1_pd(1.0000001));
        let mut a = [_mm256_set1_pd(2.0); 8];
        for _ in 0..rounds {
            for v in a[..4].iter_mut() {
                *v = _mm256_sqrt_pd(_mm256_add_pd(*v, c));
            }
            for v in a[4..].iter_mut() {
                *v = _mm256_div_pd(one, *v);
            }
        }
        sum(a)
    }

    /// One chain of square roots (the add included) and one of divisions.
    #[target_feature(enable = "avx2")]
    unsafe fn latency(rounds: usize, divide: bool) -> f64 {
        let (c, one) = (_mm256_set1_pd(1.25), _mm256_set1_pd(1.0000001));
        let mut v = _mm256_set1_pd(1.5);
        for _ in 0..rounds {
            v = if divide {
                _mm256_div_pd(one, v)
            } else {
                _mm256_sqrt_pd(_mm256_add_pd(v, c))
            };
        }
        sum([v; 1])
    }

    #[target_feature(enable = "avx2")]
    unsafe fn sum<const N: usize>(a: [__m256d; N]) -> f64 {
        let mut s = _mm256_setzero_pd();
        for v in a {
            s = _mm256_add_pd(s, v);
        }
        _mm256_cvtsd_f64(s)
    }

    /// Print the figures.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn report() {
        let r = ROUNDS;
        // SAFETY (each closure): the CPU has AVX2, as the caller checked.
        let sqrt = least(8 * r, || unsafe { sqrt_chains(r) });
        let div = least(8 * r, || unsafe { div_chains(r) });
        let pair = least(4 * r, || unsafe { pair_chains(r) });
        let sqrt_latency = least(r, || unsafe { latency(r, false) });
        let div_latency = least(r, || unsafe { latency(r, true) });
        println!("vsqrtpd (4 doubles), throughput: {sqrt:.2} ns each");
        println!("vdivpd (4 doubles), throughput: {div:.2} ns each");
        println!(
            "one vsqrtpd and one vdivpd: {pair:.2} ns, {:.2} ns a spring at four a register",
            pair / 4.0
        );
        println!(
            "vaddpd + vsqrtpd latency: {sqrt_latency:.2} ns; vdivpd latency: {div_latency:.2} ns"
        );
    }
}
