//! Same seed, same thread count → bit-identical parameters after training.

use vtlift_learning::kernels::simd::{self, Level};
use vtlift_learning::nn::{mlp, Activation, Conv2d};
use vtlift_learning::{
    clip_grad_norm, Adam, AdamConfig, Graph, ImageBatch, ImageShift, Par, ParamStore, PixelMap,
    Tensor,
};
use vtlift_rng::Rng;

/// A few AdamW steps of a pixel conv + TD-MPC2 mlp with ShiftAug, batch 12 (several
/// gradient blocks, parallel kernels), returning all parameter bits.
fn train(seed: u64, par: Par) -> Vec<u32> {
    let mut rng = Rng::for_purpose(seed, "determinism/init");
    let mut ps = ParamStore::new();
    // 64×64 → 29×29 with k7 s2 as the study's first layer (wide forward kernel), then a
    // k5 s2 layer with an input gradient.
    let conv = Conv2d::new(&mut ps, "conv", 3, 16, 7, 2, &mut rng);
    let conv2 = Conv2d::new(&mut ps, "conv2", 16, 16, 5, 2, &mut rng);
    let head = mlp(
        &mut ps,
        "head",
        16 * 13 * 13,
        &[64],
        16,
        Some(Activation::SimNorm(8)),
        &mut rng,
    );
    let mut opt = Adam::adamw(
        AdamConfig {
            lr: 1e-3,
            weight_decay: 1e-4,
            ..AdamConfig::default()
        },
        &ps,
    );
    let mut data = Rng::for_purpose(seed, "determinism/data");
    for _ in 0..4 {
        let n = 12;
        let bytes: Vec<u8> = (0..n * 3 * 64 * 64)
            .map(|_| data.below(256) as u8)
            .collect();
        let images = ImageBatch::new([n, 3, 64, 64], bytes).unwrap();
        let pixels = PixelMap {
            shift: Some(ImageShift::random(n, 2, &mut data)),
            ..PixelMap::tdmpc2()
        };
        let target = Tensor::from_fn(&[n, 16], |_| data.next_f32() / 8.0);
        let g = Graph::new(par);
        let h = conv.forward_pixels(&g, &ps, &images, &pixels, true);
        let h = conv2.forward(&ps, h, true).flatten(1);
        let loss = head.forward(&ps, h).mse_loss(g.constant(target));
        let mut grads = g.backward(loss);
        drop(g);
        ps.zero_grad();
        ps.accumulate(&mut grads);
        clip_grad_norm(&mut ps, 1.0, true).unwrap();
        opt.step(&mut ps).unwrap();
    }
    ps.ids()
        .flat_map(|id| {
            ps.value(id)
                .data()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn identical_trainings_give_identical_bits() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let (a, b) = pool.install(|| (train(7, Par::rayon(2)), train(7, Par::rayon(2))));
    assert_eq!(a, b);
    let seq = train(7, Par::Seq);
    assert_eq!(seq, train(7, Par::Seq));
    // A different seed gives different parameters (the test can fail).
    assert_ne!(a, pool.install(|| train(8, Par::rayon(2))));
    // Our kernels split work so that the thread count does not matter either.
    assert_eq!(a, seq, "parallel and sequential runs differ");
}

/// The promise of `kernels::simd`: bits are reproducible, and independent of the thread
/// count, on each level (every thread of the pool forced to it).
#[test]
fn every_level_is_deterministic_and_thread_count_independent() {
    let mut runs = Vec::new();
    for level in Level::ALL {
        if !simd::runs_here(level, &format!("determinism at {level:?}")) {
            continue;
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .start_handler(move |_| simd::set_thread_level(Some(level)))
            .build()
            .unwrap();
        let (a, b, seq) = simd::with_level(level, || {
            let (a, b) = pool.install(|| (train(3, Par::rayon(2)), train(3, Par::rayon(2))));
            (a, b, train(3, Par::Seq))
        });
        assert_eq!(a, b, "{level:?}: two parallel runs differ");
        assert_eq!(a, seq, "{level:?}: parallel and sequential runs differ");
        runs.push((level, a));
    }
    // Not promised, only reported: whether the levels happen to agree.
    for w in runs.windows(2) {
        println!(
            "{:?} vs {:?}: {}",
            w[0].0,
            w[1].0,
            if w[0].1 == w[1].1 {
                "same bits"
            } else {
                "different bits"
            }
        );
    }
}
