//! The per-phase profile counts the FLOPs of each phase and only while enabled.

use vtlift_learning::nn::Conv2d;
use vtlift_learning::profile::{self, Phase};
use vtlift_learning::{Adam, AdamConfig, Graph, Par, ParamStore, Tensor};
use vtlift_rng::Rng;

fn step(ps: &mut ParamStore, opt: &mut Adam, conv: &Conv2d, w: vtlift_learning::ParamId) {
    let g = Graph::new(Par::Seq);
    let x = g.constant(Tensor::from_fn(&[3, 2, 9, 9], |i| (i as f32 * 0.3).sin()));
    let h = conv.forward(ps, x, true).flatten(1); // [3, 4·4·4]
    let y = h.linear(g.param(ps, w), None); // [3, 5]
    let mut grads = g.backward(y.square().mean());
    drop(g);
    ps.zero_grad();
    ps.accumulate(&mut grads);
    opt.step(ps).unwrap();
}

#[test]
fn phases_get_their_flops_only_while_enabled() {
    let mut rng = Rng::for_purpose(0, "profile-test");
    let mut ps = ParamStore::new();
    let conv = Conv2d::new(&mut ps, "conv", 2, 4, 3, 2, &mut rng);
    let w = ps.add("lin", Tensor::from_fn(&[5, 64], |i| i as f32 * 1e-3));
    let mut opt = Adam::new(AdamConfig::default(), &ps);
    profile::reset();
    step(&mut ps, &mut opt, &conv, w);
    assert!(profile::totals()
        .iter()
        .all(|t| t.flops == 0 && t.seconds == 0.0));
    profile::enable(true);
    step(&mut ps, &mut opt, &conv, w);
    profile::enable(false);
    let t = profile::totals();
    // conv 2→4, k3 s2 on 9×9 (16 output pixels), 3 images; linear 64→5 on 3 rows.
    let conv_flops = 2 * 3 * 4 * 18 * 16;
    let lin = 2 * 3 * 64 * 5;
    assert_eq!(t[Phase::Forward as usize].flops, conv_flops + lin);
    // The conv input is a constant: no input gradient for it.
    assert_eq!(t[Phase::InputGrad as usize].flops, lin);
    assert_eq!(t[Phase::WeightGrad as usize].flops, conv_flops + lin);
    assert_eq!(t[Phase::Optimizer as usize].flops, 0);
    assert!(t.iter().all(|p| p.seconds > 0.0), "{t:?}");
}
