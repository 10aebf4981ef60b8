//! URDF loading into a validated [`RobotDescription`].
//!
//! Standard URDF is parsed by `urdf-rs`; the `<vtlift>` block (joint armature, position
//! actuators, contact materials, see `assets/panda.urdf`) by our own small schema. Every
//! problem comes back as a [`SimError`] that names the link, joint or field: a malformed file,
//! a joint referring to a missing link, a negative mass, a missing or unreadable mesh, a
//! visual mesh (the camera draws primitives only), a kinematic loop.
//!
//! Collision meshes (`<mesh filename=".." scale=".."/>`, OBJ or STL) become their convex hull,
//! as MuJoCo collides them. A file path is relative to the URDF's folder; the built-in URDF's
//! meshes are embedded ([`crate::assets::builtin_file`]). `package://` URIs are not resolved.
use crate::error::{Result, SimError};
use crate::robot::description::{
    ContactMaterial, Geom, GeomShape, Inertial, Joint, JointKind, Link, PositionActuator,
    RobotDescription,
};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Reads and validates a URDF file.
pub fn load_urdf_file(path: &Path) -> Result<RobotDescription> {
    let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse(&text, &path.display().to_string(), MeshFiles::Dir(dir))
}

/// Parses and validates URDF text; `origin` names it in errors (a path or `"<string>"`).
/// Mesh files are looked up among the built-in assets (`meshes/…`).
pub fn load_urdf_str(text: &str, origin: &str) -> Result<RobotDescription> {
    parse(text, origin, MeshFiles::Builtin)
}

/// Where a URDF's mesh files are found.
#[derive(Clone, Copy)]
enum MeshFiles<'a> {
    /// Among the embedded assets, by their path under `assets/`.
    Builtin,
    /// Relative to this folder.
    Dir(&'a Path),
}

impl MeshFiles<'_> {
    fn read(self, file: &str, what: &str, origin: &str) -> Result<Vec<u8>> {
        if file.contains("://") {
            return Err(invalid(
                origin,
                format!("{what}: mesh `{file}`: URIs are not resolved; give a path relative to the URDF"),
            ));
        }
        match self {
            MeshFiles::Builtin => crate::assets::builtin_file(file)
                .map(|b| b.to_vec())
                .ok_or_else(|| {
                    invalid(
                        origin,
                        format!("{what}: mesh `{file}` is not a built-in asset; load the URDF from a file to use your own meshes"),
                    )
                }),
            MeshFiles::Dir(dir) => {
                let path = dir.join(file);
                std::fs::read(&path).map_err(|source| SimError::Io { path, source })
            }
        }
    }
}

fn parse(text: &str, origin: &str, meshes: MeshFiles) -> Result<RobotDescription> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| SimError::UrdfSyntax {
        origin: origin.into(),
        message: e.to_string(),
    })?;
    let ext = parse_extension(text, origin)?;
    build(robot, ext, origin, meshes)
}

#[derive(Deserialize, Default)]
struct ExtDoc {
    #[serde(default)]
    vtlift: Vec<ExtBlock>,
}

#[derive(Deserialize, Default)]
struct ExtBlock {
    #[serde(default)]
    joint_armature: Vec<ExtArmature>,
    #[serde(default)]
    position_actuator: Vec<ExtActuator>,
    #[serde(default)]
    contact_material: Vec<ExtMaterial>,
}

#[derive(Deserialize)]
struct ExtArmature {
    joint: String,
    value: f64,
}

#[derive(Deserialize)]
struct ExtActuator {
    joint: String,
    kp: f64,
    ctrl_lower: f64,
    ctrl_upper: f64,
}

#[derive(Deserialize)]
struct ExtMaterial {
    link: String,
    friction: Option<String>,
    solref: Option<String>,
    condim: Option<u32>,
}

fn parse_extension(text: &str, origin: &str) -> Result<ExtBlock> {
    if !text.contains("<vtlift") {
        return Ok(ExtBlock::default());
    }
    let doc: ExtDoc = serde_xml_rs::from_str(text).map_err(|e| SimError::UrdfSyntax {
        origin: origin.into(),
        message: format!("in the <vtlift> block: {e}"),
    })?;
    let mut merged = ExtBlock::default();
    for b in doc.vtlift {
        merged.joint_armature.extend(b.joint_armature);
        merged.position_actuator.extend(b.position_actuator);
        merged.contact_material.extend(b.contact_material);
    }
    Ok(merged)
}

