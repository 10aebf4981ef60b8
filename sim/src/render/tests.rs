//! Tests of the rasteriser (`cargo test -p vtlift-sim --release render`).

use super::*;

const RED: [u8; 3] = [200, 30, 30];
const GREY: [u8; 3] = [128, 128, 128];

fn is_red(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(u32::from);
    r > 120 && r > 2 * g && r > 2 * b
}

fn cuboid(half: Vector3<f64>, centre: Point3<f64>, rgb: [u8; 3]) -> Primitive {
    Primitive::new(
        Shape::Box { half },
        Isometry3::translation(centre.x, centre.y, centre.z),
        rgb,
    )
}

fn red_box() -> Primitive {
    cuboid(Vector3::repeat(0.021), Point3::new(0.0, 0.0, 0.821), RED)
}

fn table() -> Primitive {
    cuboid(
        Vector3::new(0.4, 0.4, 0.025),
        Point3::new(0.0, 0.0, 0.775),
        GREY,
    )
}

/// The convex hull (counter-clockwise in image coordinates with y down means clockwise
/// on screen; orientation is normalised below) of the projected corners of `b`.
fn projected_hull(r: &Renderer, b: &Primitive) -> Vec<(f64, f64)> {
    let Shape::Box { half } = b.shape else {
        unreachable!()
    };
    let mut pts = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let local = Point3::new(sx * half.x, sy * half.y, sz * half.z);
                let (x, y, _) = r.project(b.pose * local).unwrap();
                pts.push((x, y));
            }
        }
    }
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Signed distance of `p` inside the convex polygon `hull` (positive inside).
fn inside_distance(hull: &[(f64, f64)], p: (f64, f64)) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = ex.hypot(ey);
        d = d.min((ex * (p.1 - a.1) - ey * (p.0 - a.0)) / len);
    }
    d
}

#[test]
fn render_projection_centre_right_up() {
    let cam = Camera::agentview_64();
    let r = Renderer::new(cam.clone());
    let (x, y, d) = r.project(cam.target).unwrap();
    assert!(
        (x - 32.0).abs() < 1e-9 && (y - 32.0).abs() < 1e-9,
        "({x}, {y})"
    );
    assert!((d - (cam.eye - cam.target).norm()).abs() < 1e-12);
    let (right, cam_up, _) = cam.basis();
    let (xr, yr, _) = r.project(cam.target + 0.1 * right).unwrap();
    assert!(xr > 40.0 && (yr - 32.0).abs() < 1e-9, "right: ({xr}, {yr})");
    let (xu, yu, _) = r.project(cam.target + 0.1 * cam_up).unwrap();
    assert!(yu < 24.0 && (xu - 32.0).abs() < 1e-9, "up: ({xu}, {yu})");
    // World +z is "up" in the picture too; world −x·(1,1)/√2 … the table's far corner
    // (−0.4, 0.4) lies towards the top of the picture.
    let (_, yz, _) = r.project(cam.target + Vector3::new(0.0, 0.0, 0.1)).unwrap();
    assert!(yz < 32.0);
    // Behind the camera.
    assert!(r.project(cam.eye + (cam.eye - cam.target)).is_none());
    // Field of view: a point on the top edge of the frustum projects to y = 0.
    let half = (0.5 * cam.fovy_deg.to_radians()).tan();
    let fwd = (cam.target - cam.eye).normalize();
    let (_, ytop, _) = r.project(cam.eye + fwd + half * cam_up).unwrap();
    assert!(ytop.abs() < 1e-9, "{ytop}");
}

#[test]
fn render_red_box_where_its_corners_project() {
    let scene = [table(), red_box()];
    let mut r = Renderer::new(Camera::agentview_64());
    let img = r.render(&scene);
    let hull = projected_hull(&r, &scene[1]);
    let (mut min_x, mut max_x, mut min_y, mut max_y) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &hull {
        min_x = min_x.min(x);
        max_x = max_x.max(x);
        min_y = min_y.min(y);
        max_y = max_y.max(y);
    }
    let (mut interior, mut outside) = (0, 0);
    for py in 0..64 {
        for px in 0..64 {
            let c = (px as f64 + 0.5, py as f64 + 0.5);
            let p = img.pixel(px, py);
            if inside_distance(&hull, c) >= 1.0 {
                interior += 1;
                assert!(is_red(p), "interior pixel ({px}, {py}) = {p:?}");
            }
            let gap = (min_x - c.0)
                .max(c.0 - max_x)
                .max(min_y - c.1)
                .max(c.1 - max_y);
            if gap >= 3.0 {
                outside += 1;
                assert!(!is_red(p), "outside pixel ({px}, {py}) = {p:?}");
            }
        }
    }
    assert!(interior >= 6, "only {interior} interior pixels");
    assert!(outside > 3000);
    // A pixel 4 px below the box is table, not sky.
    let p = img.pixel(((min_x + max_x) / 2.0) as usize, (max_y + 4.0) as usize);
    assert!(
        p[0] == p[1] && p[1] == p[2] && p[0] > 60,
        "table pixel {p:?}"
    );
}

