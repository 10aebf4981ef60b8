//! Direct 2-D convolution kernels (valid padding, any stride) on one image at a time.
//!
//! Layouts: input `[C_in, H, W]`, output `[C_out, OH, OW]` (PyTorch's NCHW for one image).
//! Weights are packed into blocks of 16 output channels, `[block][k][16]` with
//! `k = (c_in, ky, kx)` flattened (zero-padded channels), so that one 512-bit register
//! holds one tap for 16 output channels. The forward kernel keeps a row of up to 16 output
//! pixels × 16 channels in registers and, per tap, multiplies the broadcast input pixel by
//! the tap's weight vector; no im2col buffer is built. The weight-gradient kernel is the
//! mirror image: a tile of taps × 16 channels in registers, one pass over the pixels with
//! the output gradient transposed to `[pixel][channel]`.
//!
//! Each kernel has an AVX-512 form, an AVX2+FMA form (the same tiles in 8-lane halves,
//! summing in the same order, so both give the same bits) and a portable form (the same
//! arithmetic as the plain reference twin [`reference`](mod@reference), register-tiled,
//! with the reference's bits), chosen by [`simd::level`].

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod portable;
pub mod reference;
#[cfg(target_arch = "x86_64")]
mod wide;

use crate::kernels::simd::{self, Level};

/// Output channels per weight block (one AVX-512 register of f32).
pub const LANES: usize = 16;

/// Pixels ahead of the current group that the SIMD output-gradient transposes prefetch
/// (AVX-512 and AVX2: 32 streams, more than the hardware prefetchers follow).
#[cfg(target_arch = "x86_64")]
const PREFETCH_PIXELS: usize = 128;

/// Geometry of a valid-padding convolution on one image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConvGeom {
    /// Input channels.
    pub c_in: usize,
    /// Input height.
    pub h: usize,
    /// Input width.
    pub w: usize,
    /// Output channels.
    pub c_out: usize,
    /// Kernel height.
    pub kh: usize,
    /// Kernel width.
    pub kw: usize,
    /// Stride (both axes).
    pub stride: usize,
}

impl ConvGeom {
    /// Output height.
    pub fn oh(&self) -> usize {
        (self.h - self.kh) / self.stride + 1
    }
    /// Output width.
    pub fn ow(&self) -> usize {
        (self.w - self.kw) / self.stride + 1
    }
    /// Taps per output channel, `c_in · kh · kw`.
    pub fn k(&self) -> usize {
        self.c_in * self.kh * self.kw
    }
    /// Input elements per image.
    pub fn in_len(&self) -> usize {
        self.c_in * self.h * self.w
    }
    /// Output pixels per image.
    pub fn pixels(&self) -> usize {
        self.oh() * self.ow()
    }
    /// Output elements per image.
    pub fn out_len(&self) -> usize {
        self.c_out * self.pixels()
    }
    /// Number of 16-channel weight blocks.
    pub fn blocks(&self) -> usize {
        self.c_out.div_ceil(LANES)
    }
    /// Padded channel count, `16 · blocks`.
    pub fn c_pad(&self) -> usize {
        self.blocks() * LANES
    }
    /// True for a usable geometry (kernel fits, stride ≥ 1, no empty dimension).
    pub fn is_valid(&self) -> bool {
        self.c_in > 0
            && self.c_out > 0
            && self.kh > 0
            && self.kw > 0
            && self.stride > 0
            && self.h >= self.kh
            && self.w >= self.kw
    }
}

/// Packs PyTorch weights `[c_out, c_in, kh, kw]` into `[block][k][16]`.
pub fn pack_weight(g: &ConvGeom, w: &[f32]) -> Vec<f32> {
    let k = g.k();
    let mut p = vec![0.0; g.blocks() * k * LANES];
    for co in 0..g.c_out {
        for kk in 0..k {
            p[(co / LANES) * k * LANES + kk * LANES + co % LANES] = w[co * k + kk];
        }
    }
    p
}

