//! Tests of the MuJoCo 3.3.7 FFI wrapper (`vtlift_sim::mujoco`).
//!
//! The file compiles with or without `--features mujoco`; without it every test is listed as
//! ignored with the reason. With it: `bash scripts/get_mujoco.sh` once, then
//! `cargo test -p vtlift-sim --release --features mujoco --test mujoco_ffi`.

#[cfg(feature = "mujoco")]
mod common {
    pub use vtlift_sim::mujoco::*;

    /// mujoco-ffi.md §5: two free boxes on a plane, 2 ms steps, default contact settings.
    pub const TWO_BOXES: &str = r#"
<mujoco model="two_boxes">
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box_a" pos="0 0 0.1">
      <freejoint/>
      <geom name="box_a" type="box" size="0.1 0.1 0.1" mass="1"/>
    </body>
    <body name="box_b" pos="0.02 0 0.26">
      <freejoint/>
      <geom name="box_b" type="box" size="0.05 0.05 0.05" mass="0.5"/>
    </body>
  </worldbody>
</mujoco>"#;

    /// A 4-dof articulated chain (slide + 3 hinges about different axes) with armature,
    /// off-axis inertias and an end site; no contacts (contype 0), no limits, no damping, so
    /// M·qacc = qfrc_applied + qfrc_actuator − qfrc_bias exactly.
    pub const ARM: &str = r#"
<mujoco model="arm">
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="carriage" pos="0 0 0.5">
      <joint name="slide" type="slide" axis="1 0 0" armature="0.05"/>
      <geom type="box" size="0.1 0.05 0.05" mass="2"/>
      <body name="link1" pos="0 0 0.05">
        <joint name="shoulder" type="hinge" axis="0 0 1" armature="0.1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0.1" size="0.03" mass="1.5"/>
        <body name="link2" pos="0.3 0 0.1" euler="0.3 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" armature="0.02"/>
          <geom type="capsule" fromto="0 0 0 0.25 0.05 0" size="0.025" mass="1"/>
          <body name="link3" pos="0.25 0.05 0">
            <joint name="wrist" type="hinge" axis="1 0 0"/>
            <inertial pos="0.05 0.01 -0.02" quat="0.9 0.1 0.3 0.2" mass="0.4"
                      diaginertia="0.002 0.003 0.004"/>
            <geom type="box" size="0.05 0.02 0.02"/>
            <site name="tip" pos="0.1 0.02 -0.03"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder_motor" joint="shoulder" gear="2"/>
  </actuator>
</mujoco>"#;

    /// Twenty boxes on a floor with a 32 KiB arena: loads, but within the first steps MuJoCo's
    /// stack runs out of memory inside mj_instantiateContact, and MuJoCo 3.3.7 reports that with
    /// `mju_error("mj_stackAlloc: out of memory, stack overflow …")`.
    pub fn tiny_arena_xml() -> String {
        let mut boxes = String::new();
        for i in 0..20 {
            boxes += &format!(
                "<body pos='{} 0 0.1'><freejoint/><geom type='box' size='0.1 0.1 0.1'/></body>",
                i as f64 * 0.19
            );
        }
        format!(
            "<mujoco><size memory='32K'/><worldbody><geom type='plane' size='5 5 .1'/>{boxes}\
             </worldbody></mujoco>"
        )
    }

    pub fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
        assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
    }

    /// (exists, length) of ./MUJOCO_LOG.TXT in the test's working directory (the crate root).
    pub fn log_file_state() -> (bool, u64) {
        match std::fs::metadata("MUJOCO_LOG.TXT") {
            Ok(m) => (true, m.len()),
            Err(_) => (false, 0),
        }
    }

    pub fn assert_no_log_written(before: (bool, u64)) {
        let after = log_file_state();
        assert_eq!(
            before,
            after,
            "MUJOCO_LOG.TXT was created or appended in {:?}",
            std::env::current_dir().unwrap()
        );
        if !before.0 {
            assert!(!std::path::Path::new("MUJOCO_LOG.TXT").exists());
        }
    }

    pub fn arm_state(sim: &mut MjSim) {
        let q = [0.07, 0.4, -0.7, 1.1];
        let v = [0.3, -0.5, 0.8, 0.2];
        let f = [1.0, -0.3, 0.2, 0.05];
        sim.qpos_mut().copy_from_slice(&q);
        sim.qvel_mut().copy_from_slice(&v);
        sim.qfrc_applied_mut().copy_from_slice(&f);
        sim.ctrl_mut()[0] = 0.7;
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn version_is_337() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        assert_eq!(MjSim::version(), (337, 337));
        assert_eq!(MjSim::version_string(), "3.3.7");
        assert_eq!(MUJOCO_VERSION, 337);
    }
}

