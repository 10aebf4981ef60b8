//! Differentiable operations on [`Var`](crate::Var)s.
//!
//! Each file adds methods to `Var` (and a few to [`Graph`](crate::Graph)) together with
//! their backward rules. Shape errors in graph construction are programming mistakes and
//! panic with a message naming the operation and the shapes.

pub mod binary;
pub mod broadcast;
pub mod conv;
pub mod linear;
pub mod loss;
pub mod norm;
pub mod reduce;
pub mod shape;
pub mod unary;

use faer::Par;
use rayon::prelude::*;

/// Elements per parallel task in element-wise kernels; below 2 chunks the work stays on
/// the calling thread. The split never changes results (each element is independent).
const PAR_CHUNK: usize = 1 << 15;

fn parallel(par: Par, len: usize) -> bool {
    matches!(par, Par::Rayon(n) if n.get() > 1) && len >= 2 * PAR_CHUNK
}

/// `k(x, out)` over the whole slice, split into chunks across threads when large.
pub(crate) fn par_unary(par: Par, x: &[f32], out: &mut [f32], k: fn(&[f32], &mut [f32])) {
    if parallel(par, out.len()) {
        out.par_chunks_mut(PAR_CHUNK)
            .zip(x.par_chunks(PAR_CHUNK))
            .for_each(|(o, x)| k(x, o));
    } else {
        k(x, out);
    }
}

/// `k(a, b, out)` over whole slices, split across threads when large.
pub(crate) fn par_binary(
    par: Par,
    a: &[f32],
    b: &[f32],
    out: &mut [f32],
    k: fn(&[f32], &[f32], &mut [f32]),
) {
    if parallel(par, out.len()) {
        out.par_chunks_mut(PAR_CHUNK)
            .zip(a.par_chunks(PAR_CHUNK).zip(b.par_chunks(PAR_CHUNK)))
            .for_each(|(o, (a, b))| k(a, b, o));
    } else {
        k(a, b, out);
    }
}

/// A kernel of three inputs and one output slice.
pub(crate) type TernaryKernel = fn(&[f32], &[f32], &[f32], &mut [f32]);

/// `k(a, b, c, out)` over whole slices, split across threads when large.
pub(crate) fn par_ternary(
    par: Par,
    a: &[f32],
    b: &[f32],
    c: &[f32],
    out: &mut [f32],
    k: TernaryKernel,
) {
    if parallel(par, out.len()) {
        out.par_chunks_mut(PAR_CHUNK)
            .zip(
                a.par_chunks(PAR_CHUNK)
                    .zip(b.par_chunks(PAR_CHUNK).zip(c.par_chunks(PAR_CHUNK))),
            )
            .for_each(|(o, (a, (b, c)))| k(a, b, c, o));
    } else {
        k(a, b, c, out);
    }
}
