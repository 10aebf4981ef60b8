//! The study's tactile signal: per finger one normal and two signed tangential force sums,
//! computed from the contacts on the box exactly as the study defines them.
//!
//! 1. Closing axis n = normalize(p₂ − p₁), p_k = world centre of finger k's pad geometry.
//! 2. t1 = ẑ − n n_z (world up made perpendicular to n; x̂ − n n_x if that is shorter than
//!    1e-5), normalised; t2 = n × t1.
//! 3. For every contact of the box with finger k's geometry (pad and finger body): add the
//!    normal-force magnitude to F_k,normal and the friction force *on the box* projected on t1
//!    and t2 to F_k,t1 and F_k,t2; contact_k = 1. Contacts with the table add max(0, w_z) to
//!    the support force.
//!
//! Layout (N): `[F1_normal, F1_t1, F1_t2, F2_normal, F2_t1, F2_t2]`. Upward friction on the
//! box gives positive t1; normals are ≥ 0.
use crate::backend::{CubeContact, Partner};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One tactile reading with the privileged contact quantities computed alongside it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tactile {
    /// `[F1_normal, F1_t1, F1_t2, F2_normal, F2_t1, F2_t2]` (N).
    pub values: [f64; 6],
    /// Upward force of the table on the box (N, ≥ 0).
    pub support_force: f64,
    /// Whether each finger touches the box.
    pub contact: [bool; 2],
    /// World-z force on the box from each finger (N).
    pub vertical_force: [f64; 2],
}

impl Tactile {
    /// Normal force of finger k (N).
    pub fn normal(&self, k: usize) -> f64 {
        self.values[3 * k]
    }

    /// Both normals (N).
    pub fn normals(&self) -> [f64; 2] {
        [self.values[0], self.values[3]]
    }
}

/// The common tactile basis (n, t1, t2) for pad centres `p1`, `p2` (world).
pub fn basis(p1: &Vector3<f64>, p2: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let d = p2 - p1;
    let n = d / d.norm().max(1e-9);
    let mut t1 = Vector3::z() - n * n.z;
    if t1.norm() < 1e-5 {
        t1 = Vector3::x() - n * n.x;
    }
    let t1 = t1 / t1.norm();
    let t2 = n.cross(&t1);
    [n, t1, t2]
}

/// The tactile reading of a set of box contacts.
pub fn compute(contacts: &[CubeContact], p1: &Vector3<f64>, p2: &Vector3<f64>) -> Tactile {
    let [_, t1, t2] = basis(p1, p2);
    let mut out = Tactile::default();
    for c in contacts {
        match c.partner {
            Partner::Finger(k) => {
                let k = k as usize;
                let shear = c.shear();
                out.values[3 * k] += c.normal_force.abs();
                out.values[3 * k + 1] += shear.dot(&t1);
                out.values[3 * k + 2] += shear.dot(&t2);
                out.vertical_force[k] += c.force.z;
                out.contact[k] = true;
            }
            Partner::Table => out.support_force += c.force.z.max(0.0),
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(
        partner: Partner,
        normal: Vector3<f64>,
        fn_: f64,
        shear: Vector3<f64>,
    ) -> CubeContact {
        CubeContact {
            partner,
            geom: crate::backend::collision::Class::Pad1,
            point: Vector3::zeros(),
            normal,
            normal_force: fn_,
            force: normal * fn_ + shear,
        }
    }

    #[test]
    fn basis_is_orthonormal_with_t1_up() {
        let [n, t1, t2] = basis(
            &Vector3::new(0.0, -0.02, 0.9),
            &Vector3::new(0.0, 0.02, 0.9),
        );
        assert!((n - Vector3::y()).norm() < 1e-12);
        assert!((t1 - Vector3::z()).norm() < 1e-12);
        assert!((t2 - Vector3::y().cross(&Vector3::z())).norm() < 1e-12);
        // Vertical closing axis falls back to x.
        let [_, t1, _] = basis(&Vector3::zeros(), &Vector3::z());
        assert!((t1 - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn sums_per_finger_and_support() {
        let p1 = Vector3::new(0.0, -0.02, 0.85);
        let p2 = Vector3::new(0.0, 0.02, 0.85);
        let cs = [
            contact(
                Partner::Finger(0),
                Vector3::y(),
                3.0,
                Vector3::new(0.0, 0.0, 0.2),
            ),
            contact(
                Partner::Finger(0),
                Vector3::y(),
                2.0,
                Vector3::new(0.1, 0.0, 0.1),
            ),
            contact(
                Partner::Finger(1),
                -Vector3::y(),
                4.0,
                Vector3::new(0.0, 0.0, -0.05),
            ),
            contact(Partner::Table, Vector3::z(), 0.5, Vector3::zeros()),
            contact(Partner::Hand, Vector3::z(), 9.0, Vector3::zeros()),
        ];
        let t = compute(&cs, &p1, &p2);
        assert!((t.values[0] - 5.0).abs() < 1e-12);
        assert!((t.values[1] - 0.3).abs() < 1e-12);
        // t2 = n × t1 = y × z = x.
        assert!((t.values[2] - 0.1).abs() < 1e-12);
        assert!((t.values[3] - 4.0).abs() < 1e-12 && (t.values[4] + 0.05).abs() < 1e-12);
        assert!((t.support_force - 0.5).abs() < 1e-12);
        assert_eq!(t.contact, [true, true]);
    }
}
