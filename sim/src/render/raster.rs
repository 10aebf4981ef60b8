//! The triangle pipeline: transform, cull, clip against the near plane, rasterise with a
//! z-buffer and shade per pixel.
//!
//! Everything here is sequential f64 arithmetic in a fixed order, so a frame is a pure
//! function of its inputs (byte-identical across runs and instances).

use super::camera::{View, NEAR};
use super::mesh::{curved_radius, lod_level, shape_params, MeshSet};
use super::{Lighting, Primitive};
use nalgebra::Vector3;

/// A vertex in view space, with its world-frame unit normal.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ViewVert {
    /// View coordinates (x right, y up, z back), metres.
    pub p: Vector3<f64>,
    /// World-frame normal.
    pub n: Vector3<f64>,
}

/// A projected vertex: sample-space position, inverse depth and normal ÷ depth (for
/// perspective-correct interpolation). `inv_d == 0` marks a vertex before the near plane.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ScreenVert {
    pub x: f64,
    pub y: f64,
    pub inv_d: f64,
    pub n: [f64; 3],
}

impl ScreenVert {
    #[inline]
    fn project(view: &View, v: &ViewVert) -> ScreenVert {
        let (x, y, d) = view.to_screen(&v.p);
        let inv_d = 1.0 / d;
        ScreenVert {
            x,
            y,
            inv_d,
            n: [v.n.x * inv_d, v.n.y * inv_d, v.n.z * inv_d],
        }
    }
}

/// The sample buffers one frame draws into (a small G-buffer: shading is deferred to
/// [`Shade::color`], once per visible sample, so overdraw costs no lighting).
pub(crate) struct Target<'a> {
    pub width: usize,
    pub height: usize,
    /// Inverse depth (1 / metres) per sample; 0 = nothing drawn (background).
    pub depth: &'a mut [f64],
    /// Interpolated world normal per sample (unnormalised, any positive scale).
    pub normal: &'a mut [[f64; 3]],
    /// Albedo of the nearest primitive per sample.
    pub albedo: &'a mut [[u8; 3]],
}

/// Frame-wide lighting constants.
pub(crate) struct Shade {
    ambient: f64,
    head_k: f64,
    head: [f64; 3],
    key_k: f64,
    key: [f64; 3],
}

impl Shade {
    pub fn new(lighting: &Lighting, view: &View) -> Shade {
        let key = lighting
            .key_dir
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::z);
        Shade {
            ambient: lighting.ambient,
            head_k: lighting.headlight,
            head: [view.back.x, view.back.y, view.back.z],
            key_k: lighting.key,
            key: [key.x, key.y, key.z],
        }
    }

    /// The shaded colour of albedo `rgb` at (unnormalised) normal `n`.
    #[inline]
    pub fn color(&self, n: &[f64; 3], rgb: [u8; 3]) -> [u8; 3] {
        let len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
        let inv = if len2 > 0.0 { 1.0 / len2.sqrt() } else { 0.0 };
        let dot = |l: &[f64; 3]| (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) * inv;
        let i = self.ambient
            + self.head_k * dot(&self.head).max(0.0)
            + self.key_k * dot(&self.key).max(0.0);
        // Round half up and saturate (`as` saturates and maps NaN to 0).
        let c = |v: u8| (f64::from(v) * i + 0.5).max(0.0) as u8;
        [c(rgb[0]), c(rgb[1]), c(rgb[2])]
    }
}

/// Draws one primitive. `verts` / `screen` are scratch, resized as needed.
pub(crate) fn draw_primitive(
    target: &mut Target<'_>,
    view: &View,
    meshes: &MeshSet,
    prim: &Primitive,
    verts: &mut Vec<ViewVert>,
    screen: &mut Vec<ScreenVert>,
) {
    let (scale, offset, radius) = shape_params(&prim.shape);
    let centre = view.to_view(&prim.pose.translation.vector);
    if !(radius.is_finite() && centre.iter().all(|c| c.is_finite())) {
        return;
    }
    if view.sphere_outside(&centre, radius * (1.0 + 1e-6) + 1e-9) {
        return;
    }
    // Level of detail from the curved radius at the nearest possible depth.
    let near_d = (-centre.z - radius).max(NEAR);
    let mesh = meshes.get(
        &prim.shape,
        lod_level(view.f * curved_radius(&prim.shape) / near_d),
    );
    let rot_w = prim.pose.rotation.to_rotation_matrix().into_inner();
    let rot_v = view.rot * rot_w;

    verts.clear();
    screen.clear();
    for mv in &mesh.verts {
        let local = scale.component_mul(&mv.a) + Vector3::new(0.0, 0.0, mv.cap * offset);
        let v = ViewVert {
            p: rot_v * local + centre,
            n: rot_w * mv.n,
        };
        verts.push(v);
        screen.push(if -v.p.z >= NEAR {
            ScreenVert::project(view, &v)
        } else {
            ScreenVert::default()
        });
    }

    let rgb = prim.rgb;
    for t in &mesh.tris {
        let s = [
            &screen[t[0] as usize],
            &screen[t[1] as usize],
            &screen[t[2] as usize],
        ];
        let inside = s.iter().filter(|v| v.inv_d > 0.0).count();
        if inside == 0 {
            continue;
        }
        let v = [
            &verts[t[0] as usize],
            &verts[t[1] as usize],
            &verts[t[2] as usize],
        ];
        // Flat faces (all vertex normals equal) store their exact unit normal, so that
        // the resolve can reuse one shading result across the whole face.
        let flat = (v[0].n == v[1].n && v[1].n == v[2].n).then_some([v[0].n.x, v[0].n.y, v[0].n.z]);
        if inside == 3 {
            raster_tri(target, rgb, flat, s[0], s[1], s[2]);
        } else {
            clip_and_raster(target, view, rgb, flat, v);
        }
    }
}

