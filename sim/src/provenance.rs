//! What produced a result: every episode record, recording and stored result carries a
//! [`Provenance`], and a stored result is reused only when its [`Provenance::key`] matches what
//! the run would produce now.
//!
//! The key holds the [`BEHAVIOUR_VERSION`], the policy's source (fixed controller, or the
//! SHA-256 of every checkpoint it loaded), the SHA-256 of the condition's full parameter set,
//! the backend and the SHA-256 of its physics parameters (engine version, solver settings,
//! robot description), the seed and any extra inputs (e.g. a stress bank's fingerprint). The
//! program version and git commit are recorded for the reader but are not part of the key: a
//! comment edit must not throw away a day of computation, and a change of results is caught by
//! the golden-hash tests, which fail until [`BEHAVIOUR_VERSION`] is bumped.
use crate::condition::Condition;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The version of everything in code that shapes a result (controllers, scene, OSC, tactile
/// extraction, outcomes, network inference, selector). Bump it whenever results change; the
/// golden-hash tests (`tests/golden.rs`) fail until it is bumped and their hashes renewed.
///
/// History: 1 — first provenance-keyed results; 2 — robosuite's finger and hand collision
/// hulls replace the primitive boxes (both engines), rapier recalibrated on the collection
/// conditions; 3 — observations with robosuite's `lite_physics` timing (one substep stale,
/// `LiftEnv::set_lite_observations`), as the study's robosuite 1.5.1 made them; 4 — rapier
/// pushes penetrations out at most at 0.005 m/s (`RapierParams::max_corrective_velocity`,
/// calibrated on the collection conditions and fresh samples of every domain).
pub const BEHAVIOUR_VERSION: u32 = 4;

static COMMIT: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Records the git commit the program was built from (the CLI's build script finds it; a
/// library build has none). The first call wins.
pub fn set_commit(commit: &str) {
    let _ = COMMIT.set(commit.to_string());
}

/// The program that wrote a record: crate version and, where known, the git commit
/// (informational only).
pub fn program() -> String {
    match COMMIT.get() {
        Some(c) if !c.is_empty() => format!("vtlift {} (git {c})", env!("CARGO_PKG_VERSION")),
        _ => format!("vtlift {}", env!("CARGO_PKG_VERSION")),
    }
}

/// One file a policy loaded.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct FileHash {
    /// Path relative to the models directory (e.g. `wm-vt-s0/model.safetensors`).
    pub path: String,
    /// SHA-256 of its bytes, hex.
    pub sha256: String,
}

/// Where a policy's behaviour comes from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PolicySource {
    /// Method name.
    pub name: String,
    /// `fixed` (a controller whose constants are code, covered by [`BEHAVIOUR_VERSION`]) or
    /// `learned`.
    pub kind: String,
    /// Every checkpoint a learned policy loaded, sorted by path; empty for fixed ones.
    pub checkpoints: Vec<FileHash>,
    /// For learned policies: the neural-network kernel variant that runs them (the SIMD
    /// level; network outputs differ in their last bits between levels).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub kernels: String,
}

impl PolicySource {
    /// A fixed controller.
    pub fn fixed(name: impl Into<String>) -> Self {
        PolicySource {
            name: name.into(),
            kind: "fixed".into(),
            checkpoints: Vec::new(),
            kernels: String::new(),
        }
    }

    /// A learned policy that loaded `checkpoints`.
    pub fn learned(name: impl Into<String>, mut checkpoints: Vec<FileHash>) -> Self {
        checkpoints.sort();
        PolicySource {
            name: name.into(),
            kind: "learned".into(),
            checkpoints,
            kernels: String::new(),
        }
    }

    /// The same source run by the kernel variant `kernels`.
    pub fn with_kernels(mut self, kernels: impl Into<String>) -> Self {
        self.kernels = kernels.into();
        self
    }
}

/// Everything that produced one result.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// [`BEHAVIOUR_VERSION`] of the code.
    pub behaviour_version: u32,
    /// [`program`] (not part of the key).
    pub program: String,
    /// The policy.
    pub policy: PolicySource,
    /// [`condition_sha256`] of the condition.
    pub condition_sha256: String,
    /// Physics engine.
    pub backend: String,
    /// SHA-256 of the engine's parameters and the robot description ([`crate::Sim::physics_sha256`]).
    pub physics_sha256: String,
    /// Environment seed.
    pub seed: u64,
    /// Further inputs by name (e.g. `stress_bank`), part of the key.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub extra: BTreeMap<String, String>,
}

