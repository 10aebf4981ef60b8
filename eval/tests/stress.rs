//! Stress test through real episodes: what the policy sees, what is recorded, and the
//! experiment's clean/stressed record trees.
use std::path::PathBuf;
use vtlift_eval::methods::{self, Method};
use vtlift_eval::runner::{run_protocol, RunConfig};
use vtlift_eval::stress::{
    self, run::resolve_methods, ResidualBank, ResidualInjector, ResidualTrajectory, StressConfig,
    StressError, BLOCK_LEN,
};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::Condition;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{hash_trajectory, run_episode, RunOptions, TactileFilter};
use vtlift_sim::policy::{self, Policy, PolicyInput, Reply};
use vtlift_sim::protocol::outcome::Outcome;

fn id_conditions(n: usize) -> Vec<Condition> {
    let mut c = vtlift_eval::conditions::resolve("study-test:id").unwrap();
    c.truncate(n);
    c
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-stress-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A bank of one exact-length trajectory per finger draw (so the blocks are known).
fn constant_bank(v: f64) -> ResidualBank {
    ResidualBank::new(
        true,
        "test",
        None,
        vec![ResidualTrajectory {
            id: "only".into(),
            residuals: vec![v; BLOCK_LEN],
        }],
    )
    .unwrap()
}

/// Records every history the wrapped policy is given.
struct Spy {
    inner: Box<dyn Policy>,
    seen: Vec<(usize, Vec<[f64; 6]>)>,
}

impl Policy for Spy {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.seen.clear();
        self.inner.reset();
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> vtlift_sim::Result<Reply> {
        let frames = input.history.frames().map(|f| f.tactile).collect();
        self.seen.push((input.t, frames));
        self.inner.act(input)
    }
}

/// Records the observation indices a filter is called for.
struct Calls<'a> {
    inner: &'a mut ResidualInjector,
    calls: Vec<usize>,
}

impl TactileFilter for Calls<'_> {
    fn apply(&mut self, i: usize, tactile: &mut [f64; 6]) {
        self.calls.push(i);
        self.inner.apply(i, tactile);
    }
}

#[test]
fn the_policy_history_sees_injected_values_while_records_keep_the_true_physics() {
    let c = &id_conditions(1)[0];
    let mut env = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    // Residuals alternating in sign and large enough to clip: e = ±(0.5 + 0.01 k).
    let mut r = [[0.0; BLOCK_LEN]; 2];
    for k in 0..BLOCK_LEN {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        r[0][k] = s * (0.5 + 0.01 * k as f64);
        r[1][k] = -s * (0.3 + 0.02 * k as f64);
    }
    let run = |env: &mut LiftEnv, filter: Option<&mut dyn TactileFilter>| {
        let mut spy = Spy {
            inner: policy::fixed("ffb").unwrap(),
            seen: Vec::new(),
        };
        let ep = run_episode(
            env,
            &mut spy,
            c,
            RunOptions {
                trajectory: true,
                no_images: true,
                tactile_filter: filter,
                ..Default::default()
            },
        )
        .unwrap();
        (ep, spy.seen)
    };
    let (clean, clean_seen) = run(&mut env, None);
    let mut inj = ResidualInjector::from_residuals(r);
    let mut calls = Calls {
        inner: &mut inj,
        calls: Vec::new(),
    };
    let (stressed, seen) = run(&mut env, Some(&mut calls));
    // The filter covers exactly observations 42..=134, once each, in order.
    assert_eq!(calls.calls, (42..=134).collect::<Vec<_>>());
    let counts = inj.counts();
    assert_eq!(counts.injected, 2 * 93);

    let traj = stressed.trajectory.as_ref().unwrap();
    let obs = &traj.observations;
    assert_eq!(
        seen.iter().map(|s| s.0).collect::<Vec<_>>(),
        (42..=134).collect::<Vec<_>>()
    );
    let injected = |i: usize| {
        let mut t = obs[i].tactile;
        for (k, ch) in [0, 3].into_iter().enumerate() {
            t[ch] = (t[ch] + r[k][i - 42]).max(0.0);
        }
        t
    };
    let (mut clipped, mut differs) = (0, 0);
    for (t, frames) in &seen {
        let now = frames.last().unwrap();
        assert_eq!(*now, injected(*t), "policy view at t = {t}");
        // Tangential channels are the true ones.
        for ch in [1, 2, 4, 5] {
            assert_eq!(now[ch], obs[*t].tactile[ch]);
        }
        // Older history frames hold the injected values of their own observations
        // (front-padded at t = 42).
        for (j, f) in frames.iter().enumerate() {
            let i = (*t + j).saturating_sub(2).max(42);
            assert_eq!(*f, injected(i), "history frame {j} at t = {t}");
        }
        differs += (now[0] != obs[*t].tactile[0] || now[3] != obs[*t].tactile[3]) as usize;
        clipped += [0, 3]
            .into_iter()
            .enumerate()
            .filter(|&(k, ch)| obs[*t].tactile[ch] + r[k][*t - 42] < 0.0)
            .count();
    }
    assert_eq!(differs, 93, "every observation in the window is perturbed");
    assert_eq!(counts.clipped, clipped);
    assert!(clipped > 0, "the test residuals should clip somewhere");
    // The record is computed from the true observations.
    let budget = c.force_budget;
    assert_eq!(stressed.record.outcome, Outcome::of(obs, budget));
    assert_eq!(
        stressed.record.trajectory_hash,
        hash_trajectory(obs, &traj.actions)
    );
    // Replies at t = 42, 43 are ignored, so the physics (and the recorded tactile) is the
    // clean run's through obs[44] although the policy saw other values at 42..44.
    let clean_obs = &clean.trajectory.as_ref().unwrap().observations;
    for i in 0..=44 {
        assert_eq!(obs[i].tactile, clean_obs[i].tactile, "obs {i}");
    }
    for t in 42..=44 {
        assert_ne!(seen[t - 42].1[2], clean_seen[t - 42].1[2], "t = {t}");
    }
    // The clean run's policy saw the true tactile.
    for (t, frames) in &clean_seen {
        assert_eq!(*frames.last().unwrap(), clean_obs[*t].tactile);
    }
}

