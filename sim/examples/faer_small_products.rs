//! Why the operational-space controller's linear algebra is not on faer (issue 23): faer's
//! products of the controller's sizes do not round as one fixed sequence of operations, so
//! torques computed through faer would depend on the CPU's SIMD level.
//!
//! The controller multiplies 3 × 7, 6 × 7 and 7 × 7 matrices by each other and by vectors
//! once per 0.002 s substep. Every trajectory, recording and golden hash of vtlift follows
//! from those torques' bits, and today they are the same on every x86-64 machine (nalgebra's
//! scalar loops: one sum order, no fused multiply-add), which is what lets `collect` re-record
//! a carried study run byte for byte on another machine and CI's golden pins hold on any
//! runner. faer 0.24 picks its kernels at run time (AVX2 + FMA, NEON or scalar on stable
//! Rust; AVX-512 only with its `nightly` feature):
//!
//! - a matrix times a vector through a row-major view (`Jᵀ w`, `Nᵀ x`) goes to
//!   `matvec_rowmajor`, a dot product reduced across SIMD lanes: its sum order depends on
//!   the lane count (4 doubles with AVX2, 2 with NEON, 1 without SIMD, 8 with AVX-512);
//! - matrix products of these sizes go to nano-gemm, vectorised across rows with a fused
//!   multiply-add chain along k: one order per element, but fused, so different bits from
//!   any unfused evaluation (nalgebra's, or a machine without FMA).
//!
//! This example measures both on the machine it runs on: for random 7 × 7 matrices and
//! 7-vectors, how many of faer's entries differ in bits from the sequential unfused sum and
//! from the sequential FMA chain, and times one product both ways.
//!
//! Usage: `cargo run --release -p vtlift-sim --example faer_small_products [TRIALS]`
use faer::{Accum, Mat, Par};
use vtlift_rng::Rng;

fn product(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(c.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
    c
}

fn random(rng: &mut Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.uniform(-1.0, 1.0))
}

fn main() {
    let trials: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("TRIALS: a whole number"))
        .unwrap_or(10_000);
    let mut rng = Rng::from_words(23, &[]);
    // [differs from the unfused sum, differs from the FMA chain], entries compared
    let (mut matvec, mut matmul) = ([0usize; 2], [0usize; 2]);
    for _ in 0..trials {
        let a = random(&mut rng, 7, 7);
        let x = random(&mut rng, 7, 1);
        let b = random(&mut rng, 7, 6);
        let y = product(a.transpose(), x.as_ref());
        let c = product(a.as_ref(), b.as_ref());
        for i in 0..7 {
            let (mut plain, mut fused) = (0.0f64, 0.0f64);
            for k in 0..7 {
                plain += a[(k, i)] * x[(k, 0)];
                fused = a[(k, i)].mul_add(x[(k, 0)], fused);
            }
            matvec[0] += usize::from(plain.to_bits() != y[(i, 0)].to_bits());
            matvec[1] += usize::from(fused.to_bits() != y[(i, 0)].to_bits());
            for j in 0..6 {
                let (mut plain, mut fused) = (0.0f64, 0.0f64);
                for k in 0..7 {
                    plain += a[(i, k)] * b[(k, j)];
                    fused = a[(i, k)].mul_add(b[(k, j)], fused);
                }
                matmul[0] += usize::from(plain.to_bits() != c[(i, j)].to_bits());
                matmul[1] += usize::from(fused.to_bits() != c[(i, j)].to_bits());
            }
        }
    }
    println!("CPU SIMD: {}", simd_level());
    let row = |name: &str, d: [usize; 2], n: usize| {
        println!(
            "{name:<28} {:>6.2} % differ from the sequential sum, {:>6.2} % from the FMA chain ({n} entries)",
            100.0 * d[0] as f64 / n as f64,
            100.0 * d[1] as f64 / n as f64
        )
    };
    row("Aᵀ x (7 × 7, row-major)", matvec, trials * 7);
    row("A B (7 × 7 times 7 × 6)", matmul, trials * 42);
    timing(&mut rng);
}

/// Time per product, nalgebra's fixed-size types (the controller's) against faer's, on the
/// same operands in one sitting: the controller forms about a dozen such products a substep.
fn timing(rng: &mut Rng) {
    type M7 = nalgebra::SMatrix<f64, 7, 7>;
    type M76 = nalgebra::SMatrix<f64, 7, 6>;
    const N: usize = 200_000;
    let a = random(rng, 7, 7);
    let b = random(rng, 7, 6);
    let (na, nb) = (
        M7::from_fn(|r, c| a[(r, c)]),
        M76::from_fn(|r, c| b[(r, c)]),
    );
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..N {
        acc += (std::hint::black_box(&na) * std::hint::black_box(&nb))[(3, 2)];
    }
    let nalgebra_ns = t.elapsed().as_secs_f64() * 1e9 / N as f64;
    // faer into a preallocated output, so only the product is timed.
    let mut c = Mat::<f64>::zeros(7, 6);
    let t = std::time::Instant::now();
    for _ in 0..N {
        faer::linalg::matmul::matmul(
            c.as_mut(),
            Accum::Replace,
            std::hint::black_box(a.as_ref()),
            std::hint::black_box(b.as_ref()),
            1.0,
            Par::Seq,
        );
        acc += c[(3, 2)];
    }
    let faer_ns = t.elapsed().as_secs_f64() * 1e9 / N as f64;
    std::hint::black_box(acc);
    println!(
        "A B time per product: nalgebra {nalgebra_ns:.0} ns, faer {faer_ns:.0} ns (faer ÷ nalgebra {:.2}; one thread, same sitting)",
        faer_ns / nalgebra_ns
    );
}

fn simd_level() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "x86-64 AVX-512";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return "x86-64 AVX2 + FMA";
        }
        "x86-64 without AVX2 + FMA"
    }
    #[cfg(target_arch = "aarch64")]
    {
        "aarch64 NEON"
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        "other"
    }
}
