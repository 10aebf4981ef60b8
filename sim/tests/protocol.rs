//! The episode protocol as a method sees it: who is queried when, which replies are executed,
//! which action dims are zeroed, and how bad replies are refused.
use std::sync::{Arc, Mutex};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::study_test_conditions;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::policy::{Policy, PolicyInput, Reply};

/// One query as the spy saw it: (t, control active, history length, last proprio).
type Query = (usize, bool, usize, [f64; 9]);

#[derive(Clone, Default)]
struct Spy {
    log: Arc<Mutex<Vec<Query>>>,
    reply: [f64; 2],
}

impl Policy for Spy {
    fn name(&self) -> String {
        "spy".into()
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> vtlift_sim::Result<Reply> {
        let last = input.history.last().unwrap().proprio;
        self.log
            .lock()
            .unwrap()
            .push((input.t, input.control_active, input.history.len(), last));
        // A warm-up reply that must be ignored.
        let action = if input.control_active {
            self.reply
        } else {
            [0.9, 0.9]
        };
        Ok(Reply {
            action,
            ..Reply::default()
        })
    }
}

#[test]
fn methods_are_queried_42_to_134_warm_up_is_ignored_and_only_dims_2_and_6_act() {
    let c = study_test_conditions()[0].clone();
    let mut env = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    let mut spy = Spy {
        reply: [0.2, -0.1],
        ..Spy::default()
    };
    let ep = run_episode(
        &mut env,
        &mut spy,
        &c,
        RunOptions {
            trajectory: true,
            no_images: true,
            ..Default::default()
        },
    )
    .unwrap();
    let log = spy.log.lock().unwrap();
    let ts: Vec<usize> = log.iter().map(|x| x.0).collect();
    assert_eq!(ts, (42..135).collect::<Vec<_>>());
    assert!(
        !log[0].1 && !log[1].1 && log[2].1,
        "control_active false only at 42, 43"
    );
    assert!(
        log.iter().all(|x| x.2 == 3),
        "history always holds three frames"
    );
    let t = ep.trajectory.unwrap();
    // The first query sees obs[42], front-padded.
    assert_eq!(log[0].3, t.observations[42].proprio);
    // Warm-up replies (0.9) never reach the robot: actions 42, 43 are the script's.
    for a in &t.actions[42..44] {
        assert!(a[2] != 0.9 && a[6] == -1.0, "{a:?}");
    }
    for a in &t.actions[44..135] {
        assert_eq!(*a, [0.0, 0.0, 0.2, 0.0, 0.0, 0.0, -0.1]);
    }
    // The approach and the lowering are the script's, all dims.
    assert!(t.actions[..22].iter().any(|a| a[0] != 0.0 || a[1] != 0.0));
    assert!(t.actions[135..].iter().all(|a| a[3..6] == [0.0; 3]));
}

#[test]
fn out_of_range_and_non_finite_replies_are_refused() {
    let c = study_test_conditions()[0].clone();
    let mut env = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    let mut big = Spy {
        reply: [1.5, 0.0],
        ..Spy::default()
    };
    let e = run_episode(&mut env, &mut big, &c, RunOptions::default())
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("outside [-1, 1]") && e.to_string().contains("t = 44"),
        "{e}"
    );
    let mut nan = Spy {
        reply: [0.0, f64::NAN],
        ..Spy::default()
    };
    let e = run_episode(&mut env, &mut nan, &c, RunOptions::default())
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("non-finite policy reply at index 1"),
        "{e}"
    );
}

#[test]
fn rendering_does_not_change_the_physics() {
    let c = study_test_conditions()[3].clone();
    let run = |render: bool| {
        let mut env = LiftEnv::new(BackendKind::Rapier, render).unwrap();
        let mut p = vtlift_sim::policy::fixed("ffb").unwrap();
        let ep = run_episode(
            &mut env,
            p.as_mut(),
            &c,
            RunOptions {
                trajectory: true,
                no_images: !render,
                ..Default::default()
            },
        )
        .unwrap();
        let t = ep.trajectory.unwrap();
        assert_eq!(t.observations[10].rgb.is_some(), render);
        ep.record.trajectory_hash
    };
    assert_eq!(run(true), run(false));
}

#[test]
fn lite_physics_observations_are_one_substep_stale_and_change_no_physics() {
    // Two environments on one condition and one action sequence: the lite one observes the
    // state before each action's last substep (positions, box), the other the current state;
    // the finger joint positions and the tactile reading are current in both, and the
    // physics (what the next observation of either sees) is the same.
    let c = study_test_conditions().remove(0);
    let mut now = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    now.set_lite_observations(false);
    let mut lite = LiftEnv::new(BackendKind::Rapier, false).unwrap();
    lite.set_lite_observations(true);
    let (o0, l0) = (now.reset(&c).unwrap(), lite.reset(&c).unwrap());
    assert_eq!(
        o0, l0,
        "obs[0] has no last substep: both are the reset state"
    );
    let a = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0];
    for _ in 0..5 {
        let (o, l) = (now.step(&a).unwrap(), lite.step(&a).unwrap());
        let before = *lite.sim().before_last_substep().unwrap();
        let site = lite
            .sim()
            .model()
            .link_index(vtlift_sim::scene::GRIP_SITE_LINK)
            .unwrap();
        let p = lite
            .sim()
            .model()
            .kinematics(&before.qpos)
            .pose(site)
            .translation
            .vector;
        assert_eq!(l.eef(), [p.x, p.y, p.z], "lite eef is the pre-substep site");
        // The arm moves during a substep, so the two differ.
        assert!(
            (o.eef()[2] - l.eef()[2]).abs() > 1e-7,
            "{} vs {}",
            o.eef()[2],
            l.eef()[2]
        );
        assert_eq!(
            o.proprio[7..],
            l.proprio[7..],
            "finger qpos is current in both"
        );
        assert_eq!(o.tactile, l.tactile);
        assert_eq!(now.sim().snapshot(), lite.sim().snapshot(), "same physics");
    }
}
