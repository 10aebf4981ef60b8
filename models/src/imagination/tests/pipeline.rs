//! The pipeline with the real world model (fresh weights, saved as a checkpoint) on
//! synthetic recordings: encoded starts, both stages' directories and sidecars,
//! fingerprints, determinism, and the policy adapter.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use vtlift_learning::{Graph, Par};
use vtlift_sim::env::IMAGE_BYTES;
use vtlift_sim::policy::{Frame, History, PolicyInput};

use super::tiny;
use crate::data::tests::fake_trajectory;
use crate::data::{Dataset, Episode, NormStats, Split};
use crate::imagination::{
    encode_starts, fingerprint_file, load_actor_dir, load_wm_policy, parse_wm_method, run_stage,
    start_indices, FrozenWorldModel, ImaginationConfig, RunOptions, Stage, ACTOR_FILE, SIDECAR,
    TARGET_FILE, VALUE_FILE,
};
use crate::world_model::{
    apply_stats, save_world_model, DataInfo, Modality, Trained, WmConfig, WmSidecar, FORMAT,
    FORMAT_VERSION,
};

/// Two training and one validation episode of the data module's fake trajectories, with
/// bounded, varied actions.
fn dataset() -> &'static Dataset {
    static D: OnceLock<Dataset> = OnceLock::new();
    D.get_or_init(|| {
        let eps = [
            ("train_0000", "train", 0.0),
            ("train_0001", "train", 3.0),
            ("val_0000", "val", 5.0),
        ]
        .iter()
        .map(|(id, split, base)| {
            let mut t = fake_trajectory(id, split, *base);
            for (k, a) in t.actions.iter_mut().enumerate() {
                let x = k as f64 + base;
                *a = [
                    0.0,
                    0.0,
                    0.5 * (0.3 * x).sin(),
                    0.0,
                    0.0,
                    0.0,
                    0.4 * (0.2 * x).cos(),
                ];
            }
            Episode::from_trajectory(&t, id).unwrap()
        })
        .collect();
        Dataset::from_episodes(eps)
    })
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-imagination-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A freshly initialised world model with the dataset's statistics, saved like a trained one.
fn save_wm(dir: &Path, modality: Modality) {
    let ds = dataset();
    let (wm, mut ps) = crate::nets::WorldModel::new(11, modality.vision_only());
    let stats = NormStats::from_training(ds).unwrap();
    apply_stats(&wm, &mut ps, &stats).unwrap();
    let sidecar = WmSidecar {
        format: FORMAT.into(),
        version: FORMAT_VERSION,
        modality,
        seed: 11,
        config: WmConfig::smoke(),
        stats,
        data: DataInfo {
            dir: "in-memory".into(),
            hash: ds.hash_of(&[0, 1, 2]),
            train_episodes: 2,
            val_episodes: 1,
            train_windows: 0,
            val_windows: 0,
        },
        params: ps.num_params(),
        threads: 1,
        updates: 0,
        best_epoch: 0,
        best_val_selection: 0.0,
        curve: Vec::new(),
        wall_time_s: 0.0,
        mean_update_s: 0.0,
        checkpoint: crate::world_model::CHECKPOINT.into(),
    };
    save_world_model(dir, &Trained { wm, ps, sidecar }).unwrap();
}

fn cfg() -> ImaginationConfig {
    ImaginationConfig {
        log_every: 2,
        ..tiny(6, 4, 16)
    }
}

fn opts(models: &Path, stage: Stage, seed: u64) -> RunOptions {
    RunOptions {
        wm_dir: models.join("wm-vt-s0"),
        out: models.to_path_buf(),
        stage,
        seed,
        config: cfg(),
        bc_dir: None,
        threads: 1,
        profile_updates: None,
    }
}

fn quiet() -> impl FnMut(&crate::imagination::Progress) + Send {
    |_| {}
}

