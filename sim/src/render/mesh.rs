//! Unit meshes for the primitive shapes, tessellated once and reused every frame.
//!
//! Every shape is drawn from one cached unit mesh whose vertex `i` maps to the local
//! point `scale ⊙ a_i + (0, 0, cap_i · offset)`, where `scale` and `offset` come from the
//! shape's dimensions (`shape_params`). This covers boxes (scale = half extents),
//! cylinders (scale = (r, r, half_length)), spheres (scale = r) and capsules (scale = r,
//! offset = half_length, with `cap = ±1` on the upper / lower hemisphere) without
//! re-tessellating. Normals are given per vertex in the local frame and are unchanged by
//! these maps (they only scale uniformly across the curved directions). Triangles are
//! wound counter-clockwise seen from outside.

use super::Shape;
use nalgebra::Vector3;

/// Levels of detail: segments around the circumference of cylinders, capsules and
/// spheres. Spheres and capsules use `segments / 4` latitude rings per hemisphere, so
/// facets span the same angle both ways. Each level is tessellated once and cached.
pub const LOD_SEGMENTS: [usize; 6] = [8, 12, 16, 24, 32, 48];

/// Largest allowed silhouette error of a curved shape, in (sample) pixels: the chord
/// sagitta `r_px (1 − cos(π / segments))` of the chosen level stays below this unless
/// the finest level is reached.
pub const MAX_SAGITTA_PX: f64 = 0.2;

/// The level of detail (index into [`LOD_SEGMENTS`]) for a curved shape whose radius
/// projects to at most `radius_px` (sample) pixels: the coarsest level within
/// [`MAX_SAGITTA_PX`]. A pure function of its input, so frames stay deterministic.
pub fn lod_level(radius_px: f64) -> usize {
    LOD_SEGMENTS
        .iter()
        .position(|&s| {
            radius_px * (1.0 - (std::f64::consts::PI / s as f64).cos()) <= MAX_SAGITTA_PX
        })
        .unwrap_or(LOD_SEGMENTS.len() - 1)
}

/// One vertex of a unit mesh.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeshVertex {
    /// Scaled component of the local position.
    pub a: Vector3<f64>,
    /// Multiplier of the shape's z offset (capsule hemispheres: ±1, else 0).
    pub cap: f64,
    /// Outward unit normal, local frame.
    pub n: Vector3<f64>,
}

/// A triangle mesh in unit form.
#[derive(Clone, Debug, Default)]
pub(crate) struct UnitMesh {
    pub verts: Vec<MeshVertex>,
    pub tris: Vec<[u32; 3]>,
}

impl UnitMesh {
    fn push(&mut self, a: Vector3<f64>, cap: f64, n: Vector3<f64>) -> u32 {
        self.verts.push(MeshVertex { a, cap, n });
        (self.verts.len() - 1) as u32
    }

    /// Adds a triangle, flipping it if needed so that it winds counter-clockwise about
    /// the outward normal (judged with scale 1 and offset 1). Degenerate ones are dropped.
    fn tri(&mut self, i: u32, j: u32, k: u32) {
        let p = |v: u32| {
            let m = &self.verts[v as usize];
            m.a + Vector3::new(0.0, 0.0, m.cap)
        };
        let g = (p(j) - p(i)).cross(&(p(k) - p(i)));
        if g.norm() < 1e-12 {
            return;
        }
        let n = self.verts[i as usize].n + self.verts[j as usize].n + self.verts[k as usize].n;
        if g.dot(&n) >= 0.0 {
            self.tris.push([i, j, k]);
        } else {
            self.tris.push([i, k, j]);
        }
    }

    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.tri(a, b, c);
        self.tri(a, c, d);
    }
}

