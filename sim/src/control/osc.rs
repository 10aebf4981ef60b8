//! robosuite 1.5.1's OSC_POSE operational-space controller, on our robot model.
//!
//! Per action ([`Osc::set_goal_delta`]): the 6-D input is clipped to [−1, 1] and scaled to
//! ±0.05 m and ±0.5 rad; the goal is the *current* grip-site pose moved by that delta
//! (robosuite's "achieved" goal update: a zero action re-targets the current pose). Per
//! 0.002 s substep ([`Osc::torques`]), with fresh M, J and bias:
//!
//! τ = J_pᵀ Λ_p (kp e_p − kd v) + J_rᵀ Λ_r (kp e_r − kd ω) + bias + Nᵀ M (kn (q₀ − q) − dn q̇),
//!
//! with Λ_p = (J_p M⁻¹ J_pᵀ)⁺, Λ_r = (J_r M⁻¹ J_rᵀ)⁺ (decoupled position/orientation),
//! e_r = ½ Σᵢ (r_cur,i × r_des,i) over rotation-matrix columns, N = I − J̄ J with
//! J̄ = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁺, kp = 150, kd = 2 √kp ζ (ζ = 1), kn = 10, dn = 2 √kn, and q₀ the
//! arm configuration at reset; τ is clipped to the joint effort limits (±80 / ±12 N m).
//! M is the 7 × 7 arm block of the full mass matrix (with armature) and bias the arm part of
//! gravity + Coriolis (MuJoCo `qfrc_bias`), both over the whole tree including the fingers.
//!
//! # Why nalgebra and not faer
//! The torques' bits decide every trajectory, recording and golden hash, and with nalgebra's
//! fixed-size scalar loops (one sum order, no fused multiply-add) they are the same on every
//! x86-64 machine: a carried run re-records byte for byte on another CPU, and CI's pins hold
//! on any runner. faer picks its small-product kernels at run time: a matrix-vector product
//! through a row-major view is a dot product reduced across SIMD lanes, so its rounding
//! depends on the lane count (AVX2, NEON, none; AVX-512 with faer's `nightly` feature), and
//! matrix products are fused multiply-add chains. At these sizes faer is no faster either
//! (7 × 7 by 7 × 6: 55 ns against nalgebra's 47 on an AMD EPYC Zen 5).
//! `cargo run --release -p vtlift-sim --example faer_small_products` measures both on the
//! machine it runs on (issue 23).
use crate::robot::{Kinematics, RobotModel};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Rotation3, SMatrix, SVector, Vector3};

/// Gains and limits of the controller (robosuite defaults).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OscParams {
    /// Stiffness of position and orientation (1/s²; default 150).
    pub kp: f64,
    /// Damping ratio (default 1).
    pub damping_ratio: f64,
    /// Null-space stiffness toward the reset posture (default 10).
    pub null_kp: f64,
    /// Delta per unit action: position (m; default 0.05) and orientation (rad; default 0.5).
    pub output_max: [f64; 2],
}

impl Default for OscParams {
    fn default() -> Self {
        OscParams {
            kp: 150.0,
            damping_ratio: 1.0,
            null_kp: 10.0,
            output_max: [0.05, 0.5],
        }
    }
}

type M7 = SMatrix<f64, 7, 7>;
type J67 = SMatrix<f64, 6, 7>;
type V7 = SVector<f64, 7>;

/// Moore–Penrose pseudo-inverse with NumPy's default cut-off (1e-15 × largest singular value).
fn pinv<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let d = DMatrix::from_fn(N, N, |r, c| m[(r, c)]);
    let svd = d.svd(true, true);
    let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
    let smax = svd.singular_values.max();
    let mut out = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        let s = svd.singular_values[i];
        if s > 1e-15 * smax {
            for r in 0..N {
                for c in 0..N {
                    out[(r, c)] += vt[(i, r)] * u[(c, i)] / s;
                }
            }
        }
    }
    out
}

/// Inverse of a symmetric positive semi-definite matrix: Cholesky when it is positive definite
/// (away from singularities, where it equals the pseudo-inverse), else the pseudo-inverse.
fn spd_inverse<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N>
where
    nalgebra::Const<N>: nalgebra::DimMin<nalgebra::Const<N>, Output = nalgebra::Const<N>>,
{
    match m.cholesky() {
        Some(c) if c.l_dirty().diagonal().min() > 1e-9 * m.diagonal().max().sqrt() => c.inverse(),
        _ => pinv(m),
    }
}

/// robosuite's orientation error between desired and current rotation matrices (world).
pub fn orientation_error(desired: &Matrix3<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    let mut e = Vector3::zeros();
    for i in 0..3 {
        e += current.column(i).cross(&desired.column(i));
    }
    0.5 * e
}

/// The operational-space controller's state: goal pose and null-space posture.
#[derive(Clone, Debug)]
pub struct Osc {
    params: OscParams,
    site_link: usize,
    goal_pos: Vector3<f64>,
    goal_rot: Matrix3<f64>,
    q_null: [f64; 7],
    effort: [f64; 7],
}