fn invalid(origin: &str, message: String) -> SimError {
    SimError::UrdfInvalid {
        origin: origin.into(),
        message,
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z (R = Rz Ry Rx).
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

fn numbers<const N: usize>(s: &str, what: &str, origin: &str) -> Result<[f64; N]> {
    let v: Vec<f64> = s
        .split_whitespace()
        .map(str::parse::<f64>)
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| {
            invalid(
                origin,
                format!("{what}: `{s}` is not a list of numbers ({e})"),
            )
        })?;
    v.try_into().map_err(|v: Vec<f64>| {
        invalid(
            origin,
            format!("{what}: expected {N} numbers, found {}", v.len()),
        )
    })
}

fn shape(
    g: &urdf_rs::Geometry,
    what: &str,
    origin: &str,
    meshes: Option<MeshFiles>,
) -> Result<GeomShape> {
    let positive = |name: &str, v: f64| -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(invalid(
                origin,
                format!("{what}: {name} must be positive and finite, got {v}"),
            ))
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size } => GeomShape::Box {
            half: Vector3::new(
                positive("box size x", size.0[0])? / 2.0,
                positive("box size y", size.0[1])? / 2.0,
                positive("box size z", size.0[2])? / 2.0,
            ),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => GeomShape::Cylinder {
            radius: positive("cylinder radius", *radius)?,
            half_length: positive("cylinder length", *length)? / 2.0,
        },
        urdf_rs::Geometry::Capsule { radius, length } => GeomShape::Capsule {
            radius: positive("capsule radius", *radius)?,
            half_length: positive("capsule length", *length)? / 2.0,
        },
        urdf_rs::Geometry::Sphere { radius } => GeomShape::Sphere {
            radius: positive("sphere radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let Some(files) = meshes else {
                return Err(invalid(
                    origin,
                    format!("{what}: mesh `{filename}`: visual meshes are not supported (the camera draws primitives); use primitive shapes"),
                ));
            };
            let bytes = files.read(filename, what, origin)?;
            let mut points = crate::mesh::read_vertices(&bytes, filename)?;
            if let Some(s) = scale {
                for k in 0..3 {
                    positive("mesh scale", s.0[k])?;
                }
                for p in &mut points {
                    *p = p.component_mul(&Vector3::new(s.0[0], s.0[1], s.0[2]));
                }
            }
            let (vertices, _) = crate::mesh::convex_hull(&points, filename)?;
            GeomShape::ConvexMesh {
                vertices,
                file: filename.clone(),
            }
        }
    })
}

fn rgba(
    m: &Option<urdf_rs::Material>,
    named: &BTreeMap<String, [f64; 4]>,
    what: &str,
    origin: &str,
) -> Result<[f64; 4]> {
    const DEFAULT: [f64; 4] = [0.7, 0.7, 0.7, 1.0];
    let Some(m) = m else { return Ok(DEFAULT) };
    if let Some(c) = &m.color {
        return Ok(c.rgba.0);
    }
    if m.name.is_empty() {
        return Ok(DEFAULT);
    }
    named
        .get(&m.name)
        .copied()
        .ok_or_else(|| invalid(origin, format!("{what}: unknown material `{}`", m.name)))
}

/// Checks the parsed robot and puts it in our form: links parent-first from the one root,
/// joint `i` the parent joint of link `i + 1`, with the `<vtlift>` extension applied.
fn build(
    robot: urdf_rs::Robot,
    ext: ExtBlock,
    origin: &str,
    meshes: MeshFiles,
) -> Result<RobotDescription> {
    let named = named_colours(&robot);
    let tree = tree_order(&robot, origin)?;
    let materials = contact_materials(&ext, &tree.by_name, origin)?;
    let mut links = Vec::with_capacity(tree.order.len());
    for &old in &tree.order {
        links.push(link(&robot.links[old], &named, &materials, origin, meshes)?);
    }
    // Joints in the order of their child links, so joint i's child is link i + 1.
    let mut joints = Vec::with_capacity(robot.joints.len());
    for &old_child in tree.order.iter().skip(1) {
        let j = &robot.joints[tree.parent_of[&old_child]];
        let child = tree.new_index[&old_child];
        let parent = tree.new_index[&tree.by_name[j.parent.link.as_str()]];
        links[child].parent_joint = Some(joints.len());
        joints.push(joint(j, parent, child, origin)?);
    }
    apply_armature(&mut joints, &ext, origin)?;
    let actuators = position_actuators(&ext, &joints, origin)?;
    Ok(RobotDescription {
        name: robot.name,
        links,
        joints,
        actuators,
    })
}

