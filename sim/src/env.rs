//! `LiftEnv`: the study's environment. 150 actions at 20 Hz, 151 observations.
//!
//! Each observation carries the policy inputs (RGB, tactile, proprioception) and the privileged
//! quantities the protocol records (height, support, contacts, box pose, …). Policies see only
//! [`Observation::policy_view`]. Rendering is optional and never touches the physics.
use crate::backend::Partner;
use crate::condition::Condition;
use crate::error::{check_finite, Result, SimError};
use crate::protocol::{self, script::Script};
use crate::render::Renderer;
use crate::sim::{Sim, Snapshot, Substep};
use crate::{scene, view};
use serde::{Deserialize, Serialize};

/// Side of the square camera image (pixels).
pub const IMAGE_SIZE: usize = 64;
/// Bytes of one RGB image.
pub const IMAGE_BYTES: usize = IMAGE_SIZE * IMAGE_SIZE * 3;
/// Support-force threshold of the `support` flag (N).
pub const SUPPORT_THRESHOLD_N: f64 = 0.02;
/// robosuite Lift success: box centre above the table top by this much (m).
pub const NATIVE_SUCCESS_DZ_M: f64 = 0.04;
/// Slip: relative downward velocity of the box w.r.t. the grip site above this (m/s).
pub const SLIP_SPEED_M_S: f64 = 0.015;

/// One observation (after `i` actions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Observation index i (0..=150).
    pub i: usize,
    /// Camera image, 64 × 64 × 3 bytes, row 0 at the top (`None` when rendering is off).
    #[serde(skip)]
    pub rgb: Option<Vec<u8>>,
    /// `[F1_normal, F1_t1, F1_t2, F2_normal, F2_t1, F2_t2]` (N), see [`crate::tactile`].
    pub tactile: [f64; 6],
    /// Grip-site position (m, world), hand quaternion xyzw (robosuite `robot0_eef_quat`), finger
    /// joint positions (m).
    pub proprio: [f64; 9],
    /// Box centre height above its initial centre (m). Privileged.
    pub height: f64,
    /// Whether the table supports the box (support force > 0.02 N). Privileged.
    pub support: bool,
    /// Upward force of the table on the box (N). Privileged.
    pub support_force: f64,
    /// Per-finger contact with the box.
    pub contact: [bool; 2],
    /// World-z force on the box from each finger (N). Privileged.
    pub vertical_contact_force: [f64; 2],
    /// Box position (m) and quaternion xyzw, world. Privileged.
    pub cube_pose: [f64; 7],
    /// Box angular (rad/s) then linear (m/s) velocity, world. Privileged.
    pub cube_velocity: [f64; 6],
    /// Finger contact while the box moves down relative to the grip site faster than 0.015 m/s.
    pub slip: bool,
    /// robosuite Lift success (box centre above 0.84 m).
    pub success: bool,
    /// Both fingers touch the box (robosuite's grasp check).
    pub grasp: bool,
    /// Phase of action i (see [`protocol::phase`]).
    pub phase: u8,
    /// Per-finger maximum normal force over the substeps of action i − 1 (N; zero at i = 0).
    pub substep_normal_peak: [f64; 2],
    /// Time i · 0.05 s.
    pub time: f64,
    /// robosuite's shaped Lift reward of action i − 1 (0 at i = 0).
    pub reward: f64,
}

/// What a policy may see of an observation.
#[derive(Clone, Copy, Debug)]
pub struct PolicyView<'a> {
    /// Camera image (64 × 64 × 3, row 0 on top), if rendered.
    pub rgb: Option<&'a [u8]>,
    /// Tactile reading (N).
    pub tactile: &'a [f64; 6],
    /// Proprioception.
    pub proprio: &'a [f64; 9],
}

impl Observation {
    /// The policy's part of this observation.
    pub fn policy_view(&self) -> PolicyView<'_> {
        PolicyView {
            rgb: self.rgb.as_deref(),
            tactile: &self.tactile,
            proprio: &self.proprio,
        }
    }

    /// Grip-site position (m).
    pub fn eef(&self) -> [f64; 3] {
        [self.proprio[0], self.proprio[1], self.proprio[2]]
    }
}

/// The environment.
pub struct LiftEnv {
    sim: Sim,
    renderer: Option<Renderer>,
    /// The teaching close-up ([`LiftEnv::set_teaching_view`]); its camera is placed at reset.
    teacher: Option<Renderer>,
    teaching: bool,
    scene_buf: Vec<crate::render::Primitive>,
    statics: Vec<crate::render::Primitive>,
    condition: Option<Condition>,
    script: Option<Script>,
    t: usize,
    prev_rel_z: f64,
    lite_observations: bool,
}

