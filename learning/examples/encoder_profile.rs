//! Profiling aid: the study's TD-MPC2 conv encoder (9×64×64 u8 → 256) forward, no grad,
//! batch 256, on the engine directly. `cargo run --release --example encoder_profile -- 2`
use std::time::Instant;

use vtlift_learning::nn::{Conv2d, ParamStore};
use vtlift_learning::{Graph, ImageBatch, Par, PixelMap};
use vtlift_rng::Rng;

fn main() {
    let threads: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let reps: usize = std::env::args()
        .nth(2)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let par = if threads > 1 {
        Par::rayon(threads)
    } else {
        Par::Seq
    };
    let mut rng = Rng::for_purpose(0, "encoder-profile");
    let mut ps = ParamStore::new();
    let convs = [
        Conv2d::new(&mut ps, "c0", 9, 16, 7, 2, &mut rng),
        Conv2d::new(&mut ps, "c1", 16, 16, 5, 2, &mut rng),
        Conv2d::new(&mut ps, "c2", 16, 16, 3, 2, &mut rng),
        Conv2d::new(&mut ps, "c3", 16, 16, 3, 1, &mut rng),
    ];
    let n = 256;
    let images = ImageBatch::new(
        [n, 9, 64, 64],
        (0..n * 9 * 4096).map(|_| rng.below(256) as u8).collect(),
    )
    .expect("images");
    pool.install(|| {
        let run = || {
            let g = Graph::no_grad(par);
            let h = convs[0].forward_pixels(&g, &ps, &images, &PixelMap::tdmpc2(), true);
            let h = convs[1].forward(&ps, h, true);
            let h = convs[2].forward(&ps, h, true);
            convs[3]
                .forward(&ps, h, false)
                .flatten(1)
                .softmax_groups(8)
                .to_vec()
                .len()
        };
        run();
        let mut best = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            run();
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "conv encoder fwd B={n}: best {:.2} ms, {:.0} img/s, {:.1} GFLOP/s",
            best * 1e3,
            n as f64 / best,
            n as f64 * 14.271e6 / best / 1e9
        );
    });
}
