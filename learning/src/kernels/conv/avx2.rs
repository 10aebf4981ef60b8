//! AVX2+FMA convolution kernels: the AVX-512 pixel-tile kernels with each 16-channel block
//! held in two 8-lane registers and tiles sized for 16 registers. Every output is summed in
//! the same order as by the AVX-512 kernels (pixel-tile and wide), so the two levels give
//! the same bits. Every function requires AVX2 and FMA and lengths checked by the safe
//! wrappers in the parent module.

use std::arch::x86_64::*;

use super::{ConvGeom, LANES, PREFETCH_PIXELS};

/// Widest pixel tile of the forward kernel: 12 accumulators, 2 weights, 1 broadcast.
const TMAX: usize = 6;
/// Most taps per weight-gradient tile (12 accumulators).
const WG_TAPS: usize = 6;
/// Pixels per input-gradient tile (12 accumulators).
const IG_PIX: usize = 6;

fn tile_width(rem: usize) -> usize {
    if rem <= TMAX {
        rem
    } else if rem < 2 * TMAX {
        rem.div_ceil(2)
    } else {
        TMAX
    }
}

/// One row tile of `T` output pixels × 16 channels, accumulated over all taps, written
/// pixel-major into `tile`. `S` / `KW` as in the AVX-512 kernel (0: read from `g`).
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn fwd_tile<const T: usize, const S: usize, const KW: usize>(
    x: *const f32,
    g: &ConvGeom,
    oy: usize,
    ox: usize,
    w: *const f32,
    bias: &[f32; LANES],
    relu: bool,
    tile: &mut [[f32; LANES]; TMAX],
) {
    let s = if S == 0 { g.stride } else { S };
    let kw = if KW == 0 { g.kw } else { KW };
    let hw = g.h * g.w;
    // SAFETY (whole body): the caller checked that every tap of every pixel of the tile
    // lies inside `x` and that `w` holds the block's k packed taps; `bias` and `tile` are
    // arrays of 16 floats per row.
    unsafe {
        let b = [
            _mm256_loadu_ps(bias.as_ptr()),
            _mm256_loadu_ps(bias.as_ptr().add(8)),
        ];
        let mut acc = [b; T];
        let mut wp = w;
        for ci in 0..g.c_in {
            for ky in 0..g.kh {
                let row = x.add(ci * hw + (oy * s + ky) * g.w + ox * s);
                for kx in 0..kw {
                    let w0 = _mm256_loadu_ps(wp.add(kx * LANES));
                    let w1 = _mm256_loadu_ps(wp.add(kx * LANES + 8));
                    let p = row.add(kx);
                    for (t, a) in acc.iter_mut().enumerate() {
                        let xv = _mm256_broadcast_ss(&*p.add(t * s));
                        a[0] = _mm256_fmadd_ps(xv, w0, a[0]);
                        a[1] = _mm256_fmadd_ps(xv, w1, a[1]);
                    }
                }
                wp = wp.add(kw * LANES);
            }
        }
        let zero = _mm256_setzero_ps();
        for (t, a) in acc.iter().enumerate() {
            let (a0, a1) = if relu {
                (_mm256_max_ps(a[0], zero), _mm256_max_ps(a[1], zero))
            } else {
                (a[0], a[1])
            };
            _mm256_storeu_ps(tile[t].as_mut_ptr(), a0);
            _mm256_storeu_ps(tile[t].as_mut_ptr().add(8), a1);
        }
    }
}

macro_rules! dispatch_t {
    ($t:expr, $s:literal, $kw:literal, $($arg:expr),*) => {
        match $t {
            1 => fwd_tile::<1, $s, $kw>($($arg),*),
            2 => fwd_tile::<2, $s, $kw>($($arg),*),
            3 => fwd_tile::<3, $s, $kw>($($arg),*),
            4 => fwd_tile::<4, $s, $kw>($($arg),*),
            5 => fwd_tile::<5, $s, $kw>($($arg),*),
            _ => fwd_tile::<6, $s, $kw>($($arg),*),
        }
    };
}