#[test]
fn the_guard_acts_on_injected_force_while_outcomes_use_true_force() {
    let c = &id_conditions(1)[0];
    let mut env = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    let mut p = policy::fixed("reactive-guard").unwrap();
    let clean = run_episode(&mut env, p.as_mut(), c, RunOptions::default()).unwrap();
    let blocks = stress::sample_blocks(&constant_bank(10.0), c.seed);
    let mut inj = ResidualInjector::new(&blocks);
    let stressed = run_episode(
        &mut env,
        p.as_mut(),
        c,
        RunOptions {
            tactile_filter: Some(&mut inj),
            ..Default::default()
        },
    )
    .unwrap();
    // +10 N on both normals: the guard (7.25 N) acts at every active step 44..=134.
    assert_eq!(stressed.record.guard_interventions, 91);
    assert!(clean.record.guard_interventions < 91);
    // The gripper opens, so the true peak stays far below what the policy saw.
    assert!(stressed.record.outcome.intervention_peak_n < 8.0);
    assert!(!stressed.record.outcome.strict_lift);
    let k = inj.counts();
    assert_eq!(k.clipped, 0);
    assert_eq!(k.synthetic_contacts, k.zero_true_force);
    assert!(
        k.zero_true_force > 0,
        "opening should leave fingers without contact"
    );
}

fn fixed_methods() -> Vec<Method> {
    methods::resolve("ffb,reactive-guard").unwrap()
}

