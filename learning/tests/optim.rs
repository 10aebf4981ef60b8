//! Optimisers, clipping and EMA against hand-computed values.

use vtlift_learning::optim::{clip_grad_norm, ema_update, grad_norm};
use vtlift_learning::{Adam, AdamConfig, Graph, Par, ParamStore, Tensor};

/// Loss `p0² + 3·p1` on two scalar parameters: gradient `[2·p0, 3]`.
fn two_param_steps(mut opt: impl FnMut(&mut ParamStore), steps: usize) -> [f32; 2] {
    let mut ps = ParamStore::new();
    let a = ps.add("a", Tensor::scalar(1.0));
    let b = ps.add("b", Tensor::scalar(-2.0));
    for _ in 0..steps {
        let g = Graph::new(Par::Seq);
        let (pa, pb) = (g.param(&ps, a), g.param(&ps, b));
        let loss = pa.square() + pb.mul_scalar(3.0);
        let mut grads = g.backward(loss);
        drop(g);
        ps.zero_grad();
        assert_eq!(ps.accumulate(&mut grads), 2);
        opt(&mut ps);
    }
    [ps.value(a).data()[0], ps.value(b).data()[0]]
}

fn close(got: [f32; 2], want: [f64; 2]) {
    for i in 0..2 {
        // f32 arithmetic on O(1) values over two steps: 1e-6 absolute.
        assert!(
            (got[i] as f64 - want[i]).abs() < 1e-6,
            "param {i}: {} vs {}",
            got[i],
            want[i]
        );
    }
}

#[test]
fn adam_and_adamw_match_hand_computed_updates() {
    // Two steps at lr 0.1. Step 1 moves each parameter by lr·sign(g) (bias-corrected
    // m̂ = g, v̂ = g²). Step 2 for p0 (g = 1.8): m = 0.9·0.2 + 0.1·1.8 = 0.36,
    // v = 0.999·0.004 + 0.001·3.24 = 0.007236, m̂ = 0.36/0.19, v̂ = 0.007236/0.001999,
    // p0 = 0.9 − 0.1·m̂/√v̂ = 0.80041223; p1 has a constant gradient and moves 0.1 per step.
    let cfg = AdamConfig {
        lr: 0.1,
        ..AdamConfig::default()
    };
    let mut opt: Option<Adam> = None;
    let got = two_param_steps(
        |ps| {
            opt.get_or_insert_with(|| Adam::new(cfg, ps))
                .step(ps)
                .unwrap()
        },
        2,
    );
    close(got, [0.800_412_228_691_792_7, -2.2]);
    // Adam with L2 weight decay 0.5: g ← g + 0.5·p.
    let cfg_wd = AdamConfig {
        weight_decay: 0.5,
        ..cfg
    };
    let mut opt: Option<Adam> = None;
    let got = two_param_steps(
        |ps| {
            opt.get_or_insert_with(|| Adam::new(cfg_wd, ps))
                .step(ps)
                .unwrap()
        },
        2,
    );
    close(got, [0.800_412_228_487_683_8, -2.199_926_004_165_601_7]);
    // AdamW: p ← p·(1 − lr·λ) = 0.95·p before the Adam step; step 1: p0 = 0.95 − 0.1,
    // p1 = −1.9 − 0.1; step 2 for p0 (g = 1.7): m = 0.35, v = 0.006886,
    // p0 = 0.85·0.95 − 0.1·(0.35/0.19)/√(0.006886/0.001999) = 0.70824844.
    let mut opt: Option<Adam> = None;
    let got = two_param_steps(
        |ps| {
            opt.get_or_insert_with(|| Adam::adamw(cfg_wd, ps))
                .step(ps)
                .unwrap()
        },
        2,
    );
    close(got, [0.708_248_443_359_745_3, -2.0]);
}

