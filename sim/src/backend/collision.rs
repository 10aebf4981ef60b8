//! Which geometry may touch which, shared by every backend.
//!
//! The protocol only needs contacts involving the gripper and the box: the arm links 1–7 never
//! reach the box or the table during the study's episodes (the approach is scripted from above),
//! so they carry visual geometry only. Pairs that can collide, as robosuite's contype /
//! conaffinity and parent–child filtering leave them among these geoms:
//! box–table, box–floor, box–hand, box–pad, box–finger hull, hand/pad/hull–table,
//! pad 1–pad 2 (the pads meet when the gripper closes on nothing), and a finger hull with the
//! *other* finger's pad. The two finger hulls never touch (robosuite: contype 0, conaffinity 1
//! on both), nor does a hull touch its own pad (parent and child) or the hand (its parent).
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
    /// Finger 1's (left) pad.
    Pad1,
    /// Finger 2's (right) pad.
    Pad2,
    /// Finger 1's body: robosuite's finger collision hull.
    Hull1,
    /// Finger 2's body.
    Hull2,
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
            Class::Pad1 => 16,
            Class::Pad2 => 32,
            Class::Arm => 64,
            Class::Hull1 => 128,
            Class::Hull2 => 256,
        }
    }

    /// The mask of classes this class collides with.
    pub fn filter(self) -> u32 {
        use Class::*;
        let of = |cs: &[Class]| cs.iter().fold(0, |m, c| m | c.bit());
        match self {
            Table => of(&[Cube, Hand, Pad1, Pad2, Hull1, Hull2]),
            Floor => of(&[Cube]),
            Cube => of(&[Table, Floor, Hand, Pad1, Pad2, Hull1, Hull2]),
            Hand => of(&[Table, Cube]),
            Pad1 => of(&[Table, Cube, Pad2, Hull2]),
            Pad2 => of(&[Table, Cube, Pad1, Hull1]),
            Hull1 => of(&[Table, Cube, Pad2]),
            Hull2 => of(&[Table, Cube, Pad1]),
            Arm => 0,
        }
    }

    /// The finger (0 = left, 1 = right) this class belongs to: its pad and its hull count in
    /// that finger's tactile sums, as robosuite's finger geom sets do.
    pub fn finger(self) -> Option<u8> {
        match self {
            Class::Pad1 | Class::Hull1 => Some(0),
            Class::Pad2 | Class::Hull2 => Some(1),
            _ => None,
        }
    }

    /// Whether two classes collide (symmetric).
    pub fn collides(self, other: Class) -> bool {
        self.filter() & other.bit() != 0 && other.filter() & self.bit() != 0
    }
}

/// The class of a robot link's collision geometry, by link name.
pub fn link_class(name: &str) -> Class {
    if name == scene::PAD_LINKS[0] {
        Class::Pad1
    } else if name == scene::PAD_LINKS[1] {
        Class::Pad2
    } else if name == scene::FINGER_BODY_LINKS[0] {
        Class::Hull1
    } else if name == scene::FINGER_BODY_LINKS[1] {
        Class::Hull2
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
        .chain(scene::FINGER_BODY_LINKS)
        .chain(scene::PAD_LINKS);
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

#[cfg(test)]
mod tests {
    use super::Class::*;

    #[test]
    fn pairs_follow_robosuites_filtering() {
        let all = [Table, Floor, Cube, Hand, Pad1, Pad2, Hull1, Hull2, Arm];
        for a in all {
            for b in all {
                assert_eq!(a.collides(b), b.collides(a), "{a:?} {b:?}");
            }
        }
        assert!(Pad1.collides(Pad2) && Hull1.collides(Pad2) && Hull2.collides(Pad1));
        assert!(!Hull1.collides(Hull2) && !Hull1.collides(Pad1) && !Hull1.collides(Hand));
        assert!(Hull1.collides(Cube) && Hand.collides(Cube) && !Arm.collides(Cube));
        assert_eq!(
            (Hull2.finger(), Pad1.finger(), Hand.finger()),
            (Some(1), Some(0), None)
        );
    }
}
