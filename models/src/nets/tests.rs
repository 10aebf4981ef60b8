//! Parameter counts (asserted exactly, as in architectures.md), names, shapes and behaviour.

use vtlift_learning::{Graph, ImageBatch, Par, ParamStore, Tensor};
use vtlift_rng::Rng;

use super::*;

fn obs(n: usize, seed: u64) -> (ImageBatch, Tensor, Tensor) {
    let mut r = Rng::for_purpose(seed, "nets-test/obs");
    let rgb = ImageBatch::new(
        [n, IMG_C, IMG_HW, IMG_HW],
        (0..n * IMG_C * IMG_HW * IMG_HW)
            .map(|_| r.below(256) as u8)
            .collect(),
    )
    .unwrap();
    let t = Tensor::from_fn(&[n, HISTORY, TACT], |_| r.normal(0.0, 1.0) as f32);
    let p = Tensor::from_fn(&[n, HISTORY, PROP], |_| r.normal(0.0, 1.0) as f32);
    (rgb, t, p)
}

fn shape_of(ps: &ParamStore, name: &str) -> Vec<usize> {
    ps.value(ps.id(name).unwrap_or_else(|| panic!("no parameter {name}")))
        .shape()
        .to_vec()
}

#[test]
fn world_model_counts_names_and_buffers() {
    let (_, ps) = WorldModel::new(0, false);
    assert_eq!(ps.num_params(), 652_157);
    assert_eq!(WorldModel::encoder_params(&ps), 151_664);
    for (prefix, count) in [
        ("encoder.visual.", 18_128),
        ("encoder.touch.", 5_504),
        ("encoder.proprio.", 4_000),
        ("encoder.fusion.", 124_032),
        ("dynamics.", 251_136),
        ("physical_head.", 18_445),
        ("image_head.", 230_912),
    ] {
        assert_eq!(ps.num_params_under(prefix), count, "{prefix}");
    }
    assert_eq!(shape_of(&ps, "encoder.visual.conv0.weight"), [16, 9, 7, 7]);
    assert_eq!(shape_of(&ps, "encoder.fusion.0.weight"), [256, 352]);
    assert_eq!(shape_of(&ps, "encoder.fusion.1.ln.weight"), [128]);
    assert_eq!(shape_of(&ps, "dynamics.0.weight"), [384, 135]);
    assert_eq!(shape_of(&ps, "image_head.1.weight"), [768, 256]);
    assert_eq!(shape_of(&ps, "physical_head.1.bias"), [13]);
    let buffer_floats: usize = ps.buffer_ids().map(|b| ps.buffer(b).numel()).sum();
    assert_eq!(buffer_floats, 38);
    let (_, vision) = WorldModel::new(0, true);
    assert_eq!(vision.num_params(), 652_157);
}

#[test]
fn policy_and_critic_counts() {
    assert_eq!(WmActor::new(0).1.num_params(), 33_282);
    assert_eq!(WmValue::new(0).1.num_params(), 33_153);
    assert_eq!(ReactiveEncoder::new(0, false).1.num_params(), 151_408);
    let (_, actor) = ReactiveActor::new(0, false);
    let (_, q) = TwinQ::new(0, false);
    let (_, v) = ValueNet::new(0, false);
    assert_eq!(actor.num_params(), 184_692);
    assert_eq!(q.num_params(), 350_578);
    assert_eq!(v.num_params(), 250_481);
    assert_eq!(
        actor.num_params() + q.num_params() + v.num_params(),
        785_751
    );
    let mut target = q.clone();
    target.set_all_frozen(true);
    assert_eq!(target.num_params(), 350_578);
    assert_eq!(target.num_trainable(), 0);
    assert_eq!(actor.num_params_under("head."), 33_282);
    assert_eq!(shape_of(&actor, "log_std"), [2]);
    assert_eq!(shape_of(&q, "q2.0.weight"), [256, 130]);
    assert_eq!(shape_of(&q, "encoder.fusion.4.weight"), [128]);
    assert_eq!(shape_of(&v, "head.4.weight"), [1, 256]);
    assert_eq!(shape_of(&actor, "encoder.touch.2.weight"), [64, 64]);
}

