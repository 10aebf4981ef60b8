//! Number formatting for tables, in the study's style.
//!
//! Rounding is Rust's `{:.N}`: correct rounding of the exact binary value, ties to even,
//! the same as Python's `f"{x:.Nf}"`. A value that rounds to zero prints unsigned (`0.0`,
//! never `-0.0` or `+0.0`). `NaN` prints `n/a`; infinities print `inf` / `-inf`.

use crate::stats::Estimate;

/// `x` with `decimals` decimals; `-0.0` (and negatives that round to zero) print `0.0`.
pub fn fmt_fixed(x: f64, decimals: usize) -> String {
    if x.is_nan() {
        return "n/a".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{x:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// `x` with an explicit sign: `+6.7`, `-7.8`, and unsigned `0.0` when it rounds to zero.
pub fn fmt_signed(x: f64, decimals: usize) -> String {
    let s = fmt_fixed(x, decimals);
    let zero = s.bytes().all(|b| b == b'0' || b == b'.');
    if zero || s.starts_with('-') || s == "n/a" {
        s
    } else {
        format!("+{s}")
    }
}

/// A fraction in `[0, 1]` as a percentage with one decimal: `0.7333 → "73.3"`.
pub fn fmt_pct(fraction: f64) -> String {
    fmt_fixed(100.0 * fraction, 1)
}

/// `point [lo, hi]` unsigned: `93.3 [80.0, 100.0]`.
pub fn fmt_estimate(e: &Estimate, decimals: usize) -> String {
    format!(
        "{} [{}, {}]",
        fmt_fixed(e.point, decimals),
        fmt_fixed(e.lo, decimals),
        fmt_fixed(e.hi, decimals)
    )
}

/// A signed contrast with its interval: `+20.0 [+6.7, +33.4]`, `-0.074 [-0.087, -0.062]`.
pub fn fmt_contrast(e: &Estimate, decimals: usize) -> String {
    format!(
        "{} [{}, {}]",
        fmt_signed(e.point, decimals),
        fmt_signed(e.lo, decimals),
        fmt_signed(e.hi, decimals)
    )
}

/// A contrast of fractions in percentage points, one decimal: an estimate of
/// `0.2 [0.0667, 0.3337]` prints `+20.0 [+6.7, +33.4]`.
pub fn fmt_contrast_pp(e: &Estimate) -> String {
    fmt_contrast(&e.scaled(100.0), 1)
}

/// Values joined by `/` with `decimals` decimals: `0.939/2.567`.
pub fn fmt_slash(values: &[f64], decimals: usize) -> String {
    values
        .iter()
        .map(|&v| fmt_fixed(v, decimals))
        .collect::<Vec<_>>()
        .join("/")
}

/// Joint success / strict lift / force violation fractions as percentages:
/// `(0.7333, 1.0, 0.2667) → "73.3/100.0/26.7"` (study Table I).
pub fn fmt_jlv(joint: f64, lift: f64, violation: f64) -> String {
    fmt_slash(&[100.0 * joint, 100.0 * lift, 100.0 * violation], 1)
}

/// Seconds as `1 h 02 min`, `3 min 04 s` or `5.2 s` (stage times, progress lines).
pub fn fmt_duration(s: f64) -> String {
    let t = s.round() as u64;
    if t >= 3600 {
        format!("{} h {:02} min", t / 3600, t / 60 % 60)
    } else if t >= 60 {
        format!("{} min {:02} s", t / 60, t % 60)
    } else {
        format!("{s:.1} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_as_hours_minutes_or_seconds() {
        assert_eq!(fmt_duration(5.24), "5.2 s");
        assert_eq!(fmt_duration(184.0), "3 min 04 s");
        assert_eq!(fmt_duration(3600.0 * 2.0 + 125.0), "2 h 02 min");
    }

    #[test]
    fn fixed_and_signed() {
        assert_eq!(fmt_fixed(0.3375, 3), "0.338"); // 0.33750000000000002 in binary
        assert_eq!(fmt_fixed(-0.0, 1), "0.0");
        assert_eq!(fmt_fixed(-0.04, 1), "0.0");
        assert_eq!(fmt_fixed(-0.05001, 1), "-0.1");
        assert_eq!(fmt_fixed(f64::NAN, 1), "n/a");
        assert_eq!(fmt_fixed(f64::INFINITY, 3), "inf");
        assert_eq!(fmt_signed(6.66, 1), "+6.7");
        assert_eq!(fmt_signed(-7.8, 1), "-7.8");
        assert_eq!(fmt_signed(0.0, 1), "0.0");
        assert_eq!(fmt_signed(1e-17, 1), "0.0");
        assert_eq!(fmt_signed(-1e-17, 1), "0.0");
        assert_eq!(fmt_signed(f64::NAN, 1), "n/a");
        assert_eq!(fmt_signed(f64::INFINITY, 1), "+inf");
    }

    #[test]
    fn study_styles() {
        assert_eq!(fmt_pct(22.0 / 30.0), "73.3");
        assert_eq!(fmt_pct(1.0), "100.0");
        assert_eq!(fmt_jlv(22.0 / 30.0, 1.0, 8.0 / 30.0), "73.3/100.0/26.7");
        let e = Estimate {
            point: 0.2,
            lo: 0.0667,
            hi: 0.3337,
        };
        assert_eq!(fmt_contrast_pp(&e), "+20.0 [+6.7, +33.4]");
        let z = Estimate {
            point: 0.0,
            lo: 0.0,
            hi: 0.0,
        };
        assert_eq!(fmt_contrast_pp(&z), "0.0 [0.0, 0.0]");
        let n = Estimate {
            point: -0.0743,
            lo: -0.0871,
            hi: -0.0624,
        };
        assert_eq!(fmt_contrast(&n, 3), "-0.074 [-0.087, -0.062]");
        assert_eq!(
            fmt_estimate(
                &Estimate {
                    point: 0.9333,
                    lo: 0.8,
                    hi: 1.0
                }
                .scaled(100.0),
                1
            ),
            "93.3 [80.0, 100.0]"
        );
        assert_eq!(fmt_slash(&[0.939, 2.567], 3), "0.939/2.567");
    }
}
