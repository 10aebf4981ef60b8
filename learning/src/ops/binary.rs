//! Broadcasting element-wise binary operations: `+ − × ÷`, minimum and maximum.

use crate::graph::{BackwardCtx, Op, Var};
use crate::ops::broadcast::{broadcast_shape, reduce_to, Bcast};
use crate::tensor::{numel, Tensor};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
}

fn map2(a: &Bcast<'_>, b: &Bcast<'_>, n: usize, f: impl Fn(f32, f32) -> f32) -> Vec<f32> {
    if a.is_same() && b.is_same() {
        a.data()
            .iter()
            .zip(b.data())
            .map(|(&x, &y)| f(x, y))
            .collect()
    } else {
        (0..n).map(|i| f(a.get(i), b.get(i))).collect()
    }
}

fn map3(g: &[f32], a: &Bcast<'_>, b: &Bcast<'_>, f: impl Fn(f32, f32, f32) -> f32) -> Vec<f32> {
    if a.is_same() && b.is_same() {
        g.iter()
            .zip(a.data().iter().zip(b.data()))
            .map(|(&g, (&x, &y))| f(g, x, y))
            .collect()
    } else {
        g.iter()
            .enumerate()
            .map(|(i, &g)| f(g, a.get(i), b.get(i)))
            .collect()
    }
}

fn forward(kind: Kind, a: &Tensor, b: &Tensor) -> Tensor {
    let shape = broadcast_shape(a.shape(), b.shape()).unwrap_or_else(|| {
        panic!(
            "{kind:?}: shapes {:?} and {:?} do not broadcast",
            a.shape(),
            b.shape()
        )
    });
    let n = numel(&shape);
    let (ba, bb) = (Bcast::new(a, &shape), Bcast::new(b, &shape));
    let data = match kind {
        Kind::Add => map2(&ba, &bb, n, |x, y| x + y),
        Kind::Sub => map2(&ba, &bb, n, |x, y| x - y),
        Kind::Mul => map2(&ba, &bb, n, |x, y| x * y),
        Kind::Div => map2(&ba, &bb, n, |x, y| x / y),
        Kind::Min => map2(&ba, &bb, n, |x, y| if y < x { y } else { x }),
        Kind::Max => map2(&ba, &bb, n, |x, y| if y > x { y } else { x }),
    };
    Tensor::from_parts(shape, data)
}

struct Binary(Kind);

impl Op for Binary {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (a, b, gy) = (ctx.inputs[0], ctx.inputs[1], &ctx.grad);
        let shape = gy.shape().to_vec();
        let (ba, bb) = (Bcast::new(a, &shape), Bcast::new(b, &shape));
        let g = gy.data();
        let make = |need: bool, v: Option<Vec<f32>>, to: &[usize]| -> Option<Tensor> {
            need.then(|| match v {
                Some(v) => reduce_to(&Tensor::from_parts(shape.clone(), v), to),
                None => reduce_to(gy, to),
            })
        };
        let (na, nb) = (ctx.needs[0], ctx.needs[1]);
        let (va, vb): (Option<Vec<f32>>, Option<Vec<f32>>) = match self.0 {
            Kind::Add => (None, None),
            Kind::Sub => (None, nb.then(|| g.iter().map(|v| -v).collect())),
            Kind::Mul => (
                na.then(|| map3(g, &ba, &bb, |g, _, y| g * y)),
                nb.then(|| map3(g, &ba, &bb, |g, x, _| g * x)),
            ),
            Kind::Div => (
                na.then(|| map3(g, &ba, &bb, |g, _, y| g / y)),
                nb.then(|| map3(g, &ba, &bb, |g, x, y| -g * x / (y * y))),
            ),
            // Ties split the gradient evenly, as PyTorch does.
            Kind::Min | Kind::Max => {
                let pick_a = |x: f32, y: f32| if self.0 == Kind::Min { x < y } else { x > y };
                (
                    na.then(|| {
                        map3(g, &ba, &bb, |g, x, y| {
                            if x == y {
                                0.5 * g
                            } else if pick_a(x, y) {
                                g
                            } else {
                                0.0
                            }
                        })
                    }),
                    nb.then(|| {
                        map3(g, &ba, &bb, |g, x, y| {
                            if x == y {
                                0.5 * g
                            } else if pick_a(x, y) {
                                0.0
                            } else {
                                g
                            }
                        })
                    }),
                )
            }
        };
        vec![make(na, va, a.shape()), make(nb, vb, b.shape())]
    }
}

fn binary<'g>(kind: Kind, a: Var<'g>, b: Var<'g>) -> Var<'g> {
    let y = forward(kind, &a.value(), &b.value());
    a.g.push_op(y, &[a, b], || Binary(kind))
}

impl<'g> Var<'g> {
    /// Element-wise minimum with broadcasting (ties share the gradient).
    pub fn minimum(self, other: Var<'g>) -> Var<'g> {
        binary(Kind::Min, self, other)
    }
    /// Element-wise maximum with broadcasting (ties share the gradient).
    pub fn maximum(self, other: Var<'g>) -> Var<'g> {
        binary(Kind::Max, self, other)
    }
}

macro_rules! operator {
    ($tr:ident, $m:ident, $kind:expr, $scalar:ident) => {
        impl<'g> std::ops::$tr for Var<'g> {
            type Output = Var<'g>;
            fn $m(self, rhs: Var<'g>) -> Var<'g> {
                binary($kind, self, rhs)
            }
        }
        impl<'g> std::ops::$tr<f32> for Var<'g> {
            type Output = Var<'g>;
            fn $m(self, rhs: f32) -> Var<'g> {
                self.$scalar(rhs)
            }
        }
    };
}

operator!(Add, add, Kind::Add, add_scalar);
operator!(Sub, sub, Kind::Sub, sub_scalar);
operator!(Mul, mul, Kind::Mul, mul_scalar);
operator!(Div, div, Kind::Div, div_scalar);