#[test]
fn world_model_forward_shapes_simnorm_and_variants() {
    let (wm, ps) = WorldModel::new(1, false);
    let (rgb, t, p) = obs(3, 2);
    let g = Graph::no_grad(Par::Seq);
    let z = wm.encode(&g, &ps, &rgb, &t, &p, None).unwrap();
    assert_eq!(z.shape(), [3, 128]);
    for group in z.to_vec().chunks(8) {
        assert!(
            (group.iter().sum::<f32>() - 1.0).abs() < 1e-5,
            "SimNorm groups sum to 1"
        );
    }
    let a = g.constant(Tensor::from_fn(&[3, 7], |i| (i as f32 * 0.1).sin()));
    let z1 = wm.next(&ps, z, a).unwrap();
    assert_eq!(z1.shape(), [3, 128]);
    let both = g.stack(&[z, z1], 0);
    let d = wm.decode(&ps, both).unwrap();
    assert_eq!(d.force.shape(), [2, 3, 6]);
    assert_eq!(d.contact.shape(), [2, 3, 2]);
    assert_eq!(d.peak.shape(), [2, 3, 2]);
    assert_eq!(d.rgb16.shape(), [2, 3, 3, 16, 16]);
    assert!(d.rgb16.to_vec().iter().all(|v| (0.0..=1.0).contains(v)));
    // Eval mode is deterministic; training mode shifts the image.
    let z_again = wm.encode(&g, &ps, &rgb, &t, &p, None).unwrap();
    assert_eq!(z.to_vec(), z_again.to_vec());
    let z_aug = wm
        .encode(&g, &ps, &rgb, &t, &p, Some(&mut Rng::for_purpose(3, "aug")))
        .unwrap();
    assert_ne!(z.to_vec(), z_aug.to_vec());
    // The tactile input matters, except in the vision-only variant.
    let t2 = Tensor::from_fn(t.shape(), |i| t.data()[i] + 1.0);
    assert_ne!(
        wm.encode(&g, &ps, &rgb, &t2, &p, None).unwrap().to_vec(),
        z.to_vec()
    );
    let (wv, psv) = WorldModel::new(1, true);
    let zv = wv.encode(&g, &psv, &rgb, &t, &p, None).unwrap().to_vec();
    assert_eq!(
        wv.encode(&g, &psv, &rgb, &t2, &p, None).unwrap().to_vec(),
        zv
    );
    // Bad inputs are errors, not panics.
    let bad = Tensor::zeros(&[3, 3, 5]);
    assert!(matches!(
        wm.encode(&g, &ps, &rgb, &bad, &p, None),
        Err(NetError::Input {
            what: "tactile",
            ..
        })
    ));
    assert!(wm.next(&ps, z, g.constant(Tensor::zeros(&[3, 2]))).is_err());
}

#[test]
fn world_model_gradient_matches_directional_difference() {
    // d/dε L(θ + ε·u) at ε = 0 equals ⟨∇L, u⟩ for a random direction u over all 652,157
    // parameters; central difference with ε = 1e-3 in f32 (latent loss, N = 2): 2% tolerance
    // covers f32 rounding of the ~1e-3 loss change.
    let (wm, mut ps) = WorldModel::new(4, false);
    let (rgb, t, p) = obs(2, 5);
    let target = Tensor::from_fn(&[2, 13], |i| (i as f32).cos());
    let loss_of = |g: &Graph, ps: &ParamStore| -> f32 {
        let z = wm.encode(g, ps, &rgb, &t, &p, None).unwrap();
        let z1 = wm
            .next(ps, z, g.constant(Tensor::full(&[2, 7], 0.3)))
            .unwrap();
        let d = wm.decode(ps, z1).unwrap();
        let raw = g.concat(
            &[d.force, d.height, d.support, d.contact, d.reward, d.peak],
            -1,
        );
        (raw.huber_loss(g.constant(target.clone())) + d.rgb16.mean()).item()
    };
    let g = Graph::new(Par::Seq);
    let z = wm.encode(&g, &ps, &rgb, &t, &p, None).unwrap();
    let z1 = wm
        .next(&ps, z, g.constant(Tensor::full(&[2, 7], 0.3)))
        .unwrap();
    let d = wm.decode(&ps, z1).unwrap();
    let raw = g.concat(
        &[d.force, d.height, d.support, d.contact, d.reward, d.peak],
        -1,
    );
    let loss = raw.huber_loss(g.constant(target.clone())) + d.rgb16.mean();
    let mut grads = g.backward(loss);
    drop(g);
    ps.accumulate(&mut grads);
    let mut r = Rng::for_purpose(6, "direction");
    let ids: Vec<_> = ps.ids().collect();
    let dirs: Vec<Tensor> = ids
        .iter()
        .map(|&id| Tensor::from_fn(ps.value(id).shape(), |_| r.uniform(-1.0, 1.0) as f32))
        .collect();
    let analytic: f64 = ids
        .iter()
        .zip(&dirs)
        .map(|(&id, u)| {
            ps.grad(id).map_or(0.0, |g| {
                g.data()
                    .iter()
                    .zip(u.data())
                    .map(|(a, b)| (*a as f64) * (*b as f64))
                    .sum()
            })
        })
        .sum();
    let eps = 1e-3f32;
    let shifted = |s: f32| {
        let mut q = ps.clone();
        for (&id, u) in ids.iter().zip(&dirs) {
            let v = Tensor::from_fn(q.value(id).shape(), |i| {
                ps.value(id).data()[i] + s * u.data()[i]
            });
            q.set_value(id, v).unwrap();
        }
        loss_of(&Graph::no_grad(Par::Seq), &q) as f64
    };
    let numeric = (shifted(eps) - shifted(-eps)) / (2.0 * eps as f64);
    assert!(
        (analytic - numeric).abs() <= 0.02 * analytic.abs().max(1e-3),
        "analytic {analytic} numeric {numeric}"
    );
}