impl Osc {
    /// A controller for the grip site link of `model`, pulling the null space toward `q_null`.
    pub fn new(model: &RobotModel, site_link: usize, q_null: [f64; 7], params: OscParams) -> Self {
        let mut effort = [0.0; 7];
        for (d, e) in effort.iter_mut().enumerate() {
            *e = model.dof_joint(d).effort;
        }
        Osc {
            params,
            site_link,
            goal_pos: Vector3::zeros(),
            goal_rot: Matrix3::identity(),
            q_null,
            effort,
        }
    }

    /// The gains.
    pub fn params(&self) -> &OscParams {
        &self.params
    }

    /// The current goal (position m, rotation), world frame.
    pub fn goal(&self) -> (Vector3<f64>, Matrix3<f64>) {
        (self.goal_pos, self.goal_rot)
    }

    /// Sets an absolute goal pose for the grip site.
    pub fn set_goal_pose(&mut self, pos: Vector3<f64>, rot: Matrix3<f64>) {
        self.goal_pos = pos;
        self.goal_rot = rot;
    }

    /// One action's goal update from a 6-D delta (dx, dy, dz, dax, day, daz) in action units
    /// (clipped to [−1, 1]) relative to the current grip-site pose.
    pub fn set_goal_delta(&mut self, delta: &[f64; 6], site: &Isometry3<f64>) {
        let [pmax, rmax] = self.params.output_max;
        let d: Vec<f64> = delta.iter().map(|v| v.clamp(-1.0, 1.0)).collect();
        self.goal_pos = site.translation.vector + Vector3::new(d[0], d[1], d[2]) * pmax;
        let axis_angle = Vector3::new(d[3], d[4], d[5]) * rmax;
        let r = Rotation3::from_scaled_axis(axis_angle);
        self.goal_rot = r.matrix() * site.rotation.to_rotation_matrix().matrix();
    }

    /// Arm torques (N m) for the state `q`, `qd` (9 dofs) at kinematics `kin`, given the full
    /// mass matrix `mass` (9 × 9) and bias forces `bias` (9).
    pub fn torques(
        &self,
        model: &RobotModel,
        kin: &Kinematics,
        q: &[f64; 9],
        qd: &[f64; 9],
        mass: &DMatrix<f64>,
        bias: &DVector<f64>,
    ) -> [f64; 7] {
        let site = kin.pose(self.site_link);
        let p = site.translation.vector;
        let r = *site.rotation.to_rotation_matrix().matrix();
        let jfull = model.jacobian(kin, self.site_link, &nalgebra::Point3::from(p));
        let j = J67::from_fn(|r, c| jfull[(r, c)]);
        let m = M7::from_fn(|r, c| mass[(r, c)]);
        let qd7 = V7::from_fn(|i, _| qd[i]);
        let m_inv = m.try_inverse().unwrap_or_else(|| pinv(&m));

        let jp = j.fixed_rows::<3>(0).into_owned();
        let jr = j.fixed_rows::<3>(3).into_owned();
        let v = jp * qd7;
        let w = jr * qd7;
        let kp = self.params.kp;
        let kd = 2.0 * kp.sqrt() * self.params.damping_ratio;
        let force = kp * (self.goal_pos - p) - kd * v;
        let torque = kp * orientation_error(&self.goal_rot, &r) - kd * w;

        let lam_p = spd_inverse(&(jp * m_inv * jp.transpose()));
        let lam_r = spd_inverse(&(jr * m_inv * jr.transpose()));
        let lam = spd_inverse(&(j * m_inv * j.transpose()));
        let wrench_p = lam_p * force;
        let wrench_r = lam_r * torque;
        let mut tau = jp.transpose() * wrench_p + jr.transpose() * wrench_r;

        // Null space pull toward the reset posture.
        let jbar = m_inv * j.transpose() * lam;
        let null = M7::identity() - jbar * j;
        let kn = self.params.null_kp;
        let dn = 2.0 * kn.sqrt();
        let pose_err = V7::from_fn(|i, _| kn * (self.q_null[i] - q[i]) - dn * qd[i]);
        tau += null.transpose() * (m * pose_err);

        let mut out = [0.0; 7];
        for i in 0..7 {
            out[i] = (tau[i] + bias[i]).clamp(-self.effort[i], self.effort[i]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_error_is_small_angle_rotation_vector() {
        let cur = Matrix3::identity();
        let des = *Rotation3::from_scaled_axis(Vector3::new(0.0, 0.0, 0.01)).matrix();
        let e = orientation_error(&des, &cur);
        assert!((e - Vector3::new(0.0, 0.0, 0.01)).norm() < 1e-6);
    }

    #[test]
    fn pinv_inverts_and_handles_rank_deficiency() {
        let a = Matrix3::new(2.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 0.0);
        let p = pinv(&a);
        assert!((a * p * a - a).amax() < 1e-12);
        let b = Matrix3::new(2.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0);
        assert!((pinv(&b) - b.try_inverse().unwrap()).amax() < 1e-12);
    }
}
