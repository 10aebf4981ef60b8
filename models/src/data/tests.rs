//! Dataset tests on hand-made trajectories with known values.

use vtlift_sim::env::{Observation, IMAGE_BYTES};
use vtlift_sim::episode::{SubstepForces, Trajectory};

use super::*;

/// A protocol-shaped trajectory whose values encode their indices: tactile[i][d] =
/// base + i + d/10, proprio[i][d] = −base − i − d/10, height i/1000, peak (i, 2i)/10,
/// reward i/100, contact (i odd, i even), support i < 50, every pixel of image i = i
/// (mod 256) + base, action[t][d] = t + d/10.
pub(crate) fn fake_trajectory(id: &str, split: &str, base: f64) -> Trajectory {
    let mut condition = vtlift_sim::condition::study_collection_conditions()[0].clone();
    condition.episode_id = id.to_string();
    condition.split = split.to_string();
    let observations = (0..151)
        .map(|i| {
            let f = i as f64;
            Observation {
                i,
                rgb: Some(vec![((i + base as usize) % 256) as u8; IMAGE_BYTES]),
                tactile: std::array::from_fn(|d| base + f + d as f64 / 10.0),
                proprio: std::array::from_fn(|d| -base - f - d as f64 / 10.0),
                height: f / 1000.0,
                support: i < 50,
                support_force: 0.0,
                contact: [i % 2 == 1, i % 2 == 0],
                vertical_contact_force: [0.0; 2],
                cube_pose: [0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 1.0],
                cube_velocity: [0.0; 6],
                slip: false,
                success: false,
                grasp: false,
                phase: vtlift_sim::protocol::phase(i.min(149)),
                substep_normal_peak: if i == 0 {
                    [0.0; 2]
                } else {
                    [f / 10.0, 2.0 * f / 10.0]
                },
                time: f * 0.05,
                reward: if i == 0 { 0.0 } else { f / 100.0 },
            }
        })
        .collect();
    let actions = (0..150)
        .map(|t| std::array::from_fn(|d| t as f64 + d as f64 / 10.0))
        .collect();
    let substeps = (0..150)
        .map(|_| {
            vec![
                SubstepForces {
                    tactile: [0.0; 6],
                    support_n: 0.0,
                    actuator_n: [0.0; 2],
                };
                25
            ]
        })
        .collect();
    Trajectory {
        condition,
        method: "script".into(),
        backend: "fake".into(),
        observations,
        actions,
        substeps,
        provenance: None,
        decisions: Vec::new(),
        teaching_frames: Vec::new(),
        shadow_actions: Vec::new(),
    }
}

pub(crate) fn fake_dataset(splits: &[(&str, &str, f64)]) -> Dataset {
    Dataset::from_episodes(
        splits
            .iter()
            .map(|(id, s, b)| Episode::from_trajectory(&fake_trajectory(id, s, *b), id).unwrap())
            .collect(),
    )
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * (1.0 + b.abs())
}

#[test]
fn history_is_front_padded_with_the_first_frame() {
    assert_eq!(history_indices(0, 0), [0, 0, 0]);
    assert_eq!(history_indices(1, 0), [0, 0, 1]);
    assert_eq!(history_indices(2, 0), [0, 1, 2]);
    assert_eq!(history_indices(57, 0), [55, 56, 57]);
    // A policy's history starts at its first query, t = 42.
    assert_eq!(history_indices(42, 42), [42, 42, 42]);
    assert_eq!(history_indices(43, 42), [42, 42, 43]);
    assert_eq!(history_indices(44, 42), [42, 43, 44]);
}

