//! The portable level's forward and weight-gradient kernels: [`reference`](super::reference)'s
//! arithmetic, register-tiled in plain Rust so that the compiler keeps a tile of
//! accumulators in vector registers (SSE2 on baseline x86-64, NEON on AArch64) across the
//! taps. Each output lane is summed in the reference's order with its separate multiply and
//! add, so these give the reference's bits exactly (tested); only the loop nest differs.

use super::{ConvGeom, LANES};

/// Output pixels per forward tile: the accumulators (`PIX × 16` floats) plus one tap's 16
/// weights must fit the register file (16 SSE registers, 32 NEON ones).
#[cfg(target_arch = "aarch64")]
const PIX: usize = 6;
#[cfg(not(target_arch = "aarch64"))]
const PIX: usize = 4;

/// Taps per weight-gradient tile (as [`PIX`]).
#[cfg(target_arch = "aarch64")]
const TAPS: usize = 6;
#[cfg(not(target_arch = "aarch64"))]
const TAPS: usize = 4;

#[inline(always)]
fn axpy(acc: &mut [f32; LANES], x: f32, w: &[f32; LANES]) {
    for c in 0..LANES {
        acc[c] += x * w[c];
    }
}

/// `T` output pixels `ox..ox+T` of row `oy` of block `wb`, summed over every tap.
#[inline(always)]
fn fwd_tile<const T: usize>(
    g: &ConvGeom,
    x: &[f32],
    wb: &[f32],
    bias: &[f32; LANES],
    oy: usize,
    ox: usize,
) -> [[f32; LANES]; T] {
    let (s, hw) = (g.stride, g.h * g.w);
    let mut acc = [*bias; T];
    let mut taps = wb.chunks_exact(LANES);
    for ci in 0..g.c_in {
        for ky in 0..g.kh {
            let base = ci * hw + (oy * s + ky) * g.w + ox * s;
            for kx in 0..g.kw {
                let w: &[f32; LANES] = taps
                    .next()
                    .expect("one packed tap per (ci, ky, kx)")
                    .try_into()
                    .expect("16 lanes");
                // The T inputs first, so that the multiply-adds below have no bounds
                // check between them and the compiler keeps them in vector registers.
                let xs: [f32; T] = std::array::from_fn(|t| x[base + t * s + kx]);
                for (a, &xv) in acc.iter_mut().zip(&xs) {
                    axpy(a, xv, w);
                }
            }
        }
    }
    acc
}

/// Portable [`super::forward_image`].
pub fn forward_image(
    g: &ConvGeom,
    x: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    let (oh, ow, k) = (g.oh(), g.ow(), g.k());
    let pix = oh * ow;
    for cb in 0..g.blocks() {
        let wb = &wp[cb * k * LANES..(cb + 1) * k * LANES];
        let nvalid = LANES.min(g.c_out - cb * LANES);
        let mut b = [0.0f32; LANES];
        b[..nvalid].copy_from_slice(&bias[cb * LANES..cb * LANES + nvalid]);
        let mut store = |oy: usize, ox: usize, acc: &[[f32; LANES]]| {
            for (t, a) in acc.iter().enumerate() {
                for (c, &v) in a[..nvalid].iter().enumerate() {
                    out[(cb * LANES + c) * pix + oy * ow + ox + t] =
                        if relu && v <= 0.0 { 0.0 } else { v };
                }
            }
        };
        for oy in 0..oh {
            let mut ox = 0;
            while ox + PIX <= ow {
                store(oy, ox, &fwd_tile::<PIX>(g, x, wb, &b, oy, ox));
                ox += PIX;
            }
            while ox < ow {
                store(oy, ox, &fwd_tile::<1>(g, x, wb, &b, oy, ox));
                ox += 1;
            }
        }
    }
}

/// `C` taps `(ci, ky, kx0..kx0+C)` of block `cb`, each summed over every pixel in order.
#[inline(always)]
fn wg_tile<const C: usize>(
    g: &ConvGeom,
    x: &[f32],
    dyt: &[f32],
    cb: usize,
    ci: usize,
    ky: usize,
    kx0: usize,
) -> [[f32; LANES]; C] {
    let (ow, s, cp) = (g.ow(), g.stride, g.c_pad());
    let mut acc = [[0.0f32; LANES]; C];
    for oy in 0..g.oh() {
        let row = ci * g.h * g.w + (oy * s + ky) * g.w + kx0;
        for ox in 0..ow {
            let d: &[f32; LANES] = dyt[(oy * ow + ox) * cp + cb * LANES..][..LANES]
                .try_into()
                .expect("16 lanes");
            let xs: [f32; C] = std::array::from_fn(|j| x[row + ox * s + j]);
            for (a, &xv) in acc.iter_mut().zip(&xs) {
                axpy(a, xv, d);
            }
        }
    }
    acc
}

/// Portable [`super::weight_grad_image`].
pub fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
    let k = g.k();
    let mut add = |cb: usize, t: usize, acc: &[[f32; LANES]]| {
        for (j, a) in acc.iter().enumerate() {
            let dst = &mut dwp[(cb * k + t + j) * LANES..][..LANES];
            for c in 0..LANES {
                dst[c] += a[c];
            }
        }
    };
    for cb in 0..g.blocks() {
        for ci in 0..g.c_in {
            for ky in 0..g.kh {
                let t0 = (ci * g.kh + ky) * g.kw;
                let mut kx = 0;
                while kx + TAPS <= g.kw {
                    add(cb, t0 + kx, &wg_tile::<TAPS>(g, x, dyt, cb, ci, ky, kx));
                    kx += TAPS;
                }
                while kx < g.kw {
                    add(cb, t0 + kx, &wg_tile::<1>(g, x, dyt, cb, ci, ky, kx));
                    kx += 1;
                }
            }
        }
    }
}
