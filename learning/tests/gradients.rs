//! Finite-difference gradient checks of every differentiable operation and module.
//!
//! Unless a test says otherwise it uses [`Tolerance::default`]: central differences with
//! eps = 1e-2 on O(1) inputs in f32, pass when |a − n| ≤ 2e-4 + 2e-3·max(|a|, |n|). The
//! projection trick of `gradcheck` makes unaffected outputs cancel exactly, so f32 rounding
//! contributes ~5e-6 relative; truncation (eps²·f'''/6) ~2e-5. Inputs are kept away from
//! kinks (ReLU at 0, clamp bounds, |d| = β of Huber, ties of min/max) by more than eps.

// `&[x.clone()]` reads better than `std::slice::from_ref(&x)` next to multi-input checks.
#![allow(clippy::cloned_ref_to_slice_refs)]

use vtlift_learning::gradcheck::{check, check_params, Tolerance};
use vtlift_learning::nn::{self, Activation};
use vtlift_learning::{
    gaussian_log_prob, Graph, ImageBatch, ImageShift, ParamStore, PixelMap, Tensor, Var,
};
use vtlift_rng::Rng;

fn rand(shape: &[usize], lo: f64, hi: f64, seed: u64) -> Tensor {
    let mut r = Rng::for_purpose(seed, "gradients-test");
    Tensor::from_fn(shape, |_| r.uniform(lo, hi) as f32)
}

/// Values in ±[0.1, 1.5]: away from 0 by more than eps.
fn away_from_zero(shape: &[usize], seed: u64) -> Tensor {
    let mut r = Rng::for_purpose(seed, "away");
    Tensor::from_fn(shape, |_| {
        let m = r.uniform(0.1, 1.5) as f32;
        if r.next_f64() < 0.5 {
            -m
        } else {
            m
        }
    })
}

fn ok(res: Result<vtlift_learning::gradcheck::Worst, String>) {
    if let Err(e) = res {
        panic!("{e}");
    }
}

fn unary(f: for<'g> fn(Var<'g>) -> Var<'g>, x: Tensor) {
    ok(check(&[x], Tolerance::default(), |_, v| f(v[0])));
}

#[test]
fn broadcasting_arithmetic() {
    let a = rand(&[3, 4], -1.0, 1.0, 1);
    for b in [
        rand(&[4], 0.5, 1.5, 2),
        rand(&[3, 1], 0.5, 1.5, 3),
        rand(&[], 0.5, 1.5, 4),
        rand(&[3, 4], 0.5, 1.5, 5),
    ] {
        let inputs = [a.clone(), b];
        ok(check(&inputs, Tolerance::default(), |_, v| v[0] + v[1]));
        ok(check(&inputs, Tolerance::default(), |_, v| v[0] - v[1]));
        ok(check(&inputs, Tolerance::default(), |_, v| v[0] * v[1]));
        ok(check(&inputs, Tolerance::default(), |_, v| v[0] / v[1]));
        ok(check(&inputs, Tolerance::default(), |_, v| {
            v[1] / v[0].add_scalar(3.0)
        }));
    }
    // 3-D general broadcasting: [2, 1, 3] with [4, 1].
    let inputs = [rand(&[2, 1, 3], -1.0, 1.0, 6), rand(&[4, 1], -1.0, 1.0, 7)];
    ok(check(&inputs, Tolerance::default(), |_, v| v[0] * v[1]));
}

#[test]
fn minimum_and_maximum() {
    // a in [-1, -0.1] ∪ ... : make |a - b| > 0.1 everywhere.
    let a = rand(&[5, 3], -1.0, 1.0, 8);
    let b = Tensor::from_fn(&[5, 3], |i| {
        a.data()[i] + if i % 2 == 0 { 0.3 } else { -0.3 }
    });
    ok(check(
        &[a.clone(), b.clone()],
        Tolerance::default(),
        |_, v| v[0].minimum(v[1]),
    ));
    ok(check(&[a, b], Tolerance::default(), |_, v| {
        v[0].maximum(v[1])
    }));
    // Ties share the gradient evenly.
    let g = Graph::new(vtlift_learning::Par::Seq);
    let x = g.variable(Tensor::new(&[2], vec![1.0, 2.0]).unwrap());
    let y = g.variable(Tensor::new(&[2], vec![1.0, 3.0]).unwrap());
    let grads = g.backward(x.minimum(y).sum());
    assert_eq!(grads.of(x).unwrap().data(), &[0.5, 1.0]);
    assert_eq!(grads.of(y).unwrap().data(), &[0.5, 0.0]);
}