impl Provenance {
    /// The provenance a run of `policy` on `condition` has on a simulator whose physics
    /// fingerprint is `physics_sha256`.
    pub fn new(
        policy: PolicySource,
        condition: &Condition,
        backend: &str,
        physics_sha256: &str,
    ) -> Self {
        Provenance {
            behaviour_version: BEHAVIOUR_VERSION,
            program: program(),
            policy,
            condition_sha256: condition_sha256(condition),
            backend: backend.into(),
            physics_sha256: physics_sha256.into(),
            seed: condition.seed,
            extra: BTreeMap::new(),
        }
    }

    /// The reuse key: everything but [`Provenance::program`].
    pub fn key(&self) -> Provenance {
        Provenance {
            program: String::new(),
            ..self.clone()
        }
    }

    /// [`Provenance::mismatch`] of a stored result whose provenance may be absent (written
    /// by a version before provenance, never reused).
    pub fn mismatch_stored(&self, stored: Option<&Provenance>) -> Option<&'static str> {
        match stored {
            None => Some("no provenance (written by an older version)"),
            Some(p) => self.mismatch(p),
        }
    }

    /// Why a stored result with provenance `stored` is not what this run would produce, in a
    /// few words (`None` when the keys match).
    pub fn mismatch(&self, stored: &Provenance) -> Option<&'static str> {
        if self.behaviour_version != stored.behaviour_version {
            Some("written by code of another behaviour version")
        } else if self.policy.kernels != stored.policy.kernels {
            Some("another neural-network kernel variant (SIMD level)")
        } else if self.policy != stored.policy {
            Some("another policy or checkpoint")
        } else if self.condition_sha256 != stored.condition_sha256 {
            Some("another condition")
        } else if self.backend != stored.backend {
            Some("another backend")
        } else if self.physics_sha256 != stored.physics_sha256 {
            Some("other physics parameters")
        } else if self.seed != stored.seed {
            Some("another seed")
        } else if self.extra != stored.extra {
            Some("other inputs")
        } else {
            None
        }
    }
}

/// SHA-256 of a condition's full parameter set (its canonical JSON).
pub fn condition_sha256(c: &Condition) -> String {
    vtlift_files::sha256_hex(
        serde_json::to_string(c)
            .expect("conditions serialise")
            .as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_field_is_a_named_mismatch_and_the_program_is_not() {
        let c = crate::condition::study_test_conditions().remove(0);
        let p = Provenance::new(PolicySource::fixed("ffb"), &c, "rapier", "abc");
        let mut other = p.clone();
        other.program = "vtlift 9.9.9 (git 0000)".into();
        assert_eq!(p.mismatch(&other), None);
        assert_eq!(p.key(), other.key());
        let mut c2 = c.clone();
        c2.mass = 0.5;
        let cases: Vec<(Provenance, &str)> = vec![
            (
                Provenance {
                    behaviour_version: 0,
                    ..p.clone()
                },
                "behaviour version",
            ),
            (
                Provenance::new(PolicySource::fixed("script"), &c, "rapier", "abc"),
                "policy",
            ),
            (
                Provenance::new(PolicySource::fixed("ffb"), &c2, "rapier", "abc"),
                "condition",
            ),
            (
                Provenance::new(PolicySource::fixed("ffb"), &c, "mujoco", "abc"),
                "backend",
            ),
            (
                Provenance::new(PolicySource::fixed("ffb"), &c, "rapier", "abd"),
                "physics",
            ),
        ];
        for (q, what) in cases {
            let why = p
                .mismatch(&q)
                .unwrap_or_else(|| panic!("{what} not caught"));
            assert!(why.contains(what), "{what}: {why}");
            assert_ne!(p.key(), q.key());
        }
        let a = PolicySource::learned(
            "model-s0",
            vec![FileHash {
                path: "wm-vt-s0/model.safetensors".into(),
                sha256: "1".into(),
            }],
        );
        let mut b = a.clone();
        b.checkpoints[0].sha256 = "2".into();
        let k = Provenance::new(a.clone().with_kernels("Avx2"), &c, "rapier", "x");
        assert!(k
            .mismatch(&Provenance::new(
                a.clone().with_kernels("Avx512"),
                &c,
                "rapier",
                "x"
            ))
            .unwrap()
            .contains("SIMD"));
        assert!(Provenance::new(a, &c, "rapier", "x")
            .mismatch(&Provenance::new(b, &c, "rapier", "x"))
            .unwrap()
            .contains("checkpoint"));
    }
}
