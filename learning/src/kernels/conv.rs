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
//! Every kernel has a portable reference twin used on CPUs without AVX-512 and by tests.

/// Output channels per weight block (one AVX-512 register of f32).
pub const LANES: usize = 16;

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
    #[cfg(target_arch = "x86_64")]
    if crate::kernels::simd::level() == crate::kernels::simd::Level::Avx512 {
        // SAFETY: AVX-512F is available and the lengths were checked above.
        unsafe { avx512::forward_image(g, x, wp, bias, relu, out) };
        return;
    }
    reference::forward_image(g, x, wp, bias, relu, out);
}

/// `dwp += Σ_pixels x_tap(pixel) ⊗ dyt[pixel]` for one image, in packed layout.
///
/// `dyt` is the output gradient transposed to `[pixel][c_pad]` (padding channels zero).
pub fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
    check(g, x, dwp);
    assert!(dyt.len() >= g.pixels() * g.c_pad(), "conv dyt too short");
    #[cfg(target_arch = "x86_64")]
    if crate::kernels::simd::level() == crate::kernels::simd::Level::Avx512 && g.kw <= 7 {
        // SAFETY: AVX-512F is available and the lengths were checked above.
        unsafe { avx512::weight_grad_image(g, x, dyt, dwp) };
        return;
    }
    reference::weight_grad_image(g, x, dyt, dwp);
}

