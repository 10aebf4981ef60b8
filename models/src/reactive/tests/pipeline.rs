//! Data windows, a smoke BC + IQL run (bit-identical for a seed) and the policy adapter, on
//! three simulated collection episodes (two train, one val).

use std::path::PathBuf;
use std::sync::OnceLock;

use vtlift_learning::ParamStore;
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::study_collection_conditions;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions, Trajectory};
use vtlift_sim::policy::{Frame, History, PolicyInput};

use crate::nets::{ReactiveActor, TwinQ, ValueNet};
use crate::reactive::reward::eq5_reward;
use crate::reactive::{
    load_reactive_policy, parse_method, stack_frames, train_reactive, Algo, Modality,
    ReactiveConfig, ReactiveData, ReactivePolicy, FIRST_FRAME, SIDECAR,
};

fn trajectories() -> &'static [Trajectory] {
    static T: OnceLock<Vec<Trajectory>> = OnceLock::new();
    T.get_or_init(|| {
        let all = study_collection_conditions();
        let pick = |split: &str, n: usize| {
            all.iter()
                .filter(|c| c.split == split)
                .take(n)
                .cloned()
                .collect::<Vec<_>>()
        };
        let mut env = LiftEnv::new(BackendKind::Rapier, true).unwrap();
        pick("train", 2)
            .into_iter()
            .chain(pick("val", 1))
            .map(|c| {
                let ctrl = if c.controller.as_deref() == Some("force_feedback") {
                    "ffb"
                } else {
                    "script"
                };
                let mut p = vtlift_sim::policy::fixed(ctrl).unwrap();
                let opts = RunOptions {
                    trajectory: true,
                    ..Default::default()
                };
                run_episode(&mut env, p.as_mut(), &c, opts)
                    .unwrap()
                    .trajectory
                    .unwrap()
            })
            .collect()
    })
}

fn data() -> &'static ReactiveData {
    static D: OnceLock<ReactiveData> = OnceLock::new();
    D.get_or_init(|| ReactiveData::from_trajectories(trajectories()).unwrap())
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-reactive-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn windows_rewards_and_statistics() {
    let (trajs, d) = (trajectories(), data());
    assert_eq!((d.train.len(), d.val.len()), (2 * 91, 91));
    assert_eq!(d.episode_counts(), (2, 1));
    for tr in &d.train {
        assert_eq!(tr.bootstrap, if tr.t == 134 { 0.0 } else { 1.0 });
        let traj = &trajs[tr.episode];
        let next = &traj.observations[tr.t + 1];
        let a = traj.actions[tr.t];
        assert_eq!(tr.action, [a[2] as f32, a[6] as f32]);
        let r = eq5_reward(next.height, next.substep_normal_peak, [a[2], a[6]]);
        assert!((tr.reward as f64 - r).abs() < 1e-6, "{} vs {r}", tr.reward);
    }
    assert_eq!(d.train.first().unwrap().t, 44);
    // Statistics from the training episodes only (every observation).
    let train_obs = || trajs[..2].iter().flat_map(|t| &t.observations);
    let n = train_obs().count() as f64;
    let mean0 = train_obs().map(|o| o.proprio[0]).sum::<f64>() / n;
    assert!((d.stats.proprio_mean[0] as f64 - mean0).abs() < 1e-5);
    for j in 0..2 {
        let (lo, hi) = (d.stats.action_low[j], d.stats.action_high[j]);
        assert!((-1.0..=1.0).contains(&lo) && (-1.0..=1.0).contains(&hi) && lo < hi);
        let dim = [2, 6][j];
        let min = trajs[..2]
            .iter()
            .flat_map(|t| t.actions[44..135].iter().map(move |a| a[dim] as f32))
            .fold(f32::INFINITY, f32::min);
        assert_eq!(lo, min);
    }
}