#[test]
fn window_strides_and_bounds() {
    let ds = fake_dataset(&[("train_0000", "train", 0.0), ("val_0000", "val", 0.0)]);
    let train = windows(&ds, &ds.indices(Split::Train), &WindowSpec::train());
    let starts: Vec<usize> = train.iter().map(|w| w.t).collect();
    assert_eq!(starts.len(), 49, "0, 3, …, 144 with t + 5 ≤ 150");
    assert_eq!((starts[0], starts[1], *starts.last().unwrap()), (0, 3, 144));
    assert!(train.iter().all(|w| w.episode == 0));
    let val = windows(&ds, &ds.indices(Split::Val), &WindowSpec::val());
    assert_eq!(val.len(), 30);
    assert_eq!(
        val.last().unwrap().t,
        145,
        "the last window ends at action 149"
    );
    assert!(val.iter().all(|w| w.episode == 1));
    let spec = WindowSpec {
        first: 44,
        last: Some(130),
        stride: 2,
        horizon: 5,
    };
    assert_eq!(spec.starts(150).len(), 44, "44, 46, …, 130");
}

#[test]
fn statistics_come_from_training_episodes_only() {
    let ds = fake_dataset(&[
        ("train_0000", "train", 0.0),
        ("val_0000", "val", 1000.0),
        ("calibration_0000", "calibration", -500.0),
        ("train_0001", "train", 10.0),
    ]);
    let s = NormStats::from_training(&ds).unwrap();
    assert_eq!(s.episodes, 2);
    // Tactile dim 0 over the two training episodes: i and 10 + i, i = 0..=150.
    let vals: Vec<f64> = (0..151).flat_map(|i| [i as f64, 10.0 + i as f64]).collect();
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    let std = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64).sqrt();
    assert!(
        close(s.tactile_mean[0], mean as f32),
        "{} vs {mean}",
        s.tactile_mean[0]
    );
    assert!(close(s.tactile_std[0], std as f32), "population std");
    assert!(close(s.tactile_mean[3], mean as f32 + 0.3));
    assert!(close(s.proprio_mean[0], -mean as f32));
    // Reward over observations 1..=150 only: mean of i/100.
    assert!(close(s.reward_mean, 0.755));
    assert!(close(s.height_mean, 0.075));
    assert!(close(s.peak_mean[1], 15.0));
    // A constant quantity has its std clamped.
    let flat = Dataset::from_episodes(
        ds.episodes[..1]
            .iter()
            .cloned()
            .map(|mut e| {
                e.height.iter_mut().for_each(|h| *h = 0.25);
                e
            })
            .collect(),
    );
    let f = NormStats::from_training(&flat).unwrap();
    assert_eq!((f.height_mean, f.height_std), (0.25, MIN_STD));
    f.check().unwrap();
    // JSON round trip.
    let back: NormStats = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
    // No training episode: an error, not NaN statistics.
    let none = fake_dataset(&[("val_0000", "val", 0.0)]);
    assert!(matches!(
        NormStats::from_training(&none),
        Err(DataError::Empty(_))
    ));
}