/// Forward convolution of one image (see [`super::forward_image`]).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn forward_image(
    g: &ConvGeom,
    x: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    let (oh, ow, k, pix) = (g.oh(), g.ow(), g.k(), g.pixels());
    let mut tile = [[0.0f32; LANES]; TMAX];
    for cb in 0..g.blocks() {
        let nvalid = LANES.min(g.c_out - cb * LANES);
        let mut bb = [0.0f32; LANES];
        bb[..nvalid].copy_from_slice(&bias[cb * LANES..cb * LANES + nvalid]);
        let wb = wp[cb * k * LANES..(cb + 1) * k * LANES].as_ptr();
        let obase = &mut out[cb * LANES * pix..(cb * LANES + nvalid) * pix];
        for oy in 0..oh {
            let mut ox = 0;
            while ox < ow {
                let t = tile_width(ow - ox);
                let xp = x.as_ptr();
                // SAFETY: pixels ox..ox+t of row oy are inside the output, so all their taps
                // are inside `x` (valid padding).
                unsafe {
                    let (b, tl) = (&bb, &mut tile);
                    match (g.stride, g.kw) {
                        (2, 7) => dispatch_t!(t, 2, 7, xp, g, oy, ox, wb, b, relu, tl),
                        (2, 5) => dispatch_t!(t, 2, 5, xp, g, oy, ox, wb, b, relu, tl),
                        (2, 3) => dispatch_t!(t, 2, 3, xp, g, oy, ox, wb, b, relu, tl),
                        (1, 3) => dispatch_t!(t, 1, 3, xp, g, oy, ox, wb, b, relu, tl),
                        (1, _) => dispatch_t!(t, 1, 0, xp, g, oy, ox, wb, b, relu, tl),
                        (2, _) => dispatch_t!(t, 2, 0, xp, g, oy, ox, wb, b, relu, tl),
                        _ => dispatch_t!(t, 0, 0, xp, g, oy, ox, wb, b, relu, tl),
                    }
                }
                let o = oy * ow + ox;
                for c in 0..nvalid {
                    let dst = &mut obase[c * pix + o..c * pix + o + t];
                    for (d, tr) in dst.iter_mut().zip(&tile[..t]) {
                        *d = tr[c];
                    }
                }
                ox += t;
            }
        }
    }
}

/// Taps `(ci, ky0..ky0+R, kx0..kx0+C)` × 16 channels, summed over all pixels, added into
/// `dst` (the packed taps of row `ky0`, column 0).
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn wg_tile<const R: usize, const C: usize>(
    x: *const f32,
    g: &ConvGeom,
    ci: usize,
    ky0: usize,
    kx0: usize,
    dyt: *const f32,
    dst: *mut f32,
) {
    let (oh, ow, s, cp) = (g.oh(), g.ow(), g.stride, g.c_pad());
    let mut acc = [[[_mm256_setzero_ps(); 2]; C]; R];
    // SAFETY (whole body): the caller checked that the taps of every pixel are inside `x`,
    // that `dyt` holds pixels·c_pad floats from this block's offset and that `dst` holds
    // the R rows of kw packed taps.
    unsafe {
        for oy in 0..oh {
            let mut rows = [x; R];
            for (r, p) in rows.iter_mut().enumerate() {
                *p = x.add(ci * g.h * g.w + (oy * s + ky0 + r) * g.w + kx0);
            }
            let mut d = dyt.add(oy * ow * cp);
            for _ in 0..ow {
                let d0 = _mm256_loadu_ps(d);
                let d1 = _mm256_loadu_ps(d.add(8));
                for r in 0..R {
                    for kx in 0..C {
                        let xv = _mm256_broadcast_ss(&*rows[r].add(kx));
                        acc[r][kx][0] = _mm256_fmadd_ps(xv, d0, acc[r][kx][0]);
                        acc[r][kx][1] = _mm256_fmadd_ps(xv, d1, acc[r][kx][1]);
                    }
                    rows[r] = rows[r].add(s);
                }
                d = d.add(cp);
            }
        }
        for r in 0..R {
            for kx in 0..C {
                let p = dst.add((r * g.kw + kx0 + kx) * LANES);
                _mm256_storeu_ps(p, _mm256_add_ps(_mm256_loadu_ps(p), acc[r][kx][0]));
                let p = p.add(8);
                _mm256_storeu_ps(p, _mm256_add_ps(_mm256_loadu_ps(p), acc[r][kx][1]));
            }
        }
    }
}

