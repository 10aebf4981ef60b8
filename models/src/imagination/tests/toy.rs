//! BC and imagined RL on the hand-written toy dynamics.

use vtlift_learning::{Graph, Par, ParamStore};

use super::{tiny, toy_starts, Toy};
use crate::imagination::{
    evaluate_imagined, fingerprint_params, train_bc, train_rl, BcOutcome, ImaginationConfig,
};

fn quiet() -> impl FnMut(&crate::imagination::Progress) {
    |_| {}
}

fn bitwise_equal(a: &ParamStore, b: &ParamStore) -> bool {
    a.named_tensors().count() == b.named_tensors().count()
        && a.named_tensors().zip(b.named_tensors()).all(|(x, y)| {
            x.0 == y.0
                && x.1.shape() == y.1.shape()
                && x.1
                    .data()
                    .iter()
                    .zip(y.1.data())
                    .all(|(p, q)| p.to_bits() == q.to_bits())
        })
}

fn bc(cfg: &ImaginationConfig, seed: u64) -> BcOutcome {
    train_bc(&toy_starts(200), cfg, seed, Par::Seq, &mut quiet()).unwrap()
}

#[test]
fn bc_fits_the_recorded_actions_inside_the_training_range() {
    let starts = toy_starts(200);
    let (low, high) = starts.action_range().unwrap();
    let cfg = ImaginationConfig {
        actor_lr: 1e-3,
        ..tiny(300, 0, 64)
    };
    let out = train_bc(&starts, &cfg, 0, Par::Seq, &mut quiet()).unwrap();
    // Actions are independent of the state with variance 1/12: the fit approaches it.
    let first = out.curve.first().unwrap().mse;
    let last = out.curve.last().unwrap().mse;
    assert!(last < first && last < 0.1, "mse {first} -> {last}");
    let g = Graph::no_grad(Par::Seq);
    let a = out
        .actor
        .forward(&out.ps, g.constant(starts.latents.clone()))
        .unwrap()
        .to_vec();
    for row in a.chunks(2) {
        for j in 0..2 {
            assert!(
                row[j] >= low[j] && row[j] <= high[j],
                "{row:?} vs {low:?}..{high:?}"
            );
        }
    }
}

#[test]
fn rl_starts_from_bc_exact_weights_and_keeps_its_prior() {
    let cfg = tiny(20, 0, 32);
    let b = bc(&cfg, 3);
    let starts = toy_starts(200);
    // No RL update: the RL actor is WM-BC bit for bit.
    let rl0 = train_rl(
        &Toy::new(),
        &starts,
        (&b.actor, &b.ps),
        &cfg,
        3,
        Par::Seq,
        &mut quiet(),
    )
    .unwrap();
    assert!(bitwise_equal(&rl0.ps, &b.ps));
    assert_eq!(rl0.init_fingerprint, fingerprint_params(&b.ps));
    assert_eq!(rl0.eval_before, rl0.eval_after);
    // A few updates move the actor away from BC, but start from the same fingerprint, and
    // BC's own store is untouched (the prior is a copy).
    let before = fingerprint_params(&b.ps);
    let cfg = ImaginationConfig {
        rl_updates: 3,
        ..cfg
    };
    let rl = train_rl(
        &Toy::new(),
        &starts,
        (&b.actor, &b.ps),
        &cfg,
        3,
        Par::Seq,
        &mut quiet(),
    )
    .unwrap();
    assert_eq!(rl.init_fingerprint, before);
    assert_eq!(fingerprint_params(&b.ps), before);
    assert_ne!(fingerprint_params(&rl.ps), before);
    // Action range buffers are BC's.
    let names: Vec<&str> = rl.ps.named_tensors().map(|(n, _)| n).collect();
    assert!(names.contains(&"action_low") && names.contains(&"action_high"));
}

#[test]
fn imagined_optimisation_raises_the_imagined_return() {
    let cfg = ImaginationConfig {
        actor_lr: 1e-3,
        value_lr: 1e-3,
        ..tiny(200, 150, 64)
    };
    let starts = toy_starts(200);
    let b = train_bc(&starts, &cfg, 0, Par::Seq, &mut quiet()).unwrap();
    let toy = Toy::new();
    let rl = train_rl(
        &toy,
        &starts,
        (&b.actor, &b.ps),
        &cfg,
        0,
        Par::Seq,
        &mut quiet(),
    )
    .unwrap();
    let bc_eval =
        evaluate_imagined(&toy, &b.actor, &b.ps, &starts.latents, &cfg, Par::Seq).unwrap();
    assert_eq!(bc_eval, rl.eval_before);
    let (before, after) = (rl.eval_before, rl.eval_after);
    // Lifting pays (2 cm per unit a₂ and step, saturating at 10 cm) and squeezing above 8 N
    // costs: the optimised actor lifts more and presses less than BC (whose actions average
    // zero).
    assert!(
        after.discounted_return > before.discounted_return + 0.1,
        "imagined return {before:?} -> {after:?}"
    );
    assert!(after.height > before.height, "{before:?} -> {after:?}");
    assert!(after.force < before.force, "{before:?} -> {after:?}");
    // The logged (bootstrapped) training return rises too.
    let (first, last) = (rl.curve.first().unwrap(), rl.curve.last().unwrap());
    assert!(
        last.imagined_return > first.imagined_return,
        "{first:?} -> {last:?}"
    );
    assert!(last.bc_deviation > 0.0);
}

#[test]
fn both_stages_are_deterministic_for_a_seed() {
    let cfg = tiny(30, 8, 32);
    let starts = toy_starts(120);
    let toy = Toy::new();
    let run = |seed: u64| {
        let b = train_bc(&starts, &cfg, seed, Par::Seq, &mut quiet()).unwrap();
        let r = train_rl(
            &toy,
            &starts,
            (&b.actor, &b.ps),
            &cfg,
            seed,
            Par::Seq,
            &mut quiet(),
        )
        .unwrap();
        (
            fingerprint_params(&b.ps),
            fingerprint_params(&r.ps),
            fingerprint_params(&r.value_ps),
            fingerprint_params(&r.target_ps),
            r.curve,
        )
    };
    let (a, b) = (run(5), run(5));
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    assert_eq!(a.3, b.3);
    assert_eq!(a.4, b.4);
    let c = run(6);
    assert_ne!(a.0, c.0);
    assert_ne!(a.1, c.1);
    // Two threads give the same bits as one.
    let pool = crate::pool(2).unwrap();
    let par = pool.install(|| {
        let b = train_bc(&starts, &cfg, 5, Par::rayon(2), &mut quiet()).unwrap();
        let r = train_rl(
            &toy,
            &starts,
            (&b.actor, &b.ps),
            &cfg,
            5,
            Par::rayon(2),
            &mut quiet(),
        )
        .unwrap();
        (fingerprint_params(&b.ps), fingerprint_params(&r.ps))
    });
    assert_eq!(par, (a.0, a.1));
}

#[test]
fn invalid_configurations_are_refused() {
    let starts = toy_starts(10);
    let bad = ImaginationConfig {
        batch: 0,
        ..ImaginationConfig::smoke()
    };
    assert!(train_bc(&starts, &bad, 0, Par::Seq, &mut quiet()).is_err());
    let bad = ImaginationConfig {
        start: 133,
        ..ImaginationConfig::smoke()
    };
    assert!(bad.validate().is_err());
    assert!("nope".parse::<crate::Preset>().is_err());
    assert_eq!(
        ImaginationConfig::of("study".parse().unwrap()),
        ImaginationConfig::study()
    );
}