/// The cube [−1, 1]³ with flat faces (4 vertices per face).
fn cuboid() -> UnitMesh {
    let mut m = UnitMesh::default();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut n = Vector3::zeros();
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut idx = [0u32; 4];
            for (c, (su, sv)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .into_iter()
                .enumerate()
            {
                let mut a = n;
                a[u] = su;
                a[v] = sv;
                idx[c] = m.push(a, 0.0, n);
            }
            m.quad(idx[0], idx[1], idx[2], idx[3]);
        }
    }
    m
}

/// The square [−1, 1]² × {0}, normal +z (one-sided).
fn plane() -> UnitMesh {
    let mut m = UnitMesh::default();
    let n = Vector3::z();
    let idx: Vec<u32> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .into_iter()
        .map(|(x, y)| m.push(Vector3::new(x, y, 0.0), 0.0, n))
        .collect();
    m.quad(idx[0], idx[1], idx[2], idx[3]);
    m
}

fn ring_dir(k: usize, segments: usize) -> (f64, f64) {
    let t = std::f64::consts::TAU * k as f64 / segments as f64;
    (t.cos(), t.sin())
}

/// The cylinder of radius 1 and half length 1 about z: smooth side, flat caps.
fn cylinder(seg: usize) -> UnitMesh {
    let mut m = UnitMesh::default();
    let mut lo = Vec::with_capacity(seg);
    let mut hi = Vec::with_capacity(seg);
    for k in 0..seg {
        let (c, s) = ring_dir(k, seg);
        let n = Vector3::new(c, s, 0.0);
        lo.push(m.push(Vector3::new(c, s, -1.0), 0.0, n));
        hi.push(m.push(Vector3::new(c, s, 1.0), 0.0, n));
    }
    for k in 0..seg {
        let k1 = (k + 1) % seg;
        m.quad(lo[k], lo[k1], hi[k1], hi[k]);
    }
    for z in [-1.0, 1.0] {
        let n = Vector3::new(0.0, 0.0, z);
        let centre = m.push(Vector3::new(0.0, 0.0, z), 0.0, n);
        let rim: Vec<u32> = (0..seg)
            .map(|k| {
                let (c, s) = ring_dir(k, seg);
                m.push(Vector3::new(c, s, z), 0.0, n)
            })
            .collect();
        for k in 0..seg {
            m.tri(centre, rim[k], rim[(k + 1) % seg]);
        }
    }
    m
}

/// A unit UV sphere; with `split`, the two hemispheres carry `cap = ±1` and the
/// duplicated equator rings are joined by a band (the capsule's cylinder).
fn sphere(seg: usize, split: bool) -> UnitMesh {
    let n_rings = (seg / 4).max(2);
    let mut m = UnitMesh::default();
    // ids[h][r]: hemisphere h (0 = upper), ring r (0 = equator .. n_rings - 1 = nearest pole).
    let mut ids: Vec<Vec<Vec<u32>>> = Vec::new();
    let mut poles = Vec::new();
    for (h, zsign) in [1.0f64, -1.0].into_iter().enumerate() {
        let cap = if split { zsign } else { 0.0 };
        let mut hemi = Vec::with_capacity(n_rings);
        for r in 0..n_rings {
            if r == 0 && h == 1 && !split {
                // Share the equator with the upper hemisphere.
                hemi.push(ids[0][0].clone());
                continue;
            }
            let lat = std::f64::consts::FRAC_PI_2 * r as f64 / n_rings as f64;
            let (z, rho) = (zsign * lat.sin(), lat.cos());
            let ring = (0..seg)
                .map(|k| {
                    let (c, s) = ring_dir(k, seg);
                    let a = Vector3::new(rho * c, rho * s, z);
                    m.push(a, cap, a)
                })
                .collect();
            hemi.push(ring);
        }
        let pole = Vector3::new(0.0, 0.0, zsign);
        poles.push(m.push(pole, cap, pole));
        ids.push(hemi);
    }
    for h in 0..2 {
        let hemi = &ids[h];
        for r in 0..n_rings - 1 {
            for k in 0..seg {
                let k1 = (k + 1) % seg;
                m.quad(hemi[r][k], hemi[r][k1], hemi[r + 1][k1], hemi[r + 1][k]);
            }
        }
        let last = &hemi[n_rings - 1];
        for k in 0..seg {
            m.tri(last[k], last[(k + 1) % seg], poles[h]);
        }
    }
    if split {
        let (up, dn) = (&ids[0][0], &ids[1][0]);
        for k in 0..seg {
            let k1 = (k + 1) % seg;
            m.quad(dn[k], dn[k1], up[k1], up[k]);
        }
    }
    m
}