#[test]
fn deployment_stacking_equals_the_training_windows() {
    let (trajs, d) = (trajectories(), data());
    let t = 77;
    let o = &trajs[0].observations;
    let frames: Vec<_> = (t - 2..=t)
        .map(|i| (o[i].rgb.as_deref().unwrap(), &o[i].tactile, &o[i].proprio))
        .collect();
    let deployed = stack_frames(&frames).unwrap();
    let trained = d.obs(&[(0, t)]).unwrap();
    assert_eq!(deployed.rgb, trained.rgb);
    assert_eq!(deployed.tactile.data(), trained.tactile.data());
    assert_eq!(deployed.proprio.data(), trained.proprio.data());
    // Channel 3k + c is colour c of frame k; the recorded image is HWC with row 0 on top.
    let (row, col, c, k) = (5, 9, 2, 1);
    let img = o[t - 2 + k].rgb.as_deref().unwrap();
    assert_eq!(
        deployed.rgb.data()[((3 * k + c) * 64 + row) * 64 + col],
        img[(row * 64 + col) * 3 + c]
    );
    assert!(d.obs(&[(0, FIRST_FRAME)]).is_err(), "no full history");
}

fn tensors(path: &std::path::Path) -> Vec<(String, Vec<u32>)> {
    let name = path.file_name().unwrap().to_string_lossy();
    let mut ps = match name.as_ref() {
        "actor.safetensors" => ReactiveActor::new(99, false).1,
        "value.safetensors" => ValueNet::new(99, false).1,
        _ => TwinQ::new(99, false).1,
    };
    ps.load(path).unwrap();
    named_bits(&ps)
}

fn named_bits(ps: &ParamStore) -> Vec<(String, Vec<u32>)> {
    ps.named_tensors()
        .map(|(n, t)| {
            (
                n.to_string(),
                t.data().iter().map(|v| v.to_bits()).collect(),
            )
        })
        .collect()
}

#[test]
fn smoke_runs_are_bit_identical_for_a_seed_and_thread_count() {
    let cfg = ReactiveConfig::smoke();
    let run = |name: &str, seed: u64, threads: usize| {
        let out = tmp(name);
        let s =
            train_reactive(data(), Modality::Vt, seed, &cfg, &out, threads, &mut |_| {}).unwrap();
        assert!(s.bc_best_step > 0 && s.bc_best_val_mse.is_finite());
        let files = ["actor", "critic", "target_critic", "value"]
            .map(|f| tensors(&s.iql_dir.join(format!("{f}.safetensors"))));
        let bc = tensors(&s.bc_dir.join("actor.safetensors"));
        (out, files, bc)
    };
    let (out_a, iql_a, bc_a) = run("det-a", 7, 1);
    let (out_b, iql_b, bc_b) = run("det-b", 7, 1);
    assert!(
        iql_a == iql_b,
        "IQL parameters differ between identical runs"
    );
    assert!(bc_a == bc_b, "BC parameters differ between identical runs");
    // The engine's kernels split work independently of the thread count.
    let (out_d, iql_d, bc_d) = run("det-d", 7, 2);
    assert!(iql_a == iql_d && bc_a == bc_d, "1 and 2 threads differ");
    let (out_c, iql_c, _) = run("det-c", 8, 1);
    assert!(iql_a[0] != iql_c[0], "another seed gives another actor");
    // The IQL actor moved away from its BC initialisation.
    assert!(iql_a[0] != bc_a);
    let side: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_a.join("iql-vt-s7").join(SIDECAR)).unwrap(),
    )
    .unwrap();
    assert_eq!(side["param_counts"]["trainable"], 785_751);
    assert_eq!(side["param_counts"]["target_critic"], 350_578);
    assert_eq!(side["bc"]["curve"].as_array().unwrap().len(), 3);
    for d in [out_a, out_b, out_c, out_d] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

fn input<'a>(h: &'a History, script: &'a [f64; 7]) -> PolicyInput<'a> {
    PolicyInput {
        t: 60,
        control_active: true,
        history: h,
        script_action: script,
    }
}

