//! Small learning problems that fail if forward, backward or the optimiser is wrong.

use vtlift_learning::nn::{dense, Activation, Conv2d, Linear};
use vtlift_learning::{Adam, AdamConfig, Graph, Par, ParamStore, Tensor};
use vtlift_rng::Rng;

#[test]
fn two_layer_mlp_fits_sine() {
    // 256 points on [−π, π], Linear(1, 32) → tanh → Linear(32, 1), full batch, Adam 1e-2.
    let mut rng = Rng::for_purpose(1, "sine");
    let mut ps = ParamStore::new();
    let net = dense(&mut ps, "net", 1, &[32], 1, Activation::Tanh, &mut rng);
    let n = 256;
    let xs = Tensor::from_fn(&[n, 1], |i| {
        -std::f32::consts::PI + 2.0 * std::f32::consts::PI * i as f32 / (n - 1) as f32
    });
    let ys = Tensor::from_fn(&[n, 1], |i| xs.data()[i].sin());
    let mut opt = Adam::new(
        AdamConfig {
            lr: 1e-2,
            ..AdamConfig::default()
        },
        &ps,
    );
    let mut last = f32::INFINITY;
    for _ in 0..1500 {
        let g = Graph::new(Par::Seq);
        let loss = net
            .forward(&ps, g.constant(xs.clone()))
            .mse_loss(g.constant(ys.clone()));
        last = loss.item();
        let mut grads = g.backward(loss);
        drop(g);
        ps.zero_grad();
        ps.accumulate(&mut grads);
        opt.step(&mut ps).unwrap();
    }
    // sin has variance 0.5 on this grid; a working fit gets far below 1e-3.
    assert!(last < 1e-3, "final MSE {last}");
}

/// Images 1×12×12: class 0 has horizontal stripes, class 1 vertical ones, random phase
/// and period 2–4, plus uniform noise of amplitude 0.5 (the stripes have amplitude 1).
fn stripes(n: usize, rng: &mut Rng) -> (Tensor, Tensor) {
    let mut x = vec![0.0f32; n * 144];
    let mut y = vec![0.0f32; n];
    for i in 0..n {
        let class = rng.index(2);
        let period = 2 + rng.index(3);
        let phase = rng.index(period);
        for r in 0..12 {
            for c in 0..12 {
                let k = if class == 0 { r } else { c };
                let on = (k + phase).is_multiple_of(period);
                x[i * 144 + r * 12 + c] = if on { 1.0 } else { 0.0 } + 0.5 * (rng.next_f32() - 0.5);
            }
        }
        y[i] = class as f32;
    }
    (
        Tensor::new(&[n, 1, 12, 12], x).unwrap(),
        Tensor::new(&[n, 1], y).unwrap(),
    )
}

#[test]
fn tiny_conv_net_separates_two_image_classes() {
    let mut rng = Rng::for_purpose(2, "stripes");
    let mut ps = ParamStore::new();
    let c1 = Conv2d::new(&mut ps, "c1", 1, 4, 3, 1, &mut rng);
    let c2 = Conv2d::new(&mut ps, "c2", 4, 4, 3, 2, &mut rng);
    let head = Linear::new(&mut ps, "head", 4 * 4 * 4, 1, &mut rng);
    fn forward<'g>(
        nets: &(Conv2d, Conv2d, Linear),
        g: &'g Graph,
        ps: &ParamStore,
        x: &Tensor,
    ) -> vtlift_learning::Var<'g> {
        let h = nets.0.forward(ps, g.constant(x.clone()), true);
        let h = nets.1.forward(ps, h, true);
        nets.2.forward(ps, h.flatten(1))
    }
    let nets = (c1, c2, head);
    let mut opt = Adam::new(
        AdamConfig {
            lr: 1e-2,
            ..AdamConfig::default()
        },
        &ps,
    );
    let mut data_rng = Rng::for_purpose(3, "stripes-data");
    for _ in 0..150 {
        let (x, y) = stripes(32, &mut data_rng);
        let g = Graph::new(Par::Seq);
        let loss = forward(&nets, &g, &ps, &x).bce_with_logits_loss(g.constant(y));
        let mut grads = g.backward(loss);
        drop(g);
        ps.zero_grad();
        ps.accumulate(&mut grads);
        opt.step(&mut ps).unwrap();
    }
    let (x, y) = stripes(400, &mut Rng::for_purpose(4, "stripes-test"));
    let g = Graph::no_grad(Par::Seq);
    let logits = forward(&nets, &g, &ps, &x).to_vec();
    let correct = logits
        .iter()
        .zip(y.data())
        .filter(|(l, t)| (**l > 0.0) == (**t > 0.5))
        .count();
    // Chance is 50%; the classes are separable by orientation.
    assert!(correct >= 380, "held-out accuracy {correct}/400");
}