#[test]
fn window_batch_targets_are_aligned() {
    let ds = fake_dataset(&[("train_0000", "train", 0.0), ("train_0001", "train", 7.0)]);
    let ws = [Window { episode: 1, t: 10 }, Window { episode: 0, t: 0 }];
    let b = WindowBatch::build(&ds, &ws, 5, true).unwrap();
    assert_eq!(b.size(), 2);
    assert_eq!(b.rgb0.shape(), [2, 9, 64, 64]);
    assert_eq!(b.rgb_future.as_ref().unwrap().shape(), [10, 9, 64, 64]);
    assert_eq!(b.tactile.shape(), &[6, 2, 3, 6]);
    assert_eq!(b.action.shape(), &[5, 2, 7]);
    assert_eq!(b.rgb16.shape(), &[6, 2, 3, 16, 16]);
    for k in 0..=5 {
        // Window 0: episode 1 (base 7), t = 10: state k is observation 10 + k.
        let i = (10 + k) as f32;
        assert!(close(b.force.at(&[k, 0, 0]), 7.0 + i));
        assert!(close(b.force.at(&[k, 0, 5]), 7.0 + i + 0.5));
        assert!(close(b.peak.at(&[k, 0, 1]), 2.0 * i / 10.0));
        assert!(close(b.height.at(&[k, 0, 0]), i / 1000.0));
        assert!(close(b.reward.at(&[k, 0, 0]), i / 100.0));
        assert_eq!(b.contact.at(&[k, 0, 0]), ((10 + k) % 2 == 1) as u8 as f32);
        assert_eq!(b.support.at(&[k, 0, 0]), 1.0);
        assert_eq!(b.reward_mask.at(&[k, 0, 0]), 1.0);
        // History of state k: frames 8 + k, 9 + k, 10 + k (oldest first).
        for (slot, f) in [8 + k, 9 + k, 10 + k].into_iter().enumerate() {
            assert!(close(b.tactile.at(&[k, 0, slot, 0]), 7.0 + f as f32));
            assert!(close(b.proprio.at(&[k, 0, slot, 2]), -7.0 - f as f32 - 0.2));
        }
        // 16×16 target: every pixel of image i is i + 7, pooled / 255.
        assert!(close(
            b.rgb16.at(&[k, 0, 2, 15, 15]),
            (17 + k) as f32 / 255.0
        ));
        // Window 1: episode 0 at t = 0: no reward at observation 0, zero peak.
        assert_eq!(b.reward_mask.at(&[k, 1, 0]), (k >= 1) as u8 as f32);
        assert!(close(b.force.at(&[k, 1, 0]), k as f32));
    }
    assert_eq!(b.peak.at(&[0, 1, 0]), 0.0);
    for k in 0..5 {
        // Action from state k to k + 1 is actions[t + k].
        assert!(close(b.action.at(&[k, 0, 0]), (10 + k) as f32));
        assert!(close(b.action.at(&[k, 0, 6]), (10 + k) as f32 + 0.6));
        assert!(close(b.action.at(&[k, 1, 2]), k as f32 + 0.2));
    }
    // Images: the current history of window 0 holds frames 8, 9, 10 (+ base 7), channel
    // 3·slot + colour; window 1 at t = 0 repeats frame 0.
    let per = 64 * 64;
    let img = b.rgb0.data();
    for (slot, f) in [15u8, 16, 17].into_iter().enumerate() {
        assert_eq!(img[(3 * slot + 2) * per], f);
    }
    assert!(
        img[9 * per..18 * per].iter().all(|&v| v == 0),
        "t = 0: frame 0 three times"
    );
    // Future history row k·B + b for k = 1..=5 (rows start at state 1).
    let fut = b.rgb_future.as_ref().unwrap().data();
    let row = 9 * per;
    assert_eq!(
        fut[(2 * 2) * row + 8 * per],
        7 + 13,
        "state 3 of window 0: newest frame 13"
    );
    // Slicing helpers.
    assert_eq!(b.tactile_at(2).unwrap().shape(), &[2, 3, 6]);
    assert!(close(b.action_at(4).unwrap().at(&[0, 0]), 14.0));
    assert!(WindowBatch::steps(&b.tactile, 5, 2).is_err());
    // Out-of-range windows are errors.
    assert!(WindowBatch::build(&ds, &[Window { episode: 0, t: 146 }], 5, false).is_err());
    assert!(WindowBatch::build(&ds, &[Window { episode: 5, t: 0 }], 5, false).is_err());
    assert!(WindowBatch::build(&ds, &[], 5, false).is_err());
}