/// mujoco-ffi.md §5. Tolerances: the summed normals equal the supported weights up to the
/// residual acceleration of the soft contacts still settling after 1 s (≈ 4e-7 N here), so
/// 1e-6 N; the final pose is a deterministic replay of the same arithmetic as the reference
/// run, so 1e-9 m.
#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn two_box_stack_contact_forces() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
        assert_eq!(
            (sim.nq(), sim.nv(), sim.nbody(), sim.ngeom(), sim.njnt()),
            (14, 12, 3, 3, 2)
        );
        assert_eq!(sim.timestep(), 0.002);
        let floor = sim.name_to_id(ObjKind::Geom, "floor").unwrap();
        let ga = sim.name_to_id(ObjKind::Geom, "box_a").unwrap();
        let gb = sim.name_to_id(ObjKind::Geom, "box_b").unwrap();
        let bb = sim.name_to_id(ObjKind::Body, "box_b").unwrap();
        for _ in 0..500 {
            sim.step().unwrap();
        }
        assert_close(sim.time(), 1.0, 1e-12, "time");

        let contacts = sim.contacts();
        assert_eq!(contacts.len(), 8);
        assert_eq!(sim.ncon(), 8);
        let mut n_floor = 0;
        let mut n_ab = 0;
        for c in &contacts {
            assert!(c.dist < -1.4e-4 && c.dist > -1.7e-4, "depth {}", c.dist);
            assert_eq!(c.dim, 3);
            assert!(c.efc_address >= 0);
            assert!(c.force[0] > 0.0);
            // Frame rows are orthonormal.
            for r in 0..3 {
                for s in 0..3 {
                    let dot: f64 = (0..3)
                        .map(|k| c.frame[3 * r + k] * c.frame[3 * s + k])
                        .sum();
                    assert_close(
                        dot,
                        if r == s { 1.0 } else { 0.0 },
                        1e-12,
                        "frame orthonormal",
                    );
                }
            }
            match c.geom {
                [g0, g1] if g0 == floor && g1 == ga => n_floor += 1,
                [g0, g1] if g0 == ga && g1 == gb => n_ab += 1,
                other => panic!("unexpected contact pair {other:?}"),
            }
        }
        assert_eq!((n_floor, n_ab), (4, 4));

        let sum_normal = |a: usize, b: usize| -> f64 {
            contacts
                .iter()
                .filter(|c| c.geom == [a, b])
                .map(|c| c.force[0])
                .sum()
        };
        assert_close(
            sum_normal(floor, ga),
            14.7150,
            1e-6,
            "floor-box_a normal sum",
        );
        assert_close(sum_normal(ga, gb), 4.9050, 1e-6, "box_a-box_b normal sum");

        // World-frame pair forces via frameᵀ·f.
        let p = sim.pair_force(floor, ga);
        assert_eq!(p.count, 4);
        let expect = [0.0, 0.0, 14.7150];
        for k in 0..3 {
            assert_close(p.force[k], expect[k], 1e-6, "floor -> box_a world force");
        }
        let p = sim.pair_force(ga, gb);
        let q = sim.pair_force(gb, ga);
        let expect = [0.0, 0.0, 4.9050];
        for k in 0..3 {
            assert_close(p.force[k], expect[k], 1e-6, "box_a -> box_b world force");
            assert_eq!(q.force[k], -p.force[k], "reverse pair is the negative");
        }
        // The explicit frameᵀ·f of one contact agrees with the helper.
        let c = &contacts[0];
        let mut w = [0.0; 3];
        for k in 0..3 {
            for r in 0..3 {
                w[k] += c.frame[3 * r + k] * c.force[r];
            }
        }
        assert_eq!(w, c.world_force_on_geom1());

        let xb = sim.body_xpos(bb).unwrap();
        let expect = [0.020025612215856, 0.0, 0.24952129396327694];
        for k in 0..3 {
            assert_close(xb[k], expect[k], 1e-9, "box_b final position");
        }
        let qb = sim.body_xquat(bb).unwrap();
        let norm: f64 = qb.iter().map(|x| x * x).sum();
        assert_close(norm, 1.0, 1e-12, "unit quaternion");
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn bad_xml_returns_err_and_process_survives() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let before = log_file_state();
        let err =
            MjSim::from_xml_str("<mujoco><worldbody><bogus/></worldbody></mujoco>").unwrap_err();
        assert!(matches!(err, MjError::Load(_)), "{err:?}");
        assert!(err.to_string().contains("unrecognized"), "{err}");

        // Not XML at all.
        let err = MjSim::from_xml_str("this is not xml").unwrap_err();
        assert!(matches!(err, MjError::Load(_)), "{err:?}");

        // Parses, fails to compile: an actuator on a missing joint.
        let err = MjSim::from_xml_str(
            "<mujoco><worldbody/><actuator><motor joint='nope'/></actuator></mujoco>",
        )
        .unwrap_err();
        assert!(matches!(err, MjError::Load(_)), "{err:?}");
        assert!(err.to_string().contains("nope"), "{err}");

        // Missing file.
        let err = MjSim::from_xml_file("/nonexistent/scene.xml").unwrap_err();
        assert!(matches!(err, MjError::Load(_)), "{err:?}");

        // NUL byte.
        assert!(matches!(
            MjSim::from_xml_str("<mujoco>\0</mujoco>"),
            Err(MjError::InvalidArgument(_))
        ));

        // Still alive, and MuJoCo still works.
        let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
        sim.step().unwrap();
        assert_no_log_written(before);
    }
}