/// Named material colours: the robot's `<material>`s, then those defined inside visuals.
fn named_colours(robot: &urdf_rs::Robot) -> BTreeMap<String, [f64; 4]> {
    let mut named = BTreeMap::new();
    for m in &robot.materials {
        if let Some(c) = &m.color {
            named.insert(m.name.clone(), c.rgba.0);
        }
    }
    for l in &robot.links {
        for v in &l.visual {
            if let (Some(m), true) = (&v.material, true) {
                if let Some(c) = &m.color {
                    named.entry(m.name.clone()).or_insert(c.rgba.0);
                }
            }
        }
    }
    named
}

/// The link tree of a URDF, checked: unique names, joints between existing links, one
/// parent per child, one root, no loops.
struct Tree<'a> {
    /// Link name → index in the URDF.
    by_name: BTreeMap<&'a str, usize>,
    /// Child link (URDF index) → its joint.
    parent_of: BTreeMap<usize, usize>,
    /// URDF link indices breadth-first from the root: parents before children.
    order: Vec<usize>,
    /// URDF link index → index in `order`.
    new_index: BTreeMap<usize, usize>,
}

fn tree_order<'a>(robot: &'a urdf_rs::Robot, origin: &str) -> Result<Tree<'a>> {
    // Unique link names.
    let mut by_name: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if by_name.insert(l.name.as_str(), i).is_some() {
            return Err(invalid(origin, format!("duplicate link name `{}`", l.name)));
        }
    }
    if robot.links.is_empty() {
        return Err(invalid(origin, "the robot has no links".into()));
    }

    // Joints reference existing links; each child has one parent.
    let mut parent_of: BTreeMap<usize, usize> = BTreeMap::new(); // child link -> joint
    let mut joint_names = BTreeMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ji).is_some() {
            return Err(invalid(
                origin,
                format!("duplicate joint name `{}`", j.name),
            ));
        }
        for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !by_name.contains_key(name.as_str()) {
                return Err(invalid(
                    origin,
                    format!(
                        "joint `{}` names {role} link `{name}`, which does not exist",
                        j.name
                    ),
                ));
            }
        }
        let child = by_name[j.child.link.as_str()];
        if parent_of.insert(child, ji).is_some() {
            return Err(invalid(
                origin,
                format!(
                    "link `{}` is the child of more than one joint",
                    j.child.link
                ),
            ));
        }
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|i| !parent_of.contains_key(i))
        .collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        return Err(invalid(
            origin,
            format!(
                "expected exactly one root link, found {} ({names:?})",
                roots.len()
            ),
        ));
    }

    // Breadth-first order from the root: parents before children; detects unreachable loops.
    let mut order = vec![roots[0]];
    let mut k = 0;
    while k < order.len() {
        let p = order[k];
        for (ji, j) in robot.joints.iter().enumerate() {
            if by_name[j.parent.link.as_str()] == p {
                let c = by_name[j.child.link.as_str()];
                debug_assert_eq!(parent_of[&c], ji);
                order.push(c);
            }
        }
        k += 1;
    }
    if order.len() != robot.links.len() {
        return Err(invalid(origin, "the joints form a loop".into()));
    }
    let new_index: BTreeMap<usize, usize> = order
        .iter()
        .enumerate()
        .map(|(new, &old)| (old, new))
        .collect();
    Ok(Tree {
        by_name,
        parent_of,
        order,
        new_index,
    })
}

