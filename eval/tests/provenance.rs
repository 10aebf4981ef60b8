//! Issue 15: a stored record is reused only when everything that produced it is unchanged.
//! End-to-end through the protocol runner on two study conditions: another model, an edited
//! condition and a sampled set sharing the output folder.
use std::path::PathBuf;
use vtlift_eval::methods::{self, Method};
use vtlift_eval::runner::{self, record_path, RunConfig, RunError};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::Condition;
use vtlift_sim::policy::{self, Policy, PolicyInput, Reply};
use vtlift_sim::provenance::{FileHash, PolicySource};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-prov-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn two_conditions() -> Vec<Condition> {
    vtlift_eval::conditions::resolve("study-test:id").unwrap()[..2].to_vec()
}

fn cfg(out: &std::path::Path) -> RunConfig {
    RunConfig {
        threads: 2,
        ..RunConfig::new(BackendKind::Rapier, out)
    }
}

/// The FFB controller presented as a learned policy whose checkpoint hashes `sha`: what a
/// method resolved from another models folder looks like to the runner.
struct Labelled {
    inner: Box<dyn Policy>,
    sha: String,
}

impl Policy for Labelled {
    fn name(&self) -> String {
        "model-guard-s0".into()
    }
    fn source(&self) -> PolicySource {
        PolicySource::learned(
            self.name(),
            vec![FileHash {
                path: "wm-vt-s0/model.safetensors".into(),
                sha256: self.sha.clone(),
            }],
        )
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> vtlift_sim::Result<Reply> {
        self.inner.act(input)
    }
}

fn model(sha: &'static str) -> Method {
    Method::new("model-guard-s0", "model-guard", move || {
        Ok(Box::new(Labelled {
            inner: policy::fixed("ffb").unwrap(),
            sha: sha.into(),
        }) as Box<dyn Policy>)
    })
    .unwrap()
}

#[test]
fn another_models_records_are_refused_then_replaced_not_reported() {
    let out = scratch("models");
    let conds = two_conditions();
    let (a, reuse) = runner::run_protocol_counted(&[model("A")], &conds, &cfg(&out)).unwrap();
    assert_eq!((reuse.new, reuse.reused), (2, 0));
    // The same models again: everything reused, byte for byte.
    let (again, reuse) = runner::run_protocol_counted(&[model("A")], &conds, &cfg(&out)).unwrap();
    assert_eq!((reuse.new, reuse.reused), (0, 2));
    assert_eq!(a, again);
    // Models B into the same folder: refused before anything runs, naming the reason.
    let e = runner::run_protocol(&[model("B")], &conds, &cfg(&out)).unwrap_err();
    assert!(matches!(e, RunError::Stale { total: 2, .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("another policy or checkpoint") && text.contains("--replace"),
        "{text}"
    );
    let stored = std::fs::read_to_string(record_path(&out, "model-guard-s0", "id_000")).unwrap();
    assert!(
        stored.contains("\"A\""),
        "the refused run must not touch the records"
    );
    // With replace, B's records are computed and carry B's checkpoint.
    let replace = RunConfig {
        replace: true,
        ..cfg(&out)
    };
    let (b, reuse) = runner::run_protocol_counted(&[model("B")], &conds, &replace).unwrap();
    assert_eq!(reuse.reused, 0);
    assert_eq!(reuse.replaced["another policy or checkpoint"], 2);
    for r in &b {
        let p = r.provenance.as_ref().unwrap();
        assert_eq!(p.policy.checkpoints[0].sha256, "B");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn an_edited_condition_is_recomputed_not_reported_from_the_old_run() {
    let out = scratch("edited");
    let ffb = methods::resolve("ffb").unwrap();
    let mut conds = two_conditions();
    let old = runner::run_protocol(&ffb, &conds, &cfg(&out)).unwrap();
    assert_eq!(old[0].params.mass, 0.06);
    // Row 0 edited: mass 0.5 kg, cap 20 N (same id and seed).
    conds[0].mass = 0.5;
    conds[0].actuator_cap = 20.0;
    conds[0].validate().unwrap();
    let e = runner::run_protocol(&ffb, &conds, &cfg(&out)).unwrap_err();
    assert!(matches!(e, RunError::Stale { total: 1, .. }), "{e}");
    assert!(e.to_string().contains("another condition"), "{e}");
    let replace = RunConfig {
        replace: true,
        ..cfg(&out)
    };
    let (new, reuse) = runner::run_protocol_counted(&ffb, &conds, &replace).unwrap();
    assert_eq!((reuse.reused, reuse.replaced["another condition"]), (1, 1));
    assert_eq!(new[0].params.mass, 0.5);
    assert_eq!(new[0].params.actuator_cap, 20.0);
    assert_eq!(new[1], old[1], "the unchanged condition is reused");
    // The fresh result is what a run in an empty folder gives.
    let fresh = runner::run_protocol(&ffb, &conds[..1], &cfg(&scratch("edited-fresh"))).unwrap();
    assert_eq!(new[0].outcome, fresh[0].outcome);
    assert_eq!(new[0].trajectory_hash, fresh[0].trajectory_hash);
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(scratch("edited-fresh")).ok();
}

#[test]
fn sampled_and_study_sets_share_a_folder_without_collisions() {
    let out = scratch("shared");
    let ffb = methods::resolve("ffb").unwrap();
    let study = vtlift_eval::conditions::resolve("study-test:id").unwrap()[..1].to_vec();
    let s = runner::run_protocol(&ffb, &study, &cfg(&out)).unwrap();
    let path = record_path(&out, "ffb", "id_000");
    let before = std::fs::read(&path).unwrap();
    // The study's own seed, as a sample: a different id, so its own record.
    let sample = vtlift_eval::conditions::resolve("sample:id:20350000:1").unwrap();
    assert_eq!(sample[0].episode_id, "id_s20350000");
    let (r, reuse) = runner::run_protocol_counted(&ffb, &sample, &cfg(&out)).unwrap();
    assert_eq!((reuse.new, reuse.reused), (1, 0));
    assert_eq!(r[0].episode_id, "id_s20350000");
    assert!(record_path(&out, "ffb", "id_s20350000").is_file());
    assert_eq!(
        std::fs::read(&path).unwrap(),
        before,
        "the study's record is untouched"
    );
    assert_eq!(s[0].episode_id, "id_000");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_condition_specs_and_outputs_fail_before_any_episode() {
    use vtlift_eval::conditions::resolve;
    for (spec, what) in [
        ("sample:id:0:0", "between 1 and"),
        ("sample:id:0:99999999999", "between 1 and"),
        ("sample:id:18446744073709551615:2", "overflow"),
        ("sample:id:18446744073709551616:1", "not a seed"),
    ] {
        let e = resolve(spec).unwrap_err().to_string();
        assert!(e.contains(what), "{spec}: {e}");
    }
    // --out naming a file.
    let file = scratch("a-file");
    std::fs::write(&file, b"x").unwrap();
    let ffb = methods::resolve("ffb").unwrap();
    let e = runner::run_protocol(&ffb, &two_conditions(), &cfg(&file)).unwrap_err();
    assert!(e.to_string().contains("not a directory"), "{e}");
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn collect_refuses_recordings_of_another_condition_then_replaces_them() {
    let out = scratch("collect");
    let mut conds = vtlift_sim::condition::study_collection_conditions()[..1].to_vec();
    let first = vtlift_eval::collect::collect(
        &conds,
        &out,
        BackendKind::Rapier,
        1,
        &Default::default(),
        false,
        None,
    )
    .unwrap();
    let again = vtlift_eval::collect::collect(
        &conds,
        &out,
        BackendKind::Rapier,
        1,
        &Default::default(),
        false,
        None,
    )
    .unwrap();
    assert_eq!(first, again, "a matching recording is reused");
    conds[0].mass = 0.12;
    conds[0].validate().unwrap();
    let e = vtlift_eval::collect::collect(
        &conds,
        &out,
        BackendKind::Rapier,
        1,
        &Default::default(),
        false,
        None,
    )
    .unwrap_err();
    // A stale recording is the runner's refusal, passed through typed.
    assert!(matches!(e, vtlift_eval::Error::Run(_)), "{e:?}");
    let e = e.to_string();
    assert!(
        e.contains("1 record(s)") && e.contains("another condition") && e.contains("--replace"),
        "{e}"
    );
    let replaced = vtlift_eval::collect::collect(
        &conds,
        &out,
        BackendKind::Rapier,
        1,
        &Default::default(),
        true,
        None,
    )
    .unwrap();
    assert_eq!(replaced[0].params.mass, 0.12);
    std::fs::remove_dir_all(&out).unwrap();
}