/// Two provable `mju_error` paths of MuJoCo 3.3.7: the stack allocator running out of arena
/// inside `mj_step` (engine_memory.c, `mj_stackAlloc: out of memory`), and `mj_warning` with an
/// invalid type (engine_core_util.c, `invalid warning type`). Both must come back as
/// `MjError::Engine`, leave the process running, and need a reset before stepping again.
#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn mju_error_returns_err_and_process_survives() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let before = log_file_state();

        let mut sim = MjSim::from_xml_str(&tiny_arena_xml()).unwrap();
        let err = sim.step_n(10).unwrap_err();
        match &err {
            MjError::Engine(msg) => assert!(msg.contains("mj_stackAlloc: out of memory"), "{msg}"),
            other => panic!("expected Engine error, got {other:?}"),
        }
        assert!(sim.needs_reset());
        assert_eq!(sim.step(), Err(MjError::NeedsReset));
        assert_eq!(sim.forward(), Err(MjError::NeedsReset));
        assert!(sim.full_mass_matrix().is_err());
        assert!(sim.contacts().is_empty());
        // State arrays stay readable (memory-safe) while poisoned.
        assert_eq!(sim.qpos().len(), sim.nq());
        sim.reset().unwrap();
        assert!(!sim.needs_reset());
        // Same model, same failure: deterministic, and again caught.
        assert!(matches!(sim.step_n(10), Err(MjError::Engine(_))));
        drop(sim);

        let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
        sim.step_n(10).unwrap();
        let err = sim.raise_warning(99, 0).unwrap_err();
        assert_eq!(
            err,
            MjError::Engine("mj_warning: invalid warning type 99".into())
        );
        assert!(sim.needs_reset());
        sim.reset().unwrap();
        assert_eq!(sim.time(), 0.0);
        sim.step_n(500).unwrap();
        let bb = sim.name_to_id(ObjKind::Body, "box_b").unwrap();
        assert_close(
            sim.body_xpos(bb).unwrap()[2],
            0.24952129396327694,
            1e-9,
            "after reset",
        );

        // Errors on one thread do not leak into another thread's sim.
        let h = std::thread::spawn(|| {
            let mut s = MjSim::from_xml_str(TWO_BOXES).unwrap();
            s.step_n(5).map(|_| s.time())
        });
        assert_close(h.join().unwrap().unwrap(), 0.01, 1e-15, "other thread");
        assert_no_log_written(before);
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn warnings_go_to_stderr_not_to_a_log_file() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let before = log_file_state();
        let n0 = MjSim::thread_warning_counter();
        let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
        sim.step_n(3).unwrap();
        sim.qpos_mut()[2] = f64::NAN;
        sim.step().unwrap();
        // MuJoCo detects the NaN, warns and resets the data (warning counts survive the reset).
        assert_eq!(sim.warning_count(MjWarning::BadQpos), 1);
        assert!(
            MjSim::last_warning().contains("QPOS"),
            "{}",
            MjSim::last_warning()
        );
        assert_eq!(MjSim::thread_warning_counter(), n0 + 1);
        assert!(sim.qpos().iter().all(|x| x.is_finite()));
        // Counts only the first occurrence in stderr, counts all in warning_count.
        sim.qvel_mut()[0] = f64::INFINITY;
        sim.step().unwrap();
        assert_eq!(sim.warning_count(MjWarning::BadQvel), 1);
        // Arena overflow warning in the tiny-arena scene at 16 KiB (contacts dropped).
        let xml = tiny_arena_xml().replace("32K", "16K");
        let mut small = MjSim::from_xml_str(&xml).unwrap();
        small.step().unwrap();
        assert!(small.warning_count(MjWarning::ContactFull) >= 1);
        assert_no_log_written(before);
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn four_threads_give_bit_identical_trajectories() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        fn run() -> Vec<u64> {
            let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
            // A push, so the trajectory involves sliding friction too.
            sim.qvel_mut()[6] = 0.3;
            sim.qvel_mut()[1] = -0.2;
            let mut out = Vec::new();
            for _ in 0..500 {
                sim.step().unwrap();
                out.extend(sim.qpos().iter().map(|x| x.to_bits()));
                out.extend(
                    sim.contacts()
                        .iter()
                        .flat_map(|c| c.force)
                        .map(f64::to_bits),
                );
            }
            out
        }
        let reference = run();
        let handles: Vec<_> = (0..4).map(|_| std::thread::spawn(run)).collect();
        for h in handles {
            let t = h.join().unwrap();
            assert_eq!(t.len(), reference.len());
            assert!(t == reference, "trajectory differs between threads");
        }
        // MjSim is Send: build here, step elsewhere.
        let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
        let t = std::thread::spawn(move || {
            sim.step_n(10).unwrap();
            sim.time()
        })
        .join()
        .unwrap();
        assert_close(t, 0.02, 1e-15, "moved sim");
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn full_mass_matrix_is_symmetric_and_consistent_with_dynamics() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let mut sim = MjSim::from_xml_str(ARM).unwrap();
        let nv = sim.nv();
        assert_eq!((sim.nq(), nv, sim.nu()), (4, 4, 1));
        arm_state(&mut sim);
        sim.forward().unwrap();
        let m = sim.full_mass_matrix().unwrap();
        assert_eq!(m.len(), nv * nv);
        let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for i in 0..nv {
            assert!(m[i * nv + i] > 0.0);
            for j in 0..nv {
                assert_close(m[i * nv + j], m[j * nv + i], 1e-14 * scale, "M symmetric");
            }
        }
        // M·qacc = qfrc_applied + qfrc_actuator + qfrc_passive − qfrc_bias (+ qfrc_constraint = 0).
        let qacc = sim.qacc().to_vec();
        let rhs: Vec<f64> = (0..nv)
            .map(|i| {
                sim.qfrc_applied()[i]
                    + sim.data_f64(DataArray::QfrcActuator)[i]
                    + sim.data_f64(DataArray::QfrcPassive)[i]
                    - sim.qfrc_bias()[i]
            })
            .collect();
        assert!(sim
            .data_f64(DataArray::QfrcConstraint)
            .iter()
            .all(|x| *x == 0.0));
        let mq = sim.mul_mass_matrix(&qacc).unwrap();
        for i in 0..nv {
            let dense: f64 = (0..nv).map(|j| m[i * nv + j] * qacc[j]).sum();
            let tol = 1e-10 * (1.0 + rhs[i].abs());
            assert_close(dense, rhs[i], tol, "M·qacc = qfrc");
            assert_close(dense, mq[i], tol, "mj_fullM vs mj_mulM");
        }
        // The actuator term is gear · ctrl on the shoulder dof.
        let shoulder = sim.name_to_id(ObjKind::Joint, "shoulder").unwrap();
        let dof = sim.jnt_dofadr(shoulder).unwrap();
        assert_close(
            sim.data_f64(DataArray::QfrcActuator)[dof],
            2.0 * 0.7,
            1e-15,
            "gear",
        );
        assert_close(sim.actuator_force()[0], 0.7, 1e-15, "actuator force");

        // Armature is on the diagonal of M: M(armature) − M(0) = diag(armature).
        let arm = sim.model_f64(ModelArray::DofArmature).to_vec();
        assert_eq!(arm, vec![0.05, 0.1, 0.02, 0.0]);
        sim.model_f64_mut(ModelArray::DofArmature).fill(0.0);
        sim.forward().unwrap();
        let m0 = sim.full_mass_matrix().unwrap();
        for i in 0..nv {
            for j in 0..nv {
                let d = if i == j { arm[i] } else { 0.0 };
                assert_close(
                    m[i * nv + j] - m0[i * nv + j],
                    d,
                    1e-12,
                    "armature on diagonal",
                );
            }
        }
    }
}

