//! AVX-512 convolution kernels. Every function requires AVX-512F and lengths checked by
//! the safe wrappers in the parent module.

use std::arch::x86_64::*;

use super::{ConvGeom, LANES, PREFETCH_PIXELS};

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

/// Mask of the first `n` (≤ 16) lanes.
fn lanes(n: usize) -> __mmask16 {
    if n >= 16 {
        0xffff
    } else {
        ((1u32 << n) - 1) as __mmask16
    }
}

/// Transposes 16 rows of 16 floats in registers (row `i` lane `j` → row `j` lane `i`).
#[target_feature(enable = "avx512f")]
#[inline]
pub(super) fn transpose16(r: &mut [__m512; 16]) {
    let mut t = [_mm512_setzero_ps(); 16];
    for i in 0..8 {
        t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
        t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
    }
    // s[4g + j] lane L = column 4L + j of rows 4g..4g+4.
    let mut s = [_mm512_setzero_ps(); 16];
    for g in 0..4 {
        s[4 * g] = _mm512_shuffle_ps::<0x44>(t[4 * g], t[4 * g + 2]);
        s[4 * g + 1] = _mm512_shuffle_ps::<0xEE>(t[4 * g], t[4 * g + 2]);
        s[4 * g + 2] = _mm512_shuffle_ps::<0x44>(t[4 * g + 1], t[4 * g + 3]);
        s[4 * g + 3] = _mm512_shuffle_ps::<0xEE>(t[4 * g + 1], t[4 * g + 3]);
    }
    for j in 0..4 {
        let u = _mm512_shuffle_f32x4::<0x88>(s[j], s[4 + j]);
        let v = _mm512_shuffle_f32x4::<0xDD>(s[j], s[4 + j]);
        let u2 = _mm512_shuffle_f32x4::<0x88>(s[8 + j], s[12 + j]);
        let v2 = _mm512_shuffle_f32x4::<0xDD>(s[8 + j], s[12 + j]);
        r[j] = _mm512_shuffle_f32x4::<0x88>(u, u2);
        r[8 + j] = _mm512_shuffle_f32x4::<0xDD>(u, u2);
        r[4 + j] = _mm512_shuffle_f32x4::<0x88>(v, v2);
        r[12 + j] = _mm512_shuffle_f32x4::<0xDD>(v, v2);
    }
}

/// One row tile of `T` output pixels × 16 channels, accumulated over all taps.
/// `S` / `KW` are the stride / kernel width when non-zero (then addresses are constant
/// offsets of one base register), else read from `g`.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn fwd_tile<const T: usize, const S: usize, const KW: usize>(
    x: *const f32,
    g: &ConvGeom,
    oy: usize,
    ox: usize,
    w: *const f32,
    bias: __m512,
    acc_out: &mut [__m512; 16],
) {
    let s = if S == 0 { g.stride } else { S };
    let kw = if KW == 0 { g.kw } else { KW };
    let hw = g.h * g.w;
    let mut acc = [bias; T];
    let mut wp = w;
    // SAFETY (whole body): the caller checked that every tap of every pixel of the tile
    // lies inside `x` and that `w` holds the block's k packed taps.
    unsafe {
        for ci in 0..g.c_in {
            for ky in 0..g.kh {
                let row = x.add(ci * hw + (oy * s + ky) * g.w + ox * s);
                for kx in 0..kw {
                    let wv = _mm512_loadu_ps(wp.add(kx * LANES));
                    let p = row.add(kx);
                    for (t, a) in acc.iter_mut().enumerate() {
                        *a = _mm512_fmadd_ps(_mm512_set1_ps(*p.add(t * s)), wv, *a);
                    }
                }
                wp = wp.add(kw * LANES);
            }
        }
    }
    acc_out[..T].copy_from_slice(&acc);
}

