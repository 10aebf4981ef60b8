//! Branch-free f32 transcendental functions that vectorise, and the element-wise kernels
//! built on them.
//!
//! `exp` uses Cody–Waite range reduction and a degree-6 polynomial (Cephes' `expf`
//! coefficients); its error is within 2 ulp on [-87, 88] (tested against f64 below).
//! Written without branches so that LLVM turns each loop into vector code.

use crate::multiversion;

const LOG2E: f32 = std::f32::consts::LOG2_E;
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
/// 1.5 * 2^23: adding and subtracting it rounds to the nearest integer (ties to even).
const ROUND_MAGIC: f32 = 12_582_912.0;

/// e^x in f32 (0 below -87.3, +inf above 88.7, NaN for NaN).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let xc = x.clamp(-87.0, 88.0);
    let t = xc * LOG2E + ROUND_MAGIC;
    let n = t - ROUND_MAGIC;
    let r = xc - n * LN2_HI - n * LN2_LO;
    let r2 = r * r;
    let mut p = 1.987_569_1e-4_f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_5e-1;
    p = p * r + 5.000_000_1e-1;
    let e = p * r2 + r + 1.0;
    // n is an integer in [-126, 127]; build 2^n from its bits.
    let bits = (t.to_bits().wrapping_sub(ROUND_MAGIC.to_bits()) as i32).wrapping_add(127) << 23;
    let y = e * f32::from_bits(bits as u32);
    let y = if x > 88.72 { f32::INFINITY } else { y };
    let y = if x < -87.33 { 0.0 } else { y };
    if x.is_nan() {
        x
    } else {
        y
    }
}

/// e^x − 1, accurate near 0 (a Taylor polynomial for |x| < 0.35, `exp(x) − 1` elsewhere).
#[inline(always)]
pub fn expm1(x: f32) -> f32 {
    let big = exp(x) - 1.0;
    // Horner form of x + x²/2 + … + x⁷/5040; truncation < 2e-8 relative at |x| = 0.35.
    let mut p = 1.0 / 5040.0_f32;
    p = p * x + 1.0 / 720.0;
    p = p * x + 1.0 / 120.0;
    p = p * x + 1.0 / 24.0;
    p = p * x + 1.0 / 6.0;
    p = p * x + 0.5;
    let small = (p * x + 1.0) * x;
    if x.abs() < 0.35 {
        small
    } else {
        big
    }
}

/// Logistic sigmoid 1/(1+e^−x).
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

/// Mish x·tanh(softplus(x)), through tanh(ln(1+e^x)) = n/(n+2) with n = e^x(e^x+2).
#[inline(always)]
pub fn mish(x: f32) -> f32 {
    let e = exp(x.min(20.0));
    let n = e * (e + 2.0);
    let y = x * n / (n + 2.0);
    if x > 20.0 {
        x
    } else {
        y
    }
}

/// d mish / dx.
#[inline(always)]
pub fn mish_grad(x: f32) -> f32 {
    let e = exp(x.min(20.0));
    let n = e * (e + 2.0);
    let d = n + 2.0;
    let t = n / d;
    // dt/dx = 2·dn/dx / d², dn/dx = 2e(e+1).
    let dt = 4.0 * e * (e + 1.0) / (d * d);
    let g = t + x * dt;
    if x > 20.0 {
        1.0
    } else {
        g
    }
}

/// ELU with α = 1.
#[inline(always)]
pub fn elu(x: f32) -> f32 {
    let n = expm1(x.min(0.0));
    if x > 0.0 {
        x
    } else {
        n
    }
}

multiversion! {
    /// `y[i] = max(x[i], 0)`.
    pub fn relu_fwd(x: &[f32], y: &mut [f32]) {
        for (o, &v) in y.iter_mut().zip(x) {
            *o = if v > 0.0 { v } else { 0.0 };
        }
    }
}

multiversion! {
    /// `gx[i] = gy[i]` where `y[i] > 0`, else 0.
    pub fn relu_bwd(y: &[f32], gy: &[f32], gx: &mut [f32]) {
        for ((o, &v), &g) in gx.iter_mut().zip(y).zip(gy) {
            *o = if v > 0.0 { g } else { 0.0 };
        }
    }
}