/// Unpacks `[block][k][16]` into PyTorch's `[c_out, k]`, adding into `w`.
pub fn unpack_add_weight(g: &ConvGeom, p: &[f32], w: &mut [f32]) {
    let k = g.k();
    for co in 0..g.c_out {
        for kk in 0..k {
            w[co * k + kk] += p[(co / LANES) * k * LANES + kk * LANES + co % LANES];
        }
    }
}

fn check(g: &ConvGeom, x: &[f32], wp: &[f32]) {
    assert!(g.is_valid(), "invalid conv geometry {g:?}");
    assert!(x.len() >= g.in_len(), "conv input too short");
    assert!(
        wp.len() >= g.blocks() * g.k() * LANES,
        "packed weight too short"
    );
}

/// `out = conv(x, w) + bias` (then ReLU when `relu`) for one image.
///
/// `wp` from [`pack_weight`], `bias` of length `c_out`, `out` of length
/// [`ConvGeom::out_len`].
pub fn forward_image(
    g: &ConvGeom,
    x: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    check(g, x, wp);
    assert!(
        bias.len() >= g.c_out && out.len() >= g.out_len(),
        "conv bias/output too short"
    );
    match simd::level() {
        // SAFETY: the CPU has the level's features and the lengths were checked above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { avx512::forward_image(g, x, wp, bias, relu, out) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { avx2::forward_image(g, x, wp, bias, relu, out) },
        _ => portable::forward_image(g, x, wp, bias, relu, out),
    }
}

/// `dwp += Σ_pixels x_tap(pixel) ⊗ dyt[pixel]` for one image, in packed layout.
///
/// `dyt` is the output gradient transposed to `[pixel][c_pad]` (padding channels zero).
pub fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
    check(g, x, dwp);
    assert!(dyt.len() >= g.pixels() * g.c_pad(), "conv dyt too short");
    match simd::level() {
        // SAFETY: the CPU has the level's features and the lengths were checked above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 if g.kw <= 7 => unsafe { avx512::weight_grad_image(g, x, dyt, dwp) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { avx2::weight_grad_image(g, x, dyt, dwp) },
        _ => portable::weight_grad_image(g, x, dyt, dwp),
    }
}

/// The output gradient of one image in pixel-major layout, `dyt[p][c] = dy[c][p]` (zero
/// where the fused ReLU's output `y` is not positive, and on padding channels), adding its
/// per-channel sums into the bias gradient `db`.
pub fn output_grad_to_pixel_major(
    g: &ConvGeom,
    dy: &[f32],
    y: &[f32],
    relu: bool,
    dyt: &mut [f32],
    db: &mut [f32],
) {
    let (pix, ol) = (g.pixels(), g.out_len());
    assert!(dy.len() >= ol && y.len() >= ol && dyt.len() >= pix * g.c_pad() && db.len() >= g.c_out);
    match simd::level() {
        // SAFETY: the CPU has the level's features and the lengths were checked above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 if g.c_out == LANES => unsafe {
            avx512::output_grad_to_pixel_major16(pix, dy, y, relu, dyt, db)
        },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 if g.c_out == LANES => unsafe {
            avx2::output_grad_to_pixel_major16(pix, dy, y, relu, dyt, db)
        },
        _ => reference::output_grad_to_pixel_major(g, dy, y, relu, dyt, db),
    }
}

/// Weights rearranged for the AVX-512 and AVX2 input gradient, `[c_in/16][tap][c_pad][16]`,
/// or an empty vector when those kernels do not apply (`c_in` not a multiple of 16, or the
/// portable level); [`input_grad_image`] then uses the portable path.
pub fn pack_weight_for_input_grad(g: &ConvGeom, w: &[f32]) -> Vec<f32> {
    if !(g.c_in.is_multiple_of(LANES) && simd::level() >= Level::Avx2) {
        return Vec::new();
    }
    let (taps, cp) = (g.kh * g.kw, g.c_pad());
    let mut p = vec![0.0; g.c_in * taps * cp];
    for co in 0..g.c_out {
        for ci in 0..g.c_in {
            for t in 0..taps {
                p[(((ci / LANES) * taps + t) * cp + co) * LANES + ci % LANES] =
                    w[(co * g.c_in + ci) * taps + t];
            }
        }
    }
    p
}