/// Central differences with h = 1e-6 have truncation error O(h²·|q'''|) ≈ 1e-12 and round-off
/// ≈ ε·|x|/h ≈ 1e-10, so 1e-8 is a safe bound for an exact Jacobian.
#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn jac_site_matches_finite_differences() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let mut sim = MjSim::from_xml_str(ARM).unwrap();
        let nv = sim.nv();
        let tip = sim.name_to_id(ObjKind::Site, "tip").unwrap();
        arm_state(&mut sim);
        sim.forward().unwrap();
        let (jacp, jacr) = sim.jac_site(tip).unwrap();
        assert_eq!((jacp.len(), jacr.len()), (3 * nv, 3 * nv));
        let q0 = sim.qpos().to_vec();
        let h = 1e-6;
        for j in 0..nv {
            // All joints are 1-dof here, so qpos index = dof index.
            let mut probe = |d: f64| {
                let mut q = q0.clone();
                q[j] += d;
                sim.qpos_mut().copy_from_slice(&q);
                sim.kinematics().unwrap();
                (sim.site_xpos(tip).unwrap(), sim.site_xmat(tip).unwrap())
            };
            let (pp, rp) = probe(h);
            let (pm, rm) = probe(-h);
            for k in 0..3 {
                let fd = (pp[k] - pm[k]) / (2.0 * h);
                assert_close(jacp[k * nv + j], fd, 1e-8, "jacp");
            }
            // Angular velocity from dR: [w]× ≈ (R+ − R−)/(2h) · R0ᵀ; use R+·R−ᵀ ≈ I + 2h[w]×.
            let mut dr = [0.0; 9];
            for a in 0..3 {
                for b in 0..3 {
                    dr[3 * a + b] = (0..3).map(|k| rp[3 * a + k] * rm[3 * b + k]).sum::<f64>();
                }
            }
            let w = [
                (dr[7] - dr[5]) / (4.0 * h),
                (dr[2] - dr[6]) / (4.0 * h),
                (dr[3] - dr[1]) / (4.0 * h),
            ];
            for k in 0..3 {
                assert_close(jacr[k * nv + j], w[k], 1e-8, "jacr");
            }
        }
        // Out of range → Err, not UB.
        assert!(matches!(
            sim.jac_site(99),
            Err(MjError::BadId {
                kind: ObjKind::Site,
                ..
            })
        ));
        // The body Jacobian of the site's body has the same rotational part.
        let body = sim.site_bodyid(tip).unwrap();
        sim.qpos_mut().copy_from_slice(&q0);
        sim.kinematics().unwrap();
        let (_, jr_body) = sim.jac_body(body).unwrap();
        for (a, b) in jr_body.iter().zip(&jacr) {
            assert_close(*a, *b, 1e-12, "jacr body vs site");
        }
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn names_ids_and_bounds_are_safe() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let sim = MjSim::from_xml_str(ARM).unwrap();
        for (kind, name) in [
            (ObjKind::Body, "link2"),
            (ObjKind::Joint, "elbow"),
            (ObjKind::Site, "tip"),
            (ObjKind::Actuator, "shoulder_motor"),
        ] {
            let id = sim.name_to_id(kind, name).unwrap();
            assert_eq!(sim.id_to_name(kind, id), name);
        }
        assert_eq!(sim.name_to_id(ObjKind::Body, "nope"), None);
        assert_eq!(
            sim.name_to_id(ObjKind::Body, "link"),
            None,
            "no prefix match"
        );
        assert_eq!(sim.name_to_id(ObjKind::Body, "li\0nk2"), None);
        // Unnamed geoms and out-of-range ids give "", never UB.
        assert_eq!(sim.id_to_name(ObjKind::Geom, 0), "");
        assert_eq!(sim.id_to_name(ObjKind::Body, 0), "world");
        assert_eq!(sim.id_to_name(ObjKind::Body, 1000), "");
        assert_eq!(sim.id_to_name(ObjKind::Body, usize::MAX), "");
        assert_eq!(sim.id_to_name(ObjKind::Key, 0), "");
        // Joint addresses.
        let elbow = sim.name_to_id(ObjKind::Joint, "elbow").unwrap();
        assert_eq!(
            (
                sim.jnt_qposadr(elbow).unwrap(),
                sim.jnt_dofadr(elbow).unwrap()
            ),
            (2, 2)
        );
        assert_eq!(sim.jnt_type(elbow).unwrap(), 3);
        assert!(sim.jnt_qposadr(4).is_err());
        // Out-of-range ids on every accessor.
        let n = sim.nbody();
        assert_eq!(
            sim.body_xpos(n),
            Err(MjError::BadId {
                kind: ObjKind::Body,
                id: n,
                count: n
            })
        );
        assert!(sim.body_xquat(n).is_err());
        assert!(sim.body_xmat(usize::MAX).is_err());
        assert!(sim.body_cvel(n).is_err());
        assert!(sim.geom_xpos(sim.ngeom()).is_err());
        assert!(sim.geom_xmat(sim.ngeom()).is_err());
        assert!(sim.site_xpos(1).is_err());
        assert!(sim.site_xmat(1).is_err());
        assert!(sim.body_mass(n).is_err());
        assert!(sim.actuator_forcerange(1).is_err());
        assert!(sim.object_velocity(ObjKind::Body, n, false).is_err());
        assert!(sim.object_velocity(ObjKind::Joint, 0, false).is_err());
        assert_eq!(sim.pair_force(1000, 2000).count, 0);
        // Empty arrays are empty slices (no NULL-pointer slices).
        assert!(sim.act().is_empty());
        assert!(sim.sensordata().is_empty());
        assert!(sim.data_f64(DataArray::EfcForce).is_empty());
        assert_eq!(sim.qpos().len(), 4);
        assert_eq!(sim.data_f64(DataArray::Xpos).len(), 3 * n);
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn step1_step2_equals_step() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let mut a = MjSim::from_xml_str(ARM).unwrap();
        let mut b = MjSim::from_xml_str(ARM).unwrap();
        for i in 0..200 {
            let u = (i as f64 * 0.05).sin();
            a.ctrl_mut()[0] = u;
            a.step().unwrap();
            b.step1().unwrap();
            b.ctrl_mut()[0] = u;
            b.step2().unwrap();
        }
        assert_eq!(a.qpos(), b.qpos());
        assert_eq!(a.qvel(), b.qvel());
        assert_eq!(a.time(), b.time());
    }
}