/// Clips a triangle that crosses the near plane (Sutherland–Hodgman against `d ≥ NEAR`)
/// and rasterises the remaining polygon (at most 4 vertices) as a fan.
fn clip_and_raster(
    target: &mut Target<'_>,
    view: &View,
    rgb: [u8; 3],
    flat: Option<[f64; 3]>,
    tri: [&ViewVert; 3],
) {
    let mut poly = [ViewVert::default(); 4];
    let mut len = 0;
    for i in 0..3 {
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        let (da, db) = (-a.p.z, -b.p.z);
        if da >= NEAR {
            poly[len] = *a;
            len += 1;
        }
        if (da >= NEAR) != (db >= NEAR) {
            let t = (NEAR - da) / (db - da);
            let mut p = a.p + (b.p - a.p) * t;
            p.z = -NEAR;
            poly[len] = ViewVert {
                p,
                n: a.n + (b.n - a.n) * t,
            };
            len += 1;
        }
    }
    if len < 3 {
        return;
    }
    let mut sv = [ScreenVert::default(); 4];
    for i in 0..len {
        sv[i] = ScreenVert::project(view, &poly[i]);
    }
    for i in 1..len - 1 {
        raster_tri(target, rgb, flat, &sv[0], &sv[i], &sv[i + 1]);
    }
}

/// `ceil` for finite non-negative values below 2^52 (no libm call).
#[inline]
fn ceil_nonneg(v: f64) -> usize {
    let t = v as usize;
    if (t as f64) < v {
        t + 1
    } else {
        t
    }
}

/// Rasterises one front-facing triangle (back faces are culled here): every sample
/// whose centre lies inside (edges inclusive) and nearer than the z-buffer takes the
/// triangle's depth, interpolated normal and albedo.
#[inline]
fn raster_tri(
    target: &mut Target<'_>,
    rgb: [u8; 3],
    flat: Option<[f64; 3]>,
    a: &ScreenVert,
    b: &ScreenVert,
    c: &ScreenVert,
) {
    // Screen y points down, so a triangle wound counter-clockwise as seen by the camera
    // (front-facing) has negative signed area here; swap b and c to make it positive.
    let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if area.is_nan() || area >= -1e-12 {
        return; // back-facing, degenerate or non-finite
    }
    let (b, c) = (c, b);
    let area = -area;

    // Sample centres px + 0.5 within [min, max], clamped to the target.
    let lo_x = a.x.min(b.x).min(c.x) - 0.5;
    let hi_x = a.x.max(b.x).max(c.x) - 0.5;
    let lo_y = a.y.min(b.y).min(c.y) - 0.5;
    let hi_y = a.y.max(b.y).max(c.y) - 0.5;
    let (w_max, h_max) = ((target.width - 1) as f64, (target.height - 1) as f64);
    if !(hi_x >= 0.0 && lo_x <= w_max && hi_y >= 0.0 && lo_y <= h_max) {
        return;
    }
    let (x0, x1) = (ceil_nonneg(lo_x.max(0.0)), hi_x.min(w_max) as usize);
    let (y0, y1) = (ceil_nonneg(lo_y.max(0.0)), hi_y.min(h_max) as usize);
    if x0 > x1 || y0 > y1 {
        return;
    }

    // Edge functions e_a (opposite a), e_b, e_c; e(p) = A·px + B·py + C, normalised by
    // the area so that they are the barycentric weights.
    let inv_area = 1.0 / area;
    let edge = |p: &ScreenVert, q: &ScreenVert| {
        let ea = (p.y - q.y) * inv_area;
        let eb = (q.x - p.x) * inv_area;
        (ea, eb, -(ea * p.x + eb * p.y))
    };
    let (aa, ba, ca) = edge(b, c);
    let (ab, bb, cb) = edge(c, a);
    let (ac, bc, cc) = edge(a, b);
    let w = target.width;
    for py in y0..=y1 {
        let sy = py as f64 + 0.5;
        let (ra, rb, rc) = (ba * sy + ca, bb * sy + cb, bc * sy + cc);
        let row = py * w;
        for px in x0..=x1 {
            let sx = px as f64 + 0.5;
            let wa = aa * sx + ra;
            let wb = ab * sx + rb;
            let wc = ac * sx + rc;
            if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                continue;
            }
            let inv_d = wa * a.inv_d + wb * b.inv_d + wc * c.inv_d;
            let idx = row + px;
            if inv_d <= target.depth[idx] {
                continue;
            }
            target.depth[idx] = inv_d;
            // Perspective-correct normal direction (the common 1/d factor cancels).
            target.normal[idx] = flat.unwrap_or([
                wa * a.n[0] + wb * b.n[0] + wc * c.n[0],
                wa * a.n[1] + wb * b.n[1] + wc * c.n[1],
                wa * a.n[2] + wb * b.n[2] + wc * c.n[2],
            ]);
            target.albedo[idx] = rgb;
        }
    }
}