#[test]
fn reductions() {
    let x = rand(&[2, 3, 4], -1.0, 1.0, 9);
    let inputs = [x];
    ok(check(&inputs, Tolerance::default(), |_, v| v[0].sum()));
    ok(check(&inputs, Tolerance::default(), |_, v| v[0].mean()));
    for axis in [0isize, 1, -1] {
        for keep in [false, true] {
            ok(check(&inputs, Tolerance::default(), |_, v| {
                v[0].sum_axis(axis, keep)
            }));
            ok(check(&inputs, Tolerance::default(), |_, v| {
                v[0].mean_axis(axis, keep)
            }));
        }
    }
}

#[test]
fn shape_operations() {
    let a = rand(&[2, 3, 4], -1.0, 1.0, 10);
    let b = rand(&[2, 5, 4], -1.0, 1.0, 11);
    ok(check(&[a.clone()], Tolerance::default(), |_, v| {
        v[0].reshape(&[4, 6]).mul_scalar(2.0)
    }));
    ok(check(&[a.clone()], Tolerance::default(), |_, v| {
        v[0].flatten(1)
    }));
    ok(check(
        &[a.clone(), b.clone()],
        Tolerance::default(),
        |g, v| g.concat(&[v[0], v[1]], 1),
    ));
    ok(check(
        &[a.clone(), a.clone()],
        Tolerance::default(),
        |g, v| g.concat(&[v[0], v[1].square()], -1),
    ));
    ok(check(
        &[a.clone(), a.clone()],
        Tolerance::default(),
        |g, v| g.stack(&[v[0], v[1]], 1),
    ));
    ok(check(&[b.clone()], Tolerance::default(), |_, v| {
        v[0].narrow(1, 1, 3)
    }));
    ok(check(&[b.clone()], Tolerance::default(), |_, v| {
        let parts = v[0].split(1, &[2, 3]);
        parts[0].sum_axis(1, false) * parts[1].narrow(1, 0, 1).reshape(&[2, 4])
    }));
    ok(check(&[b], Tolerance::default(), |_, v| {
        v[0].gather_rows(&[1, 0, 1, 1])
    }));
}

#[test]
fn elementwise_functions() {
    let x = away_from_zero(&[4, 5], 12);
    unary(|v| -v, x.clone());
    unary(|v| v.exp(), x.clone());
    unary(|v| v.abs().log(), x.clone());
    unary(|v| v.relu(), x.clone());
    unary(|v| v.elu(), x.clone());
    unary(|v| v.mish(), x.clone());
    unary(|v| v.tanh(), x.clone());
    unary(|v| v.sigmoid(), x.clone());
    unary(|v| v.square(), x.clone());
    unary(|v| v.abs(), x.clone());
    unary(|v| v.abs().sqrt(), x.clone());
    unary(
        |v| {
            v.add_scalar(0.3)
                .sub_scalar(0.1)
                .mul_scalar(-1.7)
                .div_scalar(0.4)
        },
        x.clone(),
    );
    // clamp bounds at ±0.05 lie between the ±[0.1, 1.5] values: the interior is not tested
    // by those; use a shifted copy with bounds [-1.05, 0.95].
    unary(|v| v.clamp(-1.05, 0.95), x.clone());
    unary(|v| v.clamp(-0.05, 0.05), x);
    // Mish and ELU over a wide range, including large inputs.
    let wide = Tensor::from_fn(&[40], |i| -12.0 + 0.61 * i as f32 + 0.013);
    unary(|v| v.mish(), wide.clone());
    unary(|v| v.elu(), wide.clone());
    unary(|v| v.sigmoid(), wide.clone());
    unary(|v| v.tanh(), wide);
}