/// `dx += Σ_co Σ_taps dyt·W` scattered back onto the input (the gradient of the input) for
/// one image. `w` is PyTorch's `[c_out, k]`, `wi` from [`pack_weight_for_input_grad`];
/// `scratch` is reused between calls.
pub fn input_grad_image(
    g: &ConvGeom,
    dyt: &[f32],
    w: &[f32],
    wi: &[f32],
    scratch: &mut Vec<f32>,
    dx: &mut [f32],
) {
    let (p, cp) = (g.pixels(), g.c_pad());
    assert!(dyt.len() >= p * cp && w.len() >= g.c_out * g.k() && dx.len() >= g.in_len());
    #[cfg(target_arch = "x86_64")]
    if !wi.is_empty() && g.c_in.is_multiple_of(LANES) {
        assert!(
            wi.len() >= g.c_in * g.kh * g.kw * cp,
            "packed input-grad weight too short"
        );
        scratch.resize(g.in_len(), 0.0);
        match simd::level() {
            // SAFETY: the CPU has AVX-512, c_in % 16 == 0 and the lengths were checked.
            Level::Avx512 => return unsafe { avx512::input_grad_image(g, dyt, wi, scratch, dx) },
            // SAFETY: as above, with AVX2 and FMA.
            Level::Avx2 => return unsafe { avx2::input_grad_image(g, dyt, wi, scratch, dx) },
            Level::Portable => {}
        }
    }
    let _ = wi;
    reference::input_grad_image(g, dyt, w, scratch, dx);
}

/// True when the wide-output forward kernel (pixels along the vector lanes, on a
/// phase-split input) runs for this geometry: AVX-512, stride 1 or 2, ≥ 24 output columns.
/// Callers then use [`split_image`] and [`forward_image_split`] instead of
/// [`forward_image`].
pub fn wide_applies(g: &ConvGeom) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        g.is_valid() && simd::level() == Level::Avx512 && wide::applies(g)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = g;
        false
    }
}

/// Length of a phase-split image (see [`split_image`]).
pub fn split_len(g: &ConvGeom) -> usize {
    g.c_in * g.h * g.stride * g.w.div_ceil(g.stride) + 64
}

#[track_caller]
fn assert_wide(g: &ConvGeom) {
    assert!(wide_applies(g), "wide conv kernels do not apply to {g:?}");
}

/// [`split_image`] of a u8 image mapped by `b / d + offset`, the quotient as the corrected
/// reciprocal product `q = b·r; q += (b − q·d)·r` with `[d, r, offset]` (the bits of that
/// scalar arithmetic), converting and splitting in one pass.
///
/// # Panics
/// If [`wide_applies`] is false or `x` is shorter than one image.
pub fn split_bytes_image(g: &ConvGeom, x: &[u8], quotient: [f32; 3], xs: &mut Vec<f32>) {
    assert_wide(g);
    assert!(x.len() >= g.in_len());
    #[cfg(target_arch = "x86_64")]
    // SAFETY: the AVX-512 level (wide_applies) has AVX-512F, BW and VL.
    unsafe {
        wide::split_bytes_image(g, x, quotient, xs)
    };
}

/// Splits an NCHW image (one of the batch) into the phase layout of the wide kernels.
pub fn split_image(g: &ConvGeom, x: &[f32], xs: &mut Vec<f32>) {
    assert_wide(g);
    assert!(x.len() >= g.in_len());
    #[cfg(target_arch = "x86_64")]
    // SAFETY: AVX-512F is available (wide_applies).
    unsafe {
        wide::split_image(g, x, xs)
    };
}

