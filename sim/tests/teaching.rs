//! The explorer's extras leave the physics alone: the teaching close-up (with force arrows)
//! and a shadow policy asked in the executed policy's states.
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::study_test_conditions;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, Episode, RunOptions};
use vtlift_sim::policy::fixed;
use vtlift_sim::view::{ARROW_RGB, TEACHING_SIZE};

fn run(method: &str, teaching_view: bool, shadow: Option<&str>) -> Episode {
    // id_004: a 12 N cap, the fingers squeeze the box from action ~40 on.
    let c = study_test_conditions()[4].clone();
    let mut env = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    let mut p = fixed(method).unwrap();
    let mut s = shadow.map(|m| fixed(m).unwrap());
    let opts = RunOptions {
        trajectory: true,
        teaching_view,
        shadow: s
            .as_deref_mut()
            .map(|p| p as &mut dyn vtlift_sim::policy::Policy),
        ..Default::default()
    };
    run_episode(&mut env, p.as_mut(), &c, opts).unwrap()
}

fn count(rgb: &[u8], colour: [u8; 3]) -> usize {
    rgb.chunks(3).filter(|p| *p == colour).count()
}

#[test]
fn the_teaching_view_draws_the_squeeze_and_changes_nothing_else() {
    let plain = run("ffb", false, None);
    let taught = run("ffb", true, None);
    assert_eq!(
        plain.record, taught.record,
        "the close-up changed the episode"
    );
    let t = taught.trajectory.unwrap();
    assert!(plain.trajectory.unwrap().teaching_frames.is_empty());
    assert_eq!(t.teaching_frames.len(), t.observations.len());
    for f in &t.teaching_frames {
        assert_eq!(f.len(), TEACHING_SIZE * TEACHING_SIZE * 3);
    }
    // No contact at obs[0]: no arrow. Squeezing at obs[100]: both normal arrows drawn.
    let red = ARROW_RGB[0][0];
    let blue = ARROW_RGB[1][0];
    let o = &t.observations[100];
    assert!(o.tactile[0] > 1.0 && o.tactile[3] > 1.0, "{:?}", o.tactile);
    assert_eq!(count(&t.teaching_frames[0], red), 0);
    assert!(count(&t.teaching_frames[100], red) > 20);
    assert!(count(&t.teaching_frames[100], blue) > 20);
    assert_ne!(t.teaching_frames[0], t.teaching_frames[100]);
}

#[test]
fn a_shadow_policy_sees_the_executed_policys_states() {
    let alone = run("reactive", false, None);
    // The same controller as its own shadow replies exactly what was executed.
    let shadowed = run("reactive", false, Some("reactive"));
    assert_eq!(
        alone.record, shadowed.record,
        "the shadow changed the episode"
    );
    let t = shadowed.trajectory.unwrap();
    assert_eq!(
        t.shadow_actions.len(),
        91,
        "one reply per active action (t 44..=134)"
    );
    for (step, a) in &t.shadow_actions {
        assert_eq!([t.actions[*step][2], t.actions[*step][6]], *a, "t = {step}");
    }
    // Another shadow differs from what was executed somewhere.
    let other = run("reactive", false, Some("ffb")).trajectory.unwrap();
    assert!(other
        .shadow_actions
        .iter()
        .any(|(s, a)| [other.actions[*s][2], other.actions[*s][6]] != *a));
}