#[test]
fn learning_rate_changes_take_effect_and_frozen_params_stay() {
    let mut ps = ParamStore::new();
    let a = ps.add("a", Tensor::scalar(1.0));
    let b = ps.add("b", Tensor::scalar(1.0));
    ps.set_frozen(b, true);
    let mut opt = Adam::new(
        AdamConfig {
            lr: 0.1,
            ..AdamConfig::default()
        },
        &ps,
    );
    for lr in [0.1f32, 0.01] {
        opt.set_lr(lr);
        let before = ps.value(a).data()[0];
        let g = Graph::new(Par::Seq);
        let loss = g.param(&ps, a).mul_scalar(2.0) + g.param(&ps, b).mul_scalar(5.0);
        let mut grads = g.backward(loss);
        drop(g);
        ps.zero_grad();
        assert_eq!(
            ps.accumulate(&mut grads),
            1,
            "frozen parameter gets no gradient"
        );
        opt.step(&mut ps).unwrap();
        // Constant gradient: each Adam step moves by lr (up to eps).
        assert!((before - ps.value(a).data()[0] - lr).abs() < 1e-6);
    }
    assert_eq!(ps.value(b).data()[0], 1.0);
    assert_eq!(opt.step_count(0), 2);
    assert_eq!(opt.step_count(1), 0);
}

#[test]
fn clipping_follows_torch_semantics() {
    let mut ps = ParamStore::new();
    let a = ps.add("a", Tensor::zeros(&[2]));
    let b = ps.add("b", Tensor::zeros(&[1]));
    let g = Graph::new(Par::Seq);
    // Gradients [3, 0] and [4]: global norm 5.
    let loss = (g.param(&ps, a) * g.constant(Tensor::new(&[2], vec![3.0, 0.0]).unwrap())).sum()
        + g.param(&ps, b).mul_scalar(4.0).sum();
    let mut grads = g.backward(loss);
    drop(g);
    ps.accumulate(&mut grads);
    assert!((grad_norm(&ps) - 5.0).abs() < 1e-6);
    // Above the norm: untouched.
    assert!((clip_grad_norm(&mut ps, 10.0, true).unwrap() - 5.0).abs() < 1e-6);
    assert_eq!(ps.grad(b).unwrap().data(), &[4.0]);
    // Below: scaled by max/(norm + 1e-6).
    let n = clip_grad_norm(&mut ps, 1.0, true).unwrap();
    assert!((n - 5.0).abs() < 1e-6);
    let s = 1.0 / (5.0 + 1e-6);
    assert!((ps.grad(a).unwrap().data()[0] - 3.0 * s).abs() < 1e-6);
    assert!((ps.grad(b).unwrap().data()[0] - 4.0 * s).abs() < 1e-6);
    assert!((grad_norm(&ps) - 1.0).abs() < 1e-5);
    // Non-finite norms are an error when asked for.
    ps.grad_mut(a).unwrap().data_mut()[0] = f32::NAN;
    assert!(clip_grad_norm(&mut ps, 1.0, true).is_err());
}

#[test]
fn ema_lerps_towards_source_and_checks_layout() {
    let mut src = ParamStore::new();
    let a = src.add("a", Tensor::new(&[2], vec![1.0, 2.0]).unwrap());
    let mut tgt = src.clone();
    tgt.set_value(a, Tensor::new(&[2], vec![0.0, 0.0]).unwrap())
        .unwrap();
    ema_update(&mut tgt, &src, 0.25).unwrap();
    assert_eq!(tgt.value(a).data(), &[0.25, 0.5]);
    ema_update(&mut tgt, &src, 0.75).unwrap();
    // w ≥ 0.5 uses end − (end − start)(1 − w): 1 − 0.75·0.25 = 0.8125.
    assert_eq!(tgt.value(a).data(), &[0.8125, 1.625]);
    // The clone is independent and a graph on it routes no gradient to the source.
    assert_eq!(src.value(a).data(), &[1.0, 2.0]);
    let g = Graph::new(Par::Seq);
    let mut grads = g.backward(g.param(&tgt, a).sum());
    assert_eq!(src.accumulate(&mut grads), 0);
    assert_eq!(tgt.accumulate(&mut grads), 1);
    let mut other = ParamStore::new();
    other.add("b", Tensor::zeros(&[2]));
    assert!(ema_update(&mut other, &src, 0.1).is_err());
}