/// `dx += col2im(dyt · W)` for one image; `w` in PyTorch layout `[c_out, k]`, `dcol` a
/// scratch of `pixels · k` floats.
pub fn input_grad_image(g: &ConvGeom, dyt: &[f32], w: &[f32], dcol: &mut [f32], dx: &mut [f32]) {
    let (p, k, cp) = (g.pixels(), g.k(), g.c_pad());
    assert!(dyt.len() >= p * cp && w.len() >= g.c_out * k && dcol.len() >= p * k);
    assert!(dx.len() >= g.in_len());
    let a = faer::MatRef::from_row_major_slice_with_stride(
        &dyt[..(p - 1) * cp + g.c_out],
        p,
        g.c_out,
        cp,
    );
    let b = faer::MatRef::from_row_major_slice(&w[..g.c_out * k], g.c_out, k);
    let c = faer::MatMut::from_row_major_slice_mut(&mut dcol[..p * k], p, k);
    faer::linalg::matmul::matmul(c, faer::Accum::Replace, a, b, 1.0f32, faer::Par::Seq);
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

/// Portable kernels (and the ground truth for tests).
pub mod reference {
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
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{ConvGeom, LANES};
    use std::arch::x86_64::*;

    /// Widest pixel tile (accumulator registers) of the forward kernel.
    const TMAX: usize = 16;

    fn tile_width(rem: usize) -> usize {
        if rem <= TMAX {
            rem
        } else if rem < 2 * TMAX {
            rem.div_ceil(2)
        } else {
            TMAX
        }
    }

    /// One row tile of `T` output pixels × 16 channels; `S` is the stride when non-zero.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn fwd_tile<const T: usize, const S: usize>(
        x: *const f32,
        g: &ConvGeom,
        oy: usize,
        ox: usize,
        w: *const f32,
        bias: __m512,
        tmp: *mut f32,
    ) {
        let s = if S == 0 { g.stride } else { S };
        let hw = g.h * g.w;
        let mut acc = [bias; T];
        let mut wp = w;
        // SAFETY (whole body): the caller checked that every tap of every pixel in the tile
        // lies inside `x`, that `w` holds `k` packed taps and `tmp` 16·T floats.
        unsafe {
            for ci in 0..g.c_in {
                for ky in 0..g.kh {
                    let row = x.add(ci * hw + (oy * s + ky) * g.w + ox * s);
                    for kx in 0..g.kw {
                        let wv = _mm512_loadu_ps(wp);
                        wp = wp.add(LANES);
                        let p = row.add(kx);
                        for (t, a) in acc.iter_mut().enumerate() {
                            *a = _mm512_fmadd_ps(_mm512_set1_ps(*p.add(t * s)), wv, *a);
                        }
                    }
                }
            }
            for (t, a) in acc.iter().enumerate() {
                _mm512_storeu_ps(tmp.add(t * LANES), *a);
            }
        }
    }

    macro_rules! dispatch_t {
        ($t:expr, $s:literal, $($arg:expr),*) => {
            match $t {
                1 => fwd_tile::<1, $s>($($arg),*),
                2 => fwd_tile::<2, $s>($($arg),*),
                3 => fwd_tile::<3, $s>($($arg),*),
                4 => fwd_tile::<4, $s>($($arg),*),
                5 => fwd_tile::<5, $s>($($arg),*),
                6 => fwd_tile::<6, $s>($($arg),*),
                7 => fwd_tile::<7, $s>($($arg),*),
                8 => fwd_tile::<8, $s>($($arg),*),
                9 => fwd_tile::<9, $s>($($arg),*),
                10 => fwd_tile::<10, $s>($($arg),*),
                11 => fwd_tile::<11, $s>($($arg),*),
                12 => fwd_tile::<12, $s>($($arg),*),
                13 => fwd_tile::<13, $s>($($arg),*),
                14 => fwd_tile::<14, $s>($($arg),*),
                15 => fwd_tile::<15, $s>($($arg),*),
                _ => fwd_tile::<16, $s>($($arg),*),
            }
        };
    }

    /// AVX-512 [`super::forward_image`]; the caller checked all lengths.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn forward_image(
        g: &ConvGeom,
        x: &[f32],
        wp: &[f32],
        bias: &[f32],
        relu: bool,
        out: &mut [f32],
    ) {
        let (oh, ow, k) = (g.oh(), g.ow(), g.k());
        let mut tmp = [0.0f32; LANES * TMAX];
        for cb in 0..g.blocks() {
            let nvalid = LANES.min(g.c_out - cb * LANES);
            let mut bb = [0.0f32; LANES];
            bb[..nvalid].copy_from_slice(&bias[cb * LANES..cb * LANES + nvalid]);
            // SAFETY: `bb` holds 16 floats.
            let bvec = unsafe { _mm512_loadu_ps(bb.as_ptr()) };
            let wb = wp[cb * k * LANES..(cb + 1) * k * LANES].as_ptr();
            for oy in 0..oh {
                let mut ox = 0;
                while ox < ow {
                    let t = tile_width(ow - ox);
                    let args = (x.as_ptr(), g, oy, ox, wb, bvec, tmp.as_mut_ptr());
                    // SAFETY: pixels ox..ox+t of row oy are inside the output, so all their
                    // taps are inside `x` (valid padding); `tmp` holds 16·TMAX floats.
                    unsafe {
                        match g.stride {
                            1 => dispatch_t!(
                                t, 1, args.0, args.1, args.2, args.3, args.4, args.5, args.6
                            ),
                            2 => dispatch_t!(
                                t, 2, args.0, args.1, args.2, args.3, args.4, args.5, args.6
                            ),
                            _ => dispatch_t!(
                                t, 0, args.0, args.1, args.2, args.3, args.4, args.5, args.6
                            ),
                        }
                    }
                    for c in 0..nvalid {
                        let o = &mut out[(cb * LANES + c) * oh * ow + oy * ow + ox..][..t];
                        for (j, v) in o.iter_mut().enumerate() {
                            let a = tmp[j * LANES + c];
                            *v = if relu && a <= 0.0 { 0.0 } else { a };
                        }
                    }
                    ox += t;
                }
            }
        }
    }

    /// Taps `(ci, ky0..ky0+R, 0..KW)` × 16 channels, summed over all pixels.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn wg_tile<const KW: usize, const R: usize>(
        x: *const f32,
        g: &ConvGeom,
        ci: usize,
        ky0: usize,
        dyt: *const f32,
        dst: *mut f32,
    ) {
        let (oh, ow, s, cp, k_row) = (g.oh(), g.ow(), g.stride, g.c_pad(), g.kw);
        let mut acc = [[_mm512_setzero_ps(); KW]; R];
        // SAFETY (whole body): the caller checked that the taps of every pixel are inside
        // `x`, that `dyt` holds pixels·c_pad floats from this block's offset and that `dst`
        // holds the R rows of KW packed taps.
        unsafe {
            for oy in 0..oh {
                let mut rows = [x; R];
                for (r, p) in rows.iter_mut().enumerate() {
                    *p = x.add(ci * g.h * g.w + (oy * s + ky0 + r) * g.w);
                }
                let mut d = dyt.add(oy * ow * cp);
                for _ in 0..ow {
                    let dv = _mm512_loadu_ps(d);
                    for r in 0..R {
                        for kx in 0..KW {
                            acc[r][kx] =
                                _mm512_fmadd_ps(_mm512_set1_ps(*rows[r].add(kx)), dv, acc[r][kx]);
                        }
                        rows[r] = rows[r].add(s);
                    }
                    d = d.add(cp);
                }
            }
            for r in 0..R {
                for kx in 0..KW {
                    let p = dst.add((r * k_row + kx) * LANES);
                    _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), acc[r][kx]));
                }
            }
        }
    }

    macro_rules! dispatch_r {
        ($kw:literal, $r:expr, $($arg:expr),*) => {
            match $r {
                1 => wg_tile::<$kw, 1>($($arg),*),
                2 => wg_tile::<$kw, 2>($($arg),*),
                3 => wg_tile::<$kw, 3>($($arg),*),
                _ => wg_tile::<$kw, 4>($($arg),*),
            }
        };
    }

    /// AVX-512 [`super::weight_grad_image`] for `kw ≤ 7`; the caller checked all lengths.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
        let k = g.k();
        // Rows of taps per register tile: as many as fit ~24 accumulators, at most 4.
        let rmax = (24 / g.kw).clamp(1, 4);
        for cb in 0..g.blocks() {
            for ci in 0..g.c_in {
                let mut ky0 = 0;
                while ky0 < g.kh {
                    let r = rmax.min(g.kh - ky0);
                    let t0 = (ci * g.kh + ky0) * g.kw;
                    let dst =
                        dwp[(cb * k + t0) * LANES..(cb * k + t0 + r * g.kw) * LANES].as_mut_ptr();
                    let d = dyt[cb * LANES..].as_ptr();
                    let xp = x.as_ptr();
                    // SAFETY: rows ky0..ky0+r of channel ci exist; see `wg_tile`.
                    unsafe {
                        match g.kw {
                            1 => dispatch_r!(1, r, xp, g, ci, ky0, d, dst),
                            2 => dispatch_r!(2, r, xp, g, ci, ky0, d, dst),
                            3 => dispatch_r!(3, r, xp, g, ci, ky0, d, dst),
                            4 => dispatch_r!(4, r, xp, g, ci, ky0, d, dst),
                            5 => dispatch_r!(5, r, xp, g, ci, ky0, d, dst),
                            6 => dispatch_r!(6, r, xp, g, ci, ky0, d, dst),
                            _ => dispatch_r!(7, r, xp, g, ci, ky0, d, dst),
                        }
                    }
                    ky0 += r;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn forward_and_weight_grad_match_naive_for_many_shapes() {
        for &(c_in, h, w, c_out, kh, kw, stride) in &[
            (9, 64, 64, 16, 7, 7, 2),
            (16, 29, 29, 16, 5, 5, 2),
            (16, 13, 13, 16, 3, 3, 2),
            (16, 6, 6, 16, 3, 3, 1),
            (3, 11, 9, 20, 2, 4, 3),
            (2, 40, 40, 5, 3, 3, 1),
            (1, 5, 8, 1, 1, 8, 1),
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
            for co in 0..c_out {
                for p in 0..g.pixels() {
                    dyt[p * cp + co] = dy[co * g.pixels() + p];
                }
            }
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
            let mut dcol = vec![0.0; g.pixels() * g.k()];
            let mut dx = vec![0.0; g.in_len()];
            input_grad_image(&g, &dyt, &wt, &mut dcol, &mut dx);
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