#[test]
fn render_occluder_hides_red_box() {
    let cam = Camera::agentview_64();
    let box_c = Point3::new(0.0, 0.0, 0.821);
    let between = box_c + 0.3 * (cam.eye - box_c);
    let scene = [
        table(),
        red_box(),
        cuboid(Vector3::repeat(0.03), between, GREY),
    ];
    let mut r = Renderer::new(cam);
    let img = r.render(&scene);
    let reds = img
        .rgb
        .chunks_exact(3)
        .filter(|p| is_red([p[0], p[1], p[2]]))
        .count();
    assert_eq!(reds, 0);
    let (x, y, _) = r.project(box_c).unwrap();
    let p = img.pixel(x as usize, y as usize);
    assert!(p[0] == p[1] && p[1] == p[2], "occluder pixel {p:?}");
    // Draw order does not matter: the z-buffer decides.
    let reordered = [scene[2], scene[0], scene[1]];
    assert_eq!(r.render(&reordered), img);
    // Without the occluder the box is visible.
    let img2 = r.render(&scene[..2]);
    assert!(is_red(img2.pixel(x as usize, y as usize)));
}

#[test]
fn render_is_byte_identical() {
    let scene = bench_scene();
    let mut a = Renderer::new(Camera::agentview_64());
    let mut b = Renderer::new(Camera::agentview_64());
    let i1 = a.render(&scene);
    let i2 = a.render(&scene);
    let i3 = b.render(&scene);
    assert_eq!(i1, i2);
    assert_eq!(i1, i3);
    let mut out = Image::new(3, 2, [1, 2, 3]);
    a.render_into(&scene, &mut out);
    assert_eq!(out, i1);
    // No reallocation once warm.
    let ptr = out.rgb.as_ptr();
    a.render_into(&scene, &mut out);
    assert_eq!(out.rgb.as_ptr(), ptr);
    assert_eq!(out, i1);
    // Supersampled frames are deterministic too, and close to the plain one.
    a.set_supersample(2);
    let s1 = a.render(&scene);
    b.set_supersample(2);
    assert_eq!(s1, b.render(&scene));
    assert_ne!(s1, i1);
    let diff: u64 = s1
        .rgb
        .iter()
        .zip(&i1.rgb)
        .map(|(&p, &q)| u64::from(p.abs_diff(q)))
        .sum();
    assert!(diff / (s1.rgb.len() as u64) < 12, "mean diff {diff}");
    // Not all background: the scene is actually drawn.
    let bg = Lighting::default().background;
    let drawn = i1.rgb.chunks_exact(3).filter(|p| *p != bg).count();
    assert!(drawn > 2000, "{drawn}");
}

#[test]
fn render_empty_scene_is_background() {
    let bg = Lighting::default().background;
    let mut r = Renderer::new(Camera::agentview_64());
    assert_eq!(r.render(&[]), Image::new(64, 64, bg));
    let cam = Camera::look_at(Point3::new(1.0, 0.0, 1.0), Point3::origin(), 45.0, 1, 1);
    r.set_camera(cam);
    let img = r.render(&[]);
    assert_eq!((img.width, img.height, img.pixel(0, 0)), (1, 1, bg));
    // A 1×1 image of a sphere at the target is the sphere's colour, shaded.
    let sphere = Primitive::new(
        Shape::Sphere { radius: 0.2 },
        Isometry3::identity(),
        [200, 30, 30],
    );
    assert!(is_red(r.render(&[sphere]).pixel(0, 0)));
    // Off-screen geometry leaves the background.
    let away = Primitive::new(
        Shape::Sphere { radius: 0.2 },
        Isometry3::translation(0.0, 5.0, 0.0),
        [200, 30, 30],
    );
    assert_eq!(r.render(&[away]).pixel(0, 0), bg);
    // Zero-size images and negative dimensions do not panic.
    r.set_camera(Camera::look_at(
        Point3::new(1.0, 0.0, 1.0),
        Point3::origin(),
        45.0,
        0,
        7,
    ));
    let img = r.render(&[sphere]);
    assert_eq!((img.width, img.height, img.rgb.len()), (0, 7, 0));
    r.set_camera(Camera::look_at(
        Point3::new(1.0, 0.0, 1.0),
        Point3::origin(),
        45.0,
        1,
        1,
    ));
    let neg = Primitive::new(
        Shape::Box {
            half: Vector3::new(-0.1, 0.1, -0.1),
        },
        Isometry3::identity(),
        [200, 30, 30],
    );
    assert!(is_red(r.render(&[neg]).pixel(0, 0)));
}

