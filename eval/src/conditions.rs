//! Condition sets by name: the study's tables, a user's CSV, or freshly sampled ones.
use std::path::Path;

use crate::Error;
use vtlift_sim::condition::{self, Condition, Domain};
use vtlift_sim::protocol::sampler;

/// Resolves a condition-set spec:
/// - `study-test` (120), `study-test:DOMAIN` (30), `study-branch` (12),
///   `study-collection` (336), `study-train` / `study-val` / `study-calibration`;
/// - `sample:DOMAIN:FIRST_SEED:COUNT`: new conditions from the sampler;
/// - a path to a CSV file with the study's columns;
/// - several of these joined by `+` (their union, in order; a condition twice is an error).
pub fn resolve(spec: &str) -> Result<Vec<Condition>, Error> {
    if spec.contains('+') {
        let mut all: Vec<Condition> = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        for part in spec.split('+') {
            for c in resolve_one(part)? {
                if !seen.insert(c.episode_id.clone()) {
                    return Err(Error::Conditions {
                        spec: spec.to_string(),
                        reason: format!("condition `{}` is in the union twice", c.episode_id),
                    });
                }
                all.push(c);
            }
        }
        return Ok(all);
    }
    resolve_one(spec)
}

/// True if any of `conditions` is one of the study's 120 test conditions, however the set
/// was named (a union, a CSV, a `sample:` set at a test seed): same episode id, same domain
/// and seed, or the same box, physics and start.
pub fn includes_study_test(conditions: &[Condition]) -> bool {
    let physics = |c: &Condition| {
        let mut v: Vec<u64> = c.half_size.iter().map(|x| x.to_bits()).collect();
        v.extend(
            c.cube_init
                .iter()
                .chain(&c.grasp_offset)
                .map(|x| x.to_bits()),
        );
        v.extend([c.mass, c.friction, c.actuator_cap].map(f64::to_bits));
        v
    };
    let test = condition::study_test_conditions();
    let ids: std::collections::BTreeSet<&str> =
        test.iter().map(|t| t.episode_id.as_str()).collect();
    let seeds: std::collections::BTreeSet<_> =
        test.iter().map(|t| (t.domain.name(), t.seed)).collect();
    let boxes: std::collections::BTreeSet<Vec<u64>> = test.iter().map(physics).collect();
    conditions.iter().any(|c| {
        ids.contains(c.episode_id.as_str())
            || seeds.contains(&(c.domain.name(), c.seed))
            || boxes.contains(&physics(c))
    })
}

fn resolve_one(spec: &str) -> Result<Vec<Condition>, Error> {
    let bad = |reason: String| Error::Conditions {
        spec: spec.to_string(),
        reason,
    };
    let split = |s: &str| {
        condition::study_collection_conditions()
            .into_iter()
            .filter(|c| c.split == s)
            .collect::<Vec<_>>()
    };
    match spec {
        "study-test" => return Ok(condition::study_test_conditions()),
        "study-branch" => return Ok(condition::study_branch_conditions()),
        "study-collection" => return Ok(condition::study_collection_conditions()),
        "study-train" => return Ok(split("train")),
        "study-val" => return Ok(split("val")),
        "study-calibration" => return Ok(split("calibration")),
        _ => {}
    }
    if let Some(d) = spec.strip_prefix("study-test:") {
        let domain = Domain::parse(d).ok_or_else(|| bad(format!("unknown domain `{d}`")))?;
        return Ok(condition::study_test_conditions()
            .into_iter()
            .filter(|c| c.domain == domain)
            .collect());
    }
    if let Some(rest) = spec.strip_prefix("sample:") {
        let parts: Vec<&str> = rest.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("expected sample:DOMAIN:FIRST_SEED:COUNT".into()));
        }
        let domain =
            Domain::parse(parts[0]).ok_or_else(|| bad(format!("unknown domain `{}`", parts[0])))?;
        let seed: u64 = parts[1]
            .parse()
            .map_err(|_| bad(format!("`{}` is not a seed", parts[1])))?;
        let count: usize = parts[2]
            .parse()
            .map_err(|_| bad(format!("`{}` is not a count", parts[2])))?;
        return sampler::sample_domain(domain, seed, count).map_err(|e| bad(e.to_string()));
    }
    let path = Path::new(spec);
    if path.exists() {
        let text = std::fs::read_to_string(path).map_err(Error::read(path))?;
        return condition::parse_conditions_csv(&text, spec).map_err(|e| bad(e.to_string()));
    }
    Err(bad(
        "unknown: use study-test, study-test:DOMAIN, study-branch, study-collection, sample:DOMAIN:SEED:COUNT or a CSV path (join sets with +)".into(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_spec_is_a_conditions_error_naming_the_spec_and_the_problem() {
        for (spec, says) in [
            ("nope", "unknown: use study-test"),
            ("study-test:moon", "unknown domain `moon`"),
            ("sample:id:x:3", "`x` is not a seed"),
            ("sample:id:1:many", "`many` is not a count"),
            ("sample:id:1", "expected sample:DOMAIN:FIRST_SEED:COUNT"),
        ] {
            match resolve(spec) {
                Err(e @ Error::Conditions { .. }) => {
                    let msg = e.to_string();
                    assert!(msg.contains(&format!("`{spec}`")), "{msg}");
                    assert!(msg.contains(says), "{msg}");
                }
                other => panic!("{spec}: {other:?}"),
            }
        }
        assert_eq!(resolve("study-test:id").unwrap().len(), 30);
    }

    #[test]
    fn a_union_concatenates_and_refuses_a_condition_twice() {
        let u = resolve("study-test:id+sample:physics_ood:5:3").unwrap();
        assert_eq!(u.len(), 33);
        assert_eq!(u[30].episode_id, "physics_ood_s5");
        assert!(includes_study_test(&u));
        assert!(!includes_study_test(&u[30..]));
        assert!(!includes_study_test(&resolve("study-collection").unwrap()));
        // The sampler at a test seed is the test condition under another name.
        let first = &condition::study_test_conditions()[0];
        let spec = format!("sample:{}:{}:1", first.domain.name(), first.seed);
        assert!(includes_study_test(&resolve(&spec).unwrap()), "{spec}");
        let e = resolve("sample:id:5:3+sample:id:6:3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`id_s6` is in the union twice"), "{e}");
        let e = resolve("study-test:id+nope").unwrap_err().to_string();
        assert!(e.contains("`nope`"), "{e}");
    }
}