/// The `<contact_material>` of each link that has one, checked.
fn contact_materials<'a>(
    ext: &'a ExtBlock,
    by_name: &BTreeMap<&str, usize>,
    origin: &str,
) -> Result<BTreeMap<&'a str, ContactMaterial>> {
    let mut materials: BTreeMap<&str, ContactMaterial> = BTreeMap::new();
    for m in &ext.contact_material {
        if !by_name.contains_key(m.link.as_str()) {
            return Err(invalid(
                origin,
                format!(
                    "<contact_material> names link `{}`, which does not exist",
                    m.link
                ),
            ));
        }
        let mut cm = ContactMaterial::default();
        let what = format!("contact_material of `{}`", m.link);
        if let Some(f) = &m.friction {
            cm.friction = numbers::<3>(f, &what, origin)?;
        }
        if let Some(s) = &m.solref {
            cm.solref = numbers::<2>(s, &what, origin)?;
        }
        if let Some(c) = m.condim {
            if ![1, 3, 4, 6].contains(&c) {
                return Err(invalid(
                    origin,
                    format!("{what}: condim must be 1, 3, 4 or 6, got {c}"),
                ));
            }
            cm.condim = c;
        }
        if cm.friction.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(invalid(
                origin,
                format!("{what}: friction must be finite and >= 0"),
            ));
        }
        materials.insert(m.link.as_str(), cm);
    }
    Ok(materials)
}

/// One link: its mass properties (checked for a physical inertia), visuals and collisions.
fn link(
    l: &urdf_rs::Link,
    named: &BTreeMap<String, [f64; 4]>,
    materials: &BTreeMap<&str, ContactMaterial>,
    origin: &str,
    meshes: MeshFiles,
) -> Result<Link> {
    let mass = l.inertial.mass.value;
    if !mass.is_finite() || mass < 0.0 {
        return Err(invalid(
            origin,
            format!("link `{}` has invalid mass {mass}", l.name),
        ));
    }
    let i = &l.inertial.inertia;
    let inertia = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    if inertia.iter().any(|v| !v.is_finite()) || i.ixx < 0.0 || i.iyy < 0.0 || i.izz < 0.0 {
        return Err(invalid(
            origin,
            format!("link `{}` has an invalid inertia tensor", l.name),
        ));
    }
    if mass > 0.0 {
        let ev = inertia.symmetric_eigenvalues();
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        let tol = 1e-9 * (a + b + c).abs().max(1e-12);
        if ev.iter().any(|&e| e < -tol) || a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(invalid(
                origin,
                format!(
                    "link `{}`: inertia violates the triangle inequality",
                    l.name
                ),
            ));
        }
    }
    let inertial = (mass > 0.0).then(|| Inertial {
        mass,
        origin: pose(&l.inertial.origin),
        inertia,
    });
    let mut visuals = Vec::new();
    for (k, v) in l.visual.iter().enumerate() {
        let what = format!("visual {k} of link `{}`", l.name);
        visuals.push(Geom {
            name: v.name.clone(),
            origin: pose(&v.origin),
            shape: shape(&v.geometry, &what, origin, None)?,
            rgba: rgba(&v.material, named, &what, origin)?,
        });
    }
    let colour = visuals
        .first()
        .map(|v| v.rgba)
        .unwrap_or([0.7, 0.7, 0.7, 1.0]);
    let mut collisions = Vec::new();
    for (k, c) in l.collision.iter().enumerate() {
        let what = format!("collision {k} of link `{}`", l.name);
        collisions.push(Geom {
            name: c.name.clone(),
            origin: pose(&c.origin),
            shape: shape(&c.geometry, &what, origin, Some(meshes))?,
            rgba: colour,
        });
    }
    Ok(Link {
        name: l.name.clone(),
        parent_joint: None,
        inertial,
        visuals,
        collisions,
        material: materials.get(l.name.as_str()).cloned().unwrap_or_default(),
    })
}