multiversion! {
    /// `y = mish(x)`.
    pub fn mish_fwd(x: &[f32], y: &mut [f32]) {
        for (o, &v) in y.iter_mut().zip(x) {
            *o = mish(v);
        }
    }
}

multiversion! {
    /// `gx = gy · mish'(x)`.
    pub fn mish_bwd(x: &[f32], gy: &[f32], gx: &mut [f32]) {
        for ((o, &v), &g) in gx.iter_mut().zip(x).zip(gy) {
            *o = g * mish_grad(v);
        }
    }
}

multiversion! {
    /// `y = elu(x)`.
    pub fn elu_fwd(x: &[f32], y: &mut [f32]) {
        for (o, &v) in y.iter_mut().zip(x) {
            *o = elu(v);
        }
    }
}

multiversion! {
    /// `gx = gy` where `x > 0`, else `gy · (y + 1)` (= gy·e^x).
    pub fn elu_bwd(x: &[f32], y: &[f32], gy: &[f32], gx: &mut [f32]) {
        for (((o, &v), &w), &g) in gx.iter_mut().zip(x).zip(y).zip(gy) {
            *o = if v > 0.0 { g } else { g * (w + 1.0) };
        }
    }
}

multiversion! {
    /// `y = sigmoid(x)`.
    pub fn sigmoid_fwd(x: &[f32], y: &mut [f32]) {
        for (o, &v) in y.iter_mut().zip(x) {
            *o = sigmoid(v);
        }
    }
}

multiversion! {
    /// `y = e^x`.
    pub fn exp_fwd(x: &[f32], y: &mut [f32]) {
        for (o, &v) in y.iter_mut().zip(x) {
            *o = exp(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulp_err(got: f32, want: f64) -> f64 {
        let w = want as f32;
        let ulp = (f32::from_bits(w.to_bits() + 1) - w).abs() as f64;
        (got as f64 - want).abs() / ulp
    }

    #[test]
    fn exp_within_two_ulp_and_limits() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            worst = worst.max(ulp_err(exp(x), (x as f64).exp()));
            x += 0.001_37;
        }
        assert!(worst <= 2.0, "worst exp error {worst} ulp");
        assert_eq!(exp(100.0), f32::INFINITY);
        assert_eq!(exp(-100.0), 0.0);
        assert!(exp(f32::NAN).is_nan());
        assert_eq!(exp(0.0), 1.0);
    }

    #[test]
    fn expm1_mish_sigmoid_match_f64() {
        let mut x = -30.0f32;
        while x < 30.0 {
            let xd = x as f64;
            let e = expm1(x) as f64;
            assert!(
                (e - xd.exp_m1()).abs() <= 3e-7 * xd.exp_m1().abs().max(1e-30) + 1e-37,
                "expm1({x})"
            );
            let sp = if xd > 20.0 { xd } else { xd.exp().ln_1p() };
            let m = xd * sp.tanh();
            assert!(
                (mish(x) as f64 - m).abs() <= 1e-6 * m.abs().max(1.0),
                "mish({x})"
            );
            let h = 1e-4;
            let fd = ((xd + h) * ((xd + h).exp().ln_1p()).tanh()
                - (xd - h) * ((xd - h).exp().ln_1p()).tanh())
                / (2.0 * h);
            assert!((mish_grad(x) as f64 - fd).abs() < 1e-5, "mish'({x})");
            let s = 1.0 / (1.0 + (-xd).exp());
            assert!((sigmoid(x) as f64 - s).abs() <= 1e-6 * s, "sigmoid({x})");
            x += 0.0123;
        }
        assert_eq!(mish(50.0), 50.0);
        assert_eq!(mish_grad(50.0), 1.0);
        assert_eq!(elu(-1000.0), -1.0);
    }

    #[test]
    fn slice_kernels_match_scalar() {
        let x: Vec<f32> = (0..1000).map(|i| (i as f32 - 500.0) * 0.013).collect();
        let mut y = vec![0.0; x.len()];
        mish_fwd(&x, &mut y);
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(mish(*a), *b);
        }
        elu_fwd(&x, &mut y);
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(elu(*a).to_bits(), b.to_bits());
        }
    }
}