#[test]
fn starts_span_44_to_130_at_stride_2_with_no_bootstrap_at_the_boundary() {
    let study = ImaginationConfig::study();
    let s = start_indices(&study, 150);
    assert_eq!(s.len(), 44);
    assert_eq!((s[0], s[1], *s.last().unwrap()), (44, 46, 130));
    let ds = dataset();
    let (wm, ps) = crate::nets::WorldModel::new(0, false);
    let model = FrozenWorldModel::new(wm, ps).unwrap();
    let starts = encode_starts(&model, ds, &ds.indices(Split::Train), &study, Par::Seq).unwrap();
    assert_eq!(starts.len(), 88);
    assert_eq!(starts.latents.shape(), &[88, 128]);
    for (i, &(e, t)) in starts.refs.iter().enumerate() {
        let a = ds.episodes[e].action(t);
        assert_eq!(starts.actions.data()[2 * i..2 * i + 2], [a[2], a[6]]);
        let boot = starts.bootstrap.data()[i];
        assert_eq!(boot, if t == 130 { 0.0 } else { 1.0 }, "t = {t}");
    }
    // SimNorm latents: every group of 8 sums to one.
    for g in starts.latents.data().chunks(8) {
        assert!((g.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
    // Encoding in chunks does not change the latents.
    let c = ImaginationConfig {
        encode_chunk: 7,
        ..study
    };
    let again = encode_starts(&model, ds, &ds.indices(Split::Train), &c, Par::Seq).unwrap();
    for (a, b) in again.latents.data().iter().zip(starts.latents.data()) {
        assert!((a - b).abs() < 1e-6);
    }
}

fn run_both(models: &Path, seed: u64) {
    let ds = dataset();
    run_stage(ds, &opts(models, Stage::Bc, seed), &mut quiet()).unwrap();
    run_stage(ds, &opts(models, Stage::Rl, seed), &mut quiet()).unwrap();
}

#[test]
fn bc_then_rl_write_their_directories_deterministically() {
    let models = tmp("pipeline");
    save_wm(&models.join("wm-vt-s0"), Modality::Vt);
    run_both(&models, 0);
    let bc = load_actor_dir(&models.join("wm-bc-vt-s0")).unwrap();
    let rl = load_actor_dir(&models.join("wm-rl-vt-s0")).unwrap();
    assert_eq!((bc.sidecar.stage, rl.sidecar.stage), (Stage::Bc, Stage::Rl));
    assert_eq!(bc.sidecar.world_model.dir_name.as_deref(), Some("wm-vt-s0"));
    assert_eq!(
        bc.sidecar.world_model.fingerprint,
        fingerprint_file(&models.join("wm-vt-s0/model.safetensors")).unwrap()
    );
    // RL started from BC's exact weights.
    assert_eq!(
        rl.sidecar.init_fingerprint.as_ref(),
        Some(&bc.sidecar.actor_fingerprint)
    );
    assert_eq!(rl.sidecar.bc_fingerprint, rl.sidecar.init_fingerprint);
    assert_ne!(rl.sidecar.actor_fingerprint, bc.sidecar.actor_fingerprint);
    assert_eq!(rl.sidecar.eval_bc, bc.sidecar.eval_bc);
    assert_eq!(rl.sidecar.param_counts["actor"], 33_282);
    assert_eq!(rl.sidecar.param_counts["value"], 33_153);
    assert_eq!(rl.sidecar.param_counts["target_value"], 33_153);
    assert_eq!(rl.sidecar.data.starts, 88);
    assert_eq!(rl.sidecar.rl_curve.len(), 2);
    for f in [ACTOR_FILE, VALUE_FILE, TARGET_FILE, SIDECAR] {
        assert!(models.join("wm-rl-vt-s0").join(f).is_file(), "{f}");
    }
    // The same seed writes the same tensors; another seed does not.
    let again = tmp("pipeline-again");
    std::fs::rename(models.join("wm-vt-s0"), again.join("wm-vt-s0")).unwrap();
    run_both(&again, 0);
    for (d, f) in [
        ("wm-bc-vt-s0", ACTOR_FILE),
        ("wm-rl-vt-s0", ACTOR_FILE),
        ("wm-rl-vt-s0", VALUE_FILE),
    ] {
        let a = std::fs::read(models.join(d).join(f)).unwrap();
        let b = std::fs::read(again.join(d).join(f)).unwrap();
        assert!(a == b, "{d}/{f} differs between identical runs");
    }
    run_stage(dataset(), &opts(&again, Stage::Bc, 1), &mut quiet()).unwrap();
    let other = load_actor_dir(&again.join("wm-bc-vt-s1")).unwrap();
    assert_ne!(
        other.sidecar.actor_fingerprint,
        bc.sidecar.actor_fingerprint
    );
    // RL refuses a BC directory of another world model.
    save_wm(&again.join("wm-vt-s9"), Modality::Vt);
    let mut o = opts(&again, Stage::Rl, 0);
    o.wm_dir = again.join("wm-vt-s9");
    // Same weights and buffers, but a different sidecar seed is fine; change the weights.
    let (wm, mut ps) = crate::nets::WorldModel::new(12, false);
    apply_stats(&wm, &mut ps, &NormStats::from_training(dataset()).unwrap()).unwrap();
    ps.save(
        again.join("wm-vt-s9/model.safetensors"),
        &Default::default(),
    )
    .unwrap();
    let err = run_stage(dataset(), &o, &mut quiet()).unwrap_err();
    assert!(err.to_string().contains("world model"), "{err}");
    let _ = std::fs::remove_dir_all(&models);
    let _ = std::fs::remove_dir_all(&again);
}

/// The history a policy holds at t (frames from t = 42 on), from an episode's arrays.
fn history(e: &Episode, t: usize) -> History {
    let mut h = History::new();
    for i in 42..=t {
        let chw = e.frame(i);
        let mut hwc = vec![0u8; IMAGE_BYTES];
        for p in 0..64 * 64 {
            for c in 0..3 {
                hwc[3 * p + c] = chw[c * 64 * 64 + p];
            }
        }
        h.push(Frame {
            rgb: Some(hwc),
            tactile: std::array::from_fn(|d| e.tactile_at(i)[d] as f64),
            proprio: std::array::from_fn(|d| e.proprio_at(i)[d] as f64),
        });
    }
    h
}

#[test]
fn policy_adapter_replays_the_training_encoding() {
    assert_eq!(
        parse_wm_method("wm-rl-vt"),
        Some((Stage::Rl, Modality::Vt, 0))
    );
    assert_eq!(
        parse_wm_method("wm-bc-v-s2"),
        Some((Stage::Bc, Modality::V, 2))
    );
    for bad in [
        "wm-rl",
        "wm-xx-vt",
        "wm-rl-vt-2",
        "wm-rl-vt-s",
        "wm-rl-vt-s1-x",
        "bc-vt",
        "rl-vt",
    ] {
        assert_eq!(parse_wm_method(bad), None, "{bad}");
    }
    let models = tmp("adapter");
    save_wm(&models.join("wm-vt-s0"), Modality::Vt);
    run_both(&models, 0);
    assert!(load_wm_policy("ffb", &models).unwrap().is_none());
    assert!(load_wm_policy("wm-rl-vt-s4", &models).is_err());
    assert!(load_wm_policy("wm-rl-v", &models).is_err());
    // Moving the whole models directory keeps the world model found (by its sibling name).
    let moved = models.with_extension("moved");
    let _ = std::fs::remove_dir_all(&moved);
    std::fs::rename(&models, &moved).unwrap();
    let ds = dataset();
    let e = &ds.episodes[0];
    for method in ["wm-bc-vt", "wm-rl-vt-s0"] {
        let mut p = load_wm_policy(method, &moved).unwrap().unwrap();
        assert_eq!(p.name(), method);
        assert!(p.needs_rgb());
        let script = [0.0; 7];
        let h = history(e, 43);
        let warm = p
            .act(&PolicyInput {
                t: 43,
                control_active: false,
                history: &h,
                script_action: &script,
            })
            .unwrap();
        assert_eq!(warm.action, [0.0, 0.0]);
        // At t = 44 the history is frames 42, 43, 44: the training start (episode 0, t = 44).
        let h = history(e, 44);
        let reply = p
            .act(&PolicyInput {
                t: 44,
                control_active: true,
                history: &h,
                script_action: &script,
            })
            .unwrap();
        let a = load_actor_dir(&moved.join(format!("wm-{}-vt-s0", &method[3..5]))).unwrap();
        let (wm, wps) = {
            let l = crate::world_model::load_world_model(&moved.join("wm-vt-s0")).unwrap();
            (l.wm, l.ps)
        };
        let model = FrozenWorldModel::new(wm, wps).unwrap();
        let starts =
            encode_starts(&model, ds, &[0], &ImaginationConfig::study(), Par::Seq).unwrap();
        assert_eq!(starts.refs[0], (0, 44));
        let g = Graph::no_grad(Par::Seq);
        let expect = a
            .actor
            .forward(&a.ps, g.constant(starts.latents_of(&[0])))
            .unwrap()
            .to_vec();
        for j in 0..2 {
            assert!(
                (reply.action[j] - expect[j] as f64).abs() < 1e-5,
                "{reply:?} vs {expect:?}"
            );
            assert!(reply.action[j] >= a.sidecar.action_low[j] as f64 - 1e-6);
            assert!(reply.action[j] <= a.sidecar.action_high[j] as f64 + 1e-6);
        }
    }
    let _ = std::fs::remove_dir_all(&moved);
}