#[test]
fn adapters_load_and_stay_inside_the_training_range() {
    assert_eq!(
        parse_method("iql-vt-s2"),
        Some((Algo::Iql, Modality::Vt, 2))
    );
    assert_eq!(parse_method("bc-v"), Some((Algo::Bc, Modality::V, 0)));
    for bad in [
        "iql",
        "iql-x",
        "bc-vt-2",
        "bc-vt-s",
        "bc-vt-s1-x",
        "ffb",
        "wm-rl-vt-s0",
    ] {
        assert_eq!(parse_method(bad), None, "{bad}");
    }
    let out = tmp("adapter");
    let cfg = ReactiveConfig::smoke();
    for m in [Modality::V, Modality::Vt] {
        train_reactive(data(), m, 1, &cfg, &out, 1, &mut |_| {}).unwrap();
    }
    assert!(load_reactive_policy("ffb", &out).unwrap().is_none());
    assert!(
        load_reactive_policy("iql-vt-s5", &out).is_err(),
        "no such run"
    );
    // A directory holding another modality is refused.
    assert!(ReactivePolicy::load(&out.join("bc-v-s1"), "x", Algo::Bc, Modality::Vt).is_err());
    let (lo, hi) = (&data().stats.action_low, &data().stats.action_high);
    let script = [0.0; 7];
    let o = &trajectories()[2].observations;
    for method in ["bc-v-s1", "bc-vt-s1", "iql-v-s1", "iql-vt-s1"] {
        let mut p = load_reactive_policy(method, &out).unwrap().unwrap();
        assert!(p.needs_rgb());
        assert_eq!(p.name(), method);
        let mut h = History::new();
        for i in 58..=60 {
            h.push(Frame {
                rgb: o[i].rgb.clone(),
                tactile: o[i].tactile,
                proprio: o[i].proprio,
            });
        }
        let a = p.act(&input(&h, &script)).unwrap().action;
        // Extreme inputs: saturated images and huge forces still give bounded actions.
        let mut wild = History::new();
        for k in 0..3 {
            wild.push(Frame {
                rgb: Some(vec![255 * (k % 2) as u8; 64 * 64 * 3]),
                tactile: [1e4, -1e4, 3e3, 1e4, 5e3, -2e3],
                proprio: [50.0, -50.0, 9.0, 1.0, 0.0, 0.0, 0.0, 1.0, -1.0],
            });
        }
        let b = p.act(&input(&wild, &script)).unwrap().action;
        for act in [a, b] {
            for j in 0..2 {
                let v = act[j] as f32;
                assert!(v >= lo[j] - 1e-6 && v <= hi[j] + 1e-6, "{method}: {act:?}");
            }
        }
        // Vision-only actors ignore touch; visuotactile ones do not.
        let mut touched = History::new();
        for f in h.frames() {
            let mut f = f.clone();
            f.tactile = [3.0, 0.5, -0.5, 3.5, 0.2, 0.1];
            touched.push(f);
        }
        let c = p.act(&input(&touched, &script)).unwrap().action;
        assert_eq!(a == c, method.contains("-v-"), "{method}: {a:?} vs {c:?}");
        // Frames without images are an error, not a panic.
        let mut blind = History::new();
        blind.push(Frame {
            rgb: None,
            tactile: [0.0; 6],
            proprio: [0.0; 9],
        });
        assert!(p.act(&input(&blind, &script)).is_err());
    }
    // A whole protocol episode through the simulator's runner (renders for the policy).
    let cond = study_collection_conditions()
        .into_iter()
        .find(|c| c.split == "calibration")
        .unwrap();
    let mut p = crate::reactive::load_reactive("iql-vt-s1", &out)
        .unwrap()
        .unwrap();
    let mut env = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    let ep = run_episode(&mut env, &mut p, &cond, RunOptions::default()).unwrap();
    assert_eq!(ep.record.method, "iql-vt-s1");
    std::fs::remove_dir_all(out).unwrap();
}