/// One joint between links `parent` and `child` (our indices), checked.
fn joint(j: &urdf_rs::Joint, parent: usize, child: usize, origin: &str) -> Result<Joint> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        ref other => {
            return Err(invalid(
                origin,
                format!("joint `{}` has unsupported type {other:?}", j.name),
            ))
        }
    };
    let axis_v = Vector3::from(j.axis.xyz.0);
    if kind != JointKind::Fixed && !(axis_v.norm() > 1e-9 && axis_v.iter().all(|v| v.is_finite())) {
        return Err(invalid(
            origin,
            format!("joint `{}` has a zero or invalid axis", j.name),
        ));
    }
    let axis = Unit::new_normalize(if axis_v.norm() > 1e-9 {
        axis_v
    } else {
        Vector3::x()
    });
    let limits = match j.joint_type {
        urdf_rs::JointType::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
        _ if kind == JointKind::Fixed => [0.0, 0.0],
        _ => [j.limit.lower, j.limit.upper],
    };
    if kind != JointKind::Fixed && !(limits[0] <= limits[1]) {
        return Err(invalid(
            origin,
            format!(
                "joint `{}`: lower limit {} exceeds upper {}",
                j.name, limits[0], limits[1]
            ),
        ));
    }
    let (damping, friction) = j
        .dynamics
        .as_ref()
        .map(|d| (d.damping, d.friction))
        .unwrap_or((0.0, 0.0));
    for (name, v) in [
        ("damping", damping),
        ("friction", friction),
        ("effort", j.limit.effort),
    ] {
        if !v.is_finite() || v < 0.0 {
            return Err(invalid(
                origin,
                format!("joint `{}`: {name} must be >= 0, got {v}", j.name),
            ));
        }
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin: pose(&j.origin),
        axis,
        limits,
        effort: j.limit.effort,
        damping,
        friction,
        armature: 0.0,
    })
}

/// `<joint_armature>`: reflected rotor inertia on movable joints.
fn apply_armature(joints: &mut [Joint], ext: &ExtBlock, origin: &str) -> Result<()> {
    for a in &ext.joint_armature {
        let Some(j) = joints
            .iter_mut()
            .find(|j| j.name == a.joint && j.kind != JointKind::Fixed)
        else {
            return Err(invalid(
                origin,
                format!(
                    "<joint_armature> names joint `{}`, which is not a movable joint",
                    a.joint
                ),
            ));
        };
        if !a.value.is_finite() || a.value < 0.0 {
            return Err(invalid(
                origin,
                format!(
                    "joint `{}`: armature must be >= 0, got {}",
                    a.joint, a.value
                ),
            ));
        }
        j.armature = a.value;
    }
    Ok(())
}