#[test]
fn transitions_cover_the_intervention_window() {
    let ds = fake_dataset(&[("train_0000", "train", 0.0), ("val_0000", "val", 3.0)]);
    let spec = TransitionSpec::default();
    let refs = transitions(&ds, &[0, 1], &spec);
    assert_eq!(refs.len(), 2 * 91, "t = 44..=134");
    assert_eq!((refs[0].t, refs[90].t), (44, 134));
    let pick = [refs[0], refs[90], refs[91 + 10]];
    let b = TransitionBatch::build(&ds, &pick, &spec).unwrap();
    assert_eq!(b.action.shape(), &[3, 2]);
    assert!(close(b.action.at(&[0, 0]), 44.2) && close(b.action.at(&[0, 1]), 44.6));
    assert!(close(b.action7.at(&[1, 6]), 134.6));
    assert!(close(b.next_height.at(&[0]), 0.045));
    assert!(close(b.next_peak.at(&[1, 1]), 27.0), "obs 135: 2·135/10");
    assert_eq!(b.last.data(), &[0.0, 1.0, 0.0]);
    assert!(close(b.tactile.at(&[2, 2, 0]), 3.0 + 54.0));
    assert!(close(b.next_tactile.at(&[2, 2, 0]), 3.0 + 55.0));
    assert!(close(b.next_tactile.at(&[2, 0, 0]), 3.0 + 53.0));
    // Policy-style padding from the first query.
    let pol = TransitionSpec {
        history_first: 42,
        start: 42,
        ..spec
    };
    let b = TransitionBatch::build(&ds, &[TransitionRef { episode: 0, t: 42 }], &pol).unwrap();
    assert!(close(b.tactile.at(&[0, 0, 0]), 42.0) && close(b.tactile.at(&[0, 1, 0]), 42.0));
    assert!(
        close(b.next_tactile.at(&[0, 1, 0]), 42.0) && close(b.next_tactile.at(&[0, 2, 0]), 43.0)
    );
}

#[test]
fn shuffles_are_deterministic_permutations() {
    let items: Vec<usize> = (0..100).collect();
    let a = shuffled(&items, 3, 0);
    assert_eq!(a, shuffled(&items, 3, 0));
    assert_ne!(a, shuffled(&items, 3, 1));
    assert_ne!(a, shuffled(&items, 4, 0));
    let mut sorted = a.clone();
    sorted.sort();
    assert_eq!(sorted, items);
}

#[test]
fn loading_round_trips_and_names_bad_files() {
    let dir = std::env::temp_dir().join(format!("vtlift-data-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (id, split) in [
        ("train_0000", "train"),
        ("val_0000", "val"),
        ("calibration_0000", "calibration"),
    ] {
        vtlift_sim::record::write_mcap(
            &fake_trajectory(id, split, 1.0),
            &dir.join(format!("{id}.mcap")),
        )
        .unwrap();
    }
    let ds = Dataset::load_dir(&dir, &LoadOptions::default()).unwrap();
    assert_eq!(
        ds.ids(&[0, 1, 2]),
        ["calibration_0000", "train_0000", "val_0000"]
    );
    let direct =
        Episode::from_trajectory(&fake_trajectory("train_0000", "train", 1.0), "x").unwrap();
    assert_eq!(ds.episodes[1], direct, "the recording round trip is exact");
    assert_eq!(ds.episodes[1].split, Split::Train);
    let cal = Dataset::load_dir(
        &dir,
        &LoadOptions {
            name_prefixes: vec!["calibration_".into()],
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(cal.len(), 1);
    let only_val = Dataset::load_dir(
        &dir,
        &LoadOptions {
            splits: vec![Split::Val],
            threads: 1,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(only_val.ids(&[0]), ["val_0000"]);
    assert_ne!(ds.hash_of(&[0, 1]), ds.hash_of(&[1, 0]));
    // A foreign file is an error naming it.
    std::fs::write(dir.join("train_0001.mcap"), b"not an mcap file").unwrap();
    let err = Dataset::load_dir(&dir, &LoadOptions::default()).unwrap_err();
    assert!(matches!(err, DataError::Read { .. }), "{err}");
    assert!(err.to_string().contains("train_0001.mcap"), "{err}");
    // An unrendered trajectory cannot be used.
    let mut t = fake_trajectory("train_0002", "train", 0.0);
    t.observations[3].rgb = None;
    let err = Episode::from_trajectory(&t, "somewhere.mcap").unwrap_err();
    assert!(
        err.to_string().contains("somewhere.mcap") && err.to_string().contains("observation 3")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