#[test]
fn group_softmax_and_layer_norm() {
    let x = rand(&[3, 16], -2.0, 2.0, 13);
    ok(check(&[x.clone()], Tolerance::default(), |_, v| {
        v[0].softmax_groups(8)
    }));
    ok(check(&[x.clone()], Tolerance::default(), |_, v| {
        v[0].softmax_groups(4)
    }));
    ok(check(&[x.clone()], Tolerance::default(), |_, v| {
        v[0].softmax()
    }));
    let w = rand(&[16], 0.5, 1.5, 14);
    let b = rand(&[16], -0.5, 0.5, 15);
    // LayerNorm amplifies by 1/σ ≈ 0.9 for this input; default tolerances apply.
    ok(check(&[x, w, b], Tolerance::default(), |_, v| {
        v[0].layer_norm(v[1], v[2], 1e-5)
    }));
    let x3 = rand(&[2, 3, 8], -1.0, 1.0, 16);
    ok(check(
        &[x3, rand(&[8], 0.5, 1.5, 17), rand(&[8], -0.5, 0.5, 18)],
        Tolerance::default(),
        |_, v| v[0].layer_norm(v[1], v[2], 1e-5).softmax_groups(8),
    ));
}

#[test]
fn products() {
    let a = rand(&[3, 5], -1.0, 1.0, 19);
    let b = rand(&[5, 4], -1.0, 1.0, 20);
    ok(check(&[a, b], Tolerance::default(), |_, v| {
        v[0].matmul(v[1])
    }));
    let x = rand(&[2, 3, 5], -1.0, 1.0, 21);
    let w = rand(&[4, 5], -1.0, 1.0, 22);
    let bias = rand(&[4], -1.0, 1.0, 23);
    ok(check(
        &[x.clone(), w.clone(), bias],
        Tolerance::default(),
        |_, v| v[0].linear(v[1], Some(v[2])),
    ));
    ok(check(&[x, w], Tolerance::default(), |_, v| {
        v[0].linear(v[1], None)
    }));
}

#[test]
fn convolutions_with_stride() {
    for &(cin, h, cout, k, s) in &[
        (3usize, 9usize, 4usize, 3usize, 2usize),
        (2, 7, 17, 3, 1),
        (2, 11, 3, 5, 2),
        (1, 6, 2, 2, 3),
    ] {
        let x = rand(
            &[if cin == 16 || h > 12 { 1 } else { 2 }, cin, h, h],
            -1.0,
            1.0,
            24,
        );
        let w = rand(&[cout, cin, k, k], -0.5, 0.5, 25);
        let b = rand(&[cout], -0.5, 0.5, 26);
        ok(check(
            &[x.clone(), w.clone(), b.clone()],
            Tolerance::default(),
            |_, v| v[0].conv2d(v[1], Some(v[2]), s),
        ));
        ok(check(
            &[x.clone(), w.clone()],
            Tolerance::default(),
            |_, v| v[0].conv2d(v[1], None, s),
        ));
    }
    // Fused ReLU: a positive bias keeps pre-activations away from 0 for most outputs;
    // check against the unfused composition element for element and by differences.
    let x = rand(&[2, 3, 9, 9], -1.0, 1.0, 27);
    let w = rand(&[5, 3, 3, 3], -0.5, 0.5, 28);
    let b = rand(&[5], -0.5, 0.5, 29);
    let g = Graph::new(vtlift_learning::Par::Seq);
    let (xv, wv, bv) = (
        g.variable(x.clone()),
        g.variable(w.clone()),
        g.variable(b.clone()),
    );
    let fused = xv.conv2d_relu(wv, Some(bv), 2);
    let plain = xv.conv2d(wv, Some(bv), 2).relu();
    assert_eq!(fused.to_vec(), plain.to_vec());
    let loss = (fused - plain.detach()).square().sum() + fused.sum() - plain.sum();
    let grads = g.backward(loss);
    // d/dθ [Σ fused − Σ plain] = 0 exactly when the fused backward equals ReLU∘conv's.
    for v in [xv, wv, bv] {
        assert!(grads.of(v).unwrap().data().iter().all(|d| d.abs() < 1e-5));
    }
}

