//! World-model loss, training determinism and checkpoint tests.

use vtlift_learning::{Graph, Par, ParamStore, Tensor};

use super::loss::loss_vars;
use super::*;
use crate::data::tests::fake_dataset;
use crate::data::{Window, WindowBatch};
use crate::nets::{Decoded, WmActor};

fn tiny_targets(rgb16: f32) -> NormTargets {
    let t = |shape: &[usize], v: &[f32]| {
        Tensor::from_fn(shape, |i| v[i * v.len() / shape.iter().product::<usize>()])
    };
    NormTargets {
        force: Tensor::full(&[2, 1, 6], 0.5),
        peak: Tensor::full(&[2, 1, 2], 3.0),
        height: Tensor::zeros(&[2, 1, 1]),
        support: Tensor::ones(&[2, 1, 1]),
        contact: Tensor::zeros(&[2, 1, 2]),
        // State 0 has no reward: its (absurd) target must not count.
        reward: t(&[2, 1, 1], &[100.0, 2.0]),
        reward_mask: t(&[2, 1, 1], &[0.0, 1.0]),
        rgb16: Tensor::full(&[2, 1, 3, 16, 16], rgb16),
    }
}

#[test]
fn loss_has_the_weights_of_eq4() {
    let g = Graph::new(Par::Seq);
    let c = |shape: &[usize], v: f32| g.variable(Tensor::full(shape, v));
    let pred = Decoded {
        force: c(&[2, 1, 6], 0.0),
        height: c(&[2, 1, 1], 0.0),
        support: c(&[2, 1, 1], 0.0),
        contact: c(&[2, 1, 2], 0.0),
        reward: c(&[2, 1, 1], 0.0),
        peak: c(&[2, 1, 2], 0.0),
        rgb16: c(&[2, 1, 3, 16, 16], 0.5),
    };
    let z = c(&[1, 1, 128], 0.0);
    let w = LossWeights::default();
    let l = loss_vars(
        &g,
        &pred,
        &tiny_targets(0.25),
        Some((z, Tensor::full(&[1, 1, 128], 0.1))),
        &w,
    );
    let v = l.values();
    let ln2 = std::f64::consts::LN_2;
    let expect = LossTerms {
        force: 0.125, // Huber ½·0.5² below β = 1
        peak: 2.5,    // |3| − ½ above β
        height: 0.0,
        support: ln2, // BCE of logit 0
        contact: ln2,
        reward: 1.5,   // only the masked-in state: |2| − ½
        image: 0.0625, // (0.5 − 0.25)²
        latent: 0.01,  // 0.1²
    };
    for (got, want) in [
        (v.force, expect.force),
        (v.peak, expect.peak),
        (v.height, expect.height),
        (v.support, expect.support),
        (v.contact, expect.contact),
        (v.reward, expect.reward),
        (v.image, expect.image),
        (v.latent, expect.latent),
    ] {
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
    }
    let total = 0.125 + 2.5 + 0.25 * (2.0 * ln2) + 0.5 * 1.5 + 0.5 * 0.0625 + 20.0 * 0.01;
    assert!((l.total.item() as f64 - total).abs() < 1e-5);
    assert!((v.total(&w) - total).abs() < 1e-6);
    assert!(
        (v.selection(&w) - (total - 0.2)).abs() < 1e-6,
        "selection drops 20·L_z"
    );
    // The weights are the study's, and each one scales only its term.
    assert_eq!(
        (w.force, w.peak, w.height, w.support, w.contact, w.reward, w.image, w.latent),
        (1.0, 1.0, 1.0, 0.25, 0.25, 0.5, 0.5, 20.0)
    );
    // Gradient of the total w.r.t. the predicted latent: 20 · 2(z − t)/n.
    let grads = g.backward(l.total);
    let gz = grads.of(z).unwrap();
    assert!((gz.data()[0] - 20.0 * 2.0 * (-0.1) / 128.0).abs() < 1e-6);
    // Without a latent target the term is zero.
    let g2 = Graph::no_grad(Par::Seq);
    let c2 = |shape: &[usize], v: f32| g2.constant(Tensor::full(shape, v));
    let pred2 = Decoded {
        force: c2(&[2, 1, 6], 0.0),
        height: c2(&[2, 1, 1], 0.0),
        support: c2(&[2, 1, 1], 0.0),
        contact: c2(&[2, 1, 2], 0.0),
        reward: c2(&[2, 1, 1], 0.0),
        peak: c2(&[2, 1, 2], 0.0),
        rgb16: c2(&[2, 1, 3, 16, 16], 0.5),
    };
    let l2 = loss_vars(&g2, &pred2, &tiny_targets(0.25), None, &w);
    assert_eq!(l2.values().latent, 0.0);
}

