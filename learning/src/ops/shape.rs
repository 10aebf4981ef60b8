//! Shape operations: reshape, concatenation, slicing, splitting, stacking, row gathers.

use crate::graph::{BackwardCtx, Graph, Op, Var};
use crate::ops::reduce::{resolve_axis, split_axis};
use crate::tensor::{numel, Tensor};

struct Reshape;

impl Op for Reshape {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        vec![Some(ctx.grad.reshaped(ctx.inputs[0].shape().to_vec()))]
    }
}

struct Concat {
    axis: usize,
}

impl Op for Concat {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let g = &ctx.grad;
        let (outer, total, inner) = split_axis(g.shape(), self.axis);
        let mut start = 0;
        ctx.inputs
            .iter()
            .zip(&ctx.needs)
            .map(|(x, &need)| {
                let n = x.shape()[self.axis];
                let r =
                    need.then(|| narrow_data(g, outer, total, inner, start, n, x.shape().to_vec()));
                start += n;
                r
            })
            .collect()
    }
}

fn narrow_data(
    g: &Tensor,
    outer: usize,
    total: usize,
    inner: usize,
    start: usize,
    n: usize,
    shape: Vec<usize>,
) -> Tensor {
    let mut out = Vec::with_capacity(outer * n * inner);
    for o in 0..outer {
        out.extend_from_slice(
            &g.data()[(o * total + start) * inner..(o * total + start + n) * inner],
        );
    }
    Tensor::from_parts(shape, out)
}

struct Narrow {
    axis: usize,
    start: usize,
}

impl Op for Narrow {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let x = ctx.inputs[0];
        let (outer, total, inner) = split_axis(x.shape(), self.axis);
        let n = ctx.grad.shape()[self.axis];
        let mut out = vec![0.0; x.numel()];
        for o in 0..outer {
            out[(o * total + self.start) * inner..(o * total + self.start + n) * inner]
                .copy_from_slice(&ctx.grad.data()[o * n * inner..(o + 1) * n * inner]);
        }
        vec![Some(Tensor::from_parts(x.shape().to_vec(), out))]
    }
}

struct GatherRows {
    idx: Vec<usize>,
}

impl Op for GatherRows {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let x = ctx.inputs[0];
        let row = x.numel() / x.shape()[0].max(1);
        let mut out = vec![0.0; x.numel()];
        for (r, &i) in self.idx.iter().enumerate() {
            for (d, v) in out[i * row..(i + 1) * row]
                .iter_mut()
                .zip(&ctx.grad.data()[r * row..(r + 1) * row])
            {
                *d += v;
            }
        }
        vec![Some(Tensor::from_parts(x.shape().to_vec(), out))]
    }
}

