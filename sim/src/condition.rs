//! One environment's parameters, and condition tables in the study's CSV format.
//!
//! The study ships its 468 environments as tables (`assets/protocol/*.csv`, columns described
//! in `assets/protocol/README.md`); a user's own CSV with the same columns works the same way.
use crate::error::{Result, SimError};
use serde::{Deserialize, Serialize};

/// The evaluation domain of a condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Domain {
    /// In-distribution geometry and physics.
    Id,
    /// Held-out box geometries.
    GeometryOod,
    /// Out-of-distribution mass and friction.
    PhysicsOod,
    /// Both shifts.
    CombinedOod,
}

impl Domain {
    /// All domains in the study's reporting order.
    pub const ALL: [Domain; 4] = [
        Domain::Id,
        Domain::GeometryOod,
        Domain::PhysicsOod,
        Domain::CombinedOod,
    ];

    /// The study's name (`id`, `geometry_ood`, …).
    pub fn name(self) -> &'static str {
        match self {
            Domain::Id => "id",
            Domain::GeometryOod => "geometry_ood",
            Domain::PhysicsOod => "physics_ood",
            Domain::CombinedOod => "combined_ood",
        }
    }

    /// Parses the study's name.
    pub fn parse(s: &str) -> Option<Domain> {
        Domain::ALL.into_iter().find(|d| d.name() == s)
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that defines one episode's environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// train / val / calibration / test / counterfactual, or a user's label.
    pub split: String,
    /// Evaluation domain.
    pub domain: Domain,
    /// Index within the split (collection) or domain (test, branch).
    pub index: usize,
    /// e.g. `id_000`, `train_0000`.
    pub episode_id: String,
    /// Episode seed (drives every per-episode random stream).
    pub seed: u64,
    /// Collecting controller (`script` or `force_feedback`) for collection rows.
    pub controller: Option<String>,
    /// Box geometry key (legacy_cube, squat_box, tall_box, wide_box, narrow_tall_box).
    pub geometry: String,
    /// Box half sizes (m) along world x, y, z at reset (the box starts unrotated).
    pub half_size: [f64; 3],
    /// Box mass (kg).
    pub mass: f64,
    /// Sliding friction coefficient of the box and of every finger geometry.
    pub friction: f64,
    /// Force limit of each finger actuator (N).
    pub actuator_cap: f64,
    /// Peak-force budget of the joint-success outcome (N).
    pub force_budget: f64,
    /// Scripted closing-rate scale.
    pub grip_rate: f64,
    /// Scripted probe lift during actions 62–77 (m).
    pub probe_amplitude: f64,
    /// Scripted lift height (m).
    pub lift_height: f64,
    /// Horizontal grasp-target offset from the box centre (m, world x and y).
    pub grasp_offset: [f64; 2],
    /// Scripted gripper variant 0–3.
    pub behavior: u8,
    /// Initial box centre (m, world); z = table top + half_z + 0.001.
    pub cube_init: [f64; 3],
}

/// Aperture of the fully open pads (m): 0.08 + 2 (0.0085 − 0.005 − 0.004).
pub const MAX_APERTURE_M: f64 = 0.079;
/// Minimum static safety ratio of the grasp screen (study Eq. 2).
pub const MIN_SAFETY_RATIO: f64 = 1.5;
/// Gravitational acceleration used by the screen (m/s²).
pub const SCREEN_G: f64 = 9.81;
/// Force proxy ceiling of the screen (N).
pub const SCREEN_FORCE_CAP: f64 = 8.0;

/// The static antipodal grasp screen of a condition (study Eq. 2 and the aperture check).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Feasibility {
    /// 2 μ min(8, cap) / (m g).
    pub safety_ratio: f64,
    /// 2 ‖(hx, hy)‖ + 2 ‖offset‖ + 0.002 (m).
    pub required_aperture_m: f64,
}

impl Feasibility {
    /// Whether both screens pass (1e-12 tolerance, as the study).
    pub fn passes(&self) -> bool {
        self.safety_ratio >= MIN_SAFETY_RATIO - 1e-12
            && self.required_aperture_m <= MAX_APERTURE_M + 1e-12
    }
}

