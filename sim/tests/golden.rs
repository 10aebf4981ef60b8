//! Golden trajectory hashes: what ties stored results to the code that made them.
//!
//! Records are reused when their provenance key matches, and that key holds
//! [`BEHAVIOUR_VERSION`] rather than the git commit (a comment edit must not throw away a day
//! of computation). So a change of results must bump the version: these episodes' hashes are
//! pinned for the version below, and the test fails when they change while the version
//! stays, or when the version changes without the hashes being renewed.
//!
//! To renew after an intended behaviour change: bump `BEHAVIOUR_VERSION` in
//! `sim/src/provenance.rs`, run this test, and copy the printed hashes and version here.
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::study_test_conditions;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::provenance::BEHAVIOUR_VERSION;

/// The behaviour version the hashes below belong to.
const GOLDEN_VERSION: u32 = 4;

/// (backend, method, episode id) → trajectory hash, at [`GOLDEN_VERSION`].
const GOLDEN: &[(&str, &str, &str, &str)] = &[
    ("rapier", "script", "id_000", "f528717fbacafd20"),
    ("rapier", "ffb", "id_000", "21e0e87fffd643f1"),
    (
        "rapier",
        "reactive-guard",
        "geometry_ood_000",
        "31feee9e4d5cfbdd",
    ),
    ("rapier", "ffb", "combined_ood_000", "01f93e5658ff7b2a"),
    ("mujoco", "script", "id_000", "46a44b0234d21b0a"),
    ("mujoco", "ffb", "id_000", "b6a399b0ccc137a1"),
    (
        "mujoco",
        "reactive-guard",
        "geometry_ood_000",
        "6fc1a538f8e146a7",
    ),
    ("mujoco", "ffb", "combined_ood_000", "3010bd4d60b70321"),
];

fn check(backend: BackendKind) {
    let conds = study_test_conditions();
    let mut env = LiftEnv::new(backend, false).expect("simulator");
    let mut now = Vec::new();
    for &(b, method, id, _) in GOLDEN.iter().filter(|g| g.0 == backend.name()) {
        let c = conds
            .iter()
            .find(|c| c.episode_id == id)
            .expect("condition");
        let mut p = vtlift_sim::policy::fixed(method).expect("fixed controller");
        let ep = run_episode(&mut env, p.as_mut(), c, RunOptions::default()).expect("episode");
        now.push((b, method, id, ep.record.trajectory_hash));
    }
    let table: String = now
        .iter()
        .map(|(b, m, id, h)| format!("    (\"{b}\", \"{m}\", \"{id}\", \"{h}\"),\n"))
        .collect();
    let changed: Vec<String> = now
        .iter()
        .zip(GOLDEN.iter().filter(|g| g.0 == backend.name()))
        .filter(|(n, g)| n.3 != g.3)
        .map(|(n, g)| format!("{} {} {}: {} -> {}", n.0, n.1, n.2, g.3, n.3))
        .collect();
    if BEHAVIOUR_VERSION != GOLDEN_VERSION {
        panic!(
            "BEHAVIOUR_VERSION is {BEHAVIOUR_VERSION} but the golden hashes are of version \
             {GOLDEN_VERSION}: set GOLDEN_VERSION = {BEHAVIOUR_VERSION} and renew them:\n{table}"
        );
    }
    assert!(
        changed.is_empty(),
        "results changed without a behaviour-version bump (stored records would be reused \
         although the code now gives other results): bump BEHAVIOUR_VERSION in \
         sim/src/provenance.rs, then renew the hashes here.\n{}\nnew table:\n{table}",
        changed.join("\n")
    );
}

#[test]
fn rapier_episodes_match_the_golden_hashes_of_this_behaviour_version() {
    check(BackendKind::Rapier);
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco (MuJoCo 3.3.7; see scripts/get_mujoco.sh)"
)]
fn mujoco_episodes_match_the_golden_hashes_of_this_behaviour_version() {
    check(BackendKind::Mujoco);
}

/// Each engine's physics fingerprint at its default settings (`Sim::physics_sha256`: the
/// engine's version and serialised settings, and the robot description). It is part of every
/// record's provenance key and of every recording, so when it changes every stored result,
/// model and carried run is recomputed: that must be a decision, not the side effect of a new
/// settings field (which skips serialising at its default, see `RapierParams::pad_joint`).
const GOLDEN_PHYSICS: &[(&str, &str)] = &[
    (
        "rapier",
        "9373e3c56be076e184c709d20afa03a45153b2cf2fb069bbb0351566050d00ca",
    ),
    (
        "mujoco",
        "3c4a6a4e7d8e941af8c3b5d7178a6e5a010cb507645cabe1854d13620c25c265",
    ),
];

fn check_physics(backend: BackendKind) {
    let now = vtlift_sim::Sim::new(backend)
        .expect("simulator")
        .physics_sha256();
    let pinned = GOLDEN_PHYSICS
        .iter()
        .find(|g| g.0 == backend.name())
        .expect("pinned")
        .1;
    assert_eq!(
        now,
        pinned,
        "{}'s physics fingerprint changed: every stored result and model of this engine will be \
         recomputed. If that is intended, pin the new value here (and say why in the commit).",
        backend.name()
    );
}

#[test]
fn rapier_physics_fingerprint_is_pinned() {
    check_physics(BackendKind::Rapier);
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco (MuJoCo 3.3.7; see scripts/get_mujoco.sh)"
)]
fn mujoco_physics_fingerprint_is_pinned() {
    check_physics(BackendKind::Mujoco);
}