/// The cached unit meshes of all shape kinds.
#[derive(Clone, Debug)]
pub(crate) struct MeshSet {
    cuboid: UnitMesh,
    plane: UnitMesh,
    cylinder: Vec<UnitMesh>,
    sphere: Vec<UnitMesh>,
    capsule: Vec<UnitMesh>,
}

impl MeshSet {
    pub fn new() -> MeshSet {
        MeshSet {
            cuboid: cuboid(),
            plane: plane(),
            cylinder: LOD_SEGMENTS.iter().map(|&s| cylinder(s)).collect(),
            sphere: LOD_SEGMENTS.iter().map(|&s| sphere(s, false)).collect(),
            capsule: LOD_SEGMENTS.iter().map(|&s| sphere(s, true)).collect(),
        }
    }

    /// The largest vertex count of any cached mesh.
    pub fn max_verts(&self) -> usize {
        [&self.cuboid, &self.plane]
            .into_iter()
            .chain(&self.cylinder)
            .chain(&self.sphere)
            .chain(&self.capsule)
            .map(|m| m.verts.len())
            .max()
            .unwrap_or(0)
    }

    /// The unit mesh drawing `shape` at level of detail `lod` (see [`lod_level`];
    /// ignored by boxes and planes).
    pub fn get(&self, shape: &Shape, lod: usize) -> &UnitMesh {
        let lod = lod.min(LOD_SEGMENTS.len() - 1);
        match shape {
            Shape::Box { .. } => &self.cuboid,
            Shape::Plane { .. } => &self.plane,
            Shape::Cylinder { .. } => &self.cylinder[lod],
            Shape::Sphere { .. } => &self.sphere[lod],
            Shape::Capsule { .. } => &self.capsule[lod],
        }
    }
}

/// The radius in metres of a shape's curved surfaces (0 for boxes and planes).
pub(crate) fn curved_radius(shape: &Shape) -> f64 {
    match *shape {
        Shape::Box { .. } | Shape::Plane { .. } => 0.0,
        Shape::Cylinder { radius, .. }
        | Shape::Capsule { radius, .. }
        | Shape::Sphere { radius } => radius.abs(),
    }
}