impl Condition {
    /// The grasp screen of this condition.
    pub fn feasibility(&self) -> Feasibility {
        let [hx, hy, _] = self.half_size;
        let [ox, oy] = self.grasp_offset;
        Feasibility {
            safety_ratio: 2.0 * self.friction * self.actuator_cap.min(SCREEN_FORCE_CAP)
                / (self.mass * SCREEN_G),
            required_aperture_m: 2.0 * hx.hypot(hy) + 2.0 * ox.hypot(oy) + 0.002,
        }
    }

    /// Weight of the box (N) as the study computes it (m · 9.81).
    pub fn weight_n(&self) -> f64 {
        self.mass * SCREEN_G
    }

    /// The grasp target g* (m, world): box centre + offset, 2 mm above the initial centre.
    pub fn grasp_target(&self) -> [f64; 3] {
        [
            self.cube_init[0] + self.grasp_offset[0],
            self.cube_init[1] + self.grasp_offset[1],
            self.cube_init[2] + 0.002,
        ]
    }

    /// Checks every field's range and the grasp screen; names the first problem.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, value: f64, why: &str| {
            Err(SimError::InvalidParameter {
                name: format!("{} ({}): {name}", self.episode_id, self.seed),
                value,
                why: why.into(),
            })
        };
        if crate::protocol::sampler::geometry_half(&self.geometry).is_none() {
            let keys: Vec<&str> = crate::protocol::sampler::GEOMETRIES
                .iter()
                .map(|(k, _)| *k)
                .collect();
            return Err(SimError::Data {
                origin: format!("{} ({})", self.episode_id, self.seed),
                message: format!(
                    "unknown geometry `{}` (known: {})",
                    self.geometry,
                    keys.join(", ")
                ),
            });
        }
        for (k, h) in self.half_size.iter().enumerate() {
            if !(h.is_finite() && *h > 0.0 && *h < 0.2) {
                return bad(
                    ["half_x", "half_y", "half_z"][k],
                    *h,
                    "must be in (0, 0.2) m",
                );
            }
        }
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return bad("mass", self.mass, "must be positive (kg)");
        }
        if !(self.friction.is_finite() && self.friction > 0.0) {
            return bad("friction", self.friction, "must be positive");
        }
        if !(self.actuator_cap.is_finite() && self.actuator_cap > 0.0) {
            return bad("actuator_cap", self.actuator_cap, "must be positive (N)");
        }
        if !(self.force_budget.is_finite() && self.force_budget > 0.0) {
            return bad("force_budget", self.force_budget, "must be positive (N)");
        }
        if !(self.grip_rate.is_finite() && self.grip_rate > 0.0 && self.grip_rate <= 1.0) {
            return bad("grip_rate", self.grip_rate, "must be in (0, 1]");
        }
        if !(self.probe_amplitude.is_finite() && self.probe_amplitude >= 0.0) {
            return bad("probe_amplitude", self.probe_amplitude, "must be >= 0 (m)");
        }
        if !(self.lift_height.is_finite() && self.lift_height > 0.0) {
            return bad("lift_height", self.lift_height, "must be positive (m)");
        }
        if self.behavior > 3 {
            return bad("behavior", self.behavior as f64, "must be 0, 1, 2 or 3");
        }
        let off = self.grasp_offset[0].hypot(self.grasp_offset[1]);
        if !(off.is_finite() && off <= 0.0035 + 1e-9) {
            return bad("grasp_offset", off, "norm must be <= 0.0035 m");
        }
        if self.cube_init.iter().any(|v| !v.is_finite()) {
            return bad("cube_init", f64::NAN, "must be finite");
        }
        let expect_z = crate::scene::TABLE_TOP_Z + self.half_size[2] + 0.001;
        if (self.cube_init[2] - expect_z).abs() > 1e-6 {
            return bad(
                "cube_init_z",
                self.cube_init[2],
                "must equal 0.8 + half_z + 0.001",
            );
        }
        let f = self.feasibility();
        if f.safety_ratio < MIN_SAFETY_RATIO - 1e-12 {
            return bad(
                "safety_ratio",
                f.safety_ratio,
                "infeasible: 2 mu min(8, cap) / (m g) < 1.5",
            );
        }
        if f.required_aperture_m > MAX_APERTURE_M + 1e-12 {
            return bad(
                "required_aperture_m",
                f.required_aperture_m,
                "infeasible: the box does not fit the open gripper (0.079 m)",
            );
        }
        Ok(())
    }
}

