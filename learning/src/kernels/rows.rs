//! Row-wise kernels: LayerNorm and grouped softmax, forward and backward, compiled per
//! instruction set (and an explicit AVX-512 path for TD-MPC2's groups of 8).

use crate::multiversion;

/// Sum with 16 independent partial sums (vectorises; fixed order, so deterministic).
#[inline(always)]
pub fn sum16(x: &[f32]) -> f32 {
    let mut acc = [0.0f32; 16];
    let mut chunks = x.chunks_exact(16);
    for c in &mut chunks {
        for i in 0..16 {
            acc[i] += c[i];
        }
    }
    let mut s = 0.0;
    for v in chunks.remainder() {
        s += v;
    }
    let mut t = [0.0f32; 8];
    for i in 0..8 {
        t[i] = acc[i] + acc[i + 8];
    }
    (t[0] + t[4]) + (t[1] + t[5]) + ((t[2] + t[6]) + (t[3] + t[7])) + s
}

/// Σ (x − mean)² with 16 partial sums.
#[inline(always)]
fn sum_sq_dev(x: &[f32], mean: f32) -> f32 {
    let mut acc = [0.0f32; 16];
    let mut chunks = x.chunks_exact(16);
    for c in &mut chunks {
        for i in 0..16 {
            let d = c[i] - mean;
            acc[i] += d * d;
        }
    }
    let mut s = 0.0;
    for v in chunks.remainder() {
        let d = v - mean;
        s += d * d;
    }
    sum16(&acc) + s
}

multiversion! {
    /// LayerNorm of rows of width `w.len()`: `out = (x − mean)·rstd·w + b`, recording each
    /// row's mean and `rstd = 1/√(var + eps)` (biased variance).
    pub fn layer_norm_fwd(x: &[f32], w: &[f32], b: &[f32], eps: f32, out: &mut [f32], mean: &mut [f32], rstd: &mut [f32]) {
        let d = w.len();
        let n = d as f32;
        for (r, (xr, o)) in x.chunks_exact(d).zip(out.chunks_exact_mut(d)).enumerate() {
            let m = sum16(xr) / n;
            let s = 1.0 / (sum_sq_dev(xr, m) / n + eps).sqrt();
            mean[r] = m;
            rstd[r] = s;
            for (((o, &xv), &wv), &bv) in o.iter_mut().zip(xr).zip(w).zip(b) {
                *o = (xv - m) * s * wv + bv;
            }
        }
    }
}

multiversion! {
    /// LayerNorm backward: accumulates `gw += Σ g·x̂`, `gb += Σ g`, and when `gx` is
    /// non-empty writes `gx = rstd·(g·w − mean(g·w) − x̂·mean(g·w·x̂))`. `tmp` holds 3·d
    /// floats of scratch.
    pub fn layer_norm_bwd(x: &[f32], w: &[f32], g: &[f32], mean: &[f32], rstd: &[f32], gx: &mut [f32], gw: &mut [f32], gb: &mut [f32], tmp: &mut [f32]) {
        let d = w.len();
        let (xh, rest) = tmp.split_at_mut(d);
        let (gxh, prod) = rest.split_at_mut(d);
        for (r, (xr, gr)) in x.chunks_exact(d).zip(g.chunks_exact(d)).enumerate() {
            let (m, s) = (mean[r], rstd[r]);
            for j in 0..d {
                let h = (xr[j] - m) * s;
                let q = gr[j] * w[j];
                xh[j] = h;
                gxh[j] = q;
                prod[j] = q * h;
                gw[j] += gr[j] * h;
                gb[j] += gr[j];
            }
            if !gx.is_empty() {
                let c1 = sum16(gxh) / d as f32;
                let c2 = sum16(prod) / d as f32;
                for ((o, &q), &h) in gx[r * d..(r + 1) * d].iter_mut().zip(gxh.iter()).zip(xh.iter()) {
                    *o = s * (q - c1 - h * c2);
                }
            }
        }
    }
}