/// `conv2d_pixels` equals shifting and scaling by hand followed by an f32 convolution.
fn pixels_match_manual(
    n: usize,
    c: usize,
    hw: usize,
    k: usize,
    stride: usize,
    pad: usize,
    seed: u64,
) {
    let mut r = Rng::for_purpose(seed, "pixels-manual");
    let bytes: Vec<u8> = (0..n * c * hw * hw).map(|_| r.below(256) as u8).collect();
    let images = ImageBatch::new([n, c, hw, hw], bytes).unwrap();
    let shift = ImageShift::random(n, pad, &mut r);
    let pixels = PixelMap {
        divisor: 255.0,
        offset: -0.5,
        shift: Some(shift.clone()),
    };
    let mut manual = vec![0.0f32; n * c * hw * hw];
    for i in 0..n {
        let [dx, dy] = shift.shifts[i];
        for ch in 0..c {
            for y in 0..hw {
                for x in 0..hw {
                    let sy = (y as isize + dy as isize - pad as isize).clamp(0, hw as isize - 1)
                        as usize;
                    let sx = (x as isize + dx as isize - pad as isize).clamp(0, hw as isize - 1)
                        as usize;
                    manual[((i * c + ch) * hw + y) * hw + x] =
                        images.data()[((i * c + ch) * hw + sy) * hw + sx] as f32 / 255.0 - 0.5;
                }
            }
        }
    }
    let w = rand(&[4, c, k, k], -0.5, 0.5, seed + 1);
    let b = rand(&[4], -0.5, 0.5, seed + 2);
    let g = Graph::no_grad(vtlift_learning::Par::Seq);
    let (wv, bv) = (g.constant(w), g.constant(b));
    let a = g.conv2d_pixels(&images, &pixels, wv, Some(bv), stride, true);
    let m = g
        .constant(Tensor::new(&[n, c, hw, hw], manual).unwrap())
        .conv2d_relu(wv, Some(bv), stride);
    assert_eq!(a.to_vec(), m.to_vec());
}

#[test]
fn pixel_convolution_equals_manual_shift_then_convolution() {
    pixels_match_manual(2, 3, 10, 3, 2, 2, 40);
    // Wide outputs (≥ 12 columns), odd and even widths, both strides.
    pixels_match_manual(3, 9, 64, 7, 2, 3, 41);
    pixels_match_manual(2, 2, 31, 5, 2, 3, 42);
    pixels_match_manual(2, 2, 20, 3, 1, 1, 43);
}

#[test]
fn pixel_convolution_weight_gradients_with_shift() {
    let mut r = Rng::for_purpose(30, "pixels");
    let bytes: Vec<u8> = (0..2 * 3 * 10 * 10).map(|_| r.below(256) as u8).collect();
    let images = ImageBatch::new([2, 3, 10, 10], bytes).unwrap();
    let shift = ImageShift {
        pad: 2,
        shifts: vec![[0, 4], [3, 1]],
    };
    let pixels = PixelMap {
        divisor: 255.0,
        offset: -0.5,
        shift: Some(shift.clone()),
    };
    let w = rand(&[4, 3, 3, 3], -0.5, 0.5, 31);
    let b = rand(&[4], -0.5, 0.5, 32);
    ok(check(
        &[w.clone(), b.clone()],
        Tolerance::default(),
        |g, v| g.conv2d_pixels(&images, &pixels, v[0], Some(v[1]), 2, false),
    ));
    // The same as shifting and scaling by hand, then an f32 convolution.
    let mut manual = vec![0.0f32; 2 * 3 * 100];
    for n in 0..2 {
        let [dx, dy] = shift.shifts[n];
        for c in 0..3 {
            for y in 0..10 {
                for x in 0..10 {
                    let sy = (y as isize + dy as isize - 2).clamp(0, 9) as usize;
                    let sx = (x as isize + dx as isize - 2).clamp(0, 9) as usize;
                    manual[((n * 3 + c) * 10 + y) * 10 + x] =
                        images.data()[((n * 3 + c) * 10 + sy) * 10 + sx] as f32 / 255.0 - 0.5;
                }
            }
        }
    }
    let g = Graph::no_grad(vtlift_learning::Par::Seq);
    let (wv, bv) = (g.constant(w), g.constant(b));
    let a = g.conv2d_pixels(&images, &pixels, wv, Some(bv), 2, true);
    let m = g
        .constant(Tensor::new(&[2, 3, 10, 10], manual).unwrap())
        .conv2d_relu(wv, Some(bv), 2);
    assert_eq!(a.to_vec(), m.to_vec());
}