const COLUMNS: [&str; 23] = [
    "split",
    "domain",
    "index",
    "episode_id",
    "seed",
    "controller",
    "geometry",
    "half_x",
    "half_y",
    "half_z",
    "mass",
    "friction",
    "actuator_cap",
    "force_budget",
    "grip_rate",
    "probe_amplitude",
    "lift_height",
    "grasp_offset_x",
    "grasp_offset_y",
    "behavior",
    "cube_init_x",
    "cube_init_y",
    "cube_init_z",
];

/// Parses a condition table (header row + one condition per line, comma-separated, no
/// quoting; CRLF or LF). Extra columns are ignored; each row is validated.
pub fn parse_conditions_csv(text: &str, origin: &str) -> Result<Vec<Condition>> {
    let data_err = |line: usize, message: String| SimError::Data {
        origin: format!("{origin}:{line}"),
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(data_err(1, "empty file: expected a header row".into()));
    };
    let names: Vec<&str> = header
        .trim_end_matches('\r')
        .split(',')
        .map(str::trim)
        .collect();
    let mut col = [0usize; COLUMNS.len()];
    for (k, c) in COLUMNS.iter().enumerate() {
        col[k] = names
            .iter()
            .position(|n| n == c)
            .ok_or_else(|| data_err(1, format!("missing column `{c}`")))?;
    }
    let mut out = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for (ln, line) in lines {
        let line_no = ln + 1;
        let fields: Vec<&str> = line
            .trim_end_matches('\r')
            .split(',')
            .map(str::trim)
            .collect();
        if fields.len() < names.len() {
            return Err(data_err(
                line_no,
                format!("expected {} fields, found {}", names.len(), fields.len()),
            ));
        }
        let get = |k: usize| fields[col[k]];
        let num = |k: usize| -> Result<f64> {
            get(k).parse::<f64>().map_err(|_| {
                data_err(
                    line_no,
                    format!("column `{}`: `{}` is not a number", COLUMNS[k], get(k)),
                )
            })
        };
        let int = |k: usize| -> Result<u64> {
            get(k).parse::<u64>().map_err(|_| {
                data_err(
                    line_no,
                    format!(
                        "column `{}`: `{}` is not a non-negative integer",
                        COLUMNS[k],
                        get(k)
                    ),
                )
            })
        };
        let domain = Domain::parse(get(1)).ok_or_else(|| {
            data_err(
                line_no,
                format!("column `domain`: unknown domain `{}`", get(1)),
            )
        })?;
        let controller = match get(5) {
            "" => None,
            c @ ("script" | "force_feedback") => Some(c.to_string()),
            other => {
                return Err(data_err(
                    line_no,
                    format!("column `controller`: unknown controller `{other}`"),
                ))
            }
        };
        let behavior = u8::try_from(int(19)?)
            .ok()
            .filter(|b| *b <= 3)
            .ok_or_else(|| {
                data_err(
                    line_no,
                    format!("column `behavior`: `{}` is not 0, 1, 2 or 3", get(19)),
                )
            })?;
        let c = Condition {
            split: get(0).to_string(),
            domain,
            index: int(2)? as usize,
            episode_id: get(3).to_string(),
            seed: int(4)?,
            controller,
            geometry: get(6).to_string(),
            half_size: [num(7)?, num(8)?, num(9)?],
            mass: num(10)?,
            friction: num(11)?,
            actuator_cap: num(12)?,
            force_budget: num(13)?,
            grip_rate: num(14)?,
            probe_amplitude: num(15)?,
            lift_height: num(16)?,
            grasp_offset: [num(17)?, num(18)?],
            behavior,
            cube_init: [num(20)?, num(21)?, num(22)?],
        };
        c.validate().map_err(|e| data_err(line_no, e.to_string()))?;
        if let Some(first) = seen.insert(c.episode_id.clone(), line_no) {
            return Err(data_err(
                line_no,
                format!(
                    "episode_id `{}` already used on line {first}; ids must be unique",
                    c.episode_id
                ),
            ));
        }
        out.push(c);
    }
    if out.is_empty() {
        return Err(data_err(
            1,
            "no conditions: the file has a header only".into(),
        ));
    }
    Ok(out)
}

