//! AVX-512 kernels for wide outputs (≥ 12 pixels per row), with output pixels along the
//! vector lanes.
//!
//! The input is first split by column phase (`x[c][y][s·m + φ]` → `xs[c][y][φ][m]`) so
//! that 16 consecutive output pixels of one tap are 16 consecutive floats. A register tile
//! holds R rows × V vectors of 16 pixels × C output channels; per tap it loads R·V input
//! vectors and C broadcast weights for R·V·C FMAs (24 FMAs per 10 loads for the study's
//! first layer), against one load per FMA for the pixel-tile kernel. (The same idea for
//! the weight gradient measured slower than the pixel-tile kernel here, so only the
//! forward pass has a wide form.)

use std::arch::x86_64::*;

use super::{ConvGeom, LANES};

/// Floats of padding after a split image, so that full-vector loads past a row end stay
/// inside the buffer (their extra lanes are never stored or are masked).
pub(super) const SPLIT_PAD: usize = 64;

/// Phase-row width `⌈w / s⌉` of the split layout.
pub(super) fn split_width(g: &ConvGeom) -> usize {
    g.w.div_ceil(g.stride)
}

/// Elements of one split image, padding included.
pub(super) fn split_len(g: &ConvGeom) -> usize {
    g.c_in * g.h * g.stride * split_width(g) + SPLIT_PAD
}

/// True when the wide kernel handles this geometry: at least 24 output columns (rows of
/// 13 pixels fill 13 of 16 lanes and measured no faster than the pixel-tile kernel).
pub(super) fn applies(g: &ConvGeom) -> bool {
    matches!(g.stride, 1 | 2) && g.ow() >= 24
}

fn lanes(n: usize) -> __mmask16 {
    if n >= 16 {
        0xffff
    } else {
        ((1u32 << n) - 1) as __mmask16
    }
}

/// Splits one row of `w` columns into `dst[φ·wp + m] = col(s·m + φ)` (zero where
/// `s·m + φ ≥ w`), `dst` of length `s·wp`, for the wide kernels' strides 1 and 2.
/// `load(at, n)` gives columns `at..at + n` (n ≤ 16) in the low lanes of a vector.
#[target_feature(enable = "avx512f")]
#[inline]
fn split_row_by(
    w: usize,
    s: usize,
    wp: usize,
    dst: &mut [f32],
    load: impl Fn(usize, usize) -> __m512,
) {
    debug_assert!(matches!(s, 1 | 2) && wp == w.div_ceil(s) && dst.len() >= s * wp);
    if s == 1 {
        let mut m = 0;
        while m < w {
            let n = (w - m).min(16);
            // SAFETY: the mask keeps the store inside the row's n floats left of m.
            unsafe { _mm512_mask_storeu_ps(dst[m..].as_mut_ptr(), lanes(n), load(m, n)) };
            m += 16;
        }
        return;
    }
    let even = _mm512_set_epi32(30, 28, 26, 24, 22, 20, 18, 16, 14, 12, 10, 8, 6, 4, 2, 0);
    let odd = _mm512_set_epi32(31, 29, 27, 25, 23, 21, 19, 17, 15, 13, 11, 9, 7, 5, 3, 1);
    let mut m = 0;
    while 2 * m < w {
        let n = (w - 2 * m).min(32);
        let a = load(2 * m, n.min(16));
        let b = load((2 * m + 16).min(w), n.saturating_sub(16));
        let e = _mm512_permutex2var_ps(a, even, b);
        let o = _mm512_permutex2var_ps(a, odd, b);
        // SAFETY: the stores stay inside each phase row (m + ⌈n/2⌉ ≤ wp).
        unsafe {
            _mm512_mask_storeu_ps(dst[m..].as_mut_ptr(), lanes(n.div_ceil(2)), e);
            _mm512_mask_storeu_ps(dst[wp + m..].as_mut_ptr(), lanes(n / 2), o);
        }
        m += 16;
    }
    for ph in 0..2 {
        // (A phase row is at most one float longer than its columns; no memset call.)
        for v in &mut dst[ph * wp + (w + 1 - ph) / 2..(ph + 1) * wp] {
            *v = 0.0;
        }
    }
}

/// Every row of an image split into `xs` (resized to [`split_len`], its padding zeroed):
/// `row(at, dst)` writes the phase rows of the input row starting at element `at`.
#[inline(always)]
fn split_rows(g: &ConvGeom, xs: &mut Vec<f32>, mut row: impl FnMut(usize, &mut [f32])) {
    assert!(
        matches!(g.stride, 1 | 2),
        "wide kernels split strides 1 and 2"
    );
    let pitch = g.stride * split_width(g);
    xs.resize(split_len(g), 0.0);
    for r in 0..g.c_in * g.h {
        row(r * g.w, &mut xs[r * pitch..(r + 1) * pitch]);
    }
    let n = xs.len();
    xs[n - SPLIT_PAD..].fill(0.0);
}

