//! Matrix products: `matmul` and the affine `linear` layer op (faer GEMM).

use faer::Par;

use crate::graph::{BackwardCtx, Op, Var};
use crate::kernels::gemm::{matmul, Operand};
use crate::profile::{self, Phase};
use crate::tensor::Tensor;

/// Products with fewer multiply-adds than this run on one thread: below it, waking a
/// second thread costs more than it saves.
const PAR_MIN_MACS: usize = 1 << 21;

pub(crate) fn gemm_par(par: Par, m: usize, n: usize, k: usize) -> Par {
    if m * n * k >= PAR_MIN_MACS {
        par
    } else {
        Par::Seq
    }
}

struct MatMul {
    m: usize,
    k: usize,
    n: usize,
}

impl Op for MatMul {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (a, b, g) = (ctx.inputs[0], ctx.inputs[1], &ctx.grad);
        let (m, k, n) = (self.m, self.k, self.n);
        let p = gemm_par(ctx.par, m, n, k);
        let flops = 2 * (m * n * k) as u64;
        let ga = ctx.needs[0].then(|| {
            let _t = profile::timer(Phase::InputGrad, flops);
            let mut out = vec![0.0; m * k];
            matmul(
                &mut out,
                m,
                k,
                n,
                Operand::n(g.data()),
                Operand::t(b.data()),
                false,
                p,
            );
            Tensor::from_parts(a.shape().to_vec(), out)
        });
        let gb = ctx.needs[1].then(|| {
            let _t = profile::timer(Phase::WeightGrad, flops);
            let mut out = vec![0.0; k * n];
            matmul(
                &mut out,
                k,
                n,
                m,
                Operand::t(a.data()),
                Operand::n(g.data()),
                false,
                p,
            );
            Tensor::from_parts(b.shape().to_vec(), out)
        });
        vec![ga, gb]
    }
}

struct Linear {
    rows: usize,
    inp: usize,
    out: usize,
}

/// Column sums of a `[rows, width]` row-major matrix, added into `acc`.
pub(crate) fn add_column_sums(g: &[f32], width: usize, acc: &mut [f32]) {
    for row in g.chunks_exact(width) {
        for (a, v) in acc.iter_mut().zip(row) {
            *a += v;
        }
    }
}

impl Op for Linear {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (x, w, g) = (ctx.inputs[0], ctx.inputs[1], &ctx.grad);
        let (m, i, o) = (self.rows, self.inp, self.out);
        let p = gemm_par(ctx.par, m, o, i);
        let flops = 2 * (m * o * i) as u64;
        let gx = ctx.needs[0].then(|| {
            let _t = profile::timer(Phase::InputGrad, flops);
            let mut out = vec![0.0; m * i];
            matmul(
                &mut out,
                m,
                i,
                o,
                Operand::n(g.data()),
                Operand::n(w.data()),
                false,
                p,
            );
            Tensor::from_parts(x.shape().to_vec(), out)
        });
        let gw = ctx.needs[1].then(|| {
            let _t = profile::timer(Phase::WeightGrad, flops);
            let mut out = vec![0.0; o * i];
            matmul(
                &mut out,
                o,
                i,
                m,
                Operand::t(g.data()),
                Operand::n(x.data()),
                false,
                p,
            );
            Tensor::from_parts(w.shape().to_vec(), out)
        });
        let mut res = vec![gx, gw];
        if ctx.inputs.len() == 3 {
            res.push(ctx.needs[2].then(|| {
                let _t = profile::timer(Phase::WeightGrad, 0);
                let mut acc = vec![0.0; o];
                add_column_sums(g.data(), o, &mut acc);
                Tensor::from_parts(vec![o], acc)
            }));
        }
        res
    }
}

impl<'g> Var<'g> {
    /// Matrix product of `[m, k]` and `[k, n]`.
    ///
    /// # Panics
    /// If the operands are not 2-D or their inner sizes differ.
    pub fn matmul(self, other: Var<'g>) -> Var<'g> {
        let (a, b) = (self.value(), other.value());
        assert!(
            a.rank() == 2 && b.rank() == 2 && a.shape()[1] == b.shape()[0],
            "matmul {:?} x {:?}",
            a.shape(),
            b.shape()
        );
        let (m, k, n) = (a.shape()[0], a.shape()[1], b.shape()[1]);
        let t = profile::timer(Phase::Forward, 2 * (m * n * k) as u64);
        let mut out = vec![0.0; m * n];
        matmul(
            &mut out,
            m,
            n,
            k,
            Operand::n(a.data()),
            Operand::n(b.data()),
            false,
            gemm_par(self.g.par(), m, n, k),
        );
        drop(t);
        self.g
            .push_op(Tensor::from_parts(vec![m, n], out), &[self, other], || {
                MatMul { m, k, n }
            })
    }

    /// `x · Wᵀ + b` on the last dimension: `x [.., in]`, `weight [out, in]` (PyTorch's
    /// layout), `bias [out]` → `[.., out]`.
    ///
    /// # Panics
    /// If the shapes do not fit.
    pub fn linear(self, weight: Var<'g>, bias: Option<Var<'g>>) -> Var<'g> {
        let (x, w) = (self.value(), weight.value());
        assert!(
            w.rank() == 2 && x.rank() >= 1,
            "linear: weight must be [out, in], got {:?}",
            w.shape()
        );
        let (o, i) = (w.shape()[0], w.shape()[1]);
        assert_eq!(
            x.shape()[x.rank() - 1],
            i,
            "linear: input {:?} vs weight {:?}",
            x.shape(),
            w.shape()
        );
        let m = x.numel() / i.max(1);
        let t = profile::timer(Phase::Forward, 2 * (m * o * i) as u64);
        let mut out = vec![0.0; m * o];
        let accumulate = if let Some(b) = bias {
            let bv = b.value();
            assert_eq!(bv.shape(), &[o], "linear: bias shape");
            for row in out.chunks_exact_mut(o) {
                row.copy_from_slice(bv.data());
            }
            true
        } else {
            false
        };
        matmul(
            &mut out,
            m,
            o,
            i,
            Operand::n(x.data()),
            Operand::t(w.data()),
            accumulate,
            gemm_par(self.g.par(), m, o, i),
        );
        drop(t);
        let mut shape = x.shape().to_vec();
        *shape.last_mut().expect("rank >= 1") = o;
        let y = Tensor::from_parts(shape, out);
        let op = || Linear {
            rows: m,
            inp: i,
            out: o,
        };
        match bias {
            Some(b) => self.g.push_op(y, &[self, weight, b], op),
            None => self.g.push_op(y, &[self, weight], op),
        }
    }
}
