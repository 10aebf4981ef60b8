//! Pinhole cameras with MuJoCo's conventions, and the world → view → pixel maps.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Near clipping plane: distance in metres along the viewing direction below which
/// geometry is clipped away (triangles are cut at this plane, not dropped whole).
pub const NEAR: f64 = 0.01;

/// A perspective pinhole camera, all quantities in the world frame (metres, z up).
///
/// Like a MuJoCo camera it looks along its local −z axis, with local +y up in the picture
/// and local +x to the right. For this look-at description:
/// `back = normalize(eye − target)`, `right = normalize(up × back)`,
/// `cam_up = back × right`. The principal point is the image centre and pixels are
/// square, so the horizontal field of view follows from `fovy_deg` and the aspect ratio.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Optical centre, world frame, metres.
    pub eye: Point3<f64>,
    /// A point on the optical axis in front of the camera, world frame, metres.
    pub target: Point3<f64>,
    /// Approximate up direction in the world frame (need not be unit length or exactly
    /// perpendicular to the viewing direction; it is orthogonalised).
    pub up: Vector3<f64>,
    /// Full vertical field of view in degrees (MuJoCo's `fovy`), in (0, 180).
    pub fovy_deg: f64,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
}

impl Camera {
    /// A look-at camera with world +z as the up direction.
    pub fn look_at(
        eye: Point3<f64>,
        target: Point3<f64>,
        fovy_deg: f64,
        width: usize,
        height: usize,
    ) -> Camera {
        Camera {
            eye,
            target,
            up: Vector3::z(),
            fovy_deg,
            width,
            height,
        }
    }

    /// The study's "agentview" camera: eye (0.48, −0.48, 1.24) m, target (0, 0, 0.90) m,
    /// up +z, fovy 45°, 64×64 pixels.
    pub fn agentview_64() -> Camera {
        Camera::look_at(
            Point3::new(0.48, -0.48, 1.24),
            Point3::new(0.0, 0.0, 0.90),
            45.0,
            64,
            64,
        )
    }

    /// A camera from a MuJoCo-style camera pose (camera frame → world frame): the camera
    /// looks along the pose's local −z with local +y up in the picture.
    pub fn from_pose(pose: &Isometry3<f64>, fovy_deg: f64, width: usize, height: usize) -> Camera {
        let rot = pose.rotation.to_rotation_matrix();
        let eye = Point3::from(pose.translation.vector);
        Camera {
            eye,
            target: eye - rot.matrix().column(2).into_owned(),
            up: rot.matrix().column(1).into_owned(),
            fovy_deg,
            width,
            height,
        }
    }

    /// The orthonormal camera basis `(right, cam_up, back)` in the world frame.
    ///
    /// Degenerate inputs are repaired deterministically: `eye == target` looks down
    /// (back = +z), and an `up` parallel to the viewing direction is replaced by world
    /// +y, then +x.
    pub fn basis(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let d = self.eye - self.target;
        let back = if d.norm() > 1e-12 {
            d.normalize()
        } else {
            Vector3::z()
        };
        let mut right = self.up.cross(&back);
        for alt in [Vector3::y(), Vector3::x()] {
            if right.norm() > 1e-9 {
                break;
            }
            right = alt.cross(&back);
        }
        let right = right.normalize();
        let cam_up = back.cross(&right);
        (right, cam_up, back)
    }

    /// The camera pose, camera frame → world frame (MuJoCo convention: columns of the
    /// rotation are right, cam_up, back; the camera looks along local −z).
    pub fn pose(&self) -> Isometry3<f64> {
        let (r, u, b) = self.basis();
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[r, u, b]));
        Isometry3::from_parts(
            Translation3::from(self.eye.coords),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Focal length in pixels: `(height / 2) / tan(fovy / 2)`.
    pub fn focal_px(&self) -> f64 {
        0.5 * self.height as f64 / (0.5 * self.fovy_deg.to_radians()).tan()
    }
}

/// The derived world → view → sample-pixel transform of a camera, at a given
/// supersampling factor. View coordinates: x right, y up, z back (so visible points have
/// z < 0); depth `d = −z`.
#[derive(Clone, Debug)]
pub(crate) struct View {
    /// World → view rotation (rows: right, cam_up, back).
    pub rot: Matrix3<f64>,
    /// Camera centre, world frame.
    pub eye: Vector3<f64>,
    /// Unit vector from the scene towards the camera (world frame), for the headlight.
    pub back: Vector3<f64>,
    /// Focal length in (sample) pixels.
    pub f: f64,
    /// Principal point in (sample) pixels.
    pub cx: f64,
    /// Principal point in (sample) pixels.
    pub cy: f64,
    /// Half the image width / height in (sample) pixels, for frustum culling.
    pub half_w: f64,
    /// See `half_w`.
    pub half_h: f64,
}

impl View {
    /// The transform for `camera` with `scale` samples per pixel along each axis.
    pub fn new(camera: &Camera, scale: usize) -> View {
        let (r, u, b) = camera.basis();
        let s = scale.max(1) as f64;
        let half_w = 0.5 * camera.width as f64 * s;
        let half_h = 0.5 * camera.height as f64 * s;
        View {
            rot: Matrix3::from_rows(&[r.transpose(), u.transpose(), b.transpose()]),
            eye: camera.eye.coords,
            back: b,
            f: camera.focal_px() * s,
            cx: half_w,
            cy: half_h,
            half_w,
            half_h,
        }
    }

    /// World point → view coordinates.
    #[inline]
    pub fn to_view(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * (p - self.eye)
    }

    /// View coordinates → (pixel x, pixel y (down), depth); the caller ensures depth > 0.
    #[inline]
    pub fn to_screen(&self, v: &Vector3<f64>) -> (f64, f64, f64) {
        let d = -v.z;
        let inv = 1.0 / d;
        (
            self.cx + self.f * v.x * inv,
            self.cy - self.f * v.y * inv,
            d,
        )
    }

    /// Whether a sphere (view-space centre, radius in metres) lies entirely outside the
    /// view frustum (near plane and the four side planes; no far plane).
    pub fn sphere_outside(&self, c: &Vector3<f64>, radius: f64) -> bool {
        let d = -c.z;
        if d + radius < NEAR {
            return true;
        }
        // Side plane |x| f = half_w d, signed distance (f |x| − half_w d) / sqrt(f² + half_w²).
        let nx = (self.f * self.f + self.half_w * self.half_w).sqrt();
        let ny = (self.f * self.f + self.half_h * self.half_h).sqrt();
        (self.f * c.x.abs() - self.half_w * d) > radius * nx
            || (self.f * c.y.abs() - self.half_h * d) > radius * ny
    }
}