/// `<position_actuator>`s on movable joints, checked.
fn position_actuators(
    ext: &ExtBlock,
    joints: &[Joint],
    origin: &str,
) -> Result<Vec<PositionActuator>> {
    let mut actuators = Vec::new();
    for a in &ext.position_actuator {
        if !joints
            .iter()
            .any(|j| j.name == a.joint && j.kind != JointKind::Fixed)
        {
            return Err(invalid(
                origin,
                format!(
                    "<position_actuator> names joint `{}`, which is not a movable joint",
                    a.joint
                ),
            ));
        }
        if !(a.kp.is_finite() && a.kp > 0.0 && a.ctrl_lower <= a.ctrl_upper) {
            return Err(invalid(
                origin,
                format!(
                    "<position_actuator> on `{}`: need kp > 0 and ctrl_lower <= ctrl_upper",
                    a.joint
                ),
            ));
        }
        actuators.push(PositionActuator {
            joint: a.joint.clone(),
            kp: a.kp,
            ctrl_range: [a.ctrl_lower, a.ctrl_upper],
        });
    }
    Ok(actuators)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"<robot name="t">
        <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
          <collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="5" velocity="1"/><dynamics damping="0.5" friction="0.1"/></joint>
        <vtlift><joint_armature joint="j" value="0.25"/>
          <contact_material link="b" friction="2 0.05 0.0001" solref="0.01 0.5" condim="3"/></vtlift>
    </robot>"#;

    #[test]
    fn tiny_robot_loads_with_extension() {
        let r = load_urdf_str(TINY, "<tiny>").unwrap();
        assert_eq!(r.links.len(), 2);
        assert_eq!(r.joints[0].armature, 0.25);
        assert_eq!(r.joints[0].damping, 0.5);
        assert_eq!(r.links[1].material.friction, [2.0, 0.05, 0.0001]);
        assert_eq!(
            r.links[1].collisions[0].shape,
            GeomShape::Box {
                half: Vector3::new(0.05, 0.1, 0.15)
            }
        );
    }

    fn err(text: &str) -> String {
        load_urdf_str(text, "<bad>").unwrap_err().to_string()
    }

    #[test]
    fn malformed_xml_is_a_syntax_error() {
        let e = err("<robot name='x'><link name='a'></robot>");
        assert!(e.contains("malformed URDF <bad>"), "{e}");
    }

    #[test]
    fn missing_link_is_named() {
        let e = err(&TINY.replace(r#"<child link="b"/>"#, r#"<child link="nope"/>"#));
        assert!(e.contains("child link `nope`, which does not exist"), "{e}");
    }

    #[test]
    fn negative_mass_is_named() {
        let e = err(&TINY.replacen(r#"<mass value="1"/>"#, r#"<mass value="-2"/>"#, 1));
        assert!(e.contains("link `a` has invalid mass -2"), "{e}");
    }

    #[test]
    fn mesh_and_bad_extension_are_rejected() {
        let e = err(&TINY.replace(
            r#"<box size="0.1 0.2 0.3"/>"#,
            r#"<mesh filename="x.stl"/>"#,
        ));
        assert!(e.contains("mesh `x.stl` is not a built-in asset"), "{e}");
        let e = err(&TINY.replace(
            r#"<box size="0.1 0.2 0.3"/>"#,
            r#"<mesh filename="package://p/x.stl"/>"#,
        ));
        assert!(e.contains("URIs are not resolved"), "{e}");
        let e = err(&TINY.replace(
            r#"<collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision>"#,
            r#"<visual><geometry><mesh filename="meshes/finger_hull.obj"/></geometry></visual>"#,
        ));
        assert!(e.contains("visual meshes are not supported"), "{e}");
        let e = err(&TINY.replace(r#"joint_armature joint="j""#, r#"joint_armature joint="k""#));
        assert!(e.contains("names joint `k`"), "{e}");
        let e = err(&TINY.replace(r#"solref="0.01 0.5""#, r#"solref="0.01""#));
        assert!(e.contains("expected 2 numbers"), "{e}");
    }

    #[test]
    fn collision_meshes_become_their_hull_from_assets_or_the_urdf_folder() {
        let with = |file: &str, scale: &str| {
            TINY.replace(
                r#"<box size="0.1 0.2 0.3"/>"#,
                &format!(r#"<mesh filename="{file}"{scale}/>"#),
            )
        };
        let r = load_urdf_str(&with("meshes/finger_hull.obj", ""), "<t>").unwrap();
        let GeomShape::ConvexMesh { vertices, file } = &r.links[1].collisions[0].shape else {
            panic!("not a mesh");
        };
        assert_eq!(
            (vertices.len(), file.as_str()),
            (18, "meshes/finger_hull.obj")
        );
        // robosuite's finger mesh bounding box: x ±0.0105, y [-0.0001, 0.0264], z [0.0001, 0.0539].
        let (centre, half) = r.links[1].collisions[0].shape.bounding_box();
        let (lo, hi) = (centre - half, centre + half);
        let want = [(-0.0105, 0.0105), (-0.0001, 0.0264), (0.0001, 0.0539)];
        for k in 0..3 {
            assert!(
                (lo[k] - want[k].0).abs() < 1e-4 && (hi[k] - want[k].1).abs() < 1e-4,
                "{lo} {hi}"
            );
        }

        // From a file: the mesh is found next to the URDF, and scaled.
        let dir = std::env::temp_dir().join(format!("vtlift-urdf-mesh-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("m")).unwrap();
        std::fs::write(
            dir.join("m/t.obj"),
            crate::assets::builtin_file("meshes/finger_hull.obj").unwrap(),
        )
        .unwrap();
        std::fs::write(dir.join("r.urdf"), with("m/t.obj", r#" scale="2 2 2""#)).unwrap();
        let r2 = load_urdf_file(&dir.join("r.urdf")).unwrap();
        let (_, half2) = r2.links[1].collisions[0].shape.bounding_box();
        assert!((half2 - 2.0 * half).norm() < 1e-7, "{half2} vs {half}");
        std::fs::write(dir.join("r.urdf"), with("m/missing.obj", "")).unwrap();
        let e = load_urdf_file(&dir.join("r.urdf")).unwrap_err().to_string();
        assert!(e.contains("missing.obj"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn two_roots_are_rejected() {
        let e = err(&TINY.replace(r#"<link name="b">"#, r#"<link name="c"/><link name="b">"#));
        assert!(e.contains("exactly one root"), "{e}");
    }
}
