//! A deterministic pure-Rust software rasteriser for the policy's camera images.
//!
//! The study's policy observes a 64×64 RGB image from MuJoCo's "agentview" camera. This
//! module draws the same scene from body poses and primitive geometry ([`Shape`]) on the
//! CPU: no GPU, no C library, no threads.
//!
//! # Conventions
//!
//! * World frame: metres, z up. A [`Primitive`]'s `pose` maps its local frame to the
//!   world frame; every shape is centred on its local origin.
//! * Cameras follow MuJoCo: a camera looks along its local −z axis with local +y up in
//!   the picture. For a look-at [`Camera`], `back = normalize(eye − target)`,
//!   `right = normalize(up × back)`, `cam_up = back × right`. `fovy_deg` is the full
//!   vertical field of view; pixels are square (the horizontal field of view follows from
//!   the aspect ratio); the projection is perspective with the principal point at the
//!   image centre.
//! * Pixel `(px, py)` covers `[px, px + 1) × [py, py + 1)` in image coordinates (x to the
//!   right, y down) and is sampled at its centre `(px + 0.5, py + 0.5)`.
//! * [`Image`] rows are stored top-down: row 0 is the TOP of the picture. MuJoCo's
//!   offscreen buffer is bottom-up (OpenGL, row 0 at the bottom) and the study flips it
//!   vertically before the policy sees it, so the observed image is an ordinary upright
//!   picture: exactly what [`Image`] holds. Compare with MuJoCo only after that flip.
//!
//! # Pipeline
//!
//! Curved shapes are tessellated once into cached unit meshes at a few levels of detail
//! ([`mesh::LOD_SEGMENTS`] segments around); each frame picks, per primitive, the
//! coarsest level whose silhouette error stays below [`mesh::MAX_SAGITTA_PX`] at the
//! primitive's nearest depth (8–12 segments for the arm links in a 64×64 view), then
//! scales and poses it. Normals are interpolated, so even coarse levels shade smoothly.
//! Triangles are back-face culled, clipped against the near plane ([`camera::NEAR`]) and
//! rasterised with a z-buffer (perspective-correct inverse depth). Shading is per-pixel
//! Lambert on the interpolated normal with MuJoCo-like lighting ([`Lighting`]): an
//! ambient term, a headlight shining along the view direction and a fixed key light from
//! above; the background is a uniform sky colour. Optional ordered supersampling
//! ([`Renderer::set_supersample`]) averages `s × s` samples per pixel.
//!
//! Planes are one-sided (visible from their +z side only), like MuJoCo's.
//!
//! # Determinism
//!
//! A frame is a pure function of (camera, lighting, supersampling, scene): sequential
//! f64 arithmetic in a fixed order, no hashing, no parallelism, so output is
//! byte-identical across runs and [`Renderer`] instances. Rendering takes the scene by
//! shared reference and never touches the physics.

pub mod camera;
pub mod mesh;
pub mod overlay;
mod raster;
#[cfg(test)]
mod tests;

pub use camera::{Camera, NEAR};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use raster::{ScreenVert, Shade, Target, ViewVert};

/// Primitive geometry, in the shape's local frame (metres), centred on the local origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box with half extents along local x, y, z.
    Box {
        /// Half extents along local x, y, z, metres.
        half: Vector3<f64>,
    },
    /// A solid cylinder with its axis along local z.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Half the length along local z, metres.
        half_length: f64,
    },
    /// A capsule with its axis along local z: a cylinder capped by hemispheres.
    Capsule {
        /// Radius of the cylinder and the hemispheres, metres.
        radius: f64,
        /// Half length of the cylinder part (excluding the caps), metres.
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A finite one-sided rectangle in the local xy plane, normal (and visible side) +z.
    Plane {
        /// Half extent along local x, metres.
        half_x: f64,
        /// Half extent along local y, metres.
        half_y: f64,
    },
}

/// One coloured shape in the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    /// The geometry in its local frame.
    pub shape: Shape,
    /// Local frame → world frame, metres.
    pub pose: Isometry3<f64>,
    /// Base (albedo) colour, sRGB bytes; shading scales it.
    pub rgb: [u8; 3],
}

impl Primitive {
    /// A primitive from its parts.
    pub fn new(shape: Shape, pose: Isometry3<f64>, rgb: [u8; 3]) -> Primitive {
        Primitive { shape, pose, rgb }
    }
}

/// An 8-bit RGB image, row-major, row 0 at the TOP of the picture, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height * 3` bytes: pixel (x, y) starts at `3 * (y * width + x)`.
    pub rgb: Vec<u8>,
}

impl Image {
    /// An image filled with one colour.
    pub fn new(width: usize, height: usize, fill: [u8; 3]) -> Image {
        Image {
            width,
            height,
            rgb: fill.repeat(width * height),
        }
    }

