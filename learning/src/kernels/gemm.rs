//! Dense products through faer's GEMM.

use faer::mat::{MatMut, MatRef};
use faer::{Accum, Par};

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
    faer::linalg::matmul::matmul(c, beta, a, b, 1.0f32, par);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_transpose_combinations_match_naive() {
        let (m, n, k) = (5, 7, 3);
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
                assert!((x - 1.0 - y).abs() < 1e-5);
            }
        }
    }
}