#[test]
fn reactive_networks_forward_and_action_maps() {
    let (rgb, t, p) = obs(4, 7);
    let g = Graph::no_grad(Par::Seq);
    let (actor, mut aps) = ReactiveActor::new(8, false);
    actor
        .set_action_range(&mut aps, &[-0.5, -1.0], &[0.5, 1.0])
        .unwrap();
    assert!(actor
        .set_action_range(&mut aps.clone(), &[0.2, 0.0], &[0.1, 1.0])
        .is_err());
    let a = Tensor::new(&[4, 2], vec![-0.5, -1.0, 0.5, 1.0, 0.0, 0.0, 0.25, 0.5]).unwrap();
    let u = actor.normalize_action(&aps, &a).unwrap();
    assert_eq!(u.data(), &[-1.0, -1.0, 1.0, 1.0, 0.0, 0.0, 0.5, 0.5]);
    assert_eq!(actor.denormalize_action(&aps, &u).data(), a.data());
    let lp = actor.log_prob(&g, &aps, &rgb, &t, &p, &a).unwrap();
    assert_eq!(lp.shape(), [4]);
    assert!(lp.to_vec().iter().all(|v| v.is_finite()));
    let act = actor.act(&g, &aps, &rgb, &t, &p).unwrap();
    assert!(act
        .data()
        .chunks(2)
        .all(|c| (-0.5..=0.5).contains(&c[0]) && (-1.0..=1.0).contains(&c[1])));
    let (q, qps) = TwinQ::new(9, false);
    let (q1, q2) = q.forward(&g, &qps, &rgb, &t, &p, &u).unwrap();
    assert_eq!(q1.shape(), [4]);
    assert_ne!(q1.to_vec(), q2.to_vec());
    let (v, vps) = ValueNet::new(10, true);
    assert_eq!(v.forward(&g, &vps, &rgb, &t, &p).unwrap().shape(), [4]);
    let (wa, mut wps) = WmActor::new(11);
    wa.set_action_range(&mut wps, &[-0.2, 0.0], &[0.2, 1.0])
        .unwrap();
    let z = g.constant(Tensor::from_fn(&[4, 128], |i| (i as f32 * 0.37).sin()));
    let acts = wa.forward(&wps, z).unwrap().to_vec();
    assert!(acts
        .chunks(2)
        .all(|c| (-0.2..=0.2).contains(&c[0]) && (0.0..=1.0).contains(&c[1])));
    let (wv, wvps) = WmValue::new(12);
    assert_eq!(wv.forward(&wvps, z).unwrap().shape(), [4]);
    let wide = expand_policy_action(&Tensor::new(&[1, 2], vec![0.3, -0.7]).unwrap()).unwrap();
    assert_eq!(wide.data(), &[0.0, 0.0, 0.3, 0.0, 0.0, 0.0, -0.7]);
}

#[test]
fn world_model_checkpoint_round_trip_and_stats_validation() {
    let (wm, mut ps) = WorldModel::new(13, false);
    wm.set_stats(&mut ps, "tactile", &[1.0; 6], &[2.0; 6])
        .unwrap();
    assert!(wm
        .set_stats(&mut ps, "tactile", &[1.0; 6], &[0.0; 6])
        .is_err());
    assert!(wm
        .set_stats(&mut ps, "height", &[1.0; 2], &[1.0; 2])
        .is_err());
    let path = std::env::temp_dir().join(format!("vtlift-wm-{}.safetensors", std::process::id()));
    ps.save(&path, &Default::default()).unwrap();
    let (_, mut fresh) = WorldModel::new(14, false);
    fresh.load(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert!(ps
        .named_tensors()
        .zip(fresh.named_tensors())
        .all(|(a, b)| a == b));
    // A reactive checkpoint is a foreign layout for the world model.
    let (_, actor) = ReactiveActor::new(0, false);
    let path =
        std::env::temp_dir().join(format!("vtlift-actor-{}.safetensors", std::process::id()));
    actor.save(&path, &Default::default()).unwrap();
    assert!(fresh.load(&path).is_err());
    std::fs::remove_file(&path).unwrap();
}
