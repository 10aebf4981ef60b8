//! `vtlift train actor`: WM-BC or WM-RL on a frozen world model for one seed.
//!
//! `--out` is the models directory: the run writes `OUT/wm-bc-<m>-s<seed>/` (mode bc) or
//! `OUT/wm-rl-<m>-s<seed>/` (mode rl, starting from `--bc DIR` or `OUT/wm-bc-<m>-s<seed>/`);
//! `both` runs BC then RL. The modality `<m>` is the world model's. `vtlift eval --models OUT`
//! reads the methods `wm-bc-<m>-s<seed>` and `wm-rl-<m>-s<seed>` from there.
//! `--profile-updates N` times N study-batch updates of each stage (on the given data),
//! prints the projected wall time of a full BC + RL run, and writes nothing.
use std::path::PathBuf;

use clap::Args;
use vtlift_eval::pipeline::learn;
use vtlift_models::imagination::{ImaginationConfig, Stage};

#[derive(Args)]
pub struct ActorArgs {
    /// World-model directory (model.json + model.safetensors), e.g. MODELS/wm-vt-s0.
    #[arg(long)]
    pub wm: PathBuf,
    /// bc (WM-BC), rl (WM-RL from WM-BC's exact weights) or both.
    #[arg(long)]
    pub mode: String,
    /// Seed of the actor (and value) initialisation and batch sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Directory of collection recordings (training split used; the world model's data).
    #[arg(long)]
    pub data: PathBuf,
    /// Models directory; the run writes `wm-<mode>-<m>-s<seed>/` in it.
    #[arg(long)]
    pub out: PathBuf,
    /// For rl: the WM-BC directory (default OUT/wm-bc-M-sSEED).
    #[arg(long)]
    pub bc: Option<PathBuf>,
    /// study: 1,000 BC / 1,500 RL updates at batch 256; quick: 200 / 100 at batch 64; smoke: seconds.
    #[arg(long, default_value = "study", value_parser = crate::args::preset)]
    pub preset: vtlift_models::Preset,
    /// Worker threads (0: all cores). Results are deterministic for a seed and thread count.
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Make this many updates of each stage, print step times and the projected wall time
    /// of the preset's BC + RL run, save nothing.
    #[arg(long)]
    pub profile_updates: Option<usize>,
    /// No progress bar (log lines still go to stderr).
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: ActorArgs) -> anyhow::Result<()> {
    let stages: Vec<Stage> = match a.mode.as_str() {
        "bc" => vec![Stage::Bc],
        "rl" => vec![Stage::Rl],
        "both" => vec![Stage::Bc, Stage::Rl],
        other => anyhow::bail!("unknown mode `{other}` (bc, rl, both)"),
    };
    let job = learn::ActorJob {
        wm: a.wm.clone(),
        stages,
        seed: a.seed,
        data: a.data.clone(),
        out: a.out.clone(),
        bc: a.bc.clone(),
        preset: a.preset,
        threads: a.threads,
        profile_updates: a.profile_updates,
    };
    let runs = learn::actors(&job, &crate::progress::bars(a.quiet))?;
    if let (Some(_), Some(s)) = (a.profile_updates, runs.first()) {
        let t = s.timings;
        let config = ImaginationConfig::of(a.preset);
        println!(
            "{}",
            serde_json::json!({
                "starts": s.starts,
                "threads": a.threads,
                "encode_s": t.encode_s,
                "bc_update_s": t.bc_update_s,
                "rl_update_s": t.rl_update_s,
                "eval_s": t.eval_s,
                "preset": config.preset,
                "projected_bc_plus_rl_s": t.project(&config),
            })
        );
    }
    Ok(())
}
