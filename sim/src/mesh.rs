//! Collision meshes: reading OBJ and STL files and taking their convex hull.
//!
//! Both engines collide a mesh through its convex hull (MuJoCo always does; rapier gets a
//! `ConvexPolyhedron` from the same points), so the loader keeps the hull's vertices only.
//! Units are the file's, scaled by the URDF's `scale`; vertices are in the geometry frame.
use crate::error::{Result, SimError};
use nalgebra::Vector3;
use parry3d::math::Vector;
use parry3d::transformation::try_convex_hull;

fn bad(name: &str, message: impl Into<String>) -> SimError {
    SimError::UrdfInvalid {
        origin: name.into(),
        message: message.into(),
    }
}

/// The vertices of a mesh file: Wavefront OBJ (`v x y z` lines), binary STL or ASCII STL,
/// told apart by content. `name` names the file in errors.
pub fn read_vertices(bytes: &[u8], name: &str) -> Result<Vec<Vector3<f64>>> {
    let ascii_stl = bytes.starts_with(b"solid") && bytes.windows(5).any(|w| w == b"facet");
    let lower = name.to_ascii_lowercase();
    let points = if lower.ends_with(".obj") || ascii_stl {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| bad(name, "mesh text is not UTF-8".to_string()))?;
        let key = if ascii_stl { "vertex" } else { "v" };
        let mut out = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            if words.next() != Some(key) {
                continue;
            }
            let xyz: Vec<f64> = words.take(3).filter_map(|w| w.parse().ok()).collect();
            if xyz.len() != 3 || xyz.iter().any(|v| !v.is_finite()) {
                return Err(bad(name, format!("line {}: bad vertex `{line}`", i + 1)));
            }
            out.push(Vector3::new(xyz[0], xyz[1], xyz[2]));
        }
        out
    } else if lower.ends_with(".stl") {
        if bytes.len() < 84 {
            return Err(bad(name, "binary STL shorter than its 84-byte header"));
        }
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() != 84 + 50 * n {
            return Err(bad(
                name,
                format!(
                    "binary STL declares {n} triangles ({} bytes) but has {} bytes",
                    84 + 50 * n,
                    bytes.len()
                ),
            ));
        }
        let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        let mut out = Vec::with_capacity(3 * n);
        for t in 0..n {
            for k in 0..3 {
                let o = 84 + 50 * t + 12 + 12 * k;
                out.push(Vector3::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64));
            }
        }
        out
    } else {
        return Err(bad(
            name,
            "mesh format not recognised (use .obj or .stl)".to_string(),
        ));
    };
    if points.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(bad(name, "mesh has a non-finite vertex"));
    }
    Ok(points)
}

/// A triangle mesh: vertices (m) and triangles indexing them.
pub type TriMesh = (Vec<Vector3<f64>>, Vec<[u32; 3]>);

/// The convex hull of `points`: its vertices (a subset of the input, in parry's order) and
/// outward-wound triangles indexing them. Computed in f32, as rapier collides it.
pub fn convex_hull(points: &[Vector3<f64>], name: &str) -> Result<TriMesh> {
    let pts: Vec<Vector> = points
        .iter()
        .map(|p| Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let (v, f) = try_convex_hull(&pts).map_err(|e| {
        bad(
            name,
            format!("no convex hull of {} points: {e:?}", pts.len()),
        )
    })?;
    if v.len() < 4 {
        return Err(bad(name, "mesh is flat: its convex hull has no volume"));
    }
    let v = v
        .iter()
        .map(|p| Vector3::new(p.x as f64, p.y as f64, p.z as f64))
        .collect();
    Ok((v, f))
}

/// A Wavefront OBJ of a triangle mesh, each line of `header` as a `#` comment first.
/// Coordinates are written in their shortest f32 form, so reading back is exact in f32.
pub fn write_obj(header: &str, vertices: &[Vector3<f64>], faces: &[[u32; 3]]) -> String {
    let mut s = String::new();
    for line in header.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    for v in vertices {
        s.push_str(&format!(
            "v {:?} {:?} {:?}\n",
            v.x as f32, v.y as f32, v.z as f32
        ));
    }
    for f in faces {
        s.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_points() -> Vec<Vector3<f64>> {
        let mut p = Vec::new();
        for i in 0..8 {
            let b = |k: usize| if i >> k & 1 == 1 { 0.5 } else { -0.5 };
            p.push(Vector3::new(b(0), b(1), b(2)));
        }
        p.push(Vector3::zeros()); // interior, dropped by the hull
        p
    }

    #[test]
    fn hull_drops_interior_points_and_round_trips_through_obj() {
        let (v, f) = convex_hull(&cube_points(), "cube").unwrap();
        assert_eq!(v.len(), 8);
        assert_eq!(f.len(), 12);
        let obj = write_obj("a cube\nsecond line", &v, &f);
        assert!(obj.starts_with("# a cube\n# second line\n"));
        let back = read_vertices(obj.as_bytes(), "cube.obj").unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn binary_stl_is_read_and_checked() {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&1u32.to_le_bytes());
        for v in [
            0.0f32, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
        ] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&[0, 0]);
        let v = read_vertices(&b, "t.stl").unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[2], Vector3::new(0.0, 0.0, 1.0));
        let e = read_vertices(&b[..100], "t.stl").unwrap_err().to_string();
        assert!(e.contains("declares 1 triangles"), "{e}");
        let e = convex_hull(&v, "t.stl").unwrap_err().to_string();
        assert!(e.contains("t.stl"), "{e}");
    }

    #[test]
    fn bad_obj_vertex_is_named() {
        let e = read_vertices(b"v 1 2\n", "m.obj").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("m.obj"), "{e}");
        let e = read_vertices(b"x", "m.dae").unwrap_err().to_string();
        assert!(e.contains("not recognised"), "{e}");
    }
}
