//! Robot-model tests: the Panda's forward kinematics against robosuite's compiled model, and
//! the dynamics algorithms against each other and against finite differences.
use super::*;
use crate::scene;

fn model() -> RobotModel {
    RobotModel::new(crate::assets::panda(), scene::robot_base())
}

fn random_q(m: &RobotModel, seed: u64) -> Vec<f64> {
    let mut r = vtlift_rng::Rng::for_purpose(seed, "robot-test-q");
    (0..m.ndof())
        .map(|d| {
            let [lo, hi] = m.dof_joint(d).limits;
            r.uniform(lo, hi)
        })
        .collect()
}

#[test]
fn panda_has_nine_dofs_in_order() {
    let m = model();
    assert_eq!(m.ndof(), 9);
    for (d, name) in scene::ARM_JOINTS
        .iter()
        .chain(scene::FINGER_JOINTS.iter())
        .enumerate()
    {
        assert_eq!(m.dof_index(name), Some(d), "{name}");
    }
}

#[test]
fn grip_site_at_reset_matches_robosuite() {
    // robosuite 1.5.1 Lift, nominal init_qpos: grip_site at (-0.10277, 0, 1.01104) and the
    // right_hand quaternion (wxyz) 0.00002 0.99798 0.00025 0.06358 (reference notes, §5).
    let m = model();
    let kin = m.kinematics(&scene::reset_qpos());
    let site = kin
        .pose(m.link_index("grip_site").unwrap())
        .translation
        .vector;
    assert!(
        (site - Vector3::new(-0.10277, 0.0, 1.01104)).norm() < 2e-5,
        "{site}"
    );
    let hand = kin.pose(m.link_index("panda_hand").unwrap()).rotation;
    let q = hand.quaternion();
    let expect = nalgebra::Quaternion::new(0.00002, 0.99798, 0.00025, 0.06358);
    let d = (q.coords - expect.coords)
        .norm()
        .min((q.coords + expect.coords).norm());
    assert!(d < 2e-5, "{q:?}");
}

#[test]
fn jacobian_matches_finite_differences() {
    let m = model();
    let site = m.link_index("grip_site").unwrap();
    for seed in 0..5 {
        let q = random_q(&m, seed);
        let kin = m.kinematics(&q);
        let p = kin.pose(site) * Point3::origin();
        let j = m.jacobian(&kin, site, &p);
        let h = 1e-6;
        for d in 0..m.ndof() {
            let mut qp = q.clone();
            qp[d] += h;
            let mut qm = q.clone();
            qm[d] -= h;
            let (kp, km) = (m.kinematics(&qp), m.kinematics(&qm));
            let dp =
                (kp.pose(site).translation.vector - km.pose(site).translation.vector) / (2.0 * h);
            let dr = (kp.pose(site).rotation * km.pose(site).rotation.inverse()).scaled_axis()
                / (2.0 * h);
            for r in 0..3 {
                assert!((j[(r, d)] - dp[r]).abs() < 1e-7, "lin seed {seed} dof {d}");
                assert!(
                    (j[(r + 3, d)] - dr[r]).abs() < 1e-7,
                    "ang seed {seed} dof {d}"
                );
            }
        }
    }
}

#[test]
fn mass_matrix_agrees_with_inverse_dynamics_and_is_positive_definite() {
    let m = model();
    let g0 = Vector3::zeros();
    for seed in 10..15 {
        let q = random_q(&m, seed);
        let kin = m.kinematics(&q);
        let mm = m.mass_matrix(&kin);
        assert!((&mm - mm.transpose()).amax() < 1e-12);
        assert!(mm.clone().cholesky().is_some());
        let mut r = vtlift_rng::Rng::for_purpose(seed, "qdd");
        let qdd: Vec<f64> = (0..9).map(|_| r.normal(0.0, 1.0)).collect();
        let tau = m.inverse_dynamics(&kin, &[0.0; 9], &qdd, &g0);
        let arm: DVector<f64> = DVector::from_iterator(9, (0..9).map(|d| m.armature[d] * qdd[d]));
        let mq = &mm * DVector::from_column_slice(&qdd);
        assert!((mq - (tau + arm)).amax() < 1e-10);
    }
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    let m = model();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let pe = |q: &[f64]| -> f64 {
        m.link_coms(&m.kinematics(q))
            .iter()
            .map(|(mass, c)| mass * 9.81 * c.z)
            .sum()
    };
    for seed in 20..24 {
        let q = random_q(&m, seed);
        let bias = m.bias(&m.kinematics(&q), &[0.0; 9], &g);
        for d in 0..9 {
            let h = 1e-6;
            let mut qp = q.clone();
            qp[d] += h;
            let mut qm = q.clone();
            qm[d] -= h;
            let grad = (pe(&qp) - pe(&qm)) / (2.0 * h);
            assert!(
                (bias[d] - grad).abs() < 1e-6 * (1.0 + grad.abs()),
                "dof {d}: {} vs {grad}",
                bias[d]
            );
        }
    }
}

#[test]
fn coriolis_matches_the_christoffel_form() {
    // Lagrangian mechanics: c(q, q̇) = Ṁ q̇ − ½ [q̇ᵀ ∂M/∂q_i q̇]_i, with ∂M/∂q_i by central
    // differences (truncation error ~1e-10 at h = 1e-5, rounding ~1e-9).
    let m = model();
    let g0 = Vector3::zeros();
    for seed in 30..34 {
        let q = random_q(&m, seed);
        let mut r = vtlift_rng::Rng::for_purpose(seed, "qd");
        let qd: Vec<f64> = (0..9).map(|_| r.normal(0.0, 1.0)).collect();
        let c = m.bias(&m.kinematics(&q), &qd, &g0);
        let h = 1e-5;
        let dm: Vec<DMatrix<f64>> = (0..9)
            .map(|i| {
                let mut qp = q.clone();
                qp[i] += h;
                let mut qm = q.clone();
                qm[i] -= h;
                (m.mass_matrix(&m.kinematics(&qp)) - m.mass_matrix(&m.kinematics(&qm))) / (2.0 * h)
            })
            .collect();
        let v = DVector::from_column_slice(&qd);
        let mdot = dm
            .iter()
            .zip(&qd)
            .fold(DMatrix::zeros(9, 9), |acc, (d, w)| acc + d * *w);
        let mut expect = &mdot * &v;
        for i in 0..9 {
            expect[i] -= 0.5 * v.dot(&(&dm[i] * &v));
        }
        assert!((&c - &expect).amax() < 1e-6, "seed {seed}: {c} vs {expect}");
    }
}