macro_rules! dispatch_rc {
    ($r:expr, $c:expr, $($arg:expr),*) => {
        match ($r, $c) {
            (1, 1) => wg_tile::<1, 1>($($arg),*),
            (2, 1) => wg_tile::<2, 1>($($arg),*),
            (3, 1) => wg_tile::<3, 1>($($arg),*),
            (4, 1) => wg_tile::<4, 1>($($arg),*),
            (5, 1) => wg_tile::<5, 1>($($arg),*),
            (_, 1) => wg_tile::<6, 1>($($arg),*),
            (1, 2) => wg_tile::<1, 2>($($arg),*),
            (2, 2) => wg_tile::<2, 2>($($arg),*),
            (_, 2) => wg_tile::<3, 2>($($arg),*),
            (1, 3) => wg_tile::<1, 3>($($arg),*),
            (_, 3) => wg_tile::<2, 3>($($arg),*),
            (_, 4) => wg_tile::<1, 4>($($arg),*),
            (_, 5) => wg_tile::<1, 5>($($arg),*),
            _ => wg_tile::<1, 6>($($arg),*),
        }
    };
}

/// Weight gradient of one image (see [`super::weight_grad_image`]): each tile sums its
/// taps over all pixels in order and is then added to `dwp`, as in the AVX-512 kernel.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn weight_grad_image(g: &ConvGeom, x: &[f32], dyt: &[f32], dwp: &mut [f32]) {
    let k = g.k();
    // Column chunks of at most 6 taps, balanced (7 → 4 + 3).
    let nch = g.kw.div_ceil(WG_TAPS);
    for cb in 0..g.blocks() {
        for ci in 0..g.c_in {
            for ch in 0..nch {
                let kx0 = ch * g.kw / nch;
                let c = (ch + 1) * g.kw / nch - kx0;
                let rmax = WG_TAPS / c;
                let mut ky0 = 0;
                while ky0 < g.kh {
                    let r = rmax.min(g.kh - ky0);
                    let t0 = (ci * g.kh + ky0) * g.kw;
                    let dst =
                        dwp[(cb * k + t0) * LANES..(cb * k + t0 + r * g.kw) * LANES].as_mut_ptr();
                    let d = dyt[cb * LANES..].as_ptr();
                    let xp = x.as_ptr();
                    // SAFETY: rows ky0..ky0+r, columns kx0..kx0+c of channel ci exist; see
                    // `wg_tile`.
                    unsafe { dispatch_rc!(r, c, xp, g, ci, ky0, kx0, d, dst) };
                    ky0 += r;
                }
            }
        }
    }
}