fn smoke_opts(modality: Modality) -> TrainOptions {
    TrainOptions {
        modality,
        seed: 5,
        config: WmConfig::smoke(),
        threads: 1,
        profile_updates: None,
    }
}

fn smoke_data() -> crate::data::Dataset {
    fake_dataset(&[
        ("train_0000", "train", 0.0),
        ("train_0001", "train", 3.0),
        ("val_0000", "val", 1.0),
    ])
}

fn same_tensors(a: &ParamStore, b: &ParamStore) -> bool {
    a.named_tensors()
        .zip(b.named_tensors())
        .all(|((na, ta), (nb, tb))| {
            na == nb
                && ta
                    .data()
                    .iter()
                    .zip(tb.data())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
        })
}

#[test]
fn smoke_training_is_deterministic_and_round_trips() {
    let ds = smoke_data();
    let mut events = (0, 0, 0);
    let a = train_world_model(&ds, &smoke_opts(Modality::Vt), &mut |p| match p {
        Progress::Start { .. } => events.0 += 1,
        Progress::Update { .. } => events.1 += 1,
        Progress::Epoch(_) => events.2 += 1,
    })
    .unwrap();
    assert_eq!(events, (1, 6, 2), "start, 2 × 3 updates, 2 validations");
    let b = train_world_model(&ds, &smoke_opts(Modality::Vt), &mut |_| {}).unwrap();
    assert!(
        same_tensors(&a.ps, &b.ps),
        "two runs give bit-identical parameters"
    );
    assert_eq!(a.sidecar.curve.len(), 2);
    for (x, y) in a.sidecar.curve.iter().zip(&b.sidecar.curve) {
        assert_eq!((x.val, x.train), (y.val, y.train));
    }
    let (_, init) = crate::nets::WorldModel::new(5, false);
    assert!(
        !same_tensors(&a.ps, &init),
        "training changed the parameters"
    );
    let s = &a.sidecar;
    assert_eq!(
        (
            s.params,
            s.updates,
            s.data.train_episodes,
            s.data.val_episodes
        ),
        (652_157, 6, 2, 1)
    );
    assert!((1..=2).contains(&s.best_epoch));
    let best = &s.curve[s.best_epoch - 1];
    assert_eq!(s.best_val_selection, best.val_selection);
    assert!(s
        .curve
        .iter()
        .all(|r| r.val_selection >= best.val_selection));
    assert!(s
        .curve
        .iter()
        .all(|r| (r.val_total - r.val_selection - 20.0 * r.val.latent).abs() < 1e-9));
    // The statistics are the training episodes' and sit in the buffers.
    let stats = crate::data::NormStats::from_episodes(&ds, &[0, 1]);
    assert_eq!(s.stats, stats);
    // Save → load → forward gives identical outputs.
    let dir = std::env::temp_dir().join(format!("vtlift-wm-test-{}", std::process::id()));
    save_world_model(&dir, &a).unwrap();
    let loaded = load_world_model(&dir).unwrap();
    assert_eq!(loaded.sidecar, a.sidecar);
    assert!(same_tensors(&loaded.ps, &a.ps));
    let batch = WindowBatch::build(
        &ds,
        &[Window { episode: 2, t: 40 }, Window { episode: 0, t: 0 }],
        5,
        false,
    )
    .unwrap();
    let obs = |b: &WindowBatch| {
        (
            b.rgb0.clone(),
            b.tactile_at(0).unwrap(),
            b.proprio_at(0).unwrap(),
        )
    };
    let (rgb, tac, prop) = obs(&batch);
    let f1 = forecast(&a.wm, &a.ps, (&rgb, &tac, &prop), &batch.action, Par::Seq).unwrap();
    let f2 = forecast(
        &loaded.wm,
        &loaded.ps,
        (&rgb, &tac, &prop),
        &batch.action,
        Par::Seq,
    )
    .unwrap();
    assert_eq!(f1, f2);
    assert_eq!(
        (f1.steps, f1.batch, f1.force.len(), f1.height.len()),
        (6, 2, 72, 12)
    );
    // Issue 15, defect 4: two identical trainings write identical files (timings apart).
    let dir_b = dir.with_extension("b");
    save_world_model(&dir_b, &b).unwrap();
    for f in [CHECKPOINT, SIDECAR] {
        let (x, y) = (
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(dir_b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between identical trainings");
    }
    assert!(crate::sidecar::timing_path(&dir.join(SIDECAR)).is_file());
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&dir_b).unwrap();
}

#[test]
fn vision_variant_trains_with_the_same_layout() {
    let ds = smoke_data();
    let mut o = smoke_opts(Modality::V);
    o.config.epochs = 1;
    o.config.max_updates_per_epoch = Some(1);
    let v = train_world_model(&ds, &o, &mut |_| {}).unwrap();
    assert!(v.wm.vision_only);
    assert_eq!(v.ps.num_params(), 652_157);
    assert_eq!(v.sidecar.modality, Modality::V);
}

#[test]
fn bad_checkpoints_are_clear_errors() {
    let ds = smoke_data();
    let mut o = smoke_opts(Modality::Vt);
    o.config.epochs = 1;
    o.config.max_updates_per_epoch = Some(1);
    let t = train_world_model(&ds, &o, &mut |_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("vtlift-wm-bad-{}", std::process::id()));
    save_world_model(&dir, &t).unwrap();
    let ckpt = dir.join(CHECKPOINT);
    // A foreign network's checkpoint.
    let (_, actor) = WmActor::new(0);
    actor.save(&ckpt, &Default::default()).unwrap();
    let e = load_world_model(&dir).unwrap_err();
    assert!(
        matches!(
            e,
            WmError::Learning(vtlift_learning::Error::MissingTensor { .. })
        ),
        "{e}"
    );
    // The right names with one wrong shape.
    let mut wrong = ParamStore::new();
    for id in t.ps.ids() {
        let v = t.ps.value(id);
        let v = if t.ps.name(id) == "dynamics.0.weight" {
            Tensor::zeros(&[384, 130]) // a 2-dim action: the layout architectures.md rules out
        } else {
            v.clone()
        };
        wrong.add(t.ps.name(id), v);
    }
    for id in t.ps.buffer_ids() {
        wrong.add_buffer(t.ps.buffer_name(id), t.ps.buffer(id).clone());
    }
    wrong.save(&ckpt, &Default::default()).unwrap();
    let e = load_world_model(&dir).unwrap_err();
    assert!(
        matches!(
            e,
            WmError::Learning(vtlift_learning::Error::TensorShape { .. })
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("dynamics.0.weight") && e.to_string().contains("model.safetensors"),
        "{e}"
    );
    // Issue 15, defect 3: one NaN in `dynamics.0.weight` is refused, naming it.
    let mut nan = t.ps.clone();
    let id = nan.id("dynamics.0.weight").unwrap();
    let mut v = nan.value(id).clone();
    v.data_mut()[17] = f32::NAN;
    nan.set_value(id, v).unwrap();
    nan.save(&ckpt, &Default::default()).unwrap();
    let e = load_world_model(&dir).unwrap_err().to_string();
    assert!(
        e.contains("dynamics.0.weight") && e.contains("non-finite") && e.contains("element 17"),
        "{e}"
    );
    // Issue 15, defect 7: checkpoint metadata of another modality than the sidecar's.
    let meta = std::collections::BTreeMap::from([("modality".to_string(), "v".to_string())]);
    t.ps.save(&ckpt, &meta).unwrap();
    let e = load_world_model(&dir).unwrap_err().to_string();
    assert!(e.contains("modality `vt`") && e.contains("says `v`"), "{e}");
    // ... and a sidecar whose `checkpoint` points outside the model folder.
    t.ps.save(&ckpt, &Default::default()).unwrap();
    let side = std::fs::read_to_string(dir.join(SIDECAR)).unwrap();
    for escape in ["../../../etc/passwd", "/etc/passwd"] {
        let edited = side.replace(
            "\"checkpoint\": \"model.safetensors\"",
            &format!("\"checkpoint\": \"{escape}\""),
        );
        assert_ne!(edited, side);
        std::fs::write(dir.join(SIDECAR), edited).unwrap();
        let e = load_world_model(&dir).unwrap_err().to_string();
        assert!(e.contains("`checkpoint`") && e.contains(escape), "{e}");
    }
    std::fs::write(dir.join(SIDECAR), side).unwrap();
    load_world_model(&dir).unwrap();
    // Not a safetensors file at all.
    std::fs::write(&ckpt, b"\x05\x00\x00\x00\x00\x00\x00\x00junk").unwrap();
    let e = load_world_model(&dir).unwrap_err();
    assert!(
        matches!(e, WmError::Learning(vtlift_learning::Error::Format { .. })),
        "{e}"
    );
    // A sidecar of something else.
    std::fs::write(dir.join(SIDECAR), br#"{"format": "vtlift-reactive"}"#).unwrap();
    let e = load_world_model(&dir).unwrap_err();
    assert!(
        matches!(e, WmError::Sidecar { .. }) && e.to_string().contains("model.json"),
        "{e}"
    );
    std::fs::write(dir.join(SIDECAR), b"{ not json").unwrap();
    let e = load_world_model(&dir).unwrap_err();
    assert!(
        matches!(
            e,
            WmError::SidecarFile(crate::sidecar::SidecarError::Json { .. })
        ) && e.to_string().contains("model.json: not JSON"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(matches!(load_world_model(&dir), Err(WmError::Io { .. })));
}