#[test]
fn losses() {
    // Huber: residuals in ±[0.1, 1.5] relative to beta = 1 would cross |d| = 1; use
    // predictions with |d| in [0.1, 0.8] ∪ [1.2, 2].
    let t = rand(&[12], -1.0, 1.0, 33);
    let d: Vec<f32> = (0..12)
        .map(|i| [0.3f32, -0.7, 1.5, -1.9][i % 4] + 0.01 * i as f32)
        .collect();
    let p = Tensor::from_fn(&[12], |i| t.data()[i] + d[i]);
    ok(check(
        &[p.clone(), t.clone()],
        Tolerance::default(),
        |_, v| v[0].huber_elementwise(v[1], 1.0),
    ));
    ok(check(
        &[p.clone(), t.clone()],
        Tolerance::default(),
        |_, v| v[0].huber_loss(v[1]),
    ));
    ok(check(
        &[p.clone(), t.clone()],
        Tolerance::default(),
        |_, v| v[0].mse_loss(v[1]),
    ));
    let targets = Tensor::from_fn(&[12], |i| (i % 3) as f32 * 0.5);
    ok(check(
        &[p.clone(), targets],
        Tolerance::default(),
        |_, v| v[0].bce_with_logits_loss(v[1]),
    ));
    ok(check(
        &[Tensor::from_fn(&[12], |i| d[i])],
        Tolerance::default(),
        |_, v| v[0].expectile_loss(0.7),
    ));
    // Gaussian log-likelihood with learned log-std, [N, A] against [A].
    let x = rand(&[5, 2], -1.0, 1.0, 34);
    let mean = rand(&[5, 2], -1.0, 1.0, 35);
    let log_std = rand(&[2], -1.0, 0.5, 36);
    ok(check(&[x, mean, log_std], Tolerance::default(), |_, v| {
        gaussian_log_prob(v[0], v[1], v[2]).sum_axis(-1, false)
    }));
    // Known values.
    let g = Graph::no_grad(vtlift_learning::Par::Seq);
    let c = |v: Vec<f32>| g.constant(Tensor::new(&[v.len()], v).unwrap());
    assert!(
        (c(vec![0.5, 3.0]).huber_loss(c(vec![0.0, 0.0])).item() - (0.125 + 2.5) / 2.0).abs() < 1e-6
    );
    let bce = c(vec![0.0]).bce_with_logits_loss(c(vec![1.0])).item();
    assert!((bce - std::f32::consts::LN_2).abs() < 1e-6);
    assert!(
        (c(vec![2.0, -2.0]).expectile_loss(0.7).item() - (0.7 * 4.0 + 0.3 * 4.0) / 2.0).abs()
            < 1e-6
    );
}

#[test]
fn modules_route_parameter_gradients() {
    let mut rng = Rng::for_purpose(37, "modules");
    let mut ps = ParamStore::new();
    let lin = nn::Linear::new(&mut ps, "lin", 5, 4, &mut rng);
    let ln = nn::LayerNorm::new(&mut ps, "ln", 4);
    let normed = nn::NormedLinear::new(&mut ps, "nl", 4, 8, Activation::Mish, &mut rng);
    let m = nn::mlp(
        &mut ps,
        "mlp",
        8,
        &[6],
        8,
        Some(Activation::SimNorm(4)),
        &mut rng,
    );
    let d = nn::dense(&mut ps, "dense", 8, &[5], 3, Activation::Elu, &mut rng);
    let x = rand(&[3, 5], -1.0, 1.0, 38);
    // A five-layer chain through a LayerNorm of width 4 has large third derivatives: the
    // O(eps²) truncation error at eps = 1e-2 reaches 1% (it falls as eps², checked by hand),
    // so this test uses eps = 3e-3 and rtol = 5e-3.
    let tol = Tolerance {
        eps: 3e-3,
        rtol: 5e-3,
        atol: 2e-4,
    };
    ok(check_params(&mut ps, tol, |g, ps| {
        let h = lin.forward(ps, g.constant(x.clone()));
        let h = ln.forward(ps, h);
        let h = normed.forward(ps, h);
        let h = m.forward(ps, h);
        d.forward(ps, h)
    }));
    let mut ps = ParamStore::new();
    let conv = nn::Conv2d::new(&mut ps, "conv", 2, 3, 3, 2, &mut rng);
    let xi = rand(&[2, 2, 7, 7], -1.0, 1.0, 39);
    ok(check_params(&mut ps, Tolerance::default(), |g, ps| {
        conv.forward(ps, g.constant(xi.clone()), false)
    }));
}