/// `dyt[p][c] = mask(dy[c][p])`, `db[c] += Σ_p` for `c_out = 16`, eight pixels of the 16
/// channels at a time, transposed in registers. Each channel is summed in 16 lanes (pixel
/// `p` in lane `p % 16`: even groups of eight in the low half, odd in the high) and reduced
/// as `_mm512_reduce_add_ps` does, so `dyt` and `db` have the AVX-512 kernel's bits.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn output_grad_to_pixel_major16(
    pix: usize,
    dy: &[f32],
    y: &[f32],
    relu: bool,
    dyt: &mut [f32],
    db: &mut [f32],
) {
    let zero = _mm256_setzero_ps();
    // sums[half][c]: lanes 0–7 (half 0) and 8–15 (half 1) of channel c's 16-lane sum. (The
    // 16-lane kernels also add the last group's zero lanes, which changes no sum that
    // starts at +0.)
    let mut sums = [[zero; 16]; 2];
    let mut p = 0;
    while p < pix {
        let n = 8.min(pix - p);
        let mask = tail_mask(n);
        let mut r = [zero; 16];
        for (c, rc) in r.iter_mut().enumerate() {
            // SAFETY: channel c holds pixels p..p+n; the mask limits the reads to them. A
            // prefetch needs no valid address (it is dropped past the buffer).
            unsafe {
                let ahead = c * pix + p + PREFETCH_PIXELS;
                _mm_prefetch::<_MM_HINT_T0>(dy.as_ptr().wrapping_add(ahead) as *const i8);
                if relu {
                    _mm_prefetch::<_MM_HINT_T0>(y.as_ptr().wrapping_add(ahead) as *const i8);
                }
                let g = _mm256_maskload_ps(dy.as_ptr().add(c * pix + p), mask);
                *rc = if relu {
                    let yv = _mm256_maskload_ps(y.as_ptr().add(c * pix + p), mask);
                    _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(yv, zero), g)
                } else {
                    g
                };
            }
        }
        let half = (p / 8) % 2;
        for (sc, rc) in sums[half].iter_mut().zip(&r) {
            *sc = _mm256_add_ps(*sc, *rc);
        }
        let lo = transpose8(&r[..8]);
        let hi = transpose8(&r[8..]);
        for j in 0..n {
            // SAFETY: dyt holds pix·16 floats and pixel p + j < pix.
            unsafe {
                let d = dyt.as_mut_ptr().add((p + j) * LANES);
                _mm256_storeu_ps(d, lo[j]);
                _mm256_storeu_ps(d.add(8), hi[j]);
            }
        }
        p += n;
    }
    for c in 0..16 {
        let mut lanes = [0.0f32; 16];
        // SAFETY: `lanes` holds 16 floats.
        unsafe {
            _mm256_storeu_ps(lanes.as_mut_ptr(), sums[0][c]);
            _mm256_storeu_ps(lanes.as_mut_ptr().add(8), sums[1][c]);
        }
        db[c] += reduce_add16(&lanes);
    }
}

/// A load mask of the first `n` (≤ 8) lanes.
#[target_feature(enable = "avx2")]
#[inline]
fn tail_mask(n: usize) -> __m256i {
    let idx = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    _mm256_cmpgt_epi32(_mm256_set1_epi32(n as i32), idx)
}

/// The 8 × 8 transpose of rows `r[0..8]` (row `i`, lane `j` → row `j`, lane `i`).
#[target_feature(enable = "avx2")]
#[inline]
fn transpose8(r: &[__m256]) -> [__m256; 8] {
    let t0 = _mm256_unpacklo_ps(r[0], r[1]);
    let t1 = _mm256_unpackhi_ps(r[0], r[1]);
    let t2 = _mm256_unpacklo_ps(r[2], r[3]);
    let t3 = _mm256_unpackhi_ps(r[2], r[3]);
    let t4 = _mm256_unpacklo_ps(r[4], r[5]);
    let t5 = _mm256_unpackhi_ps(r[4], r[5]);
    let t6 = _mm256_unpacklo_ps(r[6], r[7]);
    let t7 = _mm256_unpackhi_ps(r[6], r[7]);
    let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
    let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
    let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
    let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
    let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
    let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
    let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
    let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
    [
        _mm256_permute2f128_ps::<0x20>(u0, u4),
        _mm256_permute2f128_ps::<0x20>(u1, u5),
        _mm256_permute2f128_ps::<0x20>(u2, u6),
        _mm256_permute2f128_ps::<0x20>(u3, u7),
        _mm256_permute2f128_ps::<0x31>(u0, u4),
        _mm256_permute2f128_ps::<0x31>(u1, u5),
        _mm256_permute2f128_ps::<0x31>(u2, u6),
        _mm256_permute2f128_ps::<0x31>(u3, u7),
    ]
}

