//! Micro-benchmark of the convolution kernels and GEMM on the study's shapes (one thread).
use std::time::Instant;
use vtlift_learning::kernels::conv::{self, ConvGeom};
use vtlift_learning::kernels::gemm::{matmul, Operand};

/// Seconds per call: the best of 40 short batches (robust to other processes sharing the
/// cores: some batches run undisturbed).
fn time<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    f();
    let mut best = f64::INFINITY;
    for _ in 0..40 {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / reps as f64);
    }
    best
}

fn main() {
    for g in [
        ConvGeom {
            c_in: 9,
            h: 64,
            w: 64,
            c_out: 16,
            kh: 7,
            kw: 7,
            stride: 2,
        },
        ConvGeom {
            c_in: 1,
            h: 64,
            w: 64,
            c_out: 16,
            kh: 7,
            kw: 7,
            stride: 2,
        },
        ConvGeom {
            c_in: 3,
            h: 64,
            w: 64,
            c_out: 16,
            kh: 7,
            kw: 7,
            stride: 2,
        },
        ConvGeom {
            c_in: 16,
            h: 29,
            w: 29,
            c_out: 16,
            kh: 5,
            kw: 5,
            stride: 2,
        },
        ConvGeom {
            c_in: 16,
            h: 13,
            w: 13,
            c_out: 16,
            kh: 3,
            kw: 3,
            stride: 2,
        },
    ] {
        let x: Vec<f32> = (0..g.in_len()).map(|i| (i as f32).sin()).collect();
        let w: Vec<f32> = (0..g.c_out * g.k()).map(|i| (i as f32).cos()).collect();
        let wp = conv::pack_weight(&g, &w);
        let b = vec![0.1; g.c_out];
        let mut out = vec![0.0; g.out_len()];
        let flops = 2.0 * (g.out_len() * g.k()) as f64;
        let t = time(10, || conv::forward_image(&g, &x, &wp, &b, true, &mut out));
        let tr = time(2, || {
            conv::reference::forward_image(&g, &x, &wp, &b, true, &mut out)
        });
        let dyt = vec![0.5; g.pixels() * g.c_pad()];
        let mut dwp = vec![0.0; wp.len()];
        let tw = time(10, || conv::weight_grad_image(&g, &x, &dyt, &mut dwp));
        let twr = time(2, || {
            conv::reference::weight_grad_image(&g, &x, &dyt, &mut dwp)
        });
        if conv::wide_applies(&g) {
            let mut xs = Vec::new();
            conv::split_image(&g, &x, &mut xs);
            let ts = time(10, || conv::split_image(&g, &x, &mut xs));
            // Pixels straight into the split layout (the u8 source of the first layer).
            let bytes: Vec<u8> = (0..g.in_len()).map(|i| (i * 37 % 251) as u8).collect();
            let tb = time(10, || {
                conv::split_bytes_image(&g, &bytes, [255.0, 1.0 / 255.0, -0.5], &mut xs)
            });
            let tf = time(10, || {
                conv::forward_image_split(&g, &xs, &wp, &b, true, &mut out)
            });
            println!(
                "  wide: split {:.1} us (from bytes {:.1} us), fwd {:.1} us {:.1} GFLOP/s",
                ts * 1e6,
                tb * 1e6,
                tf * 1e6,
                flops / tf / 1e9
            );
        }
        println!(
            "{:?}: fwd {:.1} us {:.1} GFLOP/s (ref {:.1}), wgrad {:.1} us {:.1} GFLOP/s (ref {:.1})",
            (g.c_in, g.h, g.kh, g.stride),
            t * 1e6,
            flops / t / 1e9,
            flops / tr / 1e9,
            tw * 1e6,
            flops / tw / 1e9,
            flops / twr / 1e9
        );
    }
    for (m, n, k) in [
        (64, 384, 135),
        (64, 384, 384),
        (384, 768, 256),
        (384, 256, 128),
        (256, 256, 352),
        (256, 256, 130),
    ] {
        let a = vec![0.5f32; m * k];
        let b = vec![0.25f32; k * n];
        let mut c = vec![0.0f32; m * n];
        let fl = 2.0 * (m * n * k) as f64;
        for (name, par) in [("seq", faer::Par::Seq), ("par2", faer::Par::rayon(2))] {
            let t = time(10, || {
                matmul(&mut c, m, n, k, Operand::n(&a), Operand::t(&b), false, par)
            });
            let t2 = time(200, || {
                matmul(&mut c, m, n, k, Operand::t(&a), Operand::n(&b), false, par)
            });
            println!(
                "gemm {m}x{n}x{k} {name}: NT {:.1} GFLOP/s, TN {:.1} GFLOP/s",
                fl / t / 1e9,
                fl / t2 / 1e9
            );
        }
    }
}
