//! `vtlift bench …`: throughput benchmarks printed as JSON objects with ratios.
use anyhow::Result;
use clap::{Args, Subcommand};
use serde_json::{json, Value};
use std::time::Instant;
use vtlift_sim::backend::{BackendKind, Engine};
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
        /// rapier settings (JSON, any subset of `RapierParams`) for the rapier run; the
        /// MuJoCo run is robosuite's scene.
        #[arg(long, value_name = "FILE")]
        rapier_params: Option<std::path::PathBuf>,
    },
    /// Full environment throughput: physics + controller + 64 × 64 render, protocol episodes.
    Env {
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
        /// Episodes per engine (150 actions each).
        #[arg(long, default_value_t = 2)]
        episodes: usize,
        /// rapier settings (JSON, any subset of `RapierParams`) for the rapier run; the
        /// MuJoCo run is robosuite's scene.
        #[arg(long, value_name = "FILE")]
        rapier_params: Option<std::path::PathBuf>,
    },
    /// Statistics: the paired bootstrap of Tables 1 and 3 (34 policies × 120 conditions),
    /// the count-matrix GEMM against the loop over draws, in the same sitting.
    Stats {
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
        /// Repeats (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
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
        /// The JSON that `scripts/torch_wm_bench.py --json FILE` wrote in the same
        /// sitting: adds `vs_torch`, this run's median rates over PyTorch's.
        #[arg(long, value_name = "FILE")]
        torch: Option<std::path::PathBuf>,
        /// Time only these parts (comma-separated; the others report `skipped`).
        #[arg(long, value_delimiter = ',', default_value = "wm,enc,iql",
              value_parser = crate::args::bench_part())]
        only: Vec<vtlift_models::bench::BenchPart>,
        /// Do not wait for a quiet machine before each repeat (profiling on a busy machine:
        /// the figures then include other processes' load).
        #[arg(long)]
        no_wait: bool,
    },
}

/// The three rates compared with the torch script: (name, path in vtlift's report, path in
/// the script's JSON).
const TORCH_RATES: [(&str, &[&str], &[&str]); 3] = [
    (
        "wm_train",
        &["wm_train", "per_s_median"],
        &["wm_train", "per_s_median"],
    ),
    (
        "iql_update",
        &["iql_update", "per_s_median"],
        &["iql_update", "per_s_median"],
    ),
    (
        "wm_encoder_images",
        &["encoder_fwd", "wm_encoder", "per_s_median"],
        &["encoder_fwd", "wm_encoder", "images_per_s_median"],
    ),
];

fn at<'a>(v: &'a Value, keys: &[&str]) -> Option<&'a Value> {
    keys.iter().try_fold(v, |v, k| v.get(*k))
}

/// Reads the JSON of `torch_wm_bench.py --json FILE`; an error unless it holds a rate.
fn read_torch(path: &std::path::Path) -> Result<Value> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("--torch {}: {e}", path.display()))?;
    let t: Value = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "--torch {}: not the torch script's JSON: {e}",
            path.display()
        )
    })?;
    if !TORCH_RATES
        .iter()
        .any(|(_, _, theirs)| at(&t, theirs).is_some_and(Value::is_number))
    {
        anyhow::bail!(
            "--torch {}: none of wm_train, iql_update, encoder_fwd.wm_encoder in it",
            path.display()
        );
    }
    Ok(t)
}

/// `vs_torch`: vtlift's median rates over the torch script's `t` (read from `path`).
fn vs_torch(ours: &Value, t: &Value, path: &std::path::Path) -> Value {
    let mut out = serde_json::Map::new();
    out.insert("reference".into(), json!(path.display().to_string()));
    // The script's `env`: torch version, its own SIMD level (`cpu_capability`), threads.
    if let Some(env) = t.get("env") {
        out.insert("torch_env".into(), env.clone());
        if env.get("threads") != ours.get("threads") {
            out.insert(
                "warning".into(),
                json!("the reference ran with another thread count"),
            );
        }
    }
    for (name, mine, theirs) in TORCH_RATES {
        if let (Some(a), Some(b)) = (
            at(ours, mine).and_then(Value::as_f64),
            at(t, theirs).and_then(Value::as_f64),
        ) {
            out.insert(
                name.into(),
                json!({"vtlift_per_s": a, "torch_per_s": b, "ratio": a / b}),
            );
        }
    }
    Value::Object(out)
}

