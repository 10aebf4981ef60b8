//! Differential tests: rapier against MuJoCo 3.3.7 on identical scenes driven by identical
//! controller code. Each test states what must agree and why the tolerance is what it is.
//! They need `--features mujoco` (after `eval "$(bash scripts/get_mujoco.sh)"`); without it
//! they are listed as ignored with that reason.
#![cfg_attr(not(feature = "mujoco"), allow(unused))]

macro_rules! needs_mujoco {
    ($($name:ident),* $(,)?) => {$(
        #[test]
        #[cfg_attr(not(feature = "mujoco"), ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\"")]
        fn $name() {
            #[cfg(feature = "mujoco")]
            body::$name();
        }
    )*};
}

needs_mujoco!(
    resting_box_support_agrees_within_1_percent,
    squeeze_normal_agrees_within_2_percent_at_every_cap,
    lift_and_hold_agree_on_height_normal_and_vertical_shear_sum,
    protocol_episodes_agree_on_outcomes,
);

#[cfg(feature = "mujoco")]
mod body {
    use vtlift_sim::backend::{BackendKind, Partner};
    use vtlift_sim::condition::{study_test_conditions, Condition};
    use vtlift_sim::env::LiftEnv;
    use vtlift_sim::episode::{run_episode, RunOptions};
    use vtlift_sim::{experiments, policy, scene, Sim};

    const ENGINES: [BackendKind; 2] = [BackendKind::Rapier, BackendKind::Mujoco];

    fn condition(mass: f64, friction: f64, cap: f64) -> Condition {
        let mut c = study_test_conditions()[0].clone();
        c.mass = mass;
        c.friction = friction;
        c.actuator_cap = cap;
        c.cube_init = [0.0, 0.0, scene::TABLE_TOP_Z + c.half_size[2] + 0.001];
        c.grasp_offset = [0.0, 0.0];
        c
    }

    /// Static equilibrium: both engines must carry the weight; MuJoCo's soft contact and
    /// rapier's spring both settle to m g exactly, so 1% only absorbs residual settling.
    pub fn resting_box_support_agrees_within_1_percent() {
        for mass in [0.06, 0.25, 0.5] {
            let c = condition(mass, 0.6, 12.0);
            let mut support = [0.0; 2];
            for (k, kind) in ENGINES.into_iter().enumerate() {
                let mut sim = Sim::new(kind).unwrap();
                sim.reset(&c).unwrap();
                for _ in 0..10 {
                    sim.step_action(&[0.0; 7], |_| {}).unwrap();
                }
                support[k] = sim
                    .contacts()
                    .iter()
                    .filter(|x| x.partner == Partner::Table)
                    .map(|x| x.force.z)
                    .sum();
            }
            let w = mass * 9.81;
            assert!(
                (support[0] - support[1]).abs() < 0.01 * w,
                "mass {mass}: rapier {} mujoco {}",
                support[0],
                support[1]
            );
        }
    }

    /// A held squeeze is set by the position actuator, kp (q − target) capped at ±cap, not by
    /// contact stiffness; both engines must report that force as the pad normal (2%: the
    /// pads meet the box faces at a slight angle, and the engines split that angle's
    /// component differently between normal and friction).
    pub fn squeeze_normal_agrees_within_2_percent_at_every_cap() {
        for cap in [6.0, 12.0, 20.0] {
            let c = condition(0.12, 0.75, cap);
            let mut normals = [[0.0; 2]; 2];
            for (k, kind) in ENGINES.into_iter().enumerate() {
                let mut sim = Sim::new(kind).unwrap();
                let trace = experiments::hold(&mut sim, &c, 1.0, 25).unwrap();
                let last = trace.last().unwrap().substep_tactile_n.last().unwrap();
                normals[k] = [last[0], last[3]];
            }
            for f in 0..2 {
                let (r, m) = (normals[0][f], normals[1][f]);
                assert!(
                    (r - m).abs() < 0.02 * m,
                    "cap {cap} finger {f}: rapier {r} mujoco {m}"
                );
                assert!(
                    (m - cap).abs() < 0.02 * cap,
                    "cap {cap}: mujoco normal {m} is not the cap"
                );
            }
        }
    }

    /// Lifted 0.10 m and held: box height, normals and the *sum* of both fingers' vertical
    /// shear (= m g) must agree. The per-finger split of that shear is statically
    /// indeterminate (rapier's PGS settles on a history-dependent split, MuJoCo's regularised
    /// solve on its own), so only the sum is compared.
    pub fn lift_and_hold_agree_on_height_normal_and_vertical_shear_sum() {
        let c = condition(0.12, 0.75, 12.0);
        let mut out = Vec::new();
        for kind in ENGINES {
            let mut sim = Sim::new(kind).unwrap();
            let trace = experiments::lift(&mut sim, &c, 15, 0.10, 30).unwrap();
            let last = trace.last().unwrap();
            let tac = *last.substep_tactile_n.last().unwrap();
            out.push((last.cube_height_m, tac));
        }
        let ((hr, tr), (hm, tm)) = (out[0], out[1]);
        assert!((hr - hm).abs() < 2e-3, "height: rapier {hr} mujoco {hm}");
        for k in [0, 3] {
            assert!(
                (tr[k] - tm[k]).abs() < 0.02 * tm[k],
                "normal {k}: rapier {} mujoco {}",
                tr[k],
                tm[k]
            );
        }
        let w = c.mass * 9.81;
        let (sr, sm) = (tr[1] + tr[4], tm[1] + tm[4]);
        assert!(
            (sr - w).abs() < 0.02 * w && (sm - w).abs() < 0.02 * w,
            "shear sums: rapier {sr} mujoco {sm} (m g = {w})"
        );
    }

    /// Whole protocol episodes (FFB on six ID conditions): outcomes must agree and peaks be
    /// within 1 N. 1 N is the calibration's 90th-percentile peak difference (sim/CALIBRATION.md):
    /// the engines' impact transients differ by up to that much.
    pub fn protocol_episodes_agree_on_outcomes() {
        let conds: Vec<Condition> = study_test_conditions()
            .into_iter()
            .filter(|c| c.domain == vtlift_sim::condition::Domain::Id)
            .take(6)
            .collect();
        let mut envs = ENGINES.map(|k| LiftEnv::new(k, false).unwrap());
        for c in &conds {
            let rec: Vec<_> = envs
                .iter_mut()
                .map(|env| {
                    let mut p = policy::fixed("ffb").unwrap();
                    run_episode(env, p.as_mut(), c, RunOptions::default())
                        .unwrap()
                        .record
                        .outcome
                })
                .collect();
            assert_eq!(
                (rec[0].strict_lift, rec[0].force_violation),
                (rec[1].strict_lift, rec[1].force_violation),
                "{}: {rec:?}",
                c.episode_id
            );
            assert!(
                (rec[0].peak_n - rec[1].peak_n).abs() < 1.0,
                "{}: peaks {} vs {}",
                c.episode_id,
                rec[0].peak_n,
                rec[1].peak_n
            );
        }
    }
}