/// Per-shape `(scale, offset, bounding radius)`: the unit-mesh map and the radius in
/// metres of a sphere about the local origin enclosing the shape. Dimensions are taken
/// by absolute value (a negative size would turn the mesh inside out).
pub(crate) fn shape_params(shape: &Shape) -> (Vector3<f64>, f64, f64) {
    match shape.abs() {
        Shape::Box { half } => (half, 0.0, half.norm()),
        Shape::Plane { half_x, half_y } => {
            (Vector3::new(half_x, half_y, 1.0), 0.0, half_x.hypot(half_y))
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => (
            Vector3::new(radius, radius, half_length),
            0.0,
            radius.hypot(half_length),
        ),
        Shape::Sphere { radius } => (Vector3::repeat(radius), 0.0, radius),
        Shape::Capsule {
            radius,
            half_length,
        } => (Vector3::repeat(radius), half_length, radius + half_length),
    }
}

impl Shape {
    /// The same shape with every dimension replaced by its absolute value.
    fn abs(&self) -> Shape {
        match *self {
            Shape::Box { half } => Shape::Box { half: half.abs() },
            Shape::Plane { half_x, half_y } => Shape::Plane {
                half_x: half_x.abs(),
                half_y: half_y.abs(),
            },
            Shape::Cylinder {
                radius,
                half_length,
            } => Shape::Cylinder {
                radius: radius.abs(),
                half_length: half_length.abs(),
            },
            Shape::Capsule {
                radius,
                half_length,
            } => Shape::Capsule {
                radius: radius.abs(),
                half_length: half_length.abs(),
            },
            Shape::Sphere { radius } => Shape::Sphere {
                radius: radius.abs(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed meshes have every edge shared by exactly two triangles in opposite
    /// directions, i.e. consistent winding (checked on positions, since flat-shaded
    /// meshes duplicate vertices).
    fn assert_closed(m: &UnitMesh, offset: f64) {
        let key = |i: u32| {
            let v = &m.verts[i as usize];
            let p = v.a + Vector3::new(0.0, 0.0, v.cap * offset);
            [
                (p.x * 1e6).round() as i64,
                (p.y * 1e6).round() as i64,
                (p.z * 1e6).round() as i64,
            ]
        };
        let mut edges = Vec::new();
        for t in &m.tris {
            for e in 0..3 {
                edges.push((key(t[e]), key(t[(e + 1) % 3])));
            }
        }
        edges.sort();
        for &(a, b) in &edges {
            assert!(
                edges.binary_search(&(b, a)).is_ok(),
                "edge {a:?}->{b:?} unmatched"
            );
        }
    }

    #[test]
    fn render_meshes_are_closed_and_outward() {
        let set = MeshSet::new();
        assert_closed(&set.cuboid, 0.0);
        for lod in 0..LOD_SEGMENTS.len() {
            assert_closed(&set.cylinder[lod], 0.0);
            assert_closed(&set.sphere[lod], 0.0);
            assert_closed(&set.capsule[lod], 0.5);
        }
        assert_eq!(set.cuboid.tris.len(), 12);
        assert_eq!(set.plane.tris.len(), 2);
        assert_eq!(set.capsule[1].tris.len(), 12 * 4 * 3);
        // Outward: the signed volume is positive (and close to the true volume).
        for (m, off) in [
            (&set.cuboid, 0.0),
            (&set.sphere[5], 0.0),
            (&set.capsule[5], 1.0),
            (&set.cylinder[5], 0.0),
        ] {
            let p = |i: u32| {
                let v = &m.verts[i as usize];
                v.a + Vector3::new(0.0, 0.0, v.cap * off)
            };
            let vol: f64 = m
                .tris
                .iter()
                .map(|t| p(t[0]).dot(&p(t[1]).cross(&p(t[2]))) / 6.0)
                .sum();
            assert!(vol > 0.0, "signed volume {vol}");
        }
        let vol_of = |m: &UnitMesh| -> f64 {
            let p = |i: u32| m.verts[i as usize].a;
            m.tris
                .iter()
                .map(|t| p(t[0]).dot(&p(t[1]).cross(&p(t[2]))) / 6.0)
                .sum()
        };
        let sphere = vol_of(&set.sphere[5]) / (4.0 / 3.0 * std::f64::consts::PI);
        assert!((0.97..1.0).contains(&sphere), "{sphere}");
        let cyl = vol_of(&set.cylinder[5]) / (2.0 * std::f64::consts::PI);
        assert!((0.99..1.0).contains(&cyl), "{cyl}");
    }

    #[test]
    fn render_lod_levels() {
        assert_eq!(lod_level(0.0), 0);
        assert_eq!(lod_level(2.0), 0);
        assert_eq!(lod_level(5.0), 1);
        assert_eq!(lod_level(1e9), LOD_SEGMENTS.len() - 1);
        for r in [1.0, 3.0, 7.0, 15.0, 30.0, 60.0] {
            let l = lod_level(r);
            let s = LOD_SEGMENTS[l] as f64;
            assert!(r * (1.0 - (std::f64::consts::PI / s).cos()) <= MAX_SAGITTA_PX);
            assert!(l == 0 || lod_level(r) >= lod_level(r / 2.0));
        }
    }
}