/// Splits a whole NCHW image `x` into `xs` (resized to [`split_len`]).
#[target_feature(enable = "avx512f")]
pub(super) fn split_image(g: &ConvGeom, x: &[f32], xs: &mut Vec<f32>) {
    assert!(x.len() >= g.in_len());
    split_rows(g, xs, |at, dst| {
        let src = &x[at..at + g.w];
        split_row_by(g.w, g.stride, split_width(g), dst, |c, n| {
            // SAFETY: the mask keeps the load inside the n floats at column c.
            unsafe { _mm512_maskz_loadu_ps(lanes(n), src[c..].as_ptr()) }
        })
    });
}

/// 16 bytes as f32 `b / d + offset`, the quotient as the corrected reciprocal product
/// `q = b·r; q += (b − q·d)·r` (the operations, in order, of the scalar conversion in
/// `ops::conv::source`, so the same bits).
#[target_feature(enable = "avx512f")]
#[inline]
fn bytes_to_f32(x: __m128i, d: __m512, r: __m512, offset: __m512) -> __m512 {
    let b = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(x));
    let q = _mm512_mul_ps(b, r);
    let e = _mm512_fnmadd_ps(q, d, b);
    _mm512_add_ps(_mm512_fmadd_ps(e, r, q), offset)
}

/// [`split_image`] of a u8 NCHW image mapped by `b / d + offset` through the corrected
/// reciprocal `r` (see [`bytes_to_f32`]), converting and splitting in one pass.
#[target_feature(enable = "avx512f,avx512bw,avx512vl")]
pub(super) fn split_bytes_image(
    g: &ConvGeom,
    x: &[u8],
    [d, r, offset]: [f32; 3],
    xs: &mut Vec<f32>,
) {
    assert!(x.len() >= g.in_len());
    let (dv, rv, ov) = (_mm512_set1_ps(d), _mm512_set1_ps(r), _mm512_set1_ps(offset));
    split_rows(g, xs, |at, dst| {
        let src = &x[at..at + g.w];
        split_row_by(g.w, g.stride, split_width(g), dst, |c, n| {
            let p = src[c..].as_ptr();
            // SAFETY: a full load reads the 16 bytes at column c (n = 16 of them are
            // left); the mask keeps a partial one inside the n bytes left (none at n = 0).
            let v = unsafe {
                if n >= 16 {
                    _mm_loadu_si128(p as *const __m128i)
                } else {
                    _mm_maskz_loadu_epi8(lanes(n), p as *const i8)
                }
            };
            bytes_to_f32(v, dv, rv, ov)
        })
    });
}

/// R output rows × V vectors × C channels, starting at row `oy`, column `ox0`, channel
/// `co` of the block whose packed weights start at `w`.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn fwd_tile<
    const R: usize,
    const V: usize,
    const C: usize,
    const S: usize,
    const KW: usize,
>(
    xs: *const f32,
    g: &ConvGeom,
    oy: usize,
    ox0: usize,
    co: usize,
    w: *const f32,
    bias: &[f32; LANES],
    relu: bool,
    out: *mut f32,
) {
    let (wp, ow, pix) = (split_width(g), g.ow(), g.pixels());
    let pitch = S * wp;
    let plane = g.h * pitch;
    let mut acc = [[[_mm512_setzero_ps(); C]; V]; R];
    for c in 0..C {
        let b = _mm512_set1_ps(bias[co + c]);
        for row in acc.iter_mut() {
            for vec in row.iter_mut() {
                vec[c] = b;
            }
        }
    }
    // SAFETY (whole body): the caller checked the geometry, that `xs` is a split image of
    // it (with padding for loads past a row end), that `w` holds the block's k taps × 16
    // and that rows oy..oy+R, columns ox0..ox0+16V (masked to ow) of channels co..co+C of
    // `out` exist.
    unsafe {
        // With a constant kernel width the tap loop unrolls and every load is a row
        // pointer plus a constant displacement.
        let kw = if KW == 0 { g.kw } else { KW };
        let mut wt = w;
        for ci in 0..g.c_in {
            for ky in 0..g.kh {
                let base = xs.add(ci * plane + (oy * S + ky) * pitch + ox0);
                let mut rows = [[base; S]; R];
                for (r, row) in rows.iter_mut().enumerate() {
                    for (ph, p) in row.iter_mut().enumerate() {
                        *p = base.add(r * S * pitch + ph * wp);
                    }
                }
                for kx in 0..kw {
                    let mut xv = [[_mm512_setzero_ps(); V]; R];
                    for (r, row) in xv.iter_mut().enumerate() {
                        for (v, x) in row.iter_mut().enumerate() {
                            *x = _mm512_loadu_ps(rows[r][kx % S].add(kx / S + 16 * v));
                        }
                    }
                    for c in 0..C {
                        let wb = _mm512_set1_ps(*wt.add(c));
                        for r in 0..R {
                            for v in 0..V {
                                acc[r][v][c] = _mm512_fmadd_ps(xv[r][v], wb, acc[r][v][c]);
                            }
                        }
                    }
                    wt = wt.add(C);
                }
            }
        }
        let zero = _mm512_setzero_ps();
        for r in 0..R {
            for v in 0..V {
                let m = lanes(ow.saturating_sub(ox0 + 16 * v));
                for c in 0..C {
                    let a = if relu {
                        _mm512_max_ps(acc[r][v][c], zero)
                    } else {
                        acc[r][v][c]
                    };
                    _mm512_mask_storeu_ps(
                        out.add((co + c) * pix + (oy + r) * ow + ox0 + 16 * v),
                        m,
                        a,
                    );
                }
            }
        }
    }
}

