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
    finger_hull_takes_robosuites_share_of_a_20_n_squeeze,
    tall_box_at_the_friction_limit_lifts_alike,
);

#[cfg(feature = "mujoco")]
mod body {
    use vtlift_sim::backend::collision::Class;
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

    fn hull(c: Class) -> bool {
        matches!(c, Class::Hull1 | Class::Hull2)
    }

    /// robosuite's finger hull sits 0.4 mm behind the pad face. Squeezing the legacy cube at
    /// 20 N, MuJoCo's soft contacts sink both in: one hull contact per finger carrying about
    /// 11 % (robosuite reference: 2.2–2.3 N of 20 N). rapier's rigid hull takes what the
    /// sprung pad passes on beyond 0.4 mm of travel (printed; `HullMount`, sim/CALIBRATION.md);
    /// the finger's total normal, the tactile reading, must agree within 2 % regardless.
    pub fn finger_hull_takes_robosuites_share_of_a_20_n_squeeze() {
        let c = condition(0.06, 1.0, 20.0);
        let mut totals = [[0.0; 2]; 2];
        for (e, kind) in ENGINES.into_iter().enumerate() {
            let mut sim = Sim::new(kind).unwrap();
            experiments::hold(&mut sim, &c, 1.0, 30).unwrap();
            for k in 0..2u8 {
                let mine: Vec<_> = sim
                    .contacts()
                    .iter()
                    .filter(|x| x.partner == Partner::Finger(k))
                    .collect();
                let total: f64 = mine.iter().map(|x| x.normal_force).sum();
                let on_hull: Vec<_> = mine.iter().filter(|x| hull(x.geom)).collect();
                let share = on_hull.iter().map(|x| x.normal_force).sum::<f64>() / total;
                totals[e][k as usize] = total;
                if kind == BackendKind::Mujoco {
                    assert_eq!(
                        on_hull.len(),
                        1,
                        "finger {k}: hull contacts {}",
                        on_hull.len()
                    );
                    assert!(
                        (0.08..0.16).contains(&share),
                        "finger {k}: hull share {share}"
                    );
                } else {
                    eprintln!(
                        "rapier finger {k}: hull share {share:.3} ({} contacts)",
                        on_hull.len()
                    );
                }
            }
        }
        for k in 0..2 {
            let (r, m) = (totals[0][k], totals[1][k]);
            assert!(
                (r - m).abs() < 0.02 * m && (m - 20.0).abs() < 0.4,
                "finger {k}: {r} vs {m}"
            );
        }
    }

    /// A tall box at μ 0.3 with the friction capacity only 1.53 × its weight (the study's
    /// feasibility edge, 2 μ F / m g ≥ 1.5): closed at the 6 N cap, lifted 0.10 m and held.
    /// Per substep where either touches, the engines' normal forces must track (median
    /// |Δ| ≤ 0.05 N, p90 ≤ 0.25 N: measured 0.00 / 0.04 N; the closing impacts differ most)
    /// and so must the vertical shear summed over both fingers (≤ 0.1 / 0.5 N); the final
    /// heights agree within 2 mm and the summed vertical shear equals m g within 3 % in both.
    pub fn tall_box_at_the_friction_limit_lifts_alike() {
        let mut c = condition(0.24, 0.3, 6.0);
        c.half_size = [0.018, 0.018, 0.030];
        c.cube_init = [0.0, 0.0, scene::TABLE_TOP_Z + c.half_size[2] + 0.001];
        let traces: Vec<_> = ENGINES
            .into_iter()
            .map(|kind| {
                let mut sim = Sim::new(kind).unwrap();
                experiments::lift(&mut sim, &c, 15, 0.10, 30).unwrap()
            })
            .collect();
        // Normal per finger, and the vertical shear summed over both fingers (the split
        // between fingers is statically indeterminate, see the lift-and-hold test).
        let (mut normal, mut shear) = (Vec::new(), Vec::new());
        for (a, b) in traces[0].iter().zip(&traces[1]) {
            for (x, y) in a.substep_tactile_n.iter().zip(&b.substep_tactile_n) {
                for k in [0, 3] {
                    if x[k] > 0.0 || y[k] > 0.0 {
                        normal.push((x[k] - y[k]).abs());
                    }
                }
                if x[0] > 0.0 || y[0] > 0.0 {
                    shear.push((x[1] + x[4] - y[1] - y[4]).abs());
                }
            }
        }
        for (name, v, med, p90) in [
            ("normal", &mut normal, 0.05, 0.25),
            ("shear sum", &mut shear, 0.1, 0.5),
        ] {
            v.sort_by(f64::total_cmp);
            let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
            eprintln!(
                "{name} |Δ| median {:.3} N, p90 {:.3} N over {} samples",
                q(0.5),
                q(0.9),
                v.len()
            );
            assert!(
                v.len() > 1000 && q(0.5) <= med && q(0.9) <= p90,
                "{name}: median {} p90 {}",
                q(0.5),
                q(0.9)
            );
        }
        let (lr, lm) = (traces[0].last().unwrap(), traces[1].last().unwrap());
        assert!((lr.cube_height_m - lm.cube_height_m).abs() < 2e-3 && lm.cube_height_m > 0.09);
        let w = c.mass * 9.81;
        for l in [lr, lm] {
            let t = l.substep_tactile_n.last().unwrap();
            assert!(
                (t[1] + t[4] - w).abs() < 0.03 * w,
                "shear sum {} vs m g {w}",
                t[1] + t[4]
            );
        }
    }
}
