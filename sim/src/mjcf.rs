//! MJCF generation: the lift scene (statics, robot, the box of a [`Scene`]) as a MuJoCo model, built from the same
//! robot description and scene constants the rapier backend uses.
//!
//! Physics options follow robosuite 1.5.1's Lift (timestep 0.002 s, Euler, elliptic cone,
//! impratio 20, Newton solver with 100 iterations, air density 1.2 and viscosity 2e-5). Which
//! geometry touches which is [`crate::backend::collision`]'s rule, written as explicit
//! `<contact><pair>`s (every geom has contype = conaffinity = 0), each with MuJoCo's own mixing
//! of the two geoms' materials: element-wise maximum friction, maximum condim, mean solref.
//! Always compiled (no native code), so `vtlift sim mjcf` can print it in any build.
use crate::backend::collision::{self, Class};
use crate::robot::description::{ContactMaterial, GeomShape, JointKind, RobotDescription};
use crate::scene;
use crate::scene::Scene;
use nalgebra::{Isometry3, Matrix3};
use std::fmt::Write;

/// Name of the box's collision geom (as the study's model).
pub const CUBE_GEOM: &str = "cube_g0";
/// Name of the box body.
pub const CUBE_BODY: &str = "cube";
/// Name of the table's collision geom.
pub const TABLE_GEOM: &str = "table_collision";
/// Name of the floor geom.
pub const FLOOR_GEOM: &str = "floor";

/// Name of the `k`-th collision geom of a link.
pub fn link_geom_name(link: &str, k: usize) -> String {
    format!("{link}_collision{k}")
}

/// Name of the position actuator of a finger joint.
pub fn actuator_name(joint: &str) -> String {
    format!("{joint}_actuator")
}

fn n(v: f64) -> String {
    // Shortest round-trip representation.
    format!("{v:?}")
}

fn v3(v: &[f64; 3]) -> String {
    format!("{} {} {}", n(v[0]), n(v[1]), n(v[2]))
}

fn pose_attrs(p: &Isometry3<f64>) -> String {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    format!(
        r#"pos="{} {} {}" quat="{} {} {} {}""#,
        n(t.x),
        n(t.y),
        n(t.z),
        n(q.w),
        n(q.i),
        n(q.j),
        n(q.k)
    )
}

struct PairGeom {
    name: String,
    class: Class,
    body: String,
    material: ContactMaterial,
}

/// Mesh assets of the scene: one per distinct vertex set, named after its file.
#[derive(Default)]
struct Meshes(Vec<(String, Vec<nalgebra::Vector3<f64>>)>);

impl Meshes {
    /// The asset name for a hull, adding it if new.
    fn name(&mut self, file: &str, vertices: &[nalgebra::Vector3<f64>]) -> String {
        if let Some((name, _)) = self.0.iter().find(|(_, v)| v == vertices) {
            return name.clone();
        }
        let stem: String = std::path::Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let name = format!("{stem}_{}", self.0.len());
        self.0.push((name.clone(), vertices.to_vec()));
        name
    }

