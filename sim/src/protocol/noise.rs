//! The scripted policy's per-step noise (actions 62–134): normal(0, 0.004) on dims 0 and 1 and
//! normal(0, 0.002) on dim 2, drawn in that order each step.
//!
//! For the study's 468 seeds the exact draws ship as `assets/protocol/script_noise.csv`
//! (NumPy `default_rng(seed)` after the cube-xy draw). Other seeds get the same distribution
//! from a [`vtlift_rng::Rng`] stream; those streams do not reproduce NumPy's.
use crate::error::{Result, SimError};
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// First and last (inclusive) noisy action.
pub const NOISE_STEPS: std::ops::RangeInclusive<usize> = 62..=134;
/// Standard deviation of the x and y noise (action units).
pub const NOISE_STD_XY: f64 = 0.004;
/// Standard deviation of the z noise (action units).
pub const NOISE_STD_Z: f64 = 0.002;

/// Noise of one episode: `[noise_x, noise_y, noise_z]` for t = 62..=134.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptNoise {
    steps: Vec<[f64; 3]>,
}

impl ScriptNoise {
    /// The noise for action t (zero outside 62–134).
    pub fn at(&self, t: usize) -> [f64; 3] {
        if NOISE_STEPS.contains(&t) {
            self.steps[t - NOISE_STEPS.start()]
        } else {
            [0.0; 3]
        }
    }

    /// Zero noise.
    pub fn zero() -> Self {
        ScriptNoise {
            steps: vec![[0.0; 3]; NOISE_STEPS.count()],
        }
    }

    /// The study's table for `seed`, or a fresh seeded draw if the seed is not a study seed.
    pub fn for_seed(seed: u64) -> Self {
        if let Some(n) = study_table().get(&seed) {
            return n.clone();
        }
        let mut rng = vtlift_rng::Rng::for_purpose(seed, "script-noise");
        let steps = NOISE_STEPS
            .map(|_| {
                let x = rng.normal(0.0, NOISE_STD_XY);
                let y = rng.normal(0.0, NOISE_STD_XY);
                let z = rng.normal(0.0, NOISE_STD_Z);
                [x, y, z]
            })
            .collect();
        ScriptNoise { steps }
    }

    /// Whether `seed` has tabulated study noise.
    pub fn is_study_seed(seed: u64) -> bool {
        study_table().contains_key(&seed)
    }
}

fn study_table() -> &'static BTreeMap<u64, ScriptNoise> {
    static TABLE: OnceLock<BTreeMap<u64, ScriptNoise>> = OnceLock::new();
    TABLE.get_or_init(|| {
        parse_noise_csv(
            crate::assets::SCRIPT_NOISE_CSV,
            "assets/protocol/script_noise.csv",
        )
        .expect("built-in script_noise.csv is valid (checked by tests)")
    })
}

/// Parses a noise table (columns `seed,t,noise_x,noise_y,noise_z`, every seed with all of
/// t = 62..=134).
pub fn parse_noise_csv(text: &str, origin: &str) -> Result<BTreeMap<u64, ScriptNoise>> {
    let err = |line: usize, message: String| SimError::Data {
        origin: format!("{origin}:{line}"),
        message,
    };
    let mut raw: BTreeMap<u64, BTreeMap<usize, [f64; 3]>> = BTreeMap::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let line = line.trim_end_matches('\r');
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 5 {
            return Err(err(i + 1, format!("expected 5 fields, found {}", f.len())));
        }
        let seed: u64 = f[0]
            .parse()
            .map_err(|_| err(i + 1, format!("bad seed `{}`", f[0])))?;
        let t: usize = f[1]
            .parse()
            .map_err(|_| err(i + 1, format!("bad step `{}`", f[1])))?;
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = f[2 + k]
                .parse()
                .map_err(|_| err(i + 1, format!("bad number `{}`", f[2 + k])))?;
        }
        if !NOISE_STEPS.contains(&t) {
            return Err(err(i + 1, format!("step {t} outside 62..=134")));
        }
        raw.entry(seed).or_default().insert(t, v);
    }
    let mut out = BTreeMap::new();
    for (seed, steps) in raw {
        if steps.len() != NOISE_STEPS.count() {
            return Err(err(
                0,
                format!(
                    "seed {seed} has {} of {} noise steps",
                    steps.len(),
                    NOISE_STEPS.count()
                ),
            ));
        }
        out.insert(
            seed,
            ScriptNoise {
                steps: steps.into_values().collect(),
            },
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_table_covers_every_study_seed() {
        let t = study_table();
        assert_eq!(t.len(), 468);
        for c in crate::condition::study_test_conditions() {
            assert!(ScriptNoise::is_study_seed(c.seed));
        }
        // First row of the shipped table.
        let n = ScriptNoise::for_seed(20350000).at(62);
        assert_eq!(
            n,
            [
                -0.0005175874582391386,
                0.0015775468026676168,
                0.00020145000345929198
            ]
        );
        assert_eq!(ScriptNoise::for_seed(20350000).at(61), [0.0; 3]);
    }

    #[test]
    fn new_seeds_get_seeded_noise_of_the_right_scale() {
        let a = ScriptNoise::for_seed(1);
        assert_eq!(a, ScriptNoise::for_seed(1));
        let zs: Vec<f64> = NOISE_STEPS.map(|t| a.at(t)[2]).collect();
        let sd = (zs.iter().map(|z| z * z).sum::<f64>() / zs.len() as f64).sqrt();
        assert!(sd > 0.001 && sd < 0.003, "{sd}");
    }
}
