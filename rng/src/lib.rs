//! Seeded random streams.
//!
//! Every random number in vtlift comes from a [`Rng`] built from an integer seed and a
//! *purpose* (a list of words or a label), never from time or the OS. Two streams with
//! different purposes are statistically independent; the same `(seed, purpose)` gives the
//! same numbers on every machine, because the generator (xoshiro256++, seeded through
//! SplitMix64) and every distribution here are written out in integer and IEEE arithmetic.
//!
//! ```
//! use vtlift_rng::Rng;
//! let mut a = Rng::for_purpose(20350000, "sampler/geometry");
//! let mut b = Rng::for_purpose(20350000, "sampler/geometry");
//! assert_eq!(a.next_u64(), b.next_u64());
//! let x = a.uniform(-0.018, 0.018);
//! assert!((-0.018..0.018).contains(&x));
//! ```
//!
//! The streams do not reproduce NumPy's `default_rng`: the study's own conditions ship as
//! data (`assets/protocol/`), and these streams only generate *new* conditions and training
//! randomness.
#![warn(missing_docs)]

/// One step of SplitMix64; used to expand seeds and to hash purposes.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a hash of a label, so purposes can be written as readable strings.
fn fnv1a(label: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in label.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}

/// A xoshiro256++ generator with convenience distributions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A stream from a seed and a list of purpose words (e.g. `[condition_seed, finger]`).
    pub fn from_words(seed: u64, words: &[u64]) -> Self {
        let mut st = seed ^ 0x005E_ED0F_7715_u64;
        // Mix every word into the SplitMix state so distinct word lists give distinct streams.
        let mut acc = splitmix64(&mut st);
        for &w in words {
            st ^= w.wrapping_mul(0xD6E8_FEB8_6659_FD93);
            acc ^= splitmix64(&mut st);
        }
        let mut st2 = acc;
        let mut s = [0u64; 4];
        for v in &mut s {
            *v = splitmix64(&mut st2);
        }
        if s == [0; 4] {
            s[0] = 1;
        }
        Rng { s }
    }

    /// The generator's state, to continue the stream later ([`Rng::from_state`]).
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// The stream continued from a saved [`Rng::state`]; `None` for the all-zero state,
    /// which no stream reaches.
    pub fn from_state(s: [u64; 4]) -> Option<Self> {
        (s != [0; 4]).then_some(Rng { s })
    }

    /// A stream from a seed and a readable purpose label.
    pub fn for_purpose(seed: u64, purpose: &str) -> Self {
        Self::from_words(seed, &[fnv1a(purpose)])
    }

    /// A child stream, independent of `self`'s future output, for a sub-purpose.
    pub fn fork(&mut self, purpose: &str) -> Self {
        let a = self.next_u64();
        Self::from_words(a, &[fnv1a(purpose)])
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [0, 1) as f32 with 24 random bits.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform integer in [0, n) without modulo bias (Lemire's method). `n` must be > 0.
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "Rng::below(0)");
        loop {
            let m = (self.next_u64() as u128) * (n as u128);
            let lo = m as u64;
            if lo >= n.wrapping_neg() % n {
                return (m >> 64) as u64;
            }
        }
    }

    /// Uniform index into a slice of length `n` (> 0).
    pub fn index(&mut self, n: usize) -> usize {
        self.below(n as u64) as usize
    }

    /// One element of a non-empty slice, uniformly.
    pub fn choice<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.index(items.len())]
    }

    /// Standard normal by the Box–Muller transform (one value per call, no cached state).
    pub fn standard_normal(&mut self) -> f64 {
        // 1 - u keeps the log argument in (0, 1].
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Normal with the given mean and standard deviation.
    pub fn normal(&mut self, mean: f64, std: f64) -> f64 {
        mean + std * self.standard_normal()
    }

    /// Fisher–Yates shuffle in place.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.index(i + 1);
            items.swap(i, j);
        }
    }

    /// A random permutation of `0..n`.
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        self.shuffle(&mut p);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_purposes_differ() {
        let mut a = Rng::for_purpose(7, "x");
        let mut b = Rng::for_purpose(7, "x");
        let mut c = Rng::for_purpose(7, "y");
        let va: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let vb: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let vc: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        assert_ne!(Rng::from_words(1, &[2, 3]), Rng::from_words(1, &[3, 2]));
    }

    #[test]
    fn uniform_and_normal_moments() {
        let mut r = Rng::for_purpose(1, "moments");
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = r.standard_normal();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard error of the mean is 1/sqrt(n) = 0.0022; of the variance about 0.0032.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "var {var}");
        let mut counts = [0usize; 5];
        for _ in 0..n {
            counts[r.index(5)] += 1;
        }
        for c in counts {
            // Binomial sd = sqrt(n p (1-p)) = 179; allow 5 sd.
            assert!((c as f64 - n as f64 / 5.0).abs() < 900.0, "{counts:?}");
        }
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut r = Rng::for_purpose(3, "perm");
        let mut p = r.permutation(100);
        p.sort();
        assert_eq!(p, (0..100).collect::<Vec<_>>());
    }
}
