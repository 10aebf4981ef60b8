//! Dense products through faer's GEMM, at the SIMD level in use.
//!
//! faer picks its micro-kernels from the CPU's features by itself, so on x86-64 the forced
//! levels call its kernels explicitly: AVX2 calls faer's AVX2 kernels (what faer runs on an
//! AVX2 CPU), the portable level a plain-Rust kernel compiled for the baseline target. On
//! other targets every level uses faer (NEON on AArch64).

use faer::mat::{MatMut, MatRef};
use faer::{Accum, Par};
use rayon::prelude::*;

use crate::kernels::simd::{self, Level};

/// A row-major matrix operand: `data` holds `rows × cols` (or its transpose when `trans`).
#[derive(Clone, Copy)]
pub struct Operand<'a> {
    /// The stored values.
    pub data: &'a [f32],
    /// When true the stored array is `cols × rows` row-major and is used transposed.
    pub trans: bool,
}

impl<'a> Operand<'a> {
    /// The operand as stored.
    pub fn n(data: &'a [f32]) -> Self {
        Self { data, trans: false }
    }
    /// The operand transposed.
    pub fn t(data: &'a [f32]) -> Self {
        Self { data, trans: true }
    }
    fn view(self, rows: usize, cols: usize) -> MatRef<'a, f32> {
        if self.trans {
            MatRef::from_row_major_slice(self.data, cols, rows).transpose()
        } else {
            MatRef::from_row_major_slice(self.data, rows, cols)
        }
    }
}

/// `c[m×n] (row-major) = a[m×k] · b[k×n]` (`accumulate`: `c += a·b`).
///
/// # Panics
/// If a slice is shorter than its shape needs.
pub fn matmul(
    c: &mut [f32],
    m: usize,
    n: usize,
    k: usize,
    a: Operand<'_>,
    b: Operand<'_>,
    accumulate: bool,
    par: Par,
) {
    assert!(
        a.data.len() >= m * k && b.data.len() >= k * n && c.len() >= m * n,
        "gemm sizes"
    );
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    let a = a.view(m, k);
    let b = b.view(k, n);
    let c: MatMut<'_, f32> = MatMut::from_row_major_slice_mut(&mut c[..m * n], m, n);
    let beta = if accumulate {
        Accum::Add
    } else {
        Accum::Replace
    };
    matmul_views(c, beta, a, b, par);
}

/// `c (+)= a·b` on faer views, at the current SIMD level.
pub fn matmul_views(
    c: MatMut<'_, f32>,
    beta: Accum,
    a: MatRef<'_, f32>,
    b: MatRef<'_, f32>,
    par: Par,
) {
    assert!(
        c.nrows() == a.nrows() && c.ncols() == b.ncols() && a.ncols() == b.nrows(),
        "gemm shapes"
    );
    #[cfg(target_arch = "x86_64")]
    match simd::level() {
        Level::Avx512 => {}
        // faer's own dispatch sends products this small to nano-gemm (AVX2 at most).
        Level::Avx2 if c.nrows() * c.ncols() * a.ncols() > 16 * 16 * 16 => {
            return avx2_gemm(c, beta, a, b, par);
        }
        Level::Avx2 => {}
        Level::Portable => return portable_gemm(c, beta, a, b, par),
    }
    faer::linalg::matmul::matmul(c, beta, a, b, 1.0f32, par);
}

/// faer's AVX2 GEMM kernels, called as faer calls them on an AVX2 CPU.
#[cfg(target_arch = "x86_64")]
fn avx2_gemm(
    mut c: MatMut<'_, f32>,
    beta: Accum,
    a: MatRef<'_, f32>,
    b: MatRef<'_, f32>,
    par: Par,
) {
    use private_gemm_x86 as pg;
    let (m, n, k) = (c.nrows(), c.ncols(), a.ncols());
    if k == 0 {
        if beta == Accum::Replace {
            c.fill(0.0);
        }
        return;
    }
    let alpha = 1.0f32;
    // Same threshold as faer's for handing threads to the kernel.
    let threads = if m * n * k >= 4096 * 4 {
        par.degree()
    } else {
        1
    };
    // SAFETY: the level is AVX2 (so the CPU has AVX2 and FMA); the pointers and strides
    // describe faer views of the shapes checked by the caller.
    unsafe {
        pg::gemm(
            pg::DType::F32,
            pg::IType::U64,
            pg::InstrSet::Avx256,
            m,
            n,
            k,
            c.as_ptr_mut() as *mut (),
            c.row_stride(),
            c.col_stride(),
            std::ptr::null(),
            std::ptr::null(),
            pg::DstKind::Full,
            match beta {
                Accum::Replace => pg::Accum::Replace,
                Accum::Add => pg::Accum::Add,
            },
            a.as_ptr() as *const (),
            a.row_stride(),
            a.col_stride(),
            false,
            std::ptr::null(),
            0,
            b.as_ptr() as *const (),
            b.row_stride(),
            b.col_stride(),
            false,
            &raw const alpha as *const (),
            threads,
        );
    }
}

