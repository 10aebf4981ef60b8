//! Robot-model cross-check: our mass matrix (CRBA, with armature), grip-site Jacobian and bias
//! forces (RNEA: gravity + Coriolis) against MuJoCo 3.3.7's `mj_fullM`, `mj_jacBody` and
//! `qfrc_bias` on the same URDF, at random joint configurations and velocities, to 1e-6
//! relative (both in f64; the residual is MuJoCo's own rounding).
#![cfg_attr(not(feature = "mujoco"), allow(unused))]

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn robot_model_matches_mujoco() {
    #[cfg(feature = "mujoco")]
    {
        use nalgebra::{Point3, Vector3};
        use vtlift_sim::backend::Backend;
        use vtlift_sim::mujoco::{MujocoBackend, ObjKind};
        use vtlift_sim::robot::RobotModel;
        use vtlift_sim::scene;

        let robot = vtlift_sim::assets::panda();
        let model = RobotModel::new(robot.clone(), scene::robot_base());
        let mut be = MujocoBackend::new(robot).unwrap();
        be.reset(&scene::Scene::of(
            &vtlift_sim::condition::study_test_conditions()[0],
        ))
        .unwrap();
        let names: Vec<&str> = scene::ARM_JOINTS
            .iter()
            .chain(scene::FINGER_JOINTS.iter())
            .copied()
            .collect();
        let mj = be.mj_mut().unwrap();
        let (qadr, dadr): (Vec<usize>, Vec<usize>) = names
            .iter()
            .map(|n| {
                let j = mj.name_to_id(ObjKind::Joint, n).unwrap();
                (mj.jnt_qposadr(j).unwrap(), mj.jnt_dofadr(j).unwrap())
            })
            .unzip();
        let site_body = mj.name_to_id(ObjKind::Body, scene::GRIP_SITE_LINK).unwrap();
        let site_link = model.link_index(scene::GRIP_SITE_LINK).unwrap();
        let nv = mj.nv();
        let mut rng = vtlift_rng::Rng::for_purpose(11, "mujoco-xcheck");
        let rel = |a: f64, b: f64, scale: f64| (a - b).abs() / scale.max(1e-12);
        for trial in 0..20 {
            let q: Vec<f64> = (0..9)
                .map(|d| {
                    let [lo, hi] = model.dof_joint(d).limits;
                    rng.uniform(lo, hi)
                })
                .collect();
            let qd: Vec<f64> = (0..9).map(|_| rng.normal(0.0, 1.0)).collect();
            for d in 0..9 {
                mj.qpos_mut()[qadr[d]] = q[d];
                mj.qvel_mut()[dadr[d]] = qd[d];
            }
            mj.forward().unwrap();
            let kin = model.kinematics(&q);

            let m_ours = model.mass_matrix(&kin);
            let m_mj = mj.full_mass_matrix().unwrap();
            let scale = m_ours.amax();
            for r in 0..9 {
                for c in 0..9 {
                    let e = rel(m_ours[(r, c)], m_mj[dadr[r] * nv + dadr[c]], scale);
                    assert!(
                        e < 1e-6,
                        "trial {trial}: M[{r},{c}] ours {} mujoco {}",
                        m_ours[(r, c)],
                        m_mj[dadr[r] * nv + dadr[c]]
                    );
                }
            }

            let p = kin.pose(site_link).translation.vector;
            let mj_p = mj.body_xpos(site_body).unwrap();
            assert!(
                (p - Vector3::from(mj_p)).norm() < 1e-9,
                "trial {trial}: grip site {p} vs {mj_p:?}"
            );
            let j_ours = model.jacobian(&kin, site_link, &Point3::from(p));
            let (jp, jr) = mj.jac_body(site_body).unwrap();
            let scale = j_ours.amax();
            for c in 0..9 {
                for r in 0..3 {
                    assert!(
                        rel(j_ours[(r, c)], jp[r * nv + dadr[c]], scale) < 1e-6,
                        "trial {trial}: Jp[{r},{c}]"
                    );
                    assert!(
                        rel(j_ours[(r + 3, c)], jr[r * nv + dadr[c]], scale) < 1e-6,
                        "trial {trial}: Jr[{r},{c}]"
                    );
                }
            }

            let b_ours = model.bias(&kin, &qd, &Vector3::from(scene::GRAVITY));
            let b_mj = mj.qfrc_bias();
            let scale = b_ours.amax();
            for d in 0..9 {
                assert!(
                    rel(b_ours[d], b_mj[dadr[d]], scale) < 1e-6,
                    "trial {trial}: bias[{d}] ours {} mujoco {}",
                    b_ours[d],
                    b_mj[dadr[d]]
                );
            }
        }
    }
}