/// Softmax within groups of `group` consecutive elements.
pub fn softmax_groups_fwd(x: &[f32], group: usize, out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if group == 8 && crate::kernels::simd::level() == crate::kernels::simd::Level::Avx512 {
        // SAFETY: AVX-512F is available.
        unsafe { avx512::softmax8_fwd(x, out) };
        return;
    }
    for (o, xr) in out.chunks_exact_mut(group).zip(x.chunks_exact(group)) {
        let m = xr.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
        let mut s = 0.0;
        for j in 0..group {
            o[j] = crate::kernels::math::exp(xr[j] - m);
            s += o[j];
        }
        for v in o.iter_mut() {
            *v /= s;
        }
    }
}

/// Softmax backward within groups: `gx = y·(g − Σ_group y·g)`.
pub fn softmax_groups_bwd(y: &[f32], g: &[f32], group: usize, out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if group == 8 && crate::kernels::simd::level() == crate::kernels::simd::Level::Avx512 {
        // SAFETY: AVX-512F is available.
        unsafe { avx512::softmax8_bwd(y, g, out) };
        return;
    }
    for ((o, yr), gr) in out
        .chunks_exact_mut(group)
        .zip(y.chunks_exact(group))
        .zip(g.chunks_exact(group))
    {
        let dot: f32 = yr.iter().zip(gr).map(|(a, b)| a * b).sum();
        for j in 0..group {
            o[j] = yr[j] * (gr[j] - dot);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    /// Per-lane maximum (`max`) or sum (`sum`) over each group of 8 lanes, broadcast back
    /// to the group's lanes. Sums use the pairing ((0+1)+(2+3))+((4+5)+(6+7)).
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn group8_max(v: __m512) -> __m512 {
        let a = _mm512_max_ps(v, _mm512_permute_ps::<0b10_11_00_01>(v));
        let b = _mm512_max_ps(a, _mm512_permute_ps::<0b01_00_11_10>(a));
        _mm512_max_ps(b, _mm512_shuffle_f32x4::<0b10_11_00_01>(b, b))
    }

    #[target_feature(enable = "avx512f")]
    #[inline]
    fn group8_sum(v: __m512) -> __m512 {
        let a = _mm512_add_ps(v, _mm512_permute_ps::<0b10_11_00_01>(v));
        let b = _mm512_add_ps(a, _mm512_permute_ps::<0b01_00_11_10>(a));
        _mm512_add_ps(b, _mm512_shuffle_f32x4::<0b10_11_00_01>(b, b))
    }

    /// [`crate::kernels::math::exp`] on 16 lanes, operation for operation (same bits).
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn exp16(x: __m512) -> __m512 {
        let xc = _mm512_min_ps(
            _mm512_max_ps(x, _mm512_set1_ps(-87.0)),
            _mm512_set1_ps(88.0),
        );
        let magic = _mm512_set1_ps(12_582_912.0);
        let t = _mm512_add_ps(
            _mm512_mul_ps(xc, _mm512_set1_ps(std::f32::consts::LOG2_E)),
            magic,
        );
        let n = _mm512_sub_ps(t, magic);
        let r = _mm512_sub_ps(
            _mm512_sub_ps(xc, _mm512_mul_ps(n, _mm512_set1_ps(0.693_359_4))),
            _mm512_mul_ps(n, _mm512_set1_ps(-2.121_944_4e-4)),
        );
        let r2 = _mm512_mul_ps(r, r);
        let mut p = _mm512_set1_ps(1.987_569_1e-4);
        for c in [
            1.398_199_9e-3f32,
            8.333_452e-3,
            4.166_579_6e-2,
            1.666_666_5e-1,
            5.000_000_1e-1,
        ] {
            p = _mm512_add_ps(_mm512_mul_ps(p, r), _mm512_set1_ps(c));
        }
        let e = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(p, r2), r), _mm512_set1_ps(1.0));
        let bits = _mm512_slli_epi32::<23>(_mm512_add_epi32(
            _mm512_sub_epi32(_mm512_castps_si512(t), _mm512_castps_si512(magic)),
            _mm512_set1_epi32(127),
        ));
        let y = _mm512_mul_ps(e, _mm512_castsi512_ps(bits));
        let y = _mm512_mask_mov_ps(
            y,
            _mm512_cmp_ps_mask::<_CMP_GT_OQ>(x, _mm512_set1_ps(88.72)),
            _mm512_set1_ps(f32::INFINITY),
        );
        let y = _mm512_mask_mov_ps(
            y,
            _mm512_cmp_ps_mask::<_CMP_LT_OQ>(x, _mm512_set1_ps(-87.33)),
            _mm512_setzero_ps(),
        );
        _mm512_mask_mov_ps(y, _mm512_cmp_ps_mask::<_CMP_UNORD_Q>(x, x), x)
    }

    /// Softmax over groups of 8, two groups per register.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn softmax8_fwd(x: &[f32], out: &mut [f32]) {
        let n = x.len().min(out.len());
        let mut i = 0;
        while i + 16 <= n {
            // SAFETY: i + 16 ≤ n.
            unsafe {
                let v = _mm512_loadu_ps(x.as_ptr().add(i));
                let e = exp16(_mm512_sub_ps(v, group8_max(v)));
                _mm512_storeu_ps(out.as_mut_ptr().add(i), _mm512_div_ps(e, group8_sum(e)));
            }
            i += 16;
        }
        if i < n {
            // One group of 8 left: pad the upper half with copies of it.
            let mut buf = [0.0f32; 16];
            buf[..8].copy_from_slice(&x[i..i + 8]);
            buf[8..].copy_from_slice(&x[i..i + 8]);
            // SAFETY: `buf` holds 16 floats.
            unsafe {
                let v = _mm512_loadu_ps(buf.as_ptr());
                let e = exp16(_mm512_sub_ps(v, group8_max(v)));
                _mm512_storeu_ps(buf.as_mut_ptr(), _mm512_div_ps(e, group8_sum(e)));
            }
            out[i..i + 8].copy_from_slice(&buf[..8]);
        }
    }

    /// Softmax backward over groups of 8: `y·(g − Σ_group y·g)`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn softmax8_bwd(y: &[f32], g: &[f32], out: &mut [f32]) {
        let n = y.len().min(g.len()).min(out.len());
        let mut i = 0;
        while i + 16 <= n {
            // SAFETY: i + 16 ≤ n.
            unsafe {
                let yv = _mm512_loadu_ps(y.as_ptr().add(i));
                let gv = _mm512_loadu_ps(g.as_ptr().add(i));
                let dot = group8_sum(_mm512_mul_ps(yv, gv));
                _mm512_storeu_ps(
                    out.as_mut_ptr().add(i),
                    _mm512_mul_ps(yv, _mm512_sub_ps(gv, dot)),
                );
            }
            i += 16;
        }
        if i < n {
            let dot: f32 = y[i..i + 8]
                .iter()
                .zip(&g[i..i + 8])
                .map(|(a, b)| a * b)
                .sum();
            for j in i..i + 8 {
                out[j] = y[j] * (g[j] - dot);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group8_softmax_matches_portable_loop() {
        let x: Vec<f32> = (0..8 * 37)
            .map(|i| ((i as f32) * 0.73).sin() * 6.0)
            .collect();
        let mut fast = vec![0.0; x.len()];
        softmax_groups_fwd(&x, 8, &mut fast);
        for (gi, (f, xr)) in fast.chunks(8).zip(x.chunks(8)).enumerate() {
            let m = xr.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
            let e: Vec<f64> = xr.iter().map(|&v| ((v - m) as f64).exp()).collect();
            let s: f64 = e.iter().sum();
            for j in 0..8 {
                assert!((f[j] as f64 - e[j] / s).abs() < 1e-6, "group {gi}");
            }
        }
        let g: Vec<f32> = (0..x.len()).map(|i| (i as f32 * 0.31).cos()).collect();
        let mut gx = vec![0.0; x.len()];
        softmax_groups_bwd(&fast, &g, 8, &mut gx);
        for ((o, yr), gr) in gx.chunks(8).zip(fast.chunks(8)).zip(g.chunks(8)) {
            let dot: f32 = yr.iter().zip(gr).map(|(a, b)| a * b).sum();
            for j in 0..8 {
                assert!((o[j] - yr[j] * (gr[j] - dot)).abs() < 1e-6);
            }
        }
    }
}