/// A run stopped inside IQL resumes from its last checkpoint and ends with the same bytes as
/// one that never stopped; a checkpoint of another run is not used.
#[test]
fn a_stopped_iql_run_resumes_to_the_same_bytes() {
    let cfg = ReactiveConfig::smoke();
    assert_eq!(crate::reactive::resume::every(cfg.iql_updates), 3);
    let files = |dir: &std::path::Path| {
        ["actor", "critic", "target_critic", "value"]
            .map(|f| std::fs::read(dir.join(format!("{f}.safetensors"))).unwrap())
    };
    let without_times = |dir: &std::path::Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(SIDECAR)).unwrap()).unwrap();
        v["wall_s"] = serde_json::Value::Null;
        v["bc"]["wall_s"] = serde_json::Value::Null;
        v["iql"]["wall_s"] = serde_json::Value::Null;
        v
    };
    // Trains `seed` into `dir` and stops it (a panic) at IQL update `at`.
    let stop_at = |at: usize, seed: u64, dir: &std::path::Path| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut stop = |p: &crate::reactive::Progress| {
                if p.phase == "iql" && p.step == at {
                    panic!("stopped")
                }
            };
            train_reactive(data(), Modality::Vt, seed, &cfg, dir, 1, &mut stop)
        }))
    };
    // Trains `seed` into `dir` to the end, returning its log lines.
    let logs_of = |seed: u64, dir: &std::path::Path| {
        let mut logs = Vec::new();
        train_reactive(data(), Modality::Vt, seed, &cfg, dir, 1, &mut |p| {
            logs.extend(p.log.clone())
        })
        .unwrap();
        logs
    };
    let whole = tmp("resume-whole");
    let s = train_reactive(data(), Modality::Vt, 3, &cfg, &whole, 1, &mut |_| {}).unwrap();
    let (want, want_side) = (files(&s.iql_dir), without_times(&s.iql_dir));
    assert!(
        !whole.join(".partial").exists(),
        "a finished run leaves no checkpoint"
    );

    // Stopped after IQL update 8: the checkpoint of update 6 is on disk.
    let out = tmp("resume-stopped");
    let stopped = stop_at(8, 3, &out);
    assert!(stopped.is_err());
    let ck = out.join(".partial/iql-vt-s3");
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ck.join("state.json")).unwrap()).unwrap();
    assert_eq!(state["step"], 6);
    assert!(ck.join("actor.6.safetensors").exists() && !ck.join("actor.3.safetensors").exists());

    let mut logs = Vec::new();
    let s = train_reactive(data(), Modality::Vt, 3, &cfg, &out, 1, &mut |p| {
        logs.extend(p.log.clone())
    })
    .unwrap();
    assert!(
        logs.iter()
            .any(|l| l.starts_with("iql: resumed at update 6")),
        "{logs:?}"
    );
    assert!(
        files(&s.iql_dir) == want,
        "a resumed run differs from an unbroken one"
    );
    assert_eq!(without_times(&s.iql_dir), want_side);
    assert!(!out.join(".partial").exists());

    // Another run's checkpoint (here: another seed's key) is refused, and the run starts over.
    let other = tmp("resume-other");
    let _ = stop_at(4, 3, &other);
    let moved = other.join(".partial/iql-vt-s4");
    std::fs::rename(other.join(".partial/iql-vt-s3"), &moved).unwrap();
    let logs = logs_of(4, &other);
    assert!(
        logs.iter()
            .any(|l| l.contains("not used: it is of another run")),
        "{logs:?}"
    );
    // A checkpoint of another kernel level is refused too: its sums differ.
    let level = tmp("resume-level");
    let _ = stop_at(4, 5, &level);
    let state = level.join(".partial/iql-vt-s5/state.json");
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state).unwrap()).unwrap();
    let here = vtlift_learning::kernels::simd::level().name();
    assert_eq!(doc["key"]["simd"], here, "the key names the kernel level");
    doc["key"]["simd"] = serde_json::json!(if here == "avx2" { "avx512" } else { "avx2" });
    std::fs::write(&state, doc.to_string()).unwrap();
    let logs = logs_of(5, &level);
    assert!(
        logs.iter()
            .any(|l| l.contains("not used: it is of another run")),
        "{logs:?}"
    );
    for d in [whole, out, other, level] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
