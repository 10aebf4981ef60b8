//! Eq. (5) on hand-computed values, its gradients, and the parameter counts.

use vtlift_learning::{Graph, Par, Tensor};

use crate::imagination::expand_action;
use crate::imagination::reward::{eq5, eq5_terms};
use crate::nets::{WmActor, WmValue};
use crate::reactive::reward::eq5_reward;

fn close(a: f32, b: f64) -> bool {
    (a as f64 - b).abs() <= 1e-6 * (1.0 + b.abs())
}

#[test]
fn eq5_matches_hand_computed_values() {
    // (height m, [peak N; 2], [a2, a6], expected reward) worked out by hand.
    let rows: [(f32, [f32; 2], [f32; 2], f64); 8] = [
        // Below the table: height term clipped to 0; no force, no action.
        (-0.01, [0.0, 0.0], [0.0, 0.0], 0.0),
        // 5 cm: 0.5; 0.005 · (0.4² + 0.2²)/2 = 0.0005.
        (0.05, [3.0, 7.0], [0.4, -0.2], 0.5 - 0.0005),
        // Above 10 cm saturates at 1; exactly 8 N is not penalised.
        (0.2, [8.0, 8.0], [0.0, 0.0], 1.0),
        // Just above the hinge: ½ ((8.8 − 8)/8)² = ½ · 0.01 = 0.005.
        (0.1, [8.8, 0.0], [0.0, 0.0], 1.0 - 0.005),
        // 12 N and a negative peak (clamped to 0): ½ (4/8)² = 0.125.
        (0.0, [12.0, -3.0], [0.0, 0.0], -0.125),
        // Both fingers: ½ ((16−8)/8)² + ½ ((10−8)/8)² = 0.5 + 0.03125.
        (0.03, [16.0, 10.0], [1.0, 1.0], 0.3 - 0.53125 - 0.005),
        // Action cost alone: 0.005 · (0.6² + 0.8²)/2 = 0.0025.
        (0.0, [0.0, 0.0], [0.6, -0.8], -0.0025),
        // Height 2 cm, 24 N on one finger: 0.2 − ½ · 2² = −1.8; cost 0.005 · 0.5/2.
        (0.02, [24.0, 1.0], [0.5, -0.5], 0.2 - 2.0 - 0.00125),
    ];
    let g = Graph::no_grad(Par::Seq);
    let n = rows.len();
    let h = g.constant(Tensor::from_fn(&[n], |i| rows[i].0));
    let p = g.constant(Tensor::from_fn(&[n, 2], |i| rows[i / 2].1[i % 2]));
    let u = g.constant(Tensor::from_fn(&[n, 2], |i| rows[i / 2].2[i % 2]));
    let r = eq5(h, p, u).to_vec();
    for (i, row) in rows.iter().enumerate() {
        assert!(close(r[i], row.3), "row {i}: {} vs {}", r[i], row.3);
        // The recorded-quantity version of the reactive learners agrees.
        let f = |x: f32| x as f64;
        let reference = eq5_reward(
            f(row.0),
            [f(row.1[0]), f(row.1[1])],
            [f(row.2[0]), f(row.2[1])],
        );
        assert!((reference - row.3).abs() < 1e-6, "row {i}: {reference}");
    }
    let t = eq5_terms(h, p, u);
    assert!(close(t.force.to_vec()[5], 0.53125));
    assert!(close(t.action.to_vec()[1], 0.0005));
    assert!(close(t.height.to_vec()[2], 1.0));
}

#[test]
fn eq5_gradients_respect_the_clip_and_the_hinge() {
    let g = Graph::new(Par::Seq);
    // Heights: inside the clip, below 0, above 0.10.
    let h = g.variable(Tensor::new(&[3], vec![0.05, -0.02, 0.3]).unwrap());
    // Peaks: below / at / above 8 N and a negative peak.
    let p = g.variable(Tensor::new(&[3, 2], vec![7.0, 12.0, 8.0, -1.0, 16.0, 4.0]).unwrap());
    let u = g.variable(Tensor::new(&[3, 2], vec![0.4, -0.2, 0.0, 1.0, -1.0, 0.5]).unwrap());
    let r = eq5(h, p, u).sum();
    let grads = g.backward(r);
    let gh = grads.of(h).unwrap().data().to_vec();
    assert_eq!(gh, vec![10.0, 0.0, 0.0]);
    let gp = grads.of(p).unwrap().data().to_vec();
    // d/dp of −½ ((p − 8)/8)² = −(p − 8)/64 above the hinge, 0 below it.
    let expect = [0.0, -4.0 / 64.0, 0.0, 0.0, -8.0 / 64.0, 0.0];
    for (a, b) in gp.iter().zip(expect) {
        assert!((a - b).abs() < 1e-7, "{gp:?}");
    }
    // d/du of −0.005 · mean(u²) = −0.005 · u.
    let gu = grads.of(u).unwrap().data().to_vec();
    for (a, b) in gu.iter().zip([0.4f32, -0.2, 0.0, 1.0, -1.0, 0.5]) {
        assert!((a + 0.005 * b).abs() < 1e-9, "{gu:?}");
    }
}

#[test]
fn expand_action_writes_dims_2_and_6_and_passes_gradients() {
    let g = Graph::new(Par::Seq);
    let a = g.variable(Tensor::new(&[2, 2], vec![0.3, -0.7, -1.0, 0.25]).unwrap());
    let e = expand_action(a);
    assert_eq!(
        e.to_vec(),
        vec![0.0, 0.0, 0.3, 0.0, 0.0, 0.0, -0.7, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.25]
    );
    let reference = crate::nets::expand_policy_action(&a.value()).unwrap();
    assert_eq!(e.to_vec(), reference.data());
    let w = g.constant(Tensor::from_fn(&[2, 7], |i| i as f32));
    let grads = g.backward((e * w).sum());
    assert_eq!(grads.of(a).unwrap().data(), &[2.0, 6.0, 9.0, 13.0]);
}

#[test]
fn parameter_counts_are_the_studys() {
    let (_, a) = WmActor::new(0);
    let (_, v) = WmValue::new(0);
    assert_eq!(a.num_params(), 33_282);
    assert_eq!(v.num_params(), 33_153);
    // The EMA target copy has the same count again.
    assert_eq!(v.clone().num_params(), 33_153);
    let counts: std::collections::BTreeMap<_, _> = crate::param_counts().into_iter().collect();
    assert_eq!(counts["wm_actor"], 33_282);
    assert_eq!(counts["wm_value"], 33_153);
}
