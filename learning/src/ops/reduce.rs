//! Sums and means over all elements or one axis (accumulated in f64).

use crate::graph::{BackwardCtx, Op, Var};
use crate::tensor::Tensor;

/// Splits `shape` at `axis` into (outer, axis length, inner) element counts.
pub(crate) fn split_axis(shape: &[usize], axis: usize) -> (usize, usize, usize) {
    assert!(
        axis < shape.len(),
        "axis {axis} out of range for shape {shape:?}"
    );
    (
        shape[..axis].iter().product(),
        shape[axis],
        shape[axis + 1..].iter().product(),
    )
}

/// Resolves a possibly negative axis.
pub(crate) fn resolve_axis(axis: isize, rank: usize) -> usize {
    let a = if axis < 0 { rank as isize + axis } else { axis };
    assert!(
        a >= 0 && (a as usize) < rank,
        "axis {axis} out of range for rank {rank}"
    );
    a as usize
}

struct SumAll {
    scale: f32,
}

impl Op for SumAll {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let g = ctx.grad.data()[0] * self.scale;
        vec![Some(Tensor::full(ctx.inputs[0].shape(), g))]
    }
}

struct SumAxis {
    axis: usize,
    scale: f32,
}

impl Op for SumAxis {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let x = ctx.inputs[0];
        let (outer, n, inner) = split_axis(x.shape(), self.axis);
        let g = ctx.grad.data();
        let mut out = vec![0.0; x.numel()];
        for o in 0..outer {
            for a in 0..n {
                let dst = &mut out[(o * n + a) * inner..][..inner];
                for (d, &v) in dst.iter_mut().zip(&g[o * inner..(o + 1) * inner]) {
                    *d = v * self.scale;
                }
            }
        }
        vec![Some(Tensor::from_parts(x.shape().to_vec(), out))]
    }
}

impl<'g> Var<'g> {
    /// Sum of all elements, shape `[]`.
    pub fn sum(self) -> Var<'g> {
        let x = self.value();
        let s: f64 = x.data().iter().map(|&v| v as f64).sum();
        self.g
            .push_op(Tensor::scalar(s as f32), &[self], || SumAll { scale: 1.0 })
    }

    /// Mean of all elements, shape `[]`.
    pub fn mean(self) -> Var<'g> {
        let x = self.value();
        let n = x.numel().max(1);
        let s: f64 = x.data().iter().map(|&v| v as f64).sum();
        self.g
            .push_op(Tensor::scalar((s / n as f64) as f32), &[self], || SumAll {
                scale: 1.0 / n as f32,
            })
    }

    fn reduce_axis(self, axis: isize, keepdim: bool, mean: bool) -> Var<'g> {
        let x = self.value();
        let axis = resolve_axis(axis, x.rank());
        let (outer, n, inner) = split_axis(x.shape(), axis);
        let mut acc = vec![0.0f64; outer * inner];
        let d = x.data();
        for o in 0..outer {
            for a in 0..n {
                let src = &d[(o * n + a) * inner..][..inner];
                for (s, &v) in acc[o * inner..(o + 1) * inner].iter_mut().zip(src) {
                    *s += v as f64;
                }
            }
        }
        let div = if mean { n.max(1) as f64 } else { 1.0 };
        let data: Vec<f32> = acc.iter().map(|&v| (v / div) as f32).collect();
        let mut shape = x.shape().to_vec();
        if keepdim {
            shape[axis] = 1;
        } else {
            shape.remove(axis);
        }
        let scale = if mean { 1.0 / n.max(1) as f32 } else { 1.0 };
        self.g
            .push_op(Tensor::from_parts(shape, data), &[self], || SumAxis {
                axis,
                scale,
            })
    }

    /// Sum over `axis` (negative counts from the end); `keepdim` keeps it with size 1.
    pub fn sum_axis(self, axis: isize, keepdim: bool) -> Var<'g> {
        self.reduce_axis(axis, keepdim, false)
    }

    /// Mean over `axis` (negative counts from the end); `keepdim` keeps it with size 1.
    pub fn mean_axis(self, axis: isize, keepdim: bool) -> Var<'g> {
        self.reduce_axis(axis, keepdim, true)
    }
}