/// [`forward_image`] on a split image.
pub fn forward_image_split(
    g: &ConvGeom,
    xs: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    assert_wide(g);
    assert!(xs.len() >= split_len(g) && wp.len() >= g.blocks() * g.k() * LANES);
    assert!(bias.len() >= g.c_out && out.len() >= g.out_len());
    #[cfg(target_arch = "x86_64")]
    // SAFETY: AVX-512F is available and the lengths were checked.
    unsafe {
        wide::forward_image(g, xs, wp, bias, relu, out)
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn transpose16_transposes() {
        if !simd::runs_here(Level::Avx512, "transpose16_transposes") {
            return;
        }
        // SAFETY: AVX-512F is available (checked above).
        unsafe { check_transpose() };
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lane_sum_reduces_like_avx512() {
        if !simd::runs_here(Level::Avx512, "avx2_lane_sum_reduces_like_avx512") {
            return;
        }
        // SAFETY: AVX-512F is available (checked above).
        unsafe { check_reduce() };
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn check_reduce() {
        use std::arch::x86_64::*;
        for seed in 0..50 {
            let mut v = [0.0f32; 16];
            for (i, x) in v.iter_mut().enumerate() {
                *x = ((i * 7 + seed * 13) as f32 * 0.77).sin() * 10f32.powi((i % 5) as i32 - 2);
            }
            // SAFETY: 16 floats.
            let want = _mm512_reduce_add_ps(unsafe { _mm512_loadu_ps(v.as_ptr()) });
            assert_eq!(avx2::reduce_add16(&v).to_bits(), want.to_bits(), "{v:?}");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn check_transpose() {
        use std::arch::x86_64::*;
        let src: Vec<f32> = (0..256).map(|i| i as f32).collect();
        let mut r = [_mm512_setzero_ps(); 16];
        for (i, v) in r.iter_mut().enumerate() {
            // SAFETY: 16 floats per row.
            *v = unsafe { _mm512_loadu_ps(src[i * 16..].as_ptr()) };
        }
        avx512::transpose16(&mut r);
        let mut out = [0.0f32; 256];
        for (i, v) in r.iter().enumerate() {
            // SAFETY: 16 floats per row.
            unsafe { _mm512_storeu_ps(out[i * 16..].as_mut_ptr(), *v) };
        }
        for i in 0..16 {
            for j in 0..16 {
                assert_eq!(out[i * 16 + j], src[j * 16 + i]);
            }
        }
    }

    fn naive(g: &ConvGeom, x: &[f32], w: &[f32], b: &[f32]) -> Vec<f32> {
        let (oh, ow) = (g.oh(), g.ow());
        let mut out = vec![0.0; g.out_len()];
        for co in 0..g.c_out {
            for oy in 0..oh {
                for ox in 0..ow {
                    let mut acc = b[co] as f64;
                    for ci in 0..g.c_in {
                        for ky in 0..g.kh {
                            for kx in 0..g.kw {
                                acc += (x
                                    [(ci * g.h + oy * g.stride + ky) * g.w + ox * g.stride + kx]
                                    * w[((co * g.c_in + ci) * g.kh + ky) * g.kw + kx])
                                    as f64;
                            }
                        }
                    }
                    out[(co * oh + oy) * ow + ox] = acc as f32;
                }
            }
        }
        out
    }

    fn vals(n: usize, seed: f32) -> Vec<f32> {
        (0..n)
            .map(|i| (i as f32 * 0.7 + seed).sin() * 1.3)
            .collect()
    }

    #[test]
    fn wide_kernels_match_naive() {
        for &(c_in, h, w, c_out, kh, kw, stride) in &[
            (9, 64, 64, 16, 7, 7, 2),
            (3, 40, 37, 20, 3, 3, 1),
            (2, 33, 70, 5, 5, 5, 2),
            (1, 30, 28, 3, 4, 3, 1),
            (2, 60, 90, 17, 2, 6, 2),
        ] {
            let g = ConvGeom {
                c_in,
                h,
                w,
                c_out,
                kh,
                kw,
                stride,
            };
            if !wide_applies(&g) {
                assert!(simd::level() != Level::Avx512, "{g:?}");
                println!("SKIPPED wide kernels for {g:?}: level {:?}", simd::level());
                continue;
            }
            let x = vals(g.in_len(), 0.2);
            let wt = vals(c_out * g.k(), 0.6);
            let b = vals(c_out, 1.1);
            let mut xs = Vec::new();
            split_image(&g, &x, &mut xs);
            assert_eq!(xs.len(), split_len(&g));
            let want = naive(&g, &x, &wt, &b);
            for relu in [false, true] {
                let mut out = vec![f32::NAN; g.out_len()];
                forward_image_split(&g, &xs, &pack_weight(&g, &wt), &b, relu, &mut out);
                for i in 0..out.len() {
                    let wv = if relu { want[i].max(0.0) } else { want[i] };
                    let tol = 1e-4 * (1.0 + wv.abs()) * (g.k() as f32).sqrt();
                    assert!(
                        (out[i] - wv).abs() < tol,
                        "{g:?} wide fwd {i}: {} vs {wv}",
                        out[i]
                    );
                }
            }
        }
    }

    /// Shapes of the study's encoder and odd ones (partial blocks, kw > 7, stride 3).
    const SHAPES: [(usize, usize, usize, usize, usize, usize, usize); 9] = [
        (9, 64, 64, 16, 7, 7, 2),
        (16, 29, 29, 16, 5, 5, 2),
        (16, 13, 13, 16, 3, 3, 2),
        (16, 6, 6, 16, 3, 3, 1),
        (32, 9, 10, 16, 2, 3, 1),
        (16, 7, 20, 33, 1, 2, 2),
        (3, 11, 9, 20, 2, 4, 3),
        (2, 40, 40, 5, 3, 3, 1),
        (1, 5, 8, 1, 1, 8, 1),
    ];

    #[test]
    fn every_level_matches_naive_for_many_shapes() {
        for level in Level::ALL {
            if simd::runs_here(level, &format!("conv kernels at {level:?}")) {
                simd::with_level(level, || {
                    assert_eq!(simd::level(), level);
                    check_all_kernels_against_naive();
                });
            }
        }
    }

    #[test]
    fn the_tiled_portable_kernels_give_the_reference_bits() {
        let mut shapes = SHAPES.to_vec();
        // Widths that leave every tile remainder, and a 9-wide kernel.
        shapes.extend([
            (3, 17, 23, 20, 3, 3, 1),
            (2, 21, 30, 7, 9, 9, 2),
            (4, 9, 9, 16, 1, 1, 1),
        ]);
        for &(c_in, h, w, c_out, kh, kw, stride) in &shapes {
            let g = ConvGeom {
                c_in,
                h,
                w,
                c_out,
                kh,
                kw,
                stride,
            };
            let x = vals(g.in_len(), 0.1);
            let wp = pack_weight(&g, &vals(g.c_out * g.k(), 0.5));
            let b = vals(g.c_out, 0.9);
            for relu in [false, true] {
                let (mut a, mut r) = (vec![0.0; g.out_len()], vec![0.0; g.out_len()]);
                portable::forward_image(&g, &x, &wp, &b, relu, &mut a);
                reference::forward_image(&g, &x, &wp, &b, relu, &mut r);
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&r), "forward {g:?} relu {relu}");
            }
            let dyt = vals(g.pixels() * g.c_pad(), 1.7);
            let (mut a, mut r) = (vec![0.25; wp.len()], vec![0.25; wp.len()]);
            portable::weight_grad_image(&g, &x, &dyt, &mut a);
            reference::weight_grad_image(&g, &x, &dyt, &mut r);
            assert!(
                a.iter().zip(&r).all(|(p, q)| p.to_bits() == q.to_bits()),
                "weight grad {g:?}"
            );
        }
    }

    /// Everything each kernel writes for every shape, at the current level.
    fn kernel_outputs(g: &ConvGeom) -> Vec<Vec<f32>> {
        let x = vals(g.in_len(), 0.1);
        let wt = vals(g.c_out * g.k(), 0.5);
        let b = vals(g.c_out, 0.9);
        let wp = pack_weight(g, &wt);
        let mut outs = Vec::new();
        for relu in [false, true] {
            let mut out = vec![0.0; g.out_len()];
            if wide_applies(g) {
                let mut xs = Vec::new();
                split_image(g, &x, &mut xs);
                forward_image_split(g, &xs, &wp, &b, relu, &mut out);
            } else {
                forward_image(g, &x, &wp, &b, relu, &mut out);
            }
            outs.push(out);
        }
        let dy = vals(g.out_len(), 1.7);
        let y = vals(g.out_len(), 2.3);
        let mut dyt = vec![0.0; g.pixels() * g.c_pad()];
        let mut db = vec![0.5; g.c_out];
        output_grad_to_pixel_major(g, &dy, &y, true, &mut dyt, &mut db);
        let mut dwp = vec![0.25; g.blocks() * g.k() * LANES];
        weight_grad_image(g, &x, &dyt, &mut dwp);
        let wi = pack_weight_for_input_grad(g, &wt);
        let mut dx = vec![0.125; g.in_len()];
        input_grad_image(g, &dyt, &wt, &wi, &mut Vec::new(), &mut dx);
        outs.extend([dyt, db, dwp, dx]);
        outs
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_avx512_kernels_give_the_same_bits() {
        if !simd::runs_here(Level::Avx512, "avx2_and_avx512_kernels_give_the_same_bits") {
            return;
        }
        // kw ≤ 7: the AVX-512 weight gradient falls back to the portable one beyond.
        for &(c_in, h, w, c_out, kh, kw, stride) in SHAPES.iter().filter(|s| s.5 <= 7) {
            let g = ConvGeom {
                c_in,
                h,
                w,
                c_out,
                kh,
                kw,
                stride,
            };
            let a = simd::with_level(Level::Avx2, || kernel_outputs(&g));
            let b = simd::with_level(Level::Avx512, || kernel_outputs(&g));
            for (i, (u, v)) in a.iter().zip(&b).enumerate() {
                let ub: Vec<u32> = u.iter().map(|x| x.to_bits()).collect();
                let vb: Vec<u32> = v.iter().map(|x| x.to_bits()).collect();
                assert!(
                    ub == vb,
                    "{g:?}: output {i} differs between AVX2 and AVX-512"
                );
            }
        }
    }

    fn check_all_kernels_against_naive() {
        for &(c_in, h, w, c_out, kh, kw, stride) in &SHAPES {
            let g = ConvGeom {
                c_in,
                h,
                w,
                c_out,
                kh,
                kw,
                stride,
            };
            let x = vals(g.in_len(), 0.1);
            let wt = vals(c_out * g.k(), 0.5);
            let b = vals(c_out, 0.9);
            let wp = pack_weight(&g, &wt);
            let want = naive(&g, &x, &wt, &b);
            for relu in [false, true] {
                let mut out = vec![0.0; g.out_len()];
                forward_image(&g, &x, &wp, &b, relu, &mut out);
                let mut out_ref = vec![0.0; g.out_len()];
                reference::forward_image(&g, &x, &wp, &b, relu, &mut out_ref);
                for i in 0..out.len() {
                    let wv = if relu { want[i].max(0.0) } else { want[i] };
                    // f32 sums of up to 441 products of magnitude ≤ 1.7: allow 1e-4 relative.
                    let tol = 1e-4 * (1.0 + wv.abs()) * (g.k() as f32).sqrt();
                    assert!(
                        (out[i] - wv).abs() < tol,
                        "{g:?} fwd {i}: {} vs {wv}",
                        out[i]
                    );
                    assert!((out_ref[i] - wv).abs() < tol, "{g:?} ref fwd {i}");
                }
            }
            // weight gradient: dW[co][k] = Σ_p x_k(p) dy[co][p]
            let dy = vals(g.out_len(), 1.7);
            let cp = g.c_pad();
            let mut dyt = vec![0.0; g.pixels() * cp];
            let mut db = vec![0.0; c_out];
            output_grad_to_pixel_major(&g, &dy, &dy, false, &mut dyt, &mut db);
            for co in 0..c_out {
                let want: f32 = (0..g.pixels()).map(|p| dy[co * g.pixels() + p]).sum();
                assert!((db[co] - want).abs() < 1e-3, "{g:?} db");
                for p in 0..g.pixels() {
                    assert_eq!(dyt[p * cp + co], dy[co * g.pixels() + p]);
                }
            }
            // The ReLU mask keeps exactly the positions with positive output.
            let mut masked = vec![0.0; g.pixels() * cp];
            let mut masked_ref = vec![0.0; g.pixels() * cp];
            let (mut db1, mut db2) = (vec![0.0; c_out], vec![0.0; c_out]);
            let y = vals(g.out_len(), 2.3);
            output_grad_to_pixel_major(&g, &dy, &y, true, &mut masked, &mut db1);
            reference::output_grad_to_pixel_major(&g, &dy, &y, true, &mut masked_ref, &mut db2);
            for co in 0..c_out {
                for p in 0..g.pixels() {
                    let i = co * g.pixels() + p;
                    assert_eq!(masked[p * cp + co], if y[i] > 0.0 { dy[i] } else { 0.0 });
                }
            }
            assert_eq!(masked, masked_ref);
            let mut dwp = vec![0.0; g.blocks() * g.k() * LANES];
            weight_grad_image(&g, &x, &dyt, &mut dwp);
            let mut dwp_ref = vec![0.0; dwp.len()];
            reference::weight_grad_image(&g, &x, &dyt, &mut dwp_ref);
            let mut dw = vec![0.0; c_out * g.k()];
            unpack_add_weight(&g, &dwp, &mut dw);
            let mut dw_ref = vec![0.0; c_out * g.k()];
            unpack_add_weight(&g, &dwp_ref, &mut dw_ref);
            let (oh, ow) = (g.oh(), g.ow());
            for co in 0..c_out {
                for ci in 0..c_in {
                    for ky in 0..kh {
                        for kx in 0..kw {
                            let mut acc = 0.0f64;
                            for oy in 0..oh {
                                for ox in 0..ow {
                                    acc += (x[(ci * h + oy * stride + ky) * w + ox * stride + kx]
                                        * dy[(co * oh + oy) * ow + ox])
                                        as f64;
                                }
                            }
                            let i = co * g.k() + (ci * kh + ky) * kw + kx;
                            let tol = 1e-4 * (1.0 + acc.abs() as f32) * (g.pixels() as f32).sqrt();
                            assert!(
                                (dw[i] - acc as f32).abs() < tol,
                                "{g:?} dw {i}: {} vs {acc}",
                                dw[i]
                            );
                            assert!((dw_ref[i] - acc as f32).abs() < tol, "{g:?} ref dw {i}");
                        }
                    }
                }
            }
            // input gradient: dx = Σ dy W (scatter)
            let wi = pack_weight_for_input_grad(&g, &wt);
            let mut scratch = Vec::new();
            let mut dx = vec![0.0; g.in_len()];
            input_grad_image(&g, &dyt, &wt, &wi, &mut scratch, &mut dx);
            let mut dx_ref = vec![0.0; g.in_len()];
            reference::input_grad_image(&g, &dyt, &wt, &mut scratch, &mut dx_ref);
            let mut dx_want = vec![0.0f64; g.in_len()];
            for co in 0..c_out {
                for oy in 0..oh {
                    for ox in 0..ow {
                        let d = dy[(co * oh + oy) * ow + ox] as f64;
                        for ci in 0..c_in {
                            for ky in 0..kh {
                                for kx in 0..kw {
                                    dx_want[(ci * h + oy * stride + ky) * w + ox * stride + kx] +=
                                        d * wt[((co * c_in + ci) * kh + ky) * kw + kx] as f64;
                                }
                            }
                        }
                    }
                }
            }
            for i in 0..dx.len() {
                assert!(
                    (dx[i] as f64 - dx_want[i]).abs() < 1e-3 * (1.0 + dx_want[i].abs()),
                    "{g:?} dx {i}"
                );
            }
        }
    }
}

#[cfg(test)]
mod rates {
    use super::*;

    /// Single-thread GFLOP/s of each kernel on the study encoder's layers at every level:
    /// `cargo test -p vtlift-learning --release -- --ignored conv_kernel_rates --nocapture`.
    #[test]
    #[ignore = "timing, not a check"]
    fn conv_kernel_rates() {
        let layers = [
            (9, 64, 64, 16, 7, 7, 2),
            (16, 29, 29, 16, 5, 5, 2),
            (16, 13, 13, 16, 3, 3, 2),
            (16, 6, 6, 16, 3, 3, 1),
        ];
        for level in simd::supported_levels() {
            simd::with_level(level, || {
                for &(c_in, h, w, c_out, kh, kw, stride) in &layers {
                    let g = ConvGeom {
                        c_in,
                        h,
                        w,
                        c_out,
                        kh,
                        kw,
                        stride,
                    };
                    let x: Vec<f32> = (0..g.in_len()).map(|i| (i as f32).sin()).collect();
                    let wt: Vec<f32> = (0..c_out * g.k()).map(|i| (i as f32).cos()).collect();
                    let wp = pack_weight(&g, &wt);
                    let wi = pack_weight_for_input_grad(&g, &wt);
                    let b = vec![0.1; c_out];
                    let mut out = vec![0.0; g.out_len()];
                    let mut dyt = vec![0.01; g.pixels() * g.c_pad()];
                    let mut dwp = vec![0.0; g.blocks() * g.k() * LANES];
                    let mut dx = vec![0.0; g.in_len()];
                    let (mut xs, mut scratch) = (Vec::new(), Vec::new());
                    let flops = 2.0 * (c_out * g.k() * g.pixels()) as f64;
                    let reps = (2e9 / flops) as usize + 1;
                    let time = |f: &mut dyn FnMut()| {
                        f();
                        let t = std::time::Instant::now();
                        for _ in 0..reps {
                            f();
                        }
                        flops * reps as f64 / t.elapsed().as_secs_f64() / 1e9
                    };
                    let fwd = time(&mut || {
                        if wide_applies(&g) {
                            split_image(&g, &x, &mut xs);
                            forward_image_split(&g, &xs, &wp, &b, true, &mut out);
                        } else {
                            forward_image(&g, &x, &wp, &b, true, &mut out);
                        }
                    });
                    let mut db = vec![0.0; c_out];
                    let dy = out.clone();
                    let wg = time(&mut || {
                        output_grad_to_pixel_major(&g, &dy, &dy, true, &mut dyt, &mut db);
                        weight_grad_image(&g, &x, &dyt, &mut dwp);
                    });
                    let ig =
                        time(&mut || input_grad_image(&g, &dyt, &wt, &wi, &mut scratch, &mut dx));
                    println!(
                        "{level:?} {c_in}->{c_out} {h}x{w} k{kh} s{stride}: fwd {fwd:.1} wgrad {wg:.1} igrad {ig:.1} GFLOP/s"
                    );
                }
            });
        }
    }
}