impl<'g> Var<'g> {
    /// The same elements with another shape; one dimension may be `usize::MAX` to infer it.
    ///
    /// # Panics
    /// If the element counts differ.
    pub fn reshape(self, shape: &[usize]) -> Var<'g> {
        let x = self.value();
        let mut shape = shape.to_vec();
        if let Some(p) = shape.iter().position(|&d| d == usize::MAX) {
            let rest: usize = shape
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != p)
                .map(|(_, &d)| d)
                .product();
            shape[p] = x.numel() / rest.max(1);
        }
        assert_eq!(
            numel(&shape),
            x.numel(),
            "reshape {:?} -> {shape:?}",
            x.shape()
        );
        self.g.push_op(x.reshaped(shape), &[self], || Reshape)
    }

    /// Flattens every dimension from `start` on into one (`[N, C, H, W]` → `[N, C·H·W]`
    /// for `start = 1`).
    pub fn flatten(self, start: usize) -> Var<'g> {
        let s = self.shape();
        let mut shape = s[..start].to_vec();
        shape.push(s[start..].iter().product());
        self.reshape(&shape)
    }

    /// Elements `start..start + len` along `axis` (negative counts from the end).
    ///
    /// # Panics
    /// If the range exceeds the axis.
    pub fn narrow(self, axis: isize, start: usize, len: usize) -> Var<'g> {
        let x = self.value();
        let axis = resolve_axis(axis, x.rank());
        let (outer, total, inner) = split_axis(x.shape(), axis);
        assert!(
            start + len <= total,
            "narrow {start}+{len} beyond axis size {total}"
        );
        let mut shape = x.shape().to_vec();
        shape[axis] = len;
        let y = narrow_data(&x, outer, total, inner, start, len, shape);
        self.g.push_op(y, &[self], || Narrow { axis, start })
    }

    /// Consecutive pieces of the given sizes along `axis` (the sizes must sum to its length).
    pub fn split(self, axis: isize, sizes: &[usize]) -> Vec<Var<'g>> {
        let total = self.dim(axis);
        assert_eq!(
            sizes.iter().sum::<usize>(),
            total,
            "split sizes {sizes:?} vs axis size {total}"
        );
        let mut start = 0;
        sizes
            .iter()
            .map(|&n| {
                let v = self.narrow(axis, start, n);
                start += n;
                v
            })
            .collect()
    }

    /// Rows `indices` of the first axis, in order (repeats allowed); the gradient is a
    /// scatter-add.
    ///
    /// # Panics
    /// If an index is out of range.
    pub fn gather_rows(self, indices: &[usize]) -> Var<'g> {
        let x = self.value();
        let n = x.shape()[0];
        let row = x.numel() / n.max(1);
        let mut out = Vec::with_capacity(indices.len() * row);
        for &i in indices {
            assert!(i < n, "gather_rows index {i} out of range for {n} rows");
            out.extend_from_slice(&x.data()[i * row..(i + 1) * row]);
        }
        let mut shape = x.shape().to_vec();
        shape[0] = indices.len();
        self.g
            .push_op(Tensor::from_parts(shape, out), &[self], || GatherRows {
                idx: indices.to_vec(),
            })
    }
}

impl Graph {
    /// Concatenation along `axis` (negative counts from the end); other dimensions must agree.
    ///
    /// # Panics
    /// If `parts` is empty or the shapes disagree off the axis.
    pub fn concat<'g>(&'g self, parts: &[Var<'g>], axis: isize) -> Var<'g> {
        assert!(!parts.is_empty(), "concat of nothing");
        let vals: Vec<Tensor> = parts.iter().map(|v| v.value()).collect();
        let axis = resolve_axis(axis, vals[0].rank());
        let mut shape = vals[0].shape().to_vec();
        shape[axis] = 0;
        for v in &vals {
            let mut s = v.shape().to_vec();
            assert_eq!(s.len(), shape.len(), "concat rank mismatch");
            let n = s[axis];
            s[axis] = 0;
            assert_eq!(
                s,
                {
                    let mut t = shape.clone();
                    t[axis] = 0;
                    t
                },
                "concat shapes differ off axis {axis}"
            );
            shape[axis] += n;
        }
        let (outer, _, inner) = split_axis(&shape, axis);
        let mut out = Vec::with_capacity(numel(&shape));
        for o in 0..outer {
            for v in &vals {
                let n = v.shape()[axis] * inner;
                out.extend_from_slice(&v.data()[o * n..(o + 1) * n]);
            }
        }
        self.push_op(Tensor::from_parts(shape, out), parts, || Concat { axis })
    }

    /// Stacks equal-shaped variables along a new axis `axis` (0 ≤ axis ≤ rank).
    pub fn stack<'g>(&'g self, parts: &[Var<'g>], axis: usize) -> Var<'g> {
        assert!(!parts.is_empty(), "stack of nothing");
        let expanded: Vec<Var<'g>> = parts
            .iter()
            .map(|v| {
                let mut s = v.shape();
                s.insert(axis, 1);
                v.reshape(&s)
            })
            .collect();
        self.concat(&expanded, axis as isize)
    }
}