    /// The `<asset>` block: vertices only, so MuJoCo takes their convex hull as it does for
    /// every collision mesh.
    fn xml(&self) -> String {
        let mut x = String::from("  <asset>\n");
        for (name, v) in &self.0 {
            let vs: Vec<String> = v.iter().map(|p| v3(&[p.x, p.y, p.z])).collect();
            let _ = writeln!(x, r#"    <mesh name="{name}" vertex="{}"/>"#, vs.join("  "));
        }
        x.push_str("  </asset>\n");
        x
    }
}

fn shape_attrs(s: &GeomShape, meshes: &mut Meshes) -> String {
    match *s {
        GeomShape::Box { half } => format!(
            r#"type="box" size="{} {} {}""#,
            n(half.x),
            n(half.y),
            n(half.z)
        ),
        GeomShape::Cylinder {
            radius,
            half_length,
        } => format!(r#"type="cylinder" size="{} {}""#, n(radius), n(half_length)),
        GeomShape::Capsule {
            radius,
            half_length,
        } => format!(r#"type="capsule" size="{} {}""#, n(radius), n(half_length)),
        GeomShape::Sphere { radius } => format!(r#"type="sphere" size="{}""#, n(radius)),
        GeomShape::ConvexMesh {
            ref vertices,
            ref file,
        } => format!(r#"type="mesh" mesh="{}""#, meshes.name(file, vertices)),
    }
}

/// The MJCF of the lift scene with the box of `spec`, robot at q = 0 (the backend sets the reset
/// posture after compiling).
pub fn scene_xml(robot: &RobotDescription, spec: &Scene) -> String {
    let mut x = String::new();
    let mut geoms: Vec<PairGeom> = Vec::new();
    let _ = writeln!(x, r#"<mujoco model="vtlift_lift">"#);
    let _ = writeln!(
        x,
        r#"  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>"#
    );
    let _ = writeln!(
        x,
        r#"  <option timestep="{}" gravity="{}" integrator="Euler" cone="elliptic" impratio="20" solver="Newton" iterations="100" ls_iterations="50" tolerance="1e-8" density="1.2" viscosity="2e-5"/>"#,
        n(scene::TIMESTEP_S),
        v3(&scene::GRAVITY)
    );
    let _ = writeln!(x, r#"  <size memory="8M"/>"#);
    let asset_at = x.len();
    let mut meshes = Meshes::default();
    let _ = writeln!(x, "  <worldbody>");
    let table_mat = ContactMaterial {
        friction: scene::TABLE_FRICTION,
        ..ContactMaterial::default()
    };
    let _ = writeln!(
        x,
        r#"    <geom name="{FLOOR_GEOM}" type="plane" size="3 3 0.125" contype="0" conaffinity="0"/>"#
    );
    let tc = scene::table_center();
    let _ = writeln!(
        x,
        r#"    <geom name="{TABLE_GEOM}" type="box" pos="{}" size="{}" contype="0" conaffinity="0"/>"#,
        v3(&[tc.x, tc.y, tc.z]),
        v3(&scene::TABLE_HALF)
    );
    geoms.push(PairGeom {
        name: FLOOR_GEOM.into(),
        class: Class::Floor,
        body: "world".into(),
        material: ContactMaterial::default(),
    });
    geoms.push(PairGeom {
        name: TABLE_GEOM.into(),
        class: Class::Table,
        body: "world".into(),
        material: table_mat,
    });

    // The robot: nested bodies, each link frame = its joint frame.
    fn write_link(
        robot: &RobotDescription,
        li: usize,
        depth: usize,
        origin: Isometry3<f64>,
        cond: &Scene,
        (x, geoms, meshes): (&mut String, &mut Vec<PairGeom>, &mut Meshes),
    ) {
        let pad = "  ".repeat(depth);
        let link = &robot.links[li];
        let _ = writeln!(
            x,
            r#"{pad}<body name="{}" {}>"#,
            link.name,
            pose_attrs(&origin)
        );
        if let Some(ji) = link.parent_joint {
            let j = &robot.joints[ji];
            if j.kind != JointKind::Fixed {
                let kind = if j.kind == JointKind::Revolute {
                    "hinge"
                } else {
                    "slide"
                };
                let a = j.axis.into_inner();
                let range = if j.limits[0].is_finite() && j.limits[1].is_finite() {
                    format!(
                        r#" limited="true" range="{} {}""#,
                        n(j.limits[0]),
                        n(j.limits[1])
                    )
                } else {
                    String::new()
                };
                let _ = writeln!(
                    x,
                    r#"{pad}  <joint name="{}" type="{kind}" axis="{}" damping="{}" armature="{}" frictionloss="{}"{range}/>"#,
                    j.name,
                    v3(&[a.x, a.y, a.z]),
                    n(j.damping),
                    n(j.armature),
                    n(j.friction)
                );
            }
        }
        if let Some(inr) = &link.inertial {
            // fullinertia is in the body frame (MuJoCo rejects it together with an orientation).
            let i: Matrix3<f64> = inr.inertia_in_link();
            let c = inr.com();
            let _ = writeln!(
                x,
                r#"{pad}  <inertial pos="{}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
                v3(&[c.x, c.y, c.z]),
                n(inr.mass),
                n(i[(0, 0)]),
                n(i[(1, 1)]),
                n(i[(2, 2)]),
                n(i[(0, 1)]),
                n(i[(0, 2)]),
                n(i[(1, 2)])
            );
        }
        let class = collision::link_class(&link.name);
        if class != Class::Arm {
            for (k, g) in link.collisions.iter().enumerate() {
                let name = link_geom_name(&link.name, k);
                let _ = writeln!(
                    x,
                    r#"{pad}  <geom name="{name}" {} {} contype="0" conaffinity="0" mass="0"/>"#,
                    shape_attrs(&g.shape, meshes),
                    pose_attrs(&g.origin)
                );
                let mut material = link.material.clone();
                if class.finger().is_some() {
                    material.friction[0] = cond.friction;
                }
                geoms.push(PairGeom {
                    name,
                    class,
                    body: link.name.clone(),
                    material,
                });
            }
        }
        for (cj, j) in robot.joints.iter().enumerate() {
            if j.parent == li {
                debug_assert_eq!(robot.links[j.child].parent_joint, Some(cj));
                write_link(
                    robot,
                    j.child,
                    depth + 1,
                    j.origin,
                    cond,
                    (x, geoms, meshes),
                );
            }
        }
        let _ = writeln!(x, "{pad}</body>");
    }
    write_link(
        robot,
        0,
        2,
        scene::robot_base(),
        spec,
        (&mut x, &mut geoms, &mut meshes),
    );
    if !meshes.0.is_empty() {
        x.insert_str(asset_at, &meshes.xml());
    }

    // The box.
    let inertia = scene::box_inertia(spec.box_mass, spec.box_half_size);
    let _ = writeln!(
        x,
        r#"    <body name="{CUBE_BODY}" pos="{}">"#,
        v3(&spec.box_start)
    );
    let _ = writeln!(x, r#"      <freejoint name="cube_joint"/>"#);
    let _ = writeln!(
        x,
        r#"      <inertial pos="0 0 0" mass="{}" diaginertia="{}"/>"#,
        n(spec.box_mass),
        v3(&inertia)
    );
    let _ = writeln!(
        x,
        r#"      <geom name="{CUBE_GEOM}" type="box" size="{}" contype="0" conaffinity="0" mass="0"/>"#,
        v3(&spec.box_half_size)
    );
    let _ = writeln!(x, "    </body>");
    let _ = writeln!(x, "  </worldbody>");
    let mut cube_mat = ContactMaterial {
        friction: scene::CUBE_FRICTION,
        ..ContactMaterial::default()
    };
    cube_mat.friction[0] = spec.friction;
    geoms.push(PairGeom {
        name: CUBE_GEOM.into(),
        class: Class::Cube,
        body: CUBE_BODY.into(),
        material: cube_mat,
    });

    // Explicit contact pairs with MuJoCo's mixing rules.
    let _ = writeln!(x, "  <contact>");
    for a in 0..geoms.len() {
        for b in a + 1..geoms.len() {
            let (ga, gb) = (&geoms[a], &geoms[b]);
            if ga.body == gb.body || !ga.class.collides(gb.class) {
                continue;
            }
            let f = |k: usize| ga.material.friction[k].max(gb.material.friction[k]);
            let condim = ga.material.condim.max(gb.material.condim);
            let sr = [
                0.5 * (ga.material.solref[0] + gb.material.solref[0]),
                0.5 * (ga.material.solref[1] + gb.material.solref[1]),
            ];
            let _ = writeln!(
                x,
                r#"    <pair geom1="{}" geom2="{}" condim="{condim}" friction="{} {} {} {} {}" solref="{} {}"/>"#,
                ga.name,
                gb.name,
                n(f(0)),
                n(f(0)),
                n(f(1)),
                n(f(2)),
                n(f(2)),
                n(sr[0]),
                n(sr[1])
            );
        }
    }
    let _ = writeln!(x, "  </contact>");

    // Finger position actuators: force = clip(kp (ctrl − q), ±cap).
    let _ = writeln!(x, "  <actuator>");
    for a in &robot.actuators {
        let _ = writeln!(
            x,
            r#"    <position name="{}" joint="{}" kp="{}" ctrlrange="{} {}" forcelimited="true" forcerange="{} {}"/>"#,
            actuator_name(&a.joint),
            a.joint,
            n(a.kp),
            n(a.ctrl_range[0]),
            n(a.ctrl_range[1]),
            n(-spec.finger_force_cap),
            n(spec.finger_force_cap)
        );
    }
    let _ = writeln!(x, "  </actuator>");
    let _ = writeln!(x, "</mujoco>");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_has_the_studys_pad_contact_settings() {
        let c = crate::condition::study_test_conditions()[0].clone();
        let xml = scene_xml(&crate::assets::panda(), &Scene::of(&c));
        // Pad–box: condim 3, friction (μ, μ, 0.05, 1e-4, 1e-4), solref mean (0.015, 0.75).
        let pad = link_geom_name("panda_leftfinger_tip", 0);
        let line = xml
            .lines()
            .find(|l| l.contains(&format!(r#"geom1="{pad}" geom2="{CUBE_GEOM}""#)))
            .expect("pad-box pair");
        assert!(
            line.contains(r#"condim="3""#)
                && line.contains(r#"friction="0.6 0.6 0.05 0.0001 0.0001""#),
            "{line}"
        );
        assert!(line.contains(r#"solref="0.015 0.75""#), "{line}");
        // Box–table uses the table's friction 1.
        let line = xml
            .lines()
            .find(|l| l.contains(&format!(r#"geom1="{TABLE_GEOM}" geom2="{CUBE_GEOM}""#)))
            .expect("table-box pair");
        assert!(line.contains(r#"friction="1.0 1.0 0.005"#), "{line}");
        assert!(xml.contains(r#"forcerange="-6.0 6.0""#));
        assert!(xml.contains(r#"cone="elliptic" impratio="20""#));
        // Arm links collide with nothing.
        assert!(!xml.contains("panda_link3_collision"));
    }

    #[test]
    fn finger_and_hand_hulls_are_mesh_assets_paired_as_robosuite_filters_them() {
        let c = crate::condition::study_test_conditions()[0].clone();
        let xml = scene_xml(&crate::assets::panda(), &Scene::of(&c));
        // One asset per distinct hull (both fingers share one), before the worldbody.
        let assets = xml.find("<asset>").expect("asset block");
        assert!(assets < xml.find("<worldbody>").unwrap());
        assert_eq!(xml.matches("<mesh name=").count(), 2, "{xml}");
        let (h1, h2) = (
            link_geom_name("panda_leftfinger", 0),
            link_geom_name("panda_rightfinger", 0),
        );
        let (p1, p2) = (
            link_geom_name("panda_leftfinger_tip", 0),
            link_geom_name("panda_rightfinger_tip", 0),
        );
        let pair = |a: &str, b: &str| {
            xml.lines().find(|l| {
                l.contains("<pair")
                    && (l.contains(&format!(r#"geom1="{a}" geom2="{b}""#))
                        || l.contains(&format!(r#"geom1="{b}" geom2="{a}""#)))
            })
        };
        assert!(pair(&h1, &h2).is_none() && pair(&h1, &p1).is_none());
        assert!(pair(&h1, &p2).is_some() && pair(&p1, &p2).is_some());
        // Hull–box: condim 4, the condition's sliding friction, solref (0.02, 1).
        let line = pair(&h1, CUBE_GEOM).expect("hull-box pair");
        assert!(
            line.contains(r#"condim="4""#)
                && line.contains(r#"friction="0.6 0.6 0.005 0.0001 0.0001""#)
                && line.contains(r#"solref="0.02 1.0""#),
            "{line}"
        );
    }
}
