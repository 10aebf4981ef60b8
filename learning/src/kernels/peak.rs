//! The CPU's fp32 FMA peak, measured: every thread of the current rayon pool runs a loop
//! of independent register FMAs at the widest vector level the CPU has, so a benchmark can
//! state its GFLOP/s as a share of what these cores did in the same sitting rather than of
//! a clock-rate estimate (virtual machines do not report their real clock, and turbo
//! changes it).

use std::time::Instant;

use super::simd::{self, Level};

/// One measurement: the best of a few repeats on every thread of the current pool.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FmaPeak {
    /// fp32 GFLOP/s summed over the pool's threads (an FMA counts as 2 FLOP).
    pub gflops: f64,
    /// The vector level the loop ran at (the widest the CPU has).
    pub level: Level,
    /// Threads that ran the loop at once.
    pub threads: usize,
}

/// Independent accumulator chains: enough to cover the FMA latency × pipes of current x86
/// cores (4–5 cycles × 2 pipes).
const CHAINS: usize = 12;
/// FMA rounds per timed call of one thread (≈ 25 ms at 3 GHz with two 256-bit pipes).
const ROUNDS: usize = 12_000_000;

/// Measures the peak on every thread of the current rayon pool, the best of `repeats`.
/// `None` where the CPU has no fused multiply-add vector level this crate knows (the
/// portable level: there the number would be of the compiler's code, not of the cores).
pub fn measure(repeats: usize) -> Option<FmaPeak> {
    let level = simd::detect();
    if level == Level::Portable {
        return None;
    }
    let threads = rayon::current_num_threads();
    let mut best = 0.0f64;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let sink: f32 = rayon::broadcast(|_| run(level)).into_iter().sum();
        let s = t.elapsed().as_secs_f64();
        // The sum is used so the loop cannot be removed.
        assert!(sink.is_finite(), "FMA peak loop diverged");
        best = best.max(flops_per_call(level) * threads as f64 / s / 1e9);
    }
    Some(FmaPeak {
        gflops: best,
        level,
        threads,
    })
}

fn flops_per_call(level: Level) -> f64 {
    let lanes = if level == Level::Avx512 { 16 } else { 8 };
    (ROUNDS * CHAINS * lanes * 2) as f64
}

fn run(level: Level) -> f32 {
    match level {
        // SAFETY: `detect` found the level's features on this CPU.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { x86::avx512() },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { x86::avx2() },
        _ => 0.0,
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{CHAINS, ROUNDS};
    use std::arch::x86_64::*;

    /// `a ← a·x + y` on 12 independent 8-lane chains; x slightly below 1 keeps them bounded.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn avx2() -> f32 {
        let x = _mm256_set1_ps(0.999_999);
        let y = _mm256_set1_ps(1e-6);
        let mut a = [_mm256_set1_ps(std::hint::black_box(0.5)); CHAINS];
        for _ in 0..ROUNDS {
            for v in a.iter_mut() {
                *v = _mm256_fmadd_ps(*v, x, y);
            }
        }
        let mut s = _mm256_setzero_ps();
        for v in a {
            s = _mm256_add_ps(s, v);
        }
        let mut o = [0.0f32; 8];
        // SAFETY: `o` holds 8 floats.
        unsafe { _mm256_storeu_ps(o.as_mut_ptr(), s) };
        o.iter().sum()
    }

    /// As [`avx2`] on 16-lane registers.
    #[target_feature(enable = "avx512f")]
    pub(super) fn avx512() -> f32 {
        let x = _mm512_set1_ps(0.999_999);
        let y = _mm512_set1_ps(1e-6);
        let mut a = [_mm512_set1_ps(std::hint::black_box(0.5)); CHAINS];
        for _ in 0..ROUNDS {
            for v in a.iter_mut() {
                *v = _mm512_fmadd_ps(*v, x, y);
            }
        }
        let mut s = _mm512_setzero_ps();
        for v in a {
            s = _mm512_add_ps(s, v);
        }
        _mm512_reduce_add_ps(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peak_is_measured_at_the_cpus_best_level_or_refused() {
        match measure(1) {
            Some(p) => {
                assert_eq!(p.level, simd::detect());
                assert_eq!(p.threads, rayon::current_num_threads());
                // Any machine that runs AVX2 does more than 1 GFLOP/s per thread and less
                // than 1 TFLOP/s per thread.
                let per = p.gflops / p.threads as f64;
                assert!((1.0..1000.0).contains(&per), "{p:?}");
            }
            None => {
                assert_eq!(simd::detect(), Level::Portable);
                println!("SKIPPED peak value checks: this CPU has no AVX2/AVX-512 FMA level");
            }
        }
    }
}
