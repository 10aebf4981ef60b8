//! A sampler of *new* conditions with the study's supports, grasp screen and seed scheme
//! (protocol §14–15).
//!
//! Four independent streams per seed — geometry (0), mass/friction (1), actuator cap (2),
//! nuisance (3) — plus the episode stream for the box start. The cap is uniform over
//! {6, 12, 20} N; the (mass, friction) pair is uniform among the pairs of the domain's support
//! that pass the static screen 2 μ min(8, cap) ≥ 1.5 m g for that cap. The streams are
//! [`vtlift_rng::Rng`]s, **not** NumPy's PCG64: a seed here does not reproduce the study's
//! table row of the same seed. The study's own conditions ship as data
//! ([`crate::condition::study_test_conditions`]).
use crate::condition::{Condition, Domain, MIN_SAFETY_RATIO, SCREEN_FORCE_CAP, SCREEN_G};
use crate::error::{Result, SimError};
use vtlift_rng::Rng;

/// Box geometries: key and half sizes (m). The legacy cube is robosuite's random cube as the
/// study compiled it (seed 20270915).
pub const GEOMETRIES: [(&str, [f64; 3]); 5] = [
    (
        "legacy_cube",
        [
            0.021184340710261363,
            0.021703098901018705,
            0.020551336861558217,
        ],
    ),
    ("squat_box", [0.026, 0.020, 0.014]),
    ("tall_box", [0.018, 0.018, 0.030]),
    ("wide_box", [0.030, 0.015, 0.018]),
    ("narrow_tall_box", [0.014, 0.020, 0.038]),
];
/// Training (ID) geometries.
pub const ID_GEOMETRIES: [&str; 3] = ["legacy_cube", "squat_box", "tall_box"];
/// Held-out geometries.
pub const OOD_GEOMETRIES: [&str; 2] = ["wide_box", "narrow_tall_box"];
/// ID masses (kg).
pub const ID_MASSES: [f64; 3] = [0.06, 0.12, 0.25];
/// ID friction coefficients.
pub const ID_FRICTIONS: [f64; 3] = [0.60, 0.75, 0.90];
/// Physical-parameter OOD masses (kg).
pub const OOD_MASSES: [f64; 3] = [0.30, 0.40, 0.50];
/// Physical-parameter OOD friction coefficients.
pub const OOD_FRICTIONS: [f64; 3] = [0.30, 0.40, 0.50];
/// Actuator caps (N), every domain.
pub const CAPS: [f64; 3] = [6.0, 12.0, 20.0];
/// Scripted closing-rate scales.
pub const GRIP_RATES: [f64; 4] = [0.15, 0.35, 0.65, 1.0];

/// Half sizes of a geometry key.
pub fn geometry_half(key: &str) -> Option<[f64; 3]> {
    GEOMETRIES.iter().find(|(k, _)| *k == key).map(|(_, h)| *h)
}

/// The geometry keys of a domain's support.
pub fn domain_geometries(d: Domain) -> &'static [&'static str] {
    match d {
        Domain::Id | Domain::PhysicsOod => &ID_GEOMETRIES,
        Domain::GeometryOod | Domain::CombinedOod => &OOD_GEOMETRIES,
    }
}

/// The (mass, friction) support of a domain.
pub fn domain_physics(d: Domain) -> (&'static [f64; 3], &'static [f64; 3]) {
    match d {
        Domain::Id | Domain::GeometryOod => (&ID_MASSES, &ID_FRICTIONS),
        Domain::PhysicsOod | Domain::CombinedOod => (&OOD_MASSES, &OOD_FRICTIONS),
    }
}

/// The (mass, friction) pairs of `domain` passing the safety screen at `cap` (mass outer).
pub fn feasible_pairs(domain: Domain, cap: f64) -> Vec<(f64, f64)> {
    let (masses, frictions) = domain_physics(domain);
    let mut out = Vec::new();
    for &m in masses {
        for &mu in frictions {
            if 2.0 * mu * cap.min(SCREEN_FORCE_CAP) >= MIN_SAFETY_RATIO * m * SCREEN_G - 1e-12 {
                out.push((m, mu));
            }
        }
    }
    out
}