/// The CPU's model name and the NN kernels' SIMD level, for every figure.
fn machine() -> Value {
    serde_json::to_value(vtlift_models::machine()).expect("a machine serialises")
}

/// CPU seconds this process has used (user + system), from /proc/self/stat; `None` elsewhere.
/// Rates per CPU-second stay meaningful when other processes share the cores.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Runs `f`, returning its wall and CPU seconds.
fn timed<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64, Option<f64>)> {
    let c0 = cpu_seconds();
    let t0 = Instant::now();
    let out = f()?;
    let wall = t0.elapsed().as_secs_f64();
    let cpu = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) if b > a => Some(b - a),
        _ => None,
    };
    Ok((out, wall, cpu))
}

/// rapier with the settings of `file` (default: the study's), then MuJoCo where built in.
fn engines(file: Option<&std::path::Path>) -> Result<Vec<Engine>> {
    let mut rapier = Engine::from(BackendKind::Rapier);
    if let Some(f) = file {
        rapier.rapier = vtlift_sim::backend::rapier::RapierParams::from_file(f)?;
    }
    let mut v = vec![rapier];
    if cfg!(feature = "mujoco") {
        v.push(BackendKind::Mujoco.into());
    }
    Ok(v)
}

fn bench_sim(engine: Engine, actions: usize) -> Result<Value> {
    let kind = engine.kind;
    let mut sim = Sim::new(engine)?;
    let c = vtlift_sim::condition::study_test_conditions()[0].clone();
    // Untimed: approach and close, so the timed part holds a box with both fingers.
    experiments::approach(&mut sim, &c)?;
    let g = c.grasp_target();
    for _ in 0..15 {
        let a = experiments::track(&sim, g, 1.0);
        sim.step_action(&a, |_| {})?;
    }
    let ((), secs, cpu) = timed(|| {
        for _ in 0..actions {
            let a = experiments::track(&sim, g, 0.5);
            sim.step_action(&a, |_| {})?;
        }
        Ok(())
    })?;
    let substeps = actions as f64 * vtlift_sim::scene::SUBSTEPS as f64;
    let contacts = sim.contacts().len();
    Ok(json!({
        "backend": kind.name(),
        "substeps_per_s": substeps / secs,
        "actions_per_s": actions as f64 / secs,
        "us_per_substep": secs / substeps * 1e6,
        "substeps_per_cpu_s": cpu.map(|c| substeps / c),
        "box_contacts": contacts,
    }))
}

/// Actions per wall second and per CPU second of whole rendered FFB episodes.
fn bench_env(engine: Engine, episodes: usize) -> Result<(f64, Option<f64>)> {
    let mut env = LiftEnv::new(engine, true)?;
    let conds = vtlift_sim::condition::study_test_conditions();
    let ((), wall, cpu) = timed(|| {
        for c in conds.iter().take(episodes) {
            let mut p = policy::fixed("ffb").expect("ffb exists");
            // `trajectory: true` keeps the camera on for every observation, as a recording run does.
            let opts = RunOptions {
                trajectory: true,
                ..Default::default()
            };
            run_episode(&mut env, p.as_mut(), c, opts)?;
        }
        Ok(())
    })?;
    let n = (episodes * vtlift_sim::protocol::HORIZON) as f64;
    Ok((n / wall, cpu.map(|c| n / c)))
}