impl LiftEnv {
    /// An environment on `backend` (a [`BackendKind`](crate::backend::BackendKind) or an [`Engine`](crate::backend::Engine)
    /// with settings); `render` turns the camera on.
    pub fn new(backend: impl Into<crate::backend::Engine>, render: bool) -> Result<Self> {
        Ok(Self::with_sim(Sim::new(backend)?, render))
    }

    /// An environment around an existing simulator.
    pub fn with_sim(sim: Sim, render: bool) -> Self {
        LiftEnv {
            sim,
            renderer: render.then(|| Renderer::new(view::study_camera())),
            teacher: None,
            teaching: false,
            scene_buf: Vec::new(),
            statics: view::static_primitives(),
            condition: None,
            script: None,
            t: 0,
            prev_rel_z: 0.0,
            lite_observations: true,
        }
    }

    /// Observations as robosuite's `lite_physics` makes them (on: the default, robosuite
    /// 1.5.1's default and so the study's, and what behaviour version 3 records) or of the
    /// current state (off; behaviour versions 1 and 2): with it on, everything an
    /// observation derives from body positions or velocities — the grip-site and hand pose,
    /// the box pose, velocity and height, slip, success, the reward and the camera image —
    /// comes from the state before the action's last substep ([`Sim::before_last_substep`]);
    /// the finger joint positions and the tactile reading are current, as in robosuite. The
    /// OSC is unaffected (robosuite's `mj_step1` refreshes its inputs every substep). What
    /// the choice moves: `sim/CALIBRATION.md`, "How sensitive the outcomes are".
    pub fn set_lite_observations(&mut self, on: bool) {
        self.lite_observations = on;
    }

    /// The state observations are made of (see [`Self::set_lite_observations`]).
    fn observed(&self) -> Snapshot {
        match (self.lite_observations, self.sim.before_last_substep()) {
            (true, Some(s)) => *s,
            _ => self.sim.snapshot(),
        }
    }

    /// Whether the camera is on.
    pub fn renders(&self) -> bool {
        self.renderer.is_some()
    }

    /// Turns the camera on or off (physics is unaffected either way).
    pub fn set_render(&mut self, on: bool) {
        if on && self.renderer.is_none() {
            self.renderer = Some(Renderer::new(view::study_camera()));
        } else if !on {
            self.renderer = None;
        }
    }

    /// Turns the teaching close-up on or off ([`LiftEnv::render_teaching`]; physics is
    /// unaffected). It takes effect at the next reset, which places its camera.
    pub fn set_teaching_view(&mut self, on: bool) {
        self.teaching = on;
        self.teacher = None;
    }

    /// Resets to `condition` and returns obs\[0\].
    pub fn reset(&mut self, condition: &Condition) -> Result<Observation> {
        self.sim.reset(condition)?;
        self.teacher = self.teaching.then(|| {
            let [p1, p2] = self.sim.pad_centres();
            let start = self.sim.backend().cube_pose().translation.vector;
            Renderer::new(view::teaching_camera(&start, &(p2 - p1).normalize()))
        });
        self.condition = Some(condition.clone());
        self.script = Some(Script::new(condition));
        self.t = 0;
        self.prev_rel_z = self.rel_z();
        Ok(self.observe(0.0))
    }

    fn rel_z(&self) -> f64 {
        let s = self.observed();
        s.cube_pose.translation.vector.z - self.sim.grip_site_pose_at(&s.qpos).translation.vector.z
    }

    /// Actions executed so far (the index of the next action).
    pub fn t(&self) -> usize {
        self.t
    }

    /// The condition of the episode.
    pub fn condition(&self) -> Option<&Condition> {
        self.condition.as_ref()
    }

