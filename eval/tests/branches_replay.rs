//! Prefix replays of the branch diagnostic: independent replays are bit-identical, and a
//! perturbed replay is stopped with a report naming what differs.
use std::sync::Arc;
use vtlift_eval::branches::replay::{
    compare_step, reference_prefix, replay_verified, SimState, REPLAY_TOLERANCE,
};
use vtlift_eval::branches::{
    evaluate, execute_all, ActionSequence, BranchContext, BranchError, BranchPredictor, ExecConfig,
    Forecast, PredictError, BRANCH_STEPS, CENTRE,
};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::study_branch_conditions;
use vtlift_sim::env::{LiftEnv, Observation};

fn env() -> LiftEnv {
    LiftEnv::new(BackendKind::Rapier, true).unwrap()
}

/// Replays `actions` from a fresh reset, recording every observation and state.
fn plain_replay(
    e: &mut LiftEnv,
    c: &vtlift_sim::condition::Condition,
    actions: &[[f64; 7]],
) -> Vec<(Observation, SimState)> {
    let mut o = e.reset(c).unwrap();
    let mut out = vec![(o.clone(), SimState::of(e))];
    for a in actions {
        let _ = e.script_action(&o);
        o = e.step(a).unwrap();
        out.push((o.clone(), SimState::of(e)));
    }
    out
}

#[test]
fn two_independent_replays_are_bit_identical() {
    let c = &study_branch_conditions()[0];
    let mut e = env();
    let r = reference_prefix(&mut e, c, 46, &[44]).unwrap();
    assert_eq!(r.len(), 46);
    assert_eq!(r.observations.len(), 47);
    // The reference's base at 44 is the FFB action: script a2, feedback a6, other dims 0.
    let base = r.base(44).unwrap();
    assert_eq!([base[0], base[1], base[3], base[4], base[5]], [0.0; 5]);
    let o44 = &r.observations[44];
    assert_eq!(
        base[6],
        vtlift_sim::policy::feedback_rate(o44.tactile[0], o44.tactile[3])
    );
    // Two replays in two different simulators (one reused after other work).
    let mut e2 = env();
    let _ = plain_replay(&mut e2, &study_branch_conditions()[1], &r.actions[..10]);
    let a = plain_replay(&mut e, c, &r.actions);
    let b = plain_replay(&mut e2, c, &r.actions);
    assert_eq!(a.len(), b.len());
    for (i, ((oa, sa), (ob, sb))) in a.iter().zip(&b).enumerate() {
        let rgb = oa.rgb.as_ref().expect("rendered");
        assert_eq!(Some(rgb), ob.rgb.as_ref(), "rgb at {i}");
        assert_eq!(oa, ob, "observation {i}");
        assert_eq!(sa, sb, "state {i}");
        assert_eq!(compare_step((oa, sa), (ob, sb), 0.0), Ok(0.0));
        // And both equal the reference run itself.
        assert_eq!(oa, &r.observations[i]);
        assert_eq!(sa, &r.states[i]);
    }
    // The verified replay reports zero difference.
    let v = replay_verified(&mut e2, c, &r.actions, &r, 46, REPLAY_TOLERANCE).unwrap();
    assert_eq!(v.max_abs_difference, 0.0);
    assert_eq!(v.compared, 47);
}

#[test]
fn perturbed_replays_are_detected_with_the_differing_quantity() {
    let conds = study_branch_conditions();
    let c = &conds[0];
    let mut e = env();
    let r = reference_prefix(&mut e, c, 44, &[44]).unwrap();

    // One action changed by 1e-6 in its vertical command, late in the approach.
    let mut actions = r.actions.clone();
    actions[30][2] += 1e-6;
    let err = replay_verified(&mut e, c, &actions, &r, 44, REPLAY_TOLERANCE).unwrap_err();
    let BranchError::Replay(m) = &err else {
        panic!("expected a replay mismatch, got {err}");
    };
    assert_eq!(m.episode_id, c.episode_id);
    assert_eq!(m.prefix, 44);
    assert!(
        m.step >= 31,
        "cannot differ before the perturbed action: {err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains(&c.episode_id) && msg.contains("prefix 44") && msg.contains(&m.quantity),
        "{msg}"
    );
    eprintln!("1e-6 perturbation: {msg}");

    // A different environment (another condition's box and seed) differs at reset.
    let err = replay_verified(&mut e, &conds[1], &r.actions, &r, 44, REPLAY_TOLERANCE).unwrap_err();
    let BranchError::Replay(m) = &err else {
        panic!("expected a replay mismatch, got {err}");
    };
    assert_eq!(m.step, 0, "{err}");
    eprintln!("other condition: {err}");

    // A different seed alone changes only the script's noise, which a replay of stored
    // actions never executes: the replay still matches.
    let mut reseeded = c.clone();
    reseeded.seed += 1000;
    assert!(replay_verified(&mut e, &reseeded, &r.actions, &r, 44, REPLAY_TOLERANCE).is_ok());
}