macro_rules! fwd_c {
    ($r:literal, $v:literal, $c:expr, $s:literal, $kw:literal, $($a:expr),*) => {
        match $c {
            6 => fwd_tile::<$r, $v, 6, $s, $kw>($($a),*),
            4 => fwd_tile::<$r, $v, 4, $s, $kw>($($a),*),
            2 => fwd_tile::<$r, $v, 2, $s, $kw>($($a),*),
            _ => fwd_tile::<$r, $v, 1, $s, $kw>($($a),*),
        }
    };
}

macro_rules! fwd_rv {
    ($r:expr, $v:expr, $c:expr, $s:literal, $kw:literal, $($a:expr),*) => {
        match ($r, $v) {
            (2, 2) => fwd_c!(2, 2, $c, $s, $kw, $($a),*),
            (1, 2) => fwd_c!(1, 2, $c, $s, $kw, $($a),*),
            (4, 1) => fwd_c!(4, 1, $c, $s, $kw, $($a),*),
            (3, 1) => fwd_c!(3, 1, $c, $s, $kw, $($a),*),
            (2, 1) => fwd_c!(2, 1, $c, $s, $kw, $($a),*),
            _ => fwd_c!(1, 1, $c, $s, $kw, $($a),*),
        }
    };
}

/// Channels per register tile: groups of 6, then 4, 2, 1.
fn channel_group(left: usize) -> usize {
    match left {
        6.. => 6,
        4 | 5 => 4,
        2 | 3 => 2,
        _ => 1,
    }
}

/// Forward convolution of one split image `xs` (see [`super::forward_image`]).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn forward_image(
    g: &ConvGeom,
    xs: &[f32],
    wp: &[f32],
    bias: &[f32],
    relu: bool,
    out: &mut [f32],
) {
    let (oh, ow, k) = (g.oh(), g.ow(), g.k());
    for cb in 0..g.blocks() {
        let nvalid = LANES.min(g.c_out - cb * LANES);
        let mut bb = [0.0f32; LANES];
        bb[..nvalid].copy_from_slice(&bias[cb * LANES..cb * LANES + nvalid]);
        let wblk = &wp[cb * k * LANES..(cb + 1) * k * LANES];
        // Weights regrouped per channel group, [group][k][C], so that a group's taps are
        // contiguous (a third of the L1 footprint of the 16-wide layout for C = 6).
        let mut groups: Vec<(usize, usize, Vec<f32>)> = Vec::new();
        let mut co = 0;
        while co < nvalid {
            let c = channel_group(nvalid - co);
            let mut wgv = vec![0.0f32; k * c];
            for t in 0..k {
                wgv[t * c..(t + 1) * c].copy_from_slice(&wblk[t * LANES + co..t * LANES + co + c]);
            }
            groups.push((co, c, wgv));
            co += c;
        }
        let ob = out[cb * LANES * g.pixels()..].as_mut_ptr();
        let mut ox0 = 0;
        while ox0 < ow {
            let v = if ow - ox0 > 16 { 2 } else { 1 };
            let rmax = if v == 2 { 2 } else { 4 };
            let mut oy = 0;
            while oy < oh {
                let r = rmax.min(oh - oy);
                for (co, c, wgv) in &groups {
                    let (co, c) = (*co, *c);
                    let wb = wgv.as_ptr();
                    let xp = xs.as_ptr();
                    // SAFETY: the tile lies inside the output; see `fwd_tile`.
                    unsafe {
                        if g.stride == 2 {
                            if g.kw == 7 {
                                fwd_rv!(r, v, c, 2, 7, xp, g, oy, ox0, co, wb, &bb, relu, ob);
                            } else {
                                fwd_rv!(r, v, c, 2, 0, xp, g, oy, ox0, co, wb, &bb, relu, ob);
                            }
                        } else {
                            fwd_rv!(r, v, c, 1, 0, xp, g, oy, ox0, co, wb, &bb, relu, ob);
                        }
                    }
                }
                oy += r;
            }
            ox0 += 16 * v;
        }
    }
}
