//! Portable kernels (and the ground truth for tests).

use super::{ConvGeom, LANES};

/// Portable [`super::forward_image`].
pub fn forward_image(
    g: &ConvGeom,
    x: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    let (oh, ow, k, s, hw) = (g.oh(), g.ow(), g.k(), g.stride, g.h * g.w);
    for cb in 0..g.blocks() {
        let wb = &wp[cb * k * LANES..(cb + 1) * k * LANES];
        let nvalid = LANES.min(g.c_out - cb * LANES);
        for oy in 0..oh {
            for ox in 0..ow {
                let mut acc = [0.0f32; LANES];
                acc[..nvalid].copy_from_slice(&bias[cb * LANES..cb * LANES + nvalid]);
                let mut t = 0;
                for ci in 0..g.c_in {
                    for ky in 0..g.kh {
                        let base = ci * hw + (oy * s + ky) * g.w + ox * s;
                        for kx in 0..g.kw {
                            let xv = x[base + kx];
                            let wv = &wb[t * LANES..(t + 1) * LANES];
                            for c in 0..LANES {
                                acc[c] += xv * wv[c];
                            }
                            t += 1;
                        }
                    }
                }
                for c in 0..nvalid {
                    let v = acc[c];
                    out[(cb * LANES + c) * oh * ow + oy * ow + ox] =
                        if relu && v <= 0.0 { 0.0 } else { v };
                }
            }
        }
    }
}

/// Portable [`super::weight_grad_image`].
pub fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
    let (oh, ow, k, s, hw, cp) = (g.oh(), g.ow(), g.k(), g.stride, g.h * g.w, g.c_pad());
    for cb in 0..g.blocks() {
        let mut t = 0;
        for ci in 0..g.c_in {
            for ky in 0..g.kh {
                for kx in 0..g.kw {
                    let mut acc = [0.0f32; LANES];
                    for oy in 0..oh {
                        for ox in 0..ow {
                            let xv = x[ci * hw + (oy * s + ky) * g.w + ox * s + kx];
                            let d = &dyt[(oy * ow + ox) * cp + cb * LANES..][..LANES];
                            for c in 0..LANES {
                                acc[c] += xv * d[c];
                            }
                        }
                    }
                    let dst = &mut dwp[(cb * k + t) * LANES..][..LANES];
                    for c in 0..LANES {
                        dst[c] += acc[c];
                    }
                    t += 1;
                }
            }
        }
    }
}

/// Portable [`super::input_grad_image`]: `dx += col2im(dyt · W)` through a GEMM into the
/// scratch `dcol`.
pub fn input_grad_image(g: &ConvGeom, dyt: &[f32], w: &[f32], dcol: &mut Vec<f32>, dx: &mut [f32]) {
    let (p, k, cp) = (g.pixels(), g.k(), g.c_pad());
    dcol.resize(p * k, 0.0);
    let a = faer::MatRef::from_row_major_slice_with_stride(
        &dyt[..(p - 1) * cp + g.c_out],
        p,
        g.c_out,
        cp,
    );
    let b = faer::MatRef::from_row_major_slice(&w[..g.c_out * k], g.c_out, k);
    let c = faer::MatMut::from_row_major_slice_mut(&mut dcol[..p * k], p, k);
    crate::kernels::gemm::matmul_views(c, faer::Accum::Replace, a, b, faer::Par::Seq);
    let (ow, s, hw) = (g.ow(), g.stride, g.h * g.w);
    for pix in 0..p {
        let (oy, ox) = (pix / ow, pix % ow);
        let row = &dcol[pix * k..(pix + 1) * k];
        let mut t = 0;
        for ci in 0..g.c_in {
            for ky in 0..g.kh {
                let base = ci * hw + (oy * s + ky) * g.w + ox * s;
                let dst = &mut dx[base..base + g.kw];
                for (d, v) in dst.iter_mut().zip(&row[t..t + g.kw]) {
                    *d += v;
                }
                t += g.kw;
            }
        }
    }
}

/// Portable [`super::output_grad_to_pixel_major`].
pub fn output_grad_to_pixel_major(
    g: &ConvGeom,
    dy: &[f32],
    y: &[f32],
    relu: bool,
    dyt: &mut [f32],
    db: &mut [f32],
) {
    let (pix, cp) = (g.pixels(), g.c_pad());
    for co in 0..g.c_out {
        let mut s = 0.0f32;
        for p in 0..pix {
            let i = co * pix + p;
            let v = if relu && y[i] <= 0.0 { 0.0 } else { dy[i] };
            dyt[p * cp + co] = v;
            s += v;
        }
        db[co] += s;
    }
}