/// The study's 120 test conditions in protocol order.
pub fn study_test_conditions() -> Vec<Condition> {
    parse_conditions_csv(
        crate::assets::TEST_ENVS_CSV,
        "assets/protocol/test_envs.csv",
    )
    .expect("built-in test_envs.csv is valid (checked by tests)")
}

/// The study's 336 collection conditions (train, val, calibration).
pub fn study_collection_conditions() -> Vec<Condition> {
    parse_conditions_csv(
        crate::assets::TRAIN_ENVS_CSV,
        "assets/protocol/train_envs.csv",
    )
    .expect("built-in train_envs.csv is valid (checked by tests)")
}

/// The study's 12 branch-diagnostic conditions.
pub fn study_branch_conditions() -> Vec<Condition> {
    parse_conditions_csv(
        crate::assets::BRANCH_ENVS_CSV,
        "assets/protocol/branch_envs.csv",
    )
    .expect("built-in branch_envs.csv is valid (checked by tests)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_tables_load_and_pass_the_screen() {
        let t = study_test_conditions();
        assert_eq!(t.len(), 120);
        for (k, d) in Domain::ALL.iter().enumerate() {
            assert!(t[k * 30..(k + 1) * 30].iter().all(|c| c.domain == *d));
        }
        assert_eq!(study_collection_conditions().len(), 336);
        assert_eq!(study_branch_conditions().len(), 12);
        // The tables' own screen columns agree with ours.
        let c = &t[0];
        let f = c.feasibility();
        assert!((f.safety_ratio - 12.232415902140671).abs() < 1e-9);
        assert!((f.required_aperture_m - 0.0635660158755109).abs() < 1e-12);
    }

    #[test]
    fn bad_tables_are_named() {
        let text = crate::assets::TEST_ENVS_CSV;
        let header = text.lines().next().unwrap();
        let row = text.lines().nth(1).unwrap();
        let e = parse_conditions_csv(
            &format!("{}\n{row}", header.replace("mass,", "weight,")),
            "u.csv",
        )
        .unwrap_err();
        assert!(e.to_string().contains("missing column `mass`"), "{e}");
        let e = parse_conditions_csv(
            &format!("{header}\n{}", row.replacen(",0.06,", ",heavy,", 1)),
            "u.csv",
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("u.csv:2") && e.to_string().contains("`heavy` is not a number"),
            "{e}"
        );
        // Mass 5 kg with friction 0.6 and cap 6 N fails the safety screen.
        let e = parse_conditions_csv(
            &format!("{header}\n{}", row.replacen(",0.06,", ",5.0,", 1)),
            "u.csv",
        )
        .unwrap_err();
        assert!(e.to_string().contains("infeasible"), "{e}");
        // Issue 15, defect 7: unknown geometry, duplicate ids, header only, behavior > 255.
        let e = parse_conditions_csv(
            &format!("{header}\n{}", row.replacen(",legacy_cube,", ",sphere,", 1)),
            "u.csv",
        )
        .unwrap_err();
        assert!(e.to_string().contains("unknown geometry `sphere`"), "{e}");
        let e = parse_conditions_csv(&format!("{header}\n{row}\n{row}"), "u.csv").unwrap_err();
        assert!(
            e.to_string().contains("u.csv:3") && e.to_string().contains("already used on line 2"),
            "{e}"
        );
        let e = parse_conditions_csv(&format!("{header}\n"), "u.csv").unwrap_err();
        assert!(e.to_string().contains("header only"), "{e}");
        let mut fields: Vec<&str> = row.split(',').collect();
        fields[19] = "256";
        let e =
            parse_conditions_csv(&format!("{header}\n{}", fields.join(",")), "u.csv").unwrap_err();
        assert!(e.to_string().contains("`256` is not 0, 1, 2 or 3"), "{e}");
        fields[19] = "0";
        fields[4] = "18446744073709551616";
        let e =
            parse_conditions_csv(&format!("{header}\n{}", fields.join(",")), "u.csv").unwrap_err();
        assert!(e.to_string().contains("column `seed`"), "{e}");
    }
}