#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn model_parameter_setters() {
    #[cfg(feature = "mujoco")]
    {
        use common::*;
        let mut sim = MjSim::from_xml_str(TWO_BOXES).unwrap();
        let ba = sim.name_to_id(ObjKind::Body, "box_a").unwrap();
        let bb = sim.name_to_id(ObjKind::Body, "box_b").unwrap();
        let ga = sim.name_to_id(ObjKind::Geom, "box_a").unwrap();
        let gb = sim.name_to_id(ObjKind::Geom, "box_b").unwrap();
        let floor = sim.name_to_id(ObjKind::Geom, "floor").unwrap();

        assert_eq!(sim.body_mass(bb).unwrap(), 0.5);
        sim.set_body_mass(bb, 0.8).unwrap();
        let i = sim.body_inertia(bb).unwrap();
        sim.set_body_inertia(bb, [i[0] * 1.6, i[1] * 1.6, i[2] * 1.6])
            .unwrap();
        sim.set_body_ipos(ba, [0.0, 0.0, 0.0]).unwrap();
        sim.set_const().unwrap();
        assert_close(
            sim.model_f64(ModelArray::BodySubtreemass)[bb],
            0.8,
            1e-15,
            "subtree mass",
        );
        assert_eq!(sim.body_mass(bb).unwrap(), 0.8);
        assert!(sim.set_body_mass(bb, -1.0).is_err());
        assert!(sim.set_body_mass(bb, f64::NAN).is_err());
        assert!(sim.set_body_inertia(bb, [1.0, f64::INFINITY, 1.0]).is_err());

        sim.set_geom_friction(ga, [0.7, 0.01, 0.001]).unwrap();
        assert_eq!(sim.geom_friction(ga).unwrap(), [0.7, 0.01, 0.001]);
        assert!(sim.set_geom_friction(ga, [-0.1, 0.0, 0.0]).is_err());

        // Bigger box_b: rbound / aabb follow, and it now rests higher.
        sim.set_geom_size(gb, [0.06, 0.06, 0.06]).unwrap();
        assert_eq!(sim.geom_size(gb).unwrap(), [0.06, 0.06, 0.06]);
        assert_close(
            sim.model_f64(ModelArray::GeomRbound)[gb],
            0.06 * 3f64.sqrt(),
            1e-15,
            "rbound",
        );
        assert_eq!(
            &sim.model_f64(ModelArray::GeomAabb)[6 * gb..6 * gb + 6],
            &[0.0, 0.0, 0.0, 0.06, 0.06, 0.06]
        );
        sim.set_geom_size(floor, [2.0, 2.0, 0.1]).unwrap();

        sim.set_opt_timestep(0.001).unwrap();
        assert_eq!(sim.timestep(), 0.001);
        assert!(sim.set_opt_timestep(0.0).is_err());
        sim.set_gravity([0.0, 0.0, -9.81]).unwrap();

        sim.reset().unwrap();
        sim.step_n(1000).unwrap();
        sim.forward().unwrap();
        let z = sim.body_xpos(bb).unwrap()[2];
        assert!(
            (z - (0.2 + 0.06)).abs() < 1e-3,
            "box_b rests on box_a: z = {z}"
        );
        let p = sim.pair_force(ga, gb);
        assert_close(p.force[2], 0.8 * 9.81, 1e-4, "heavier box_b weight");

        // Actuator force range: clamp the shoulder motor of the arm.
        let mut arm = MjSim::from_xml_str(ARM).unwrap();
        assert!(!arm.actuator_forcelimited(0).unwrap());
        arm.set_actuator_forcerange(0, -0.25, 0.25).unwrap();
        assert!(arm.actuator_forcelimited(0).unwrap());
        assert_eq!(arm.actuator_forcerange(0).unwrap(), (-0.25, 0.25));
        assert!(arm.set_actuator_forcerange(0, 1.0, -1.0).is_err());
        arm.ctrl_mut()[0] = 3.0;
        arm.forward().unwrap();
        assert_eq!(arm.actuator_force()[0], 0.25);
        assert_eq!(arm.actuator_ctrlrange(0).unwrap(), (0.0, 0.0));

        // Body velocity of a falling box: linear z velocity ≈ −g·t.
        let mut s = MjSim::from_xml_str(TWO_BOXES).unwrap();
        s.qpos_mut()[2] = 1.0; // box_a up high
        s.qpos_mut()[9] = 2.0; // box_b higher
        s.step_n(50).unwrap();
        s.forward().unwrap();
        let v = s.object_velocity(ObjKind::Body, ba, false).unwrap();
        assert_close(
            v[5],
            s.qvel()[2],
            1e-12,
            "object velocity = free-joint velocity",
        );
        assert_close(v[5], -9.81 * 0.1, 1e-9, "free fall");
        let _ = s.body_cvel(ba).unwrap();
    }
}