macro_rules! dispatch_t {
    ($t:expr, $s:literal, $kw:literal, $($arg:expr),*) => {
        match $t {
            1 => fwd_tile::<1, $s, $kw>($($arg),*),
            2 => fwd_tile::<2, $s, $kw>($($arg),*),
            3 => fwd_tile::<3, $s, $kw>($($arg),*),
            4 => fwd_tile::<4, $s, $kw>($($arg),*),
            5 => fwd_tile::<5, $s, $kw>($($arg),*),
            6 => fwd_tile::<6, $s, $kw>($($arg),*),
            7 => fwd_tile::<7, $s, $kw>($($arg),*),
            8 => fwd_tile::<8, $s, $kw>($($arg),*),
            9 => fwd_tile::<9, $s, $kw>($($arg),*),
            10 => fwd_tile::<10, $s, $kw>($($arg),*),
            11 => fwd_tile::<11, $s, $kw>($($arg),*),
            12 => fwd_tile::<12, $s, $kw>($($arg),*),
            13 => fwd_tile::<13, $s, $kw>($($arg),*),
            14 => fwd_tile::<14, $s, $kw>($($arg),*),
            15 => fwd_tile::<15, $s, $kw>($($arg),*),
            _ => fwd_tile::<16, $s, $kw>($($arg),*),
        }
    };
}