/// The study's bootstrap workload: 34 policies' per-condition joint success on 120
/// conditions (4 strata of 30), resampled 2,000 times; every policy's resampled means, as
/// Tables 1 and 3 need them. Median seconds of `repeats` runs of the GEMM path and of the
/// loop over draws, and their ratio.
fn bench_stats(repeats: usize) -> Value {
    use vtlift_eval::stats::bootstrap::BootstrapPlan;
    let strata: Vec<usize> = (0..4).flat_map(|d| std::iter::repeat_n(d, 30)).collect();
    let mut rng = vtlift_rng::Rng::for_purpose(1, "bench-stats");
    let cols: Vec<Vec<f64>> = (0..34)
        .map(|_| (0..120).map(|_| rng.below(2) as f64).collect())
        .collect();
    let refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
    let plan = BootstrapPlan::study(&strata);
    let median = |f: &dyn Fn() -> f64| {
        let mut t: Vec<f64> = (0..repeats.max(1))
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(f());
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let gemm = median(&|| plan.resampled_means_of(&refs).iter().map(|v| v[0]).sum());
    let looped = median(&|| refs.iter().map(|c| plan.resampled_means_loop(c)[0]).sum());
    let t0 = Instant::now();
    let _ = BootstrapPlan::study(&strata);
    json!({
        "machine": machine(),
        "workload": "34 policies x 120 conditions, 2,000 resamples (Tables 1 and 3)",
        "gemm_s": gemm,
        "loop_s": looped,
        "ratio_loop_over_gemm": looped / gemm,
        "plan_draw_s": t0.elapsed().as_secs_f64(),
    })
}

pub fn run(args: BenchArgs) -> Result<()> {
    match args.what {
        BenchWhat::Stats { json, repeats } => print_json(&bench_stats(repeats), json),
        BenchWhat::Sim {
            json,
            actions,
            rapier_params,
        } => {
            let mut out = serde_json::Map::new();
            let engines = engines(rapier_params.as_deref())?;
            out.insert("rapier_params".into(), json!(engines[0].rapier));
            let mut per = Vec::new();
            for e in engines {
                per.push(bench_sim(e, actions)?);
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
        BenchWhat::Env {
            json,
            episodes,
            rapier_params,
        } => {
            let mut out = serde_json::Map::new();
            let mut engines = engines(rapier_params.as_deref())?.into_iter();
            let rapier = engines.next().expect("rapier is always there");
            out.insert("rapier_params".into(), json!(rapier.rapier));
            let (r, rc) = bench_env(rapier, episodes)?;
            out.insert("rapier_actions_per_s".into(), json!(r));
            out.insert("rapier_actions_per_cpu_s".into(), json!(rc));
            if let Some(mujoco) = engines.next() {
                let (m, mc) = bench_env(mujoco, episodes)?;
                out.insert("mujoco_actions_per_s".into(), json!(m));
                out.insert("mujoco_actions_per_cpu_s".into(), json!(mc));
            }
            let [lo, hi] = STUDY_PYTHON_ENV_ACTIONS_PER_S;
            out.insert(
                "study_python_actions_per_s_reference".into(),
                json!([lo, hi]),
            );
            out.insert("ratio_vs_study_python".into(), json!([r / hi, r / lo]));
            if let Some(rc) = rc {
                out.insert(
                    "ratio_per_cpu_s_vs_study_python".into(),
                    json!([rc / hi, rc / lo]),
                );
            }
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
            torch,
            only,
            no_wait,
        } => {
            // A bad reference file fails before minutes of timing.
            let reference = torch.as_deref().map(read_torch).transpose()?;
            use vtlift_models::bench::{learning_bench, BenchOptions};
            let opts = BenchOptions {
                parts: only,
                wait_for_quiet: !no_wait,
                ..BenchOptions::all(steps, threads)
            };
            let mut report = learning_bench(&opts)?;
            if let (Some(p), Some(t)) = (&torch, &reference) {
                report["vs_torch"] = vs_torch(&report, t, p);
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torch_ratios_divide_the_medians_and_bad_references_are_refused() {
        let dir = std::env::temp_dir().join(format!("vtlift-bench-torch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("t.json");
        std::fs::write(
            &good,
            r#"{"env": {"threads": 2, "torch": "2.15.0"}, "wm_train": {"per_s_median": 8.0},
               "iql_update": {"per_s_median": 2.0}}"#,
        )
        .unwrap();
        let t = read_torch(&good).unwrap();
        let ours = json!({"threads": 1, "wm_train": {"per_s_median": 12.0},
                          "iql_update": {"per_s_median": 3.0}});
        let v = vs_torch(&ours, &t, &good);
        assert_eq!(v["wm_train"]["ratio"], 1.5);
        assert_eq!(v["iql_update"]["ratio"], 1.5);
        assert!(v.get("wm_encoder_images").is_none());
        assert_eq!(v["torch_env"]["torch"], "2.15.0");
        assert!(v["warning"].as_str().unwrap().contains("thread count"));
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{}").unwrap();
        assert!(read_torch(&bad)
            .unwrap_err()
            .to_string()
            .contains("none of"));
        assert!(read_torch(&dir.join("missing.json")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