#[test]
fn an_all_zero_bank_leaves_every_record_unchanged() {
    let out = scratch("zero");
    let conds = id_conditions(2);
    let ms = fixed_methods();
    let cfg = StressConfig {
        threads: 2,
        ..StressConfig::study(BackendKind::Rapier, &out)
    };
    let s = stress::run_experiment(&ms, &conds, &constant_bank(0.0), &cfg).unwrap();
    let mut clean = vtlift_eval::runner::read_episodes(&out.join("clean/episodes.jsonl")).unwrap();
    // The stressed tree reads as plain episode records too.
    let mut stressed =
        vtlift_eval::runner::read_episodes(&out.join("stress/episodes.jsonl")).unwrap();
    assert_eq!(clean.len(), 4);
    // The provenance differs by the bank only: it is an input of every stressed record.
    for (c, s) in clean.iter_mut().zip(&mut stressed) {
        let (pc, mut ps) = (c.provenance.take().unwrap(), s.provenance.take().unwrap());
        assert!(ps.extra.remove("stress_bank").is_some());
        assert_eq!(pc, ps);
    }
    assert_eq!(
        clean, stressed,
        "identical records, trajectory hashes included"
    );
    assert_eq!(s.executions, 4);
    for g in &s.groups {
        for d in g.delta {
            assert_eq!((d.point, d.lo, d.hi), (0.0, 0.0, 0.0), "{}", g.group);
        }
        assert_eq!((g.changed_outcomes, g.changed_trajectories), (0, 0));
        assert_eq!(g.counts.injected, 2 * 93 * 2);
        assert_eq!(g.counts.clipped + g.counts.synthetic_contacts, 0);
    }
    for f in [
        "bank.json",
        "blocks.json",
        "summary.json",
        "stress_table.md",
        "stress_table.csv",
        "stress_policies.md",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("stress_table.md")).unwrap();
    assert!(md.contains("| FFB |") && md.contains("J and V retained") && md.contains("retained |"));
    // Resuming with the same bank reruns nothing and gives the same summary.
    let again = stress::run_experiment(&ms, &conds, &constant_bank(0.0), &cfg).unwrap();
    assert_eq!(again, s);
    // Another bank into the same output is refused, naming the record.
    let e = stress::run_experiment(&ms, &conds, &constant_bank(0.1), &cfg).unwrap_err();
    assert!(matches!(e, StressError::Mixed { .. }), "{e}");
    assert!(e.to_string().contains("another --out"), "{e}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_same_blocks_are_shared_by_every_method_on_a_condition() {
    let out = scratch("shared");
    let conds = id_conditions(2);
    let bank = stress::SyntheticSpec::study_like(17).generate().unwrap();
    let cfg = RunConfig {
        threads: 2,
        ..RunConfig::new(BackendKind::Rapier, out.clone())
    };
    let recs = stress::run_stressed(&fixed_methods(), &conds, &bank, &cfg).unwrap();
    assert_eq!(recs.len(), 4);
    for ci in 0..2 {
        assert_eq!(recs[ci].stress.blocks, recs[2 + ci].stress.blocks);
        assert_eq!(recs[ci].record.episode_id, conds[ci].episode_id);
    }
    assert_ne!(recs[0].stress.blocks, recs[1].stress.blocks);
    // Unchanged physics before the window: clean run of the same methods agrees on setup.
    let clean = run_protocol(
        &fixed_methods(),
        &conds,
        &RunConfig {
            out_dir: out.join("clean"),
            ..cfg.clone()
        },
    )
    .unwrap();
    for (c, s) in clean.iter().zip(&recs) {
        assert_eq!(c.outcome.setup_peak_n, s.record.outcome.setup_peak_n);
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn unavailable_methods_are_listed_together() {
    let names: Vec<String> = ["no-such-a", "ffb", "no-such-b"].map(String::from).to_vec();
    let e = resolve_methods(&names, None).unwrap_err();
    let s = e.to_string();
    assert!(
        s.starts_with("requested methods not available: no-such-a, no-such-b"),
        "{s}"
    );
    assert!(s.contains("--methods ffb"), "{s}");
    // The study's list either resolves or names only study methods as missing.
    let study: Vec<String> = stress::STUDY_METHODS.map(String::from).to_vec();
    if let Err(StressError::Methods { missing, .. }) = resolve_methods(&study, None) {
        assert!(missing
            .iter()
            .all(|m| stress::STUDY_METHODS.contains(&m.as_str())));
        assert!(!missing.contains(&"ffb".to_string()));
    }
}

#[test]
fn stress_shards_merge_to_the_tables_of_one_run() {
    let conds = id_conditions(2);
    let ms = fixed_methods();
    let bank = constant_bank(0.5);
    let at = |out: &std::path::Path, shard| StressConfig {
        threads: 2,
        shard,
        ..StressConfig::study(BackendKind::Rapier, out)
    };
    let one = scratch("shard-one");
    stress::run_experiment(&ms, &conds, &bank, &at(&one, None)).unwrap();
    let out = scratch("shard-merged");
    let mut n = 0;
    for i in [2, 0, 1] {
        let s = Some(vtlift_eval::runner::Shard::new(i, 3).unwrap());
        n += stress::run::run_shard(&ms, &conds, &bank, &at(&out, s)).unwrap();
    }
    assert_eq!(n, 4, "the shards cover the 4 executions once");
    assert!(!out.join("summary.json").exists() && !out.join("clean/episodes.jsonl").exists());
    stress::run_experiment(&ms, &conds, &bank, &at(&out, None)).unwrap();
    for f in [
        "clean/episodes.jsonl",
        "stress/episodes.jsonl",
        "summary.json",
    ] {
        assert_eq!(
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
            "{f}"
        );
    }
}