/// Forward convolution of one image (see [`super::forward_image`]).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn forward_image(
    g: &ConvGeom,
    x: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    let (oh, ow, k, pix) = (g.oh(), g.ow(), g.k(), g.pixels());
    let zero = _mm512_setzero_ps();
    for cb in 0..g.blocks() {
        let nvalid = LANES.min(g.c_out - cb * LANES);
        let mut bb = [0.0f32; LANES];
        bb[..nvalid].copy_from_slice(&bias[cb * LANES..cb * LANES + nvalid]);
        // SAFETY: `bb` holds 16 floats.
        let bvec = unsafe { _mm512_loadu_ps(bb.as_ptr()) };
        let wb = wp[cb * k * LANES..(cb + 1) * k * LANES].as_ptr();
        let obase = &mut out[cb * LANES * pix..(cb * LANES + nvalid) * pix];
        for oy in 0..oh {
            let mut ox = 0;
            while ox < ow {
                let t = tile_width(ow - ox);
                let mut acc = [zero; 16];
                let xp = x.as_ptr();
                // SAFETY: pixels ox..ox+t of row oy are inside the output, so all their taps
                // are inside `x` (valid padding).
                unsafe {
                    let a = &mut acc;
                    match (g.stride, g.kw) {
                        (2, 7) => dispatch_t!(t, 2, 7, xp, g, oy, ox, wb, bvec, a),
                        (2, 5) => dispatch_t!(t, 2, 5, xp, g, oy, ox, wb, bvec, a),
                        (2, 3) => dispatch_t!(t, 2, 3, xp, g, oy, ox, wb, bvec, a),
                        (1, 3) => dispatch_t!(t, 1, 3, xp, g, oy, ox, wb, bvec, a),
                        (1, _) => dispatch_t!(t, 1, 0, xp, g, oy, ox, wb, bvec, a),
                        (2, _) => dispatch_t!(t, 2, 0, xp, g, oy, ox, wb, bvec, a),
                        _ => dispatch_t!(t, 0, 0, xp, g, oy, ox, wb, bvec, a),
                    }
                }
                if relu {
                    for a in acc[..t].iter_mut() {
                        *a = _mm512_max_ps(*a, zero);
                    }
                }
                // Pixel-major tile → channel rows.
                transpose16(&mut acc);
                let m = lanes(t);
                for (c, row) in acc[..nvalid].iter().enumerate() {
                    let dst = &mut obase[c * pix + oy * ow + ox..c * pix + oy * ow + ox + t];
                    // SAFETY: `dst` holds the t ≤ 16 floats the mask writes.
                    unsafe { _mm512_mask_storeu_ps(dst.as_mut_ptr(), m, *row) };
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
    // SAFETY (whole body): the caller checked that the taps of every pixel are inside `x`,
    // that `dyt` holds pixels·c_pad floats from this block's offset and that `dst` holds
    // the R rows of KW packed taps.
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

/// Weight gradient of one image for `kw ≤ 7` (see [`super::weight_grad_image`]).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
    let k = g.k();
    // Rows of taps per register tile: as many as fit ~24 accumulators, at most 4.
    let rmax = (24 / g.kw).clamp(1, 4);
    for cb in 0..g.blocks() {
        for ci in 0..g.c_in {
            let mut ky0 = 0;
            while ky0 < g.kh {
                let r = rmax.min(g.kh - ky0);
                let t0 = (ci * g.kh + ky0) * g.kw;
                let dst = dwp[(cb * k + t0) * LANES..(cb * k + t0 + r * g.kw) * LANES].as_mut_ptr();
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

/// `dyt[p][c] = mask(dy[c][p])`, `db[c] += Σ_p` for `c_out = 16` (see
/// [`super::output_grad_to_pixel_major`]).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn output_grad_to_pixel_major16(
    pix: usize,
    dy: &[f32],
    y: &[f32],
    relu: bool,
    dyt: &mut [f32],
    db: &mut [f32],
) {
    let zero = _mm512_setzero_ps();
    let mut sums = [zero; 16];
    let mut p = 0;
    while p < pix {
        let n = LANES.min(pix - p);
        let m = lanes(n);
        let mut r = [zero; 16];
        for c in 0..16 {
            // SAFETY: channel c holds pixels p..p+n; the mask limits the read to them.
            // A prefetch needs no valid address (it is dropped past the buffer).
            unsafe {
                // 32 streams (dy and y of 16 channels) are more than the hardware
                // prefetchers follow; fetch ahead by hand (8 groups ≈ one DRAM latency).
                let ahead = c * pix + p + PREFETCH_PIXELS;
                _mm_prefetch::<_MM_HINT_T0>(dy.as_ptr().wrapping_add(ahead) as *const i8);
                if relu {
                    _mm_prefetch::<_MM_HINT_T0>(y.as_ptr().wrapping_add(ahead) as *const i8);
                }
                let g = _mm512_maskz_loadu_ps(m, dy[c * pix + p..].as_ptr());
                r[c] = if relu {
                    let yv = _mm512_maskz_loadu_ps(m, y[c * pix + p..].as_ptr());
                    _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_GT_OQ>(yv, zero), g)
                } else {
                    g
                };
            }
            sums[c] = _mm512_add_ps(sums[c], r[c]);
        }
        transpose16(&mut r);
        for (j, row) in r[..n].iter().enumerate() {
            // SAFETY: dyt holds pix·16 floats.
            unsafe { _mm512_storeu_ps(dyt[(p + j) * LANES..].as_mut_ptr(), *row) };
        }
        p += n;
    }
    for c in 0..16 {
        db[c] += _mm512_reduce_add_ps(sums[c]);
    }
}

/// `N` pixels of one output row: `xt[pos_j] += Σ_c d[j][c]·w[c]` (16-lane vectors over the
/// input channels), `pos_j = base + (ox + j)·s`.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn ig_pixels<const N: usize>(
    xt: *mut f32,
    base: usize,
    ox: usize,
    s: usize,
    drow: *const f32,
    cp: usize,
    w: &[__m512; 16],
) {
    // SAFETY: the caller guarantees every position and pixel is in range.
    unsafe {
        let mut acc = [_mm512_setzero_ps(); N];
        for (j, a) in acc.iter_mut().enumerate() {
            *a = _mm512_loadu_ps(xt.add((base + (ox + j) * s) * LANES));
        }
        for (c, wc) in w.iter().enumerate() {
            for (j, a) in acc.iter_mut().enumerate() {
                *a = _mm512_fmadd_ps(_mm512_set1_ps(*drow.add((ox + j) * cp + c)), *wc, *a);
            }
        }
        for (j, a) in acc.iter().enumerate() {
            _mm512_storeu_ps(xt.add((base + (ox + j) * s) * LANES), *a);
        }
    }
}

/// Input gradient of one image for `c_in % 16 == 0`: `dxt[cib][pos][16] += Σ_co dyt·W`
/// with the tap's weights in registers, eight pixels in flight, then a transpose into
/// `dx` (see [`super::input_grad_image`]). `wi` is [`super::pack_weight_for_input_grad`].
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn input_grad_image(
    g: &ConvGeom,
    dyt: &[f32],
    wi: &[f32],
    dxt: &mut [f32],
    dx: &mut [f32],
) {
    let (oh, ow, s, cp, hw) = (g.oh(), g.ow(), g.stride, g.c_pad(), g.h * g.w);
    let taps = g.kh * g.kw;
    let cibs = g.c_in / LANES;
    dxt[..cibs * hw * LANES].fill(0.0);
    for cib in 0..cibs {
        let xt = &mut dxt[cib * hw * LANES..(cib + 1) * hw * LANES];
        for ky in 0..g.kh {
            for kx in 0..g.kw {
                for cb in 0..g.blocks() {
                    let wt = &wi[((cib * taps + ky * g.kw + kx) * cp + cb * LANES) * LANES..]
                        [..LANES * LANES];
                    let mut wv = [_mm512_setzero_ps(); 16];
                    for (c, v) in wv.iter_mut().enumerate() {
                        // SAFETY: `wt` holds 16 vectors.
                        *v = unsafe { _mm512_loadu_ps(wt[c * LANES..].as_ptr()) };
                    }
                    for oy in 0..oh {
                        let base = (oy * s + ky) * g.w + kx;
                        let drow = &dyt[oy * ow * cp + cb * LANES..];
                        let mut ox = 0;
                        while ox < ow {
                            let n = 8.min(ow - ox);
                            let xp = xt.as_mut_ptr();
                            let dp = drow.as_ptr();
                            // SAFETY: positions base + (ox+j)·s are inside the image for every
                            // output pixel; `drow` holds the block's 16 channels per pixel.
                            unsafe {
                                match n {
                                    8 => ig_pixels::<8>(xp, base, ox, s, dp, cp, &wv),
                                    7 => ig_pixels::<7>(xp, base, ox, s, dp, cp, &wv),
                                    6 => ig_pixels::<6>(xp, base, ox, s, dp, cp, &wv),
                                    5 => ig_pixels::<5>(xp, base, ox, s, dp, cp, &wv),
                                    4 => ig_pixels::<4>(xp, base, ox, s, dp, cp, &wv),
                                    3 => ig_pixels::<3>(xp, base, ox, s, dp, cp, &wv),
                                    2 => ig_pixels::<2>(xp, base, ox, s, dp, cp, &wv),
                                    _ => ig_pixels::<1>(xp, base, ox, s, dp, cp, &wv),
                                }
                            }
                            ox += n;
                        }
                    }
                }
            }
        }
        // [pos][16 ci] → dx[ci][pos].
        let mut p = 0;
        while p < hw {
            let n = LANES.min(hw - p);
            let mut r = [_mm512_setzero_ps(); 16];
            for (j, v) in r[..n].iter_mut().enumerate() {
                // SAFETY: position p + j < hw.
                *v = unsafe { _mm512_loadu_ps(xt[(p + j) * LANES..].as_ptr()) };
            }
            transpose16(&mut r);
            let m = lanes(n);
            for (c, row) in r.iter().enumerate() {
                let dst = dx[(cib * LANES + c) * hw + p..].as_mut_ptr();
                // SAFETY: the mask limits the access to the n positions left in the channel.
                unsafe {
                    _mm512_mask_storeu_ps(
                        dst,
                        m,
                        _mm512_add_ps(_mm512_maskz_loadu_ps(m, dst), *row),
                    )
                };
            }
            p += n;
        }
    }
}