#[test]
fn rgb_difference_is_reported_by_byte() {
    let c = &study_branch_conditions()[2];
    let mut e = env();
    let o = e.reset(c).unwrap();
    let s = SimState::of(&e);
    let mut o2 = o.clone();
    o2.rgb.as_mut().unwrap()[3 * 65 + 1] ^= 1;
    let d = compare_step((&o, &s), (&o2, &s), REPLAY_TOLERANCE).unwrap_err();
    assert_eq!(d.quantity, "rgb");
    assert!(d.detail.contains("1 of 12288 bytes differ"), "{}", d.detail);
    assert!(
        d.detail.contains("row 1, column 1, channel 1"),
        "{}",
        d.detail
    );
    // A state difference within tolerance passes and is reported as the max difference.
    let mut s2 = s.clone();
    s2.qvel[3] += 5e-8;
    let diff = compare_step((&o, &s), (&o, &s2), REPLAY_TOLERANCE).unwrap();
    assert!(diff > 0.0 && diff <= 5e-8 * 1.01);
    s2.qvel[3] += 1e-7;
    let d = compare_step((&o, &s), (&o, &s2), REPLAY_TOLERANCE).unwrap_err();
    assert_eq!(d.quantity, "qvel[3]");
}

#[test]
fn one_condition_one_prefix_executes_nine_branches_deterministically() {
    let conds = &study_branch_conditions()[..1];
    let cfg = ExecConfig {
        prefixes: vec![44],
        threads: 2,
        ..ExecConfig::default()
    };
    let a = execute_all(conds, &cfg).unwrap();
    assert_eq!(a.states.len(), 1);
    assert_eq!(a.branches.len(), 9);
    assert!(a
        .branches
        .iter()
        .all(|b| b.replay_max_abs_difference == 0.0));
    assert!(a.branches.iter().all(|b| b.replay_compared == 45));
    let st = &a.states[0];
    assert_eq!(st.frames.len(), 3);
    assert!(st.frames.iter().all(|f| f.rgb.is_some()));
    assert_eq!(st.grid[CENTRE].action, st.base);
    // Clipping duplicates execute identically.
    for (k, c) in st.grid.iter().enumerate() {
        if let Some(d) = c.duplicate_of {
            assert_eq!(a.branches[k].peaks, a.branches[d].peaks);
            assert_eq!(a.branches[k].heights, a.branches[d].heights);
        }
    }
    assert!(a.branches.iter().all(|b| b.heights.len() == BRANCH_STEPS));
    // One thread gives the same numbers.
    let b = execute_all(
        conds,
        &ExecConfig {
            threads: 1,
            ..cfg.clone()
        },
    )
    .unwrap();
    assert_eq!(a.branches, b.branches);

    // A user's predictor that fails is named, with the condition, the prefix and its own
    // error as the source.
    struct Failing;
    impl BranchPredictor for Failing {
        fn name(&self) -> String {
            "failing".into()
        }
        fn privileged(&self) -> bool {
            false
        }
        fn predict(
            &self,
            _: &BranchContext<'_>,
            _: &[ActionSequence],
        ) -> Result<Vec<Forecast>, PredictError> {
            Err(std::io::Error::other("out of model files").into())
        }
    }
    let e = evaluate(&a, &[Arc::new(Failing) as Arc<dyn BranchPredictor>]).unwrap_err();
    let id = &conds[0].episode_id;
    assert_eq!(
        e.to_string(),
        format!("predictor `failing`: {id} prefix 44: out of model files")
    );
    let source = std::error::Error::source(&e).expect("the predictor's error is the source");
    assert!(source.downcast_ref::<std::io::Error>().is_some());
}

#[test]
fn branch_shards_through_unit_files_merge_to_the_in_memory_run() {
    let conds = &study_branch_conditions()[..3];
    let cfg = ExecConfig {
        prefixes: vec![44],
        threads: 2,
        ..ExecConfig::default()
    };
    let whole = execute_all(conds, &cfg).unwrap();
    let units = std::env::temp_dir().join(format!("vtlift-branch-units-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&units);
    let sharded = |i| ExecConfig {
        units: Some(units.clone()),
        shard: Some(vtlift_eval::runner::Shard::new(i, 2).unwrap()),
        ..cfg.clone()
    };
    let part = execute_all(conds, &sharded(1)).unwrap();
    assert_eq!((part.conditions.len(), part.branches.len()), (1, 9));
    execute_all(conds, &sharded(0)).unwrap();
    // Every condition now comes from its unit file; the merge equals the in-memory run.
    let merged = execute_all(
        conds,
        &ExecConfig {
            units: Some(units.clone()),
            ..cfg.clone()
        },
    )
    .unwrap();
    assert_eq!(merged.branches, whole.branches);
    let json = |d: &vtlift_eval::branches::BranchData| serde_json::to_string(&d.states).unwrap();
    assert_eq!(json(&merged), json(&whole));
    std::fs::remove_dir_all(&units).unwrap();
}