    /// The colour of pixel (x → right, y → down, 0 = top row). Panics when out of range.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) out of range"
        );
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// Lighting and background. Intensity at a surface with world normal `n` is
/// `ambient + headlight · max(0, n · back) + key · max(0, n · key_dir)`, where `back`
/// points from the scene to the camera; each colour channel is multiplied by it,
/// rounded and clamped to 0..=255.
#[derive(Clone, Debug, PartialEq)]
pub struct Lighting {
    /// Ambient intensity (dimensionless, 0..1).
    pub ambient: f64,
    /// Headlight diffuse intensity (light along the camera's viewing direction).
    pub headlight: f64,
    /// Key light diffuse intensity.
    pub key: f64,
    /// World-frame direction from the surface towards the key light (any length > 0).
    pub key_dir: Vector3<f64>,
    /// Uniform background (sky) colour.
    pub background: [u8; 3],
}

impl Default for Lighting {
    /// Ambient 0.3, headlight 0.45, key 0.35 from above (0.3, −0.3, 1), sky (140, 160, 190).
    fn default() -> Lighting {
        Lighting {
            ambient: 0.3,
            headlight: 0.45,
            key: 0.35,
            key_dir: Vector3::new(0.3, -0.3, 1.0),
            background: [140, 160, 190],
        }
    }
}

/// The reusable renderer: owns the camera, z-buffer, colour samples, cached unit meshes
/// and per-primitive scratch, so [`Renderer::render_into`] allocates nothing once warm.
#[derive(Clone, Debug)]
pub struct Renderer {
    camera: Camera,
    view: camera::View,
    lighting: Lighting,
    supersample: usize,
    meshes: mesh::MeshSet,
    depth: Vec<f64>,
    normal: Vec<[f64; 3]>,
    albedo: Vec<[u8; 3]>,
    verts: Vec<ViewVert>,
    screen: Vec<ScreenVert>,
}

impl Renderer {
    /// A renderer for `camera` with default [`Lighting`] and no supersampling.
    pub fn new(camera: Camera) -> Renderer {
        let view = camera::View::new(&camera, 1);
        let meshes = mesh::MeshSet::new();
        let n = meshes.max_verts();
        Renderer {
            camera,
            view,
            lighting: Lighting::default(),
            supersample: 1,
            meshes,
            depth: Vec::new(),
            normal: Vec::new(),
            albedo: Vec::new(),
            verts: Vec::with_capacity(n),
            screen: Vec::with_capacity(n),
        }
    }

    /// The current camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Replaces the camera (pose, field of view and / or resolution).
    pub fn set_camera(&mut self, c: Camera) {
        self.camera = c;
        self.view = camera::View::new(&self.camera, self.supersample);
    }

    /// The current lighting.
    pub fn lighting(&self) -> &Lighting {
        &self.lighting
    }

    /// Replaces the lighting.
    pub fn set_lighting(&mut self, l: Lighting) {
        self.lighting = l;
    }

    /// Samples per pixel along each axis (1 = one sample at each pixel centre).
    pub fn supersample(&self) -> usize {
        self.supersample
    }

    /// Sets `s × s` ordered-grid samples per pixel (clamped to 1..=8), averaged with
    /// integer rounding. Costs about `s²` times the fill work.
    pub fn set_supersample(&mut self, s: usize) {
        self.supersample = s.clamp(1, 8);
        self.view = camera::View::new(&self.camera, self.supersample);
    }

    /// Renders `scene` into a newly allocated image of the camera's size.
    pub fn render(&mut self, scene: &[Primitive]) -> Image {
        let mut out = Image::default();
        self.render_into(scene, &mut out);
        out
    }