    /// The simulator.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulator, mutable (experiments only: it bypasses the protocol).
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The scripted action for the next step given the latest observation (privileged: it
    /// uses the true initial box pose). Every method calls it each step to keep its noise
    /// stream aligned.
    pub fn script_action(&self, obs: &Observation) -> [f64; 7] {
        self.script
            .as_ref()
            .expect("reset first")
            .action(self.t, &obs.eef())
    }

    /// Executes one action and returns the next observation.
    pub fn step(&mut self, action: &[f64; 7]) -> Result<Observation> {
        self.step_with(action, |_| {})
    }

    /// As [`Self::step`], calling `on_substep` after every 0.002 s substep.
    pub fn step_with(
        &mut self,
        action: &[f64; 7],
        on_substep: impl FnMut(&Substep),
    ) -> Result<Observation> {
        if self.condition.is_none() {
            return Err(SimError::Data {
                origin: "LiftEnv".into(),
                message: "step before reset".into(),
            });
        }
        if self.t >= protocol::HORIZON {
            return Err(SimError::Data {
                origin: "LiftEnv".into(),
                message: format!("episode is over after {} actions", protocol::HORIZON),
            });
        }
        check_finite("action", action)?;
        self.sim.step_action(action, on_substep)?;
        self.t += 1;
        let s = self.observed();
        let eef = self.sim.grip_site_pose_at(&s.qpos).translation.vector;
        let cube = s.cube_pose.translation.vector;
        let reward = self.native_reward(&eef, &cube);
        Ok(self.observe(reward))
    }

    fn native_reward(&self, eef: &nalgebra::Vector3<f64>, cube: &nalgebra::Vector3<f64>) -> f64 {
        if cube.z > scene::TABLE_TOP_Z + NATIVE_SUCCESS_DZ_M {
            return 1.0;
        }
        let d = (eef - cube).norm();
        let grasp = self.grasp();
        (1.0 - (10.0 * d).tanh() + if grasp { 0.25 } else { 0.0 }) / 2.25
    }

    fn grasp(&self) -> bool {
        let mut touch = [false; 2];
        for c in self.sim.contacts() {
            if let Partner::Finger(k) = c.partner {
                touch[k as usize] = true;
            }
        }
        touch[0] && touch[1]
    }

    /// Fills `scene_buf` with the current scene (statics, robot, box); false before a reset.
    fn fill_scene(&mut self) -> bool {
        let Some(cond) = self.condition.as_ref() else {
            return false;
        };
        let s = self.observed();
        self.scene_buf.clear();
        self.scene_buf.extend_from_slice(&self.statics);
        let kin = self.sim.model().kinematics(&s.qpos);
        view::push_robot(self.sim.model(), &kin, &mut self.scene_buf);
        self.scene_buf.push(view::cube_primitive(cond, s.cube_pose));
        true
    }

    /// Renders the current scene (64 × 64 RGB, row 0 on top) if the camera is on.
    pub fn render(&mut self) -> Option<Vec<u8>> {
        if self.renderer.is_none() || !self.fill_scene() {
            return None;
        }
        let renderer = self.renderer.as_mut()?;
        Some(renderer.render(&self.scene_buf).rgb)
    }

    /// The teaching close-up of the current state ([`view::TEACHING_SIZE`]² RGB, row 0 on
    /// top) with each finger's normal and friction force on the box drawn as arrows
    /// ([`view::draw_force_arrows`]), if the teaching view is on.
    pub fn render_teaching(&mut self) -> Option<Vec<u8>> {
        if self.teacher.is_none() || !self.fill_scene() {
            return None;
        }
        let teacher = self.teacher.as_mut()?;
        let mut img = teacher.render(&self.scene_buf);
        let pads = self.sim.pad_centres();
        view::draw_force_arrows(&mut img, teacher, &pads, &self.sim.tactile().values);
        Some(img.rgb)
    }

    fn observe(&mut self, reward: f64) -> Observation {
        let i = self.t;
        let rgb = self.render();
        let seen = self.observed();
        let sim = &self.sim;
        let tac = *sim.tactile();
        let kin = sim.model().kinematics(&seen.qpos);
        let site = kin
            .pose(
                sim.model()
                    .link_index(scene::GRIP_SITE_LINK)
                    .expect("checked"),
            )
            .translation
            .vector;
        let hand = kin
            .pose(sim.model().link_index(scene::HAND_LINK).expect("checked"))
            .rotation;
        let q = sim.backend().qpos();
        let hq = hand.quaternion().coords; // (x, y, z, w)
        let proprio = [site.x, site.y, site.z, hq.x, hq.y, hq.z, hq.w, q[7], q[8]];
        let cube = seen.cube_pose;
        let cq = cube.rotation.quaternion().coords;
        let c = cube.translation.vector;
        let (w, v) = seen.cube_velocity;
        let rel = c.z - site.z;
        let slip = i > 0
            && (tac.contact[0] || tac.contact[1])
            && (rel - self.prev_rel_z) / scene::CONTROL_DT_S < -SLIP_SPEED_M_S;
        self.prev_rel_z = rel;
        Observation {
            i,
            rgb,
            tactile: tac.values,
            proprio,
            height: c.z - self.condition.as_ref().map_or(0.0, |c| c.cube_init[2]),
            support: tac.support_force > SUPPORT_THRESHOLD_N,
            support_force: tac.support_force,
            contact: tac.contact,
            vertical_contact_force: tac.vertical_force,
            cube_pose: [c.x, c.y, c.z, cq.x, cq.y, cq.z, cq.w],
            cube_velocity: [w.x, w.y, w.z, v.x, v.y, v.z],
            slip,
            success: c.z > scene::TABLE_TOP_Z + NATIVE_SUCCESS_DZ_M,
            grasp: self.grasp(),
            phase: protocol::phase(i),
            substep_normal_peak: if i == 0 { [0.0; 2] } else { sim.substep_peak() },
            time: i as f64 * scene::CONTROL_DT_S,
            reward,
        }
    }
}