#[test]
fn render_aspect_keeps_spheres_round() {
    let target = Point3::new(0.1, 0.2, 0.9);
    for (w, h) in [(96, 64), (64, 96), (64, 64)] {
        let cam = Camera::look_at(Point3::new(1.0, -0.6, 1.4), target, 45.0, w, h);
        let mut r = Renderer::new(cam);
        let sphere = Primitive::new(
            Shape::Sphere { radius: 0.2 },
            Isometry3::translation(target.x, target.y, target.z),
            RED,
        );
        let img = r.render(&[sphere]);
        let bg = Lighting::default().background;
        let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
        for y in 0..h {
            for x in 0..w {
                if img.pixel(x, y) != bg {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        let (pw, ph) = (x1 + 1 - x0, y1 + 1 - y0);
        assert!(pw > 15 && pw.abs_diff(ph) <= 1, "{w}x{h}: {pw} x {ph}");
        eprintln!("{w}x{h}: sphere {pw} x {ph} px");
        // Centred on the image centre.
        assert!((x0 + x1 + 1).abs_diff(w) <= 1 && (y0 + y1 + 1).abs_diff(h) <= 1);
    }
}

#[test]
fn render_clips_against_near_plane() {
    // Eye 0.3 m above a large floor, looking horizontally: the floor plane passes under
    // and behind the camera, so its triangles straddle the near plane.
    let cam = Camera::look_at(
        Point3::new(0.0, 0.0, 0.3),
        Point3::new(1.0, 0.0, 0.3),
        60.0,
        48,
        32,
    );
    let floor = Primitive::new(
        Shape::Plane {
            half_x: 20.0,
            half_y: 20.0,
        },
        Isometry3::identity(),
        [100, 100, 100],
    );
    let bg = Lighting::default().background;
    let mut r = Renderer::new(cam);
    let img = r.render(&[floor]);
    for x in 0..48 {
        // Bottom row is floor, top rows (above the horizon) are sky.
        assert_ne!(img.pixel(x, 31), bg, "bottom ({x})");
        assert_eq!(img.pixel(x, 0), bg, "top ({x})");
        assert_eq!(img.pixel(x, 15), bg, "horizon ({x})");
    }
    // Seen from below, the one-sided plane is invisible.
    let below = Camera::look_at(
        Point3::new(0.0, 0.0, -0.3),
        Point3::new(1.0, 0.0, -0.3),
        60.0,
        48,
        32,
    );
    r.set_camera(below);
    assert_eq!(r.render(&[floor]), Image::new(48, 32, bg));
    // A capsule the camera sits inside of must not produce garbage or panic, and
    // everything except its inside is culled (back faces), so the sky shows.
    r.set_camera(Camera::agentview_64());
    let around = Primitive::new(
        Shape::Capsule {
            radius: 0.5,
            half_length: 0.2,
        },
        Isometry3::translation(0.48, -0.48, 1.24),
        RED,
    );
    assert_eq!(r.render(&[around]), Image::new(64, 64, bg));
}

#[test]
fn render_shapes_and_camera_pose() {
    // Every shape kind draws, red-dominant, centred where its origin projects.
    let cam = Camera::agentview_64();
    let mut r = Renderer::new(cam.clone());
    let c = cam.target;
    let pose = Isometry3::from_parts(
        Translation3::new(c.x, c.y, c.z),
        UnitQuaternion::from_euler_angles(0.4, -0.3, 0.2),
    );
    let shapes = [
        Shape::Box {
            half: Vector3::new(0.05, 0.04, 0.03),
        },
        Shape::Cylinder {
            radius: 0.04,
            half_length: 0.05,
        },
        Shape::Capsule {
            radius: 0.03,
            half_length: 0.04,
        },
        Shape::Sphere { radius: 0.05 },
    ];
    for shape in shapes {
        let img = r.render(&[Primitive::new(shape, pose, RED)]);
        assert!(is_red(img.pixel(32, 32)), "{shape:?}");
        assert!(!is_red(img.pixel(2, 2)), "{shape:?}");
    }
    // The plane, tilted to face the camera.
    let (_, _, back) = cam.basis();
    let face = UnitQuaternion::rotation_between(&Vector3::z(), &back).unwrap();
    let plane = Primitive::new(
        Shape::Plane {
            half_x: 0.05,
            half_y: 0.05,
        },
        Isometry3::from_parts(Translation3::new(c.x, c.y, c.z), face),
        RED,
    );
    assert!(is_red(r.render(&[plane]).pixel(32, 32)));
    // Camera pose round trip (MuJoCo: looks along local −z).
    let back_cam = Camera::from_pose(&cam.pose(), cam.fovy_deg, cam.width, cam.height);
    let r2 = Renderer::new(back_cam);
    for p in [Point3::new(0.1, 0.2, 0.8), Point3::new(-0.3, 0.0, 1.0)] {
        let (a, b) = (r.project(p).unwrap(), r2.project(p).unwrap());
        assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9 && (a.2 - b.2).abs() < 1e-9);
    }
}

#[test]
fn render_bench_runs() {
    assert_eq!(bench_scene().len(), 39);
    let fps = bench_frames_per_s(20);
    assert!(fps.is_finite() && fps > 0.0);
}
