//! Which geometry may touch which, shared by every backend.
//!
//! The protocol only needs contacts involving the gripper and the box: the arm links 1–7 never
//! reach the box or the table during the study's episodes (the approach is scripted from above),
//! so they carry visual geometry only. Pairs that can collide:
//! box–table, box–floor, box–hand, box–finger (pads and finger bodies),
//! hand/finger–table, finger 1–finger 2 (the pads meet when the gripper closes on nothing).
use crate::robot::description::RobotDescription;
use crate::scene;

/// The collision class of a geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Class {
    /// The table box.
    Table,
    /// The floor plane.
    Floor,
    /// The box being lifted.
    Cube,
    /// The gripper housing.
    Hand,
    /// Finger 1 (left): finger body and pad.
    Finger1,
    /// Finger 2 (right).
    Finger2,
    /// Any other robot link: collides with nothing.
    Arm,
}

impl Class {
    /// A bit for collision-group masks.
    pub fn bit(self) -> u32 {
        match self {
            Class::Table => 1,
            Class::Floor => 2,
            Class::Cube => 4,
            Class::Hand => 8,
            Class::Finger1 => 16,
            Class::Finger2 => 32,
            Class::Arm => 64,
        }
    }

    /// The mask of classes this class collides with.
    pub fn filter(self) -> u32 {
        use Class::*;
        let of = |cs: &[Class]| cs.iter().fold(0, |m, c| m | c.bit());
        match self {
            Table => of(&[Cube, Hand, Finger1, Finger2]),
            Floor => of(&[Cube]),
            Cube => of(&[Table, Floor, Hand, Finger1, Finger2]),
            Hand => of(&[Table, Cube]),
            Finger1 => of(&[Table, Cube, Finger2]),
            Finger2 => of(&[Table, Cube, Finger1]),
            Arm => 0,
        }
    }

    /// Whether two classes collide (symmetric).
    pub fn collides(self, other: Class) -> bool {
        self.filter() & other.bit() != 0 && other.filter() & self.bit() != 0
    }
}

/// The class of a robot link's collision geometry, by link name.
pub fn link_class(name: &str) -> Class {
    if scene::FINGER1_LINKS.contains(&name) {
        Class::Finger1
    } else if scene::FINGER2_LINKS.contains(&name) {
        Class::Finger2
    } else if name == scene::GRIPPER_LINK || name == scene::HAND_LINK {
        Class::Hand
    } else {
        Class::Arm
    }
}

/// Checks that the description has every link and joint the scene needs.
pub fn check_robot(robot: &RobotDescription) -> crate::Result<()> {
    let links = [scene::GRIP_SITE_LINK, scene::HAND_LINK, scene::GRIPPER_LINK]
        .into_iter()
        .chain(scene::FINGER1_LINKS)
        .chain(scene::FINGER2_LINKS);
    for l in links {
        if robot.link_index(l).is_none() {
            return Err(crate::SimError::MissingLink(l.into()));
        }
    }
    for j in scene::ARM_JOINTS.iter().chain(scene::FINGER_JOINTS.iter()) {
        match robot.joint_index(j) {
            Some(i) if robot.joints[i].kind != crate::robot::description::JointKind::Fixed => {}
            _ => return Err(crate::SimError::MissingJoint((*j).into())),
        }
    }
    for j in scene::FINGER_JOINTS {
        if !robot.actuators.iter().any(|a| a.joint == j) {
            return Err(crate::SimError::UrdfInvalid {
                origin: robot.name.clone(),
                message: format!("joint `{j}` has no <position_actuator> in the <vtlift> block"),
            });
        }
    }
    Ok(())
}
