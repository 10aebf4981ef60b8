//! Axis ranges with "nice" ticks and linear scales.

/// A "nice" number near `x > 0`: 1, 2, 5 or 10 times a power of ten (Heckbert, Graphics
/// Gems, 1990). With `round`, the nearest such number (thresholds 1.5, 3, 7); otherwise the
/// smallest one `≥ x`.
pub(crate) fn nice_number(x: f64, round: bool) -> f64 {
    let exp = x.log10().floor();
    let base = 10f64.powi(exp as i32);
    let f = x / base;
    let nice = if round {
        match f {
            f if f < 1.5 => 1.0,
            f if f < 3.0 => 2.0,
            f if f < 7.0 => 5.0,
            _ => 10.0,
        }
    } else {
        match f {
            f if f <= 1.0 => 1.0,
            f if f <= 2.0 => 2.0,
            f if f <= 5.0 => 5.0,
            _ => 10.0,
        }
    };
    nice * base
}

/// A numeric axis: `[lo, hi]` spanned by ticks at multiples of `step`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub step: f64,
    /// Decimals that show every tick exactly (`step` is 1, 2 or 5 × 10^e).
    pub decimals: usize,
}

impl Axis {
    /// A loose axis covering `[min, max]` with about `target` ticks, at multiples of a nice
    /// step. A degenerate range is widened (`x ± |x|/10`, or `[0, 1]` around 0).
    pub fn covering(min: f64, max: f64, target: usize) -> Axis {
        let (mut min, mut max) = if min.is_finite() && max.is_finite() && min <= max {
            (min, max)
        } else {
            (0.0, 1.0)
        };
        if max - min <= f64::EPSILON * max.abs().max(min.abs()).max(1e-300) {
            let pad = if min == 0.0 { 0.5 } else { min.abs() / 10.0 };
            min -= pad;
            max += pad;
        }
        let range = nice_number(max - min, false);
        let step = nice_number(range / (target.max(2) - 1) as f64, true);
        let lo = (min / step).floor() * step;
        let hi = (max / step).ceil() * step;
        let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
        Axis {
            lo,
            hi,
            step,
            decimals,
        }
    }

    /// An axis over exactly `[lo, hi]` (user-fixed range) with nice ticks inside it.
    pub fn fixed(lo: f64, hi: f64, target: usize) -> Axis {
        let nice = Axis::covering(lo, hi, target);
        Axis { lo, hi, ..nice }
    }

    /// Tick values: the multiples of `step` in `[lo, hi]` (computed as `k · step`, so no
    /// error accumulates).
    pub fn ticks(&self) -> Vec<f64> {
        let k0 = (self.lo / self.step - 1e-9).ceil() as i64;
        let k1 = (self.hi / self.step + 1e-9).floor() as i64;
        (k0..=k1).map(|k| k as f64 * self.step).collect()
    }

    /// Tick label text with [`Axis::decimals`] decimals (`-0` printed as `0`).
    pub fn label(&self, v: f64) -> String {
        crate::report::format::fmt_fixed(v, self.decimals)
    }
}

/// Affine map from data `[d0, d1]` to pixels `[r0, r1]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scale {
    pub d0: f64,
    pub d1: f64,
    pub r0: f64,
    pub r1: f64,
}

impl Scale {
    /// Pixel position of data value `v`.
    pub fn at(&self, v: f64) -> f64 {
        let span = self.d1 - self.d0;
        if span == 0.0 {
            return (self.r0 + self.r1) / 2.0;
        }
        self.r0 + (v - self.d0) / span * (self.r1 - self.r0)
    }
}

/// Minimum and maximum of the finite values, or `None` if there are none.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_numbers() {
        assert_eq!(nice_number(0.7, false), 1.0);
        assert_eq!(nice_number(13.0, false), 20.0);
        assert_eq!(nice_number(4.2, true), 5.0);
        assert_eq!(nice_number(2.9, true), 2.0);
        assert!((nice_number(0.029, true) - 0.02).abs() < 1e-15);
        assert!((nice_number(0.031, true) - 0.05).abs() < 1e-15);
    }

    #[test]
    fn axis_ticks_are_nice_and_cover_the_data() {
        let a = Axis::covering(0.0, 7.3, 6);
        assert_eq!((a.lo, a.hi, a.step, a.decimals), (0.0, 8.0, 2.0, 0));
        assert_eq!(a.ticks(), vec![0.0, 2.0, 4.0, 6.0, 8.0]);
        let b = Axis::covering(0.062, 0.413, 6);
        assert!((b.step - 0.1).abs() < 1e-15 && b.decimals == 1);
        assert!(b.lo <= 0.062 && b.hi >= 0.413);
        let labels: Vec<String> = b.ticks().iter().map(|&v| b.label(v)).collect();
        assert_eq!(labels, ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5"]);
        let c = Axis::covering(-1.3, 0.2, 5);
        assert_eq!(c.label(c.ticks()[3]), "0.0");
        assert!(c
            .ticks()
            .iter()
            .all(|t| (t / c.step - (t / c.step).round()).abs() < 1e-9));
    }

    #[test]
    fn degenerate_ranges_widen() {
        let a = Axis::covering(3.0, 3.0, 5);
        assert!(a.lo < 3.0 && a.hi > 3.0);
        let z = Axis::covering(0.0, 0.0, 5);
        assert!(z.lo <= -0.5 && z.hi >= 0.5);
        let n = Axis::covering(f64::NAN, 1.0, 5);
        assert_eq!((n.lo, n.hi), (0.0, 1.0));
    }

    #[test]
    fn scale_maps_endpoints() {
        let s = Scale {
            d0: 0.0,
            d1: 8.0,
            r0: 300.0,
            r1: 60.0,
        };
        assert_eq!(s.at(0.0), 300.0);
        assert_eq!(s.at(8.0), 60.0);
        assert_eq!(s.at(4.0), 180.0);
        assert_eq!(
            finite_range([f64::NAN, 2.0, -1.0, f64::INFINITY]),
            Some((-1.0, 2.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }
}
