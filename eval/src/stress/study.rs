//! The study's stress results (§V-D), for the table beside ours.

/// What the study reports for one method group under its (real) residual bank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyStress {
    /// Our group name.
    pub group: &'static str,
    /// The study's label.
    pub label: &'static str,
    /// Stress-minus-clean joint success (pp): point, lo, hi; `None` where the study only
    /// states that the clean rates were retained.
    pub joint_pp: Option<[f64; 3]>,
    /// The study retains the clean joint-success and force-violation rates exactly.
    pub retains_clean: bool,
}

/// The study's five stressed groups (11 configurations), in its order.
pub const STUDY_STRESS: [StudyStress; 5] = [
    StudyStress {
        group: "wm-rl-vt",
        label: "WM-RL VT",
        joint_pp: Some([-1.1, -3.3, 0.0]),
        retains_clean: false,
    },
    StudyStress {
        group: "iql-vt",
        label: "IQL VT",
        joint_pp: Some([1.1, -2.2, 5.6]),
        retains_clean: false,
    },
    StudyStress {
        group: "model-guard",
        label: "Model+guard",
        joint_pp: None,
        retains_clean: true,
    },
    StudyStress {
        group: "ffb",
        label: "FFB",
        joint_pp: None,
        retains_clean: true,
    },
    StudyStress {
        group: "reactive-guard",
        label: "Reactive+guard",
        joint_pp: None,
        retains_clean: true,
    },
];

/// The study's entry for a group.
pub fn study_stress(group: &str) -> Option<&'static StudyStress> {
    STUDY_STRESS.iter().find(|s| s.group == group)
}