/// The sum of 16 lanes in `_mm512_reduce_add_ps`'s order: halves, quarters, pairs.
#[inline(always)]
pub(super) fn reduce_add16(s: &[f32; 16]) -> f32 {
    let mut a = [0.0f32; 8];
    for i in 0..8 {
        a[i] = s[i] + s[i + 8];
    }
    let mut b = [0.0f32; 4];
    for i in 0..4 {
        b[i] = a[i] + a[i + 4];
    }
    (b[0] + b[2]) + (b[1] + b[3])
}

/// `N` pixels of one output row: `xt[pos_j] += Σ_c d[j][c]·w[c]` (two 8-lane vectors over
/// the 16 input channels of the block), `pos_j = base + (ox + j)·s`; `w` holds 16 channel
/// rows of 16 floats.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn ig_pixels<const N: usize>(
    xt: *mut f32,
    base: usize,
    ox: usize,
    s: usize,
    drow: *const f32,
    cp: usize,
    w: *const f32,
) {
    // SAFETY: the caller guarantees every position and pixel is in range and that `w`
    // holds 256 floats.
    unsafe {
        let mut acc = [[_mm256_setzero_ps(); 2]; N];
        for (j, a) in acc.iter_mut().enumerate() {
            let p = xt.add((base + (ox + j) * s) * LANES);
            a[0] = _mm256_loadu_ps(p);
            a[1] = _mm256_loadu_ps(p.add(8));
        }
        for c in 0..LANES {
            let w0 = _mm256_loadu_ps(w.add(c * LANES));
            let w1 = _mm256_loadu_ps(w.add(c * LANES + 8));
            for (j, a) in acc.iter_mut().enumerate() {
                let dv = _mm256_broadcast_ss(&*drow.add((ox + j) * cp + c));
                a[0] = _mm256_fmadd_ps(dv, w0, a[0]);
                a[1] = _mm256_fmadd_ps(dv, w1, a[1]);
            }
        }
        for (j, a) in acc.iter().enumerate() {
            let p = xt.add((base + (ox + j) * s) * LANES);
            _mm256_storeu_ps(p, a[0]);
            _mm256_storeu_ps(p.add(8), a[1]);
        }
    }
}

/// Input gradient of one image for `c_in % 16 == 0` (see [`super::input_grad_image`]), in
/// the AVX-512 kernel's loop order; `wi` is [`super::pack_weight_for_input_grad`].
#[target_feature(enable = "avx2,fma")]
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
                    let wt = wi[((cib * taps + ky * g.kw + kx) * cp + cb * LANES) * LANES..]
                        [..LANES * LANES]
                        .as_ptr();
                    for oy in 0..oh {
                        let base = (oy * s + ky) * g.w + kx;
                        let dp = dyt[oy * ow * cp + cb * LANES..].as_ptr();
                        let mut ox = 0;
                        while ox < ow {
                            let n = IG_PIX.min(ow - ox);
                            let xp = xt.as_mut_ptr();
                            // SAFETY: positions base + (ox+j)·s are inside the image for every
                            // output pixel; the row holds the block's 16 channels per pixel.
                            unsafe {
                                match n {
                                    6 => ig_pixels::<6>(xp, base, ox, s, dp, cp, wt),
                                    5 => ig_pixels::<5>(xp, base, ox, s, dp, cp, wt),
                                    4 => ig_pixels::<4>(xp, base, ox, s, dp, cp, wt),
                                    3 => ig_pixels::<3>(xp, base, ox, s, dp, cp, wt),
                                    2 => ig_pixels::<2>(xp, base, ox, s, dp, cp, wt),
                                    _ => ig_pixels::<1>(xp, base, ox, s, dp, cp, wt),
                                }
                            }
                            ox += n;
                        }
                    }
                }
            }
        }
        // [pos][16 ci] → dx[ci][pos].
        for c in 0..LANES {
            let dst = &mut dx[(cib * LANES + c) * hw..(cib * LANES + c + 1) * hw];
            for (p, d) in dst.iter_mut().enumerate() {
                *d += xt[p * LANES + c];
            }
        }
    }
}
