//! Condition sets by name: the study's tables, a user's CSV, or freshly sampled ones.
use std::path::Path;

use crate::Error;
use vtlift_sim::condition::{self, Condition, Domain};
use vtlift_sim::protocol::sampler;

/// Resolves a condition-set spec:
/// - `study-test` (120), `study-test:DOMAIN` (30), `study-branch` (12),
///   `study-collection` (336), `study-train` / `study-val` / `study-calibration`;
/// - `sample:DOMAIN:FIRST_SEED:COUNT`: new conditions from the sampler;
/// - a path to a CSV file with the study's columns.
pub fn resolve(spec: &str) -> Result<Vec<Condition>, Error> {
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
        "unknown: use study-test, study-test:DOMAIN, study-branch, study-collection, sample:DOMAIN:SEED:COUNT or a CSV path".into(),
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
}
