//! `vtlift sim …`: poke the physics: close on a box, lift it, print the MuJoCo scene.
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use serde_json::json;
use vtlift_sim::condition::{study_test_conditions, Condition, Domain};
use vtlift_sim::experiments;
use vtlift_sim::protocol::sampler;
use vtlift_sim::Sim;

/// Which scene to simulate: a study condition, optionally with its box changed.
#[derive(Args, Clone, Debug)]
pub struct SceneArgs {
    /// Study test condition to start from, as DOMAIN:INDEX (e.g. id:0, physics_ood:12).
    #[arg(long, default_value = "id:0")]
    pub condition: String,
    /// Box geometry key (legacy_cube, squat_box, tall_box, wide_box, narrow_tall_box).
    #[arg(long)]
    pub geometry: Option<String>,
    /// Box mass (kg).
    #[arg(long)]
    pub mass: Option<f64>,
    /// Sliding friction of the box and fingers.
    #[arg(long)]
    pub friction: Option<f64>,
    /// Finger actuator force cap (N).
    #[arg(long)]
    pub cap: Option<f64>,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
}

impl SceneArgs {
    /// The condition these arguments describe (box centred under the gripper, no offset).
    pub fn condition(&self) -> Result<Condition> {
        let mut c = parse_condition_ref(&self.condition)?;
        if let Some(g) = &self.geometry {
            c.half_size =
                sampler::geometry_half(g).with_context(|| format!("unknown geometry `{g}`"))?;
            c.geometry = g.clone();
        }
        if let Some(m) = self.mass {
            c.mass = m;
        }
        if let Some(f) = self.friction {
            c.friction = f;
        }
        if let Some(cap) = self.cap {
            c.actuator_cap = cap;
        }
        c.cube_init[2] = vtlift_sim::scene::TABLE_TOP_Z + c.half_size[2] + 0.001;
        c.validate()?;
        Ok(c)
    }

    /// The engine and its settings.
    pub fn backend(&self) -> Result<vtlift_sim::backend::Engine> {
        self.engine.engine()
    }
}

/// Parses DOMAIN:INDEX into a study test condition.
pub fn parse_condition_ref(s: &str) -> Result<Condition> {
    let (d, i) = s
        .split_once(':')
        .with_context(|| format!("`{s}`: expected DOMAIN:INDEX, e.g. id:0"))?;
    let domain = Domain::parse(d).with_context(|| {
        format!("unknown domain `{d}` (id, geometry_ood, physics_ood, combined_ood)")
    })?;
    let index: usize = i
        .parse()
        .with_context(|| format!("`{i}` is not an index"))?;
    study_test_conditions()
        .into_iter()
        .find(|c| c.domain == domain && c.index == index)
        .with_context(|| format!("the study has no condition {domain}:{index} (indices 0-29)"))
}

#[derive(Args)]
pub struct SimArgs {
    #[command(subcommand)]
    what: SimWhat,
}

#[derive(Subcommand)]
enum SimWhat {
    /// Approach, close on the box and hold it on the table; print per-substep finger forces.
    Hold {
        #[command(flatten)]
        scene: SceneArgs,
        /// Gripper rate while closing (−1..1; the study's script uses 0.15–1).
        #[arg(long, default_value_t = 1.0, value_parser = crate::args::gripper_rate)]
        rate: f64,
        /// Actions of closing and holding (20 Hz).
        #[arg(long, default_value_t = 20)]
        actions: usize,
        /// Print JSON (per-substep forces) instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Approach, close, lift the grip site 0.10 m and hold; print the trace and a summary.
    Lift {
        #[command(flatten)]
        scene: SceneArgs,
        /// Lift height of the grip site (m, up to 0.25).
        #[arg(long, default_value_t = 0.10, value_parser = crate::args::lift_height)]
        height: f64,
        /// Actions of holding after the lift.
        #[arg(long, default_value_t = 30)]
        hold: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print the scene of a condition as MuJoCo MJCF (what the mujoco backend compiles).
    Mjcf {
        #[command(flatten)]
        scene: SceneArgs,
    },
}

pub fn run(args: SimArgs) -> Result<()> {
    match args.what {
        SimWhat::Hold {
            scene,
            rate,
            actions,
            json,
        } => {
            let c = scene.condition()?;
            let mut sim = Sim::new(scene.backend()?)?;
            let trace = experiments::hold(&mut sim, &c, rate, actions)?;
            if json {
                let subs: Vec<_> = trace
                    .iter()
                    .flat_map(|a| {
                        a.substep_tactile_n.iter().zip(&a.substep_support_n).enumerate().map(move |(j, (t, s))| {
                            json!({"t": a.t, "substep": j, "time_s": (a.t as f64 * 25.0 + j as f64 + 1.0) * 0.002,
                                   "tactile_n": t, "support_n": s})
                        })
                    })
                    .collect();
                println!(
                    "{}",
                    serde_json::to_string_pretty(
                        &json!({"condition": c, "backend": sim.backend().name(), "substeps": subs})
                    )?
                );
            } else {
                println!(
                    "{} on {}: {} box, m {} kg, mu {}, cap {} N",
                    sim.backend().name(),
                    c.episode_id,
                    c.geometry,
                    c.mass,
                    c.friction,
                    c.actuator_cap
                );
                println!(
                    "{:>4} {:>9} {:>9} {:>9} {:>9} {:>9}",
                    "t", "F1 n (N)", "F2 n (N)", "peak (N)", "support", "fingers"
                );
                for a in &trace {
                    let last = a.substep_tactile_n.last().copied().unwrap_or([0.0; 6]);
                    let peak = a
                        .substep_tactile_n
                        .iter()
                        .map(|v| v[0].max(v[3]))
                        .fold(0.0, f64::max);
                    println!(
                        "{:>4} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>+.4}/{:>+.4}",
                        a.t,
                        last[0],
                        last[3],
                        peak,
                        a.substep_support_n.last().unwrap_or(&0.0),
                        a.finger_q_m[0],
                        a.finger_q_m[1]
                    );
                }
            }
        }
        SimWhat::Lift {
            scene,
            height,
            hold,
            json,
        } => {
            let c = scene.condition()?;
            let mut sim = Sim::new(scene.backend()?)?;
            let trace = experiments::lift(&mut sim, &c, 15, height, hold)?;
            let (before, last) = (&trace[14], trace.last().expect("non-empty trace"));
            let tac = last.substep_tactile_n.last().copied().unwrap_or([0.0; 6]);
            let summary = json!({
                "backend": sim.backend().name(),
                "condition": c.episode_id, "geometry": c.geometry, "mass_kg": c.mass, "friction": c.friction, "cap_n": c.actuator_cap,
                "grip_site_rise_m": last.site_z_m - before.site_z_m,
                "box_rise_m": last.cube_height_m - before.cube_height_m,
                "hold_normal_n": [tac[0], tac[3]],
                "hold_shear_t1_sum_n": tac[1] + tac[4],
                "weight_n": c.mass * 9.81,
                "lifted": last.substep_support_n.iter().all(|s| *s == 0.0),
            });
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&json!({"summary": summary, "trace": trace}))?
                );
            } else {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            }
        }
        SimWhat::Mjcf { scene } => {
            let c = scene.condition()?;
            print!(
                "{}",
                vtlift_sim::mjcf::scene_xml(
                    &vtlift_sim::assets::panda(),
                    &vtlift_sim::scene::Scene::of(&c)
                )
            );
        }
    }
    Ok(())
}