    /// Renders `scene` into `out`, resizing it to the camera's size if needed. Allocates
    /// nothing once the buffers have reached their size (after the first frame).
    pub fn render_into(&mut self, scene: &[Primitive], out: &mut Image) {
        let s = self.supersample;
        let (w, h) = (self.camera.width, self.camera.height);
        let (sw, sh) = (w * s, h * s);
        let bg = self.lighting.background;
        self.depth.clear();
        self.depth.resize(sw * sh, 0.0);
        self.normal.resize(sw * sh, [0.0; 3]);
        self.albedo.resize(sw * sh, [0; 3]);
        if sw > 0 && sh > 0 {
            let mut target = Target {
                width: sw,
                height: sh,
                depth: &mut self.depth,
                normal: &mut self.normal,
                albedo: &mut self.albedo,
            };
            for prim in scene {
                raster::draw_primitive(
                    &mut target,
                    &self.view,
                    &self.meshes,
                    prim,
                    &mut self.verts,
                    &mut self.screen,
                );
            }
        }

        // Deferred shading and the box-filter resolve. Consecutive samples of one flat
        // face carry bit-identical normals and albedo, so the last result is reused (a
        // pure memo: the output is the same as shading every sample).
        let shade = Shade::new(&self.lighting, &self.view);
        let mut memo: ([f64; 3], [u8; 3], [u8; 3]) = ([f64::NAN; 3], [0; 3], [0; 3]);
        let (depth, normal, albedo) = (&self.depth, &self.normal, &self.albedo);
        let mut sample = |i: usize| {
            if depth[i] > 0.0 {
                let (n, a) = (&normal[i], albedo[i]);
                if *n != memo.0 || a != memo.1 {
                    memo = (*n, a, shade.color(n, a));
                }
                memo.2
            } else {
                bg
            }
        };
        out.width = w;
        out.height = h;
        out.rgb.resize(w * h * 3, 0);
        if s == 1 {
            for (i, px) in out.rgb.chunks_exact_mut(3).enumerate() {
                px.copy_from_slice(&sample(i));
            }
            return;
        }
        let n = (s * s) as u32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0u32; 3];
                for sy in 0..s {
                    let row = (y * s + sy) * sw;
                    for sx in 0..s {
                        let c = sample(row + x * s + sx);
                        for k in 0..3 {
                            acc[k] += u32::from(c[k]);
                        }
                    }
                }
                let o = 3 * (y * w + x);
                for k in 0..3 {
                    out.rgb[o + k] = ((acc[k] + n / 2) / n) as u8;
                }
            }
        }
    }

    /// Projects a world point (metres) to `(pixel x → right, pixel y → down with 0 at
    /// the top edge, depth in metres along the viewing direction)`, in output-image
    /// pixels (a pixel's centre is at `+0.5`). `None` when the point is behind the camera
    /// or in its eye plane (depth ≤ 0); points with depth below [`NEAR`] project but
    /// are not drawn.
    pub fn project(&self, world: Point3<f64>) -> Option<(f64, f64, f64)> {
        let v = camera::View::new(&self.camera, 1);
        let p = v.to_view(&world.coords);
        if -p.z <= 0.0 {
            return None;
        }
        Some(v.to_screen(&p))
    }
}

/// The representative benchmark scene (39 primitives): a floor plane at z 0, a grey
/// table (box, half (0.4, 0.4, 0.025) m at z 0.775) with four legs, the red cube (half
/// 0.021 m at (0, 0, 0.821)), an arm of 30 white / grey capsules over
/// x ∈ [−0.3, 0], z ∈ [0.9, 1.3], and two finger boxes.
pub fn bench_scene() -> Vec<Primitive> {
    let at = |x: f64, y: f64, z: f64| Isometry3::translation(x, y, z);
    let mut s = vec![
        Primitive::new(
            Shape::Plane {
                half_x: 3.0,
                half_y: 3.0,
            },
            at(0.0, 0.0, 0.0),
            [90, 95, 105],
        ),
        Primitive::new(
            Shape::Box {
                half: Vector3::new(0.4, 0.4, 0.025),
            },
            at(0.0, 0.0, 0.775),
            [128, 128, 128],
        ),
        Primitive::new(
            Shape::Box {
                half: Vector3::repeat(0.021),
            },
            at(0.0, 0.0, 0.821),
            [200, 30, 30],
        ),
    ];
    for (x, y) in [(-0.35, -0.35), (-0.35, 0.35), (0.35, -0.35), (0.35, 0.35)] {
        s.push(Primitive::new(
            Shape::Box {
                half: Vector3::new(0.025, 0.025, 0.375),
            },
            at(x, y, 0.375),
            [110, 110, 110],
        ));
    }
    for i in 0..30 {
        let t = i as f64 / 29.0;
        let x = -0.3 + 0.3 * t;
        let z = 1.3 - 0.4 * t + 0.05 * (6.0 * t).sin();
        let y = 0.03 * (4.0 * t).sin();
        let rot = UnitQuaternion::from_euler_angles(0.3 * t, 1.2 - 2.0 * t, 0.1 * i as f64);
        let radius = 0.06 - 0.025 * t;
        let rgb = if i % 2 == 0 {
            [235, 235, 235]
        } else {
            [170, 170, 175]
        };
        s.push(Primitive::new(
            Shape::Capsule {
                radius,
                half_length: 0.05,
            },
            Isometry3::from_parts(Translation3::new(x, y, z), rot),
            rgb,
        ));
    }
    for y in [-0.03, 0.03] {
        s.push(Primitive::new(
            Shape::Box {
                half: Vector3::new(0.01, 0.005, 0.025),
            },
            at(0.0, y, 0.87),
            [60, 60, 60],
        ));
    }
    s
}

/// Renders [`bench_scene`] `n` times (at least once) with [`Camera::agentview_64`] on
/// one core after one warm-up frame and returns frames per second (wall clock).
pub fn bench_frames_per_s(n: usize) -> f64 {
    let scene = bench_scene();
    let mut r = Renderer::new(Camera::agentview_64());
    let mut img = r.render(&scene);
    let n = n.max(1);
    let start = std::time::Instant::now();
    for _ in 0..n {
        r.render_into(std::hint::black_box(&scene), &mut img);
        std::hint::black_box(&img);
    }
    n as f64 / start.elapsed().as_secs_f64().max(1e-12)
}