/// Rows × columns of the portable kernel's register tile.
const PM: usize = 4;
const PN: usize = 8;

/// A plain-Rust GEMM for the portable level: operands packed row-major, a 4 × 8 register
/// tile summing `k` in order (so results do not depend on the thread count), rows of
/// tiles spread over threads.
fn portable_gemm(
    mut c: MatMut<'_, f32>,
    beta: Accum,
    a: MatRef<'_, f32>,
    b: MatRef<'_, f32>,
    par: Par,
) {
    let (m, n, k) = (c.nrows(), c.ncols(), a.ncols());
    let ap: Vec<f32> = (0..m * k).map(|i| a[(i / k, i % k)]).collect();
    let np = n.div_ceil(PN) * PN;
    let mut bp = vec![0.0f32; k * np];
    for p in 0..k {
        for j in 0..n {
            bp[p * np + j] = b[(p, j)];
        }
    }
    let mut out = vec![0.0f32; m.div_ceil(PM) * PM * np];
    let rows = |(ib, o): (usize, &mut [f32])| portable_rows(&ap, &bp, ib * PM, m, k, np, o);
    if par.degree() > 1 && m * n * k >= 1 << 18 {
        out.par_chunks_mut(PM * np).enumerate().for_each(rows);
    } else {
        out.chunks_mut(PM * np).enumerate().for_each(rows);
    }
    for i in 0..m {
        for j in 0..n {
            let v = out[i * np + j];
            c[(i, j)] = match beta {
                Accum::Replace => v,
                Accum::Add => c[(i, j)] + v,
            };
        }
    }
}

/// `PM` rows starting at `i0` of the portable product, into `out` (`PM × np`).
fn portable_rows(
    ap: &[f32],
    bp: &[f32],
    i0: usize,
    m: usize,
    k: usize,
    np: usize,
    out: &mut [f32],
) {
    let mut arow = [0.0f32; PM];
    for j0 in (0..np).step_by(PN) {
        let mut acc = [[0.0f32; PN]; PM];
        for p in 0..k {
            for (r, a) in arow.iter_mut().enumerate() {
                *a = if i0 + r < m {
                    ap[(i0 + r) * k + p]
                } else {
                    0.0
                };
            }
            let bv = &bp[p * np + j0..p * np + j0 + PN];
            for r in 0..PM {
                for (q, &bq) in bv.iter().enumerate() {
                    acc[r][q] += arow[r] * bq;
                }
            }
        }
        for r in 0..PM {
            out[r * np + j0..r * np + j0 + PN].copy_from_slice(&acc[r]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_transpose_combinations_match_naive_at_every_level() {
        for level in Level::ALL {
            if simd::runs_here(level, &format!("gemm at {level:?}")) {
                for (m, n, k) in [(5, 7, 3), (33, 70, 41), (1, 1, 1), (9, 300, 20)] {
                    simd::with_level(level, || check_shapes(m, n, k));
                }
            }
        }
    }

    fn check_shapes(m: usize, n: usize, k: usize) {
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
        let at: Vec<f32> = (0..m * k).map(|i| a[(i % m) * k + i / m]).collect();
        let bt: Vec<f32> = (0..k * n).map(|i| b[(i % k) * n + i / k]).collect();
        let mut want = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                want[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
            }
        }
        for (ao, bo) in [
            (Operand::n(&a), Operand::n(&b)),
            (Operand::t(&at), Operand::n(&b)),
            (Operand::n(&a), Operand::t(&bt)),
            (Operand::t(&at), Operand::t(&bt)),
        ] {
            let mut c = vec![1.0f32; m * n];
            matmul(&mut c, m, n, k, ao, bo, true, Par::Seq);
            for (x, y) in c.iter().zip(&want) {
                assert!(
                    (x - 1.0 - y).abs() < 1e-5 * (k as f32),
                    "{m}x{n}x{k}: {x} vs {y}"
                );
            }
        }
    }
}
