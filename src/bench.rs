//! `vtlift bench …`: throughput benchmarks printed as JSON objects with ratios.
use anyhow::Result;
use clap::{Args, Subcommand};
use serde_json::{json, Value};
use std::time::Instant;
use vtlift_sim::backend::BackendKind;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::{experiments, policy, Sim};

/// MuJoCo's raw `mj_step` on robosuite's Lift model while grasping, this 2-core machine
/// (reference notes §12a): steps per second.
const MUJOCO_RAW_GRASP_STEPS_PER_S: f64 = 23_500.0;
/// The study's Python stack with its 64 × 64 camera on this machine (notes §12c): actions/s.
const STUDY_PYTHON_ENV_ACTIONS_PER_S: [f64; 2] = [13.7, 16.0];

#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Physics + controller throughput of a grasp-and-hold (no camera).
    Sim {
        /// Print one JSON line (default: pretty JSON).
        #[arg(long)]
        json: bool,
        /// Timed hold actions per engine.
        #[arg(long, default_value_t = 200)]
        actions: usize,
    },
    /// Full environment throughput: physics + controller + 64 × 64 render, protocol episodes.
    Env {
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
        /// Episodes per engine (150 actions each).
        #[arg(long, default_value_t = 2)]
        episodes: usize,
    },
    /// Neural-network engine: world-model training steps, encoder images/s, IQL updates, GFLOP/s.
    Learning {
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
        /// Timed iterations per measurement.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Worker threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

fn engines() -> Vec<BackendKind> {
    let mut v = vec![BackendKind::Rapier];
    if cfg!(feature = "mujoco") {
        v.push(BackendKind::Mujoco);
    }
    v
}

fn bench_sim(kind: BackendKind, actions: usize) -> Result<Value> {
    let mut sim = Sim::new(kind)?;
    let c = vtlift_sim::condition::study_test_conditions()[0].clone();
    // Untimed: approach and close, so the timed part holds a box with both fingers.
    experiments::approach(&mut sim, &c)?;
    let g = c.grasp_target();
    for _ in 0..15 {
        let a = experiments::track(&sim, g, 1.0);
        sim.step_action(&a, |_| {})?;
    }
    let t0 = Instant::now();
    for _ in 0..actions {
        let a = experiments::track(&sim, g, 0.5);
        sim.step_action(&a, |_| {})?;
    }
    let secs = t0.elapsed().as_secs_f64();
    let substeps = actions as f64 * vtlift_sim::scene::SUBSTEPS as f64;
    let contacts = sim.contacts().len();
    Ok(json!({
        "backend": kind.name(),
        "substeps_per_s": substeps / secs,
        "actions_per_s": actions as f64 / secs,
        "us_per_substep": secs / substeps * 1e6,
        "box_contacts": contacts,
    }))
}

fn bench_env(kind: BackendKind, episodes: usize) -> Result<f64> {
    let mut env = LiftEnv::new(kind, true)?;
    let conds = vtlift_sim::condition::study_test_conditions();
    let t0 = Instant::now();
    for c in conds.iter().take(episodes) {
        let mut p = policy::fixed("ffb").expect("ffb exists");
        // `trajectory: true` keeps the camera on for every observation, as a recording run does.
        run_episode(
            &mut env,
            p.as_mut(),
            c,
            RunOptions {
                trajectory: true,
                ..Default::default()
            },
        )?;
    }
    Ok((episodes * vtlift_sim::protocol::HORIZON) as f64 / t0.elapsed().as_secs_f64())
}

pub fn run(args: BenchArgs) -> Result<()> {
    match args.what {
        BenchWhat::Sim { json, actions } => {
            let mut out = serde_json::Map::new();
            let mut per = Vec::new();
            for k in engines() {
                per.push(bench_sim(k, actions)?);
            }
            let rapier = per[0].clone();
            out.insert("substeps_per_s".into(), rapier["substeps_per_s"].clone());
            out.insert("actions_per_s".into(), rapier["actions_per_s"].clone());
            let sps = rapier["substeps_per_s"].as_f64().unwrap_or(0.0);
            out.insert(
                "ratio_vs_mujoco_raw_step_reference".into(),
                json!(sps / MUJOCO_RAW_GRASP_STEPS_PER_S),
            );
            out.insert(
                "mujoco_raw_grasp_steps_per_s_reference".into(),
                json!(MUJOCO_RAW_GRASP_STEPS_PER_S),
            );
            if per.len() > 1 {
                out.insert(
                    "mujoco_substeps_per_s".into(),
                    per[1]["substeps_per_s"].clone(),
                );
                let m = per[1]["substeps_per_s"].as_f64().unwrap_or(1.0);
                out.insert("ratio_rapier_vs_mujoco_same_harness".into(), json!(sps / m));
            }
            out.insert("engines".into(), Value::Array(per));
            out.insert("note".into(), json!("substeps include the OSC torque computation; the MuJoCo reference is a bare mj_step"));
            print_json(&Value::Object(out), json)
        }
        BenchWhat::Env { json, episodes } => {
            let mut out = serde_json::Map::new();
            let r = bench_env(BackendKind::Rapier, episodes)?;
            out.insert("rapier_actions_per_s".into(), json!(r));
            if cfg!(feature = "mujoco") {
                out.insert(
                    "mujoco_actions_per_s".into(),
                    json!(bench_env(BackendKind::Mujoco, episodes)?),
                );
            }
            let [lo, hi] = STUDY_PYTHON_ENV_ACTIONS_PER_S;
            out.insert(
                "study_python_actions_per_s_reference".into(),
                json!([lo, hi]),
            );
            out.insert("ratio_vs_study_python".into(), json!([r / hi, r / lo]));
            out.insert(
                "render_frames_per_s".into(),
                json!(vtlift_sim::render::bench_frames_per_s(500)),
            );
            print_json(&Value::Object(out), json)
        }
        BenchWhat::Learning {
            json,
            steps,
            threads,
        } => {
            let report =
                vtlift_models::bench::learning_bench(steps, threads).map_err(anyhow::Error::msg)?;
            print_json(&report, json)
        }
    }
}

fn print_json(v: &Value, compact: bool) -> Result<()> {
    if compact {
        println!("{}", serde_json::to_string(v)?);
    } else {
        println!("{}", serde_json::to_string_pretty(v)?);
    }
    Ok(())
}