/// One new condition of `domain` from `seed`. `geometry` overrides the geometry stream (the
/// protocol assigns geometries by index); `split` and `index` label it.
pub fn sample(
    domain: Domain,
    seed: u64,
    geometry: Option<&str>,
    split: &str,
    index: usize,
) -> Result<Condition> {
    let mut s_geom = Rng::from_words(seed, &[0]);
    let mut s_phys = Rng::from_words(seed, &[1]);
    let mut s_cap = Rng::from_words(seed, &[2]);
    let mut s_nuis = Rng::from_words(seed, &[3]);
    let drawn = *s_geom.choice(domain_geometries(domain));
    let key = geometry.unwrap_or(drawn);
    let half = geometry_half(key).ok_or_else(|| SimError::Data {
        origin: "sampler".into(),
        message: format!("unknown geometry `{key}`"),
    })?;
    let cap = *s_cap.choice(&CAPS);
    let pairs = feasible_pairs(domain, cap);
    if pairs.is_empty() {
        return Err(SimError::Data {
            origin: "sampler".into(),
            message: format!("no feasible (mass, friction) pair in {domain} at cap {cap} N"),
        });
    }
    let (mass, friction) = pairs[s_phys.index(pairs.len())];
    let grip_rate = *s_nuis.choice(&GRIP_RATES);
    let probe_amplitude = s_nuis.uniform(0.003, 0.012);
    let lift_height = s_nuis.uniform(0.12, 0.18);
    let mut off = [s_nuis.normal(0.0, 0.0025), s_nuis.normal(0.0, 0.0025)];
    let norm = off[0].hypot(off[1]);
    if norm > 0.0035 {
        off = [off[0] * 0.0035 / norm, off[1] * 0.0035 / norm];
    }
    let behavior = s_nuis.below(4) as u8;
    let mut episode = Rng::for_purpose(seed, "episode");
    let (x, y) = (
        episode.uniform(-0.018, 0.018),
        episode.uniform(-0.018, 0.018),
    );
    let c = Condition {
        split: split.into(),
        domain,
        index,
        episode_id: format!(
            "{}_{index:03}",
            if split == "test" {
                domain.name()
            } else {
                split
            }
        ),
        seed,
        controller: None,
        geometry: key.into(),
        half_size: half,
        mass,
        friction,
        actuator_cap: cap,
        force_budget: crate::protocol::FORCE_BUDGET_N,
        grip_rate,
        probe_amplitude,
        lift_height,
        grasp_offset: off,
        behavior,
        cube_init: [x, y, crate::scene::TABLE_TOP_Z + half[2] + 0.001],
    };
    c.validate()?;
    Ok(c)
}

/// Most conditions one `sample_domain` call makes (a study domain has 30).
pub const MAX_SAMPLES: usize = 100_000;

/// `count` (1 to [`MAX_SAMPLES`]) new test conditions of `domain` with seeds
/// `first_seed + i` and the protocol's geometry assignment (ID geometries cycle by index
/// i % 3, OOD by i % 2). Their episode ids name the seed (`id_s20350000`), so that sets of
/// different seeds, and the study's own `id_000 …`, never collide in one output folder.
pub fn sample_domain(domain: Domain, first_seed: u64, count: usize) -> Result<Vec<Condition>> {
    let bad = |message: String| SimError::Data {
        origin: "sampler".into(),
        message,
    };
    if count == 0 || count > MAX_SAMPLES {
        return Err(bad(format!(
            "sample count must be between 1 and {MAX_SAMPLES}, got {count}"
        )));
    }
    if first_seed.checked_add(count as u64 - 1).is_none() {
        return Err(bad(format!(
            "seeds {first_seed} + {count} overflow 64 bits (largest seed {})",
            u64::MAX
        )));
    }
    let geoms = domain_geometries(domain);
    (0..count)
        .map(|i| {
            let seed = first_seed + i as u64;
            let mut c = sample(domain, seed, Some(geoms[i % geoms.len()]), "test", i)?;
            c.episode_id = format!("{}_s{seed}", domain.name());
            Ok(c)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feasible_pair_counts_match_the_study() {
        for cap in CAPS {
            assert_eq!(feasible_pairs(Domain::Id, cap).len(), 9);
        }
        assert_eq!(feasible_pairs(Domain::PhysicsOod, 6.0).len(), 3);
        assert_eq!(feasible_pairs(Domain::PhysicsOod, 12.0).len(), 6);
        assert_eq!(feasible_pairs(Domain::CombinedOod, 20.0).len(), 6);
    }

    #[test]
    fn sample_ids_name_their_seed_and_counts_are_bounded() {
        let a = sample_domain(Domain::Id, 20350000, 2).unwrap();
        assert_eq!(a[0].episode_id, "id_s20350000");
        assert_eq!(a[1].episode_id, "id_s20350001");
        // Never the study's ids, so both can share an output folder.
        assert!(crate::condition::study_test_conditions()
            .iter()
            .all(|c| c.episode_id != a[0].episode_id));
        for (seed, count, what) in [
            (0, 0, "between 1 and"),
            (0, MAX_SAMPLES + 1, "between 1 and"),
            (u64::MAX, 2, "overflow"),
        ] {
            let e = sample_domain(Domain::Id, seed, count).unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
        }
        assert_eq!(
            sample_domain(Domain::Id, u64::MAX, 1).unwrap()[0].seed,
            u64::MAX
        );
    }

    #[test]
    fn samples_are_seeded_feasible_and_in_support() {
        let a = sample_domain(Domain::CombinedOod, 900, 30).unwrap();
        assert_eq!(a, sample_domain(Domain::CombinedOod, 900, 30).unwrap());
        for (i, c) in a.iter().enumerate() {
            assert!(c.feasibility().passes());
            assert_eq!(c.geometry, OOD_GEOMETRIES[i % 2]);
            assert!(OOD_MASSES.contains(&c.mass) && OOD_FRICTIONS.contains(&c.friction));
            assert!(c.grasp_offset[0].hypot(c.grasp_offset[1]) <= 0.0035 + 1e-12);
            assert!(c.cube_init[0].abs() <= 0.018 && c.cube_init[1].abs() <= 0.018);
        }
        // Caps are drawn independently of the screen: all three appear.
        for cap in CAPS {
            assert!(a.iter().any(|c| c.actuator_cap == cap));
        }
    }
}
