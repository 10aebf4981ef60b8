//! `vtlift plan`: the study as cluster jobs. `--engine slurm` writes one job array per stage
//! that has independent units, chained with `--dependency=afterok:`, a merging job, and a
//! `submit.sh` that submits them in order.
//!
//! Every array task runs `vtlift reproduce --stage S --shard slurm` into one shared run
//! folder; each writes only its own units' files (records, recordings, model directories and
//! their `units/` markers, all by atomic rename). The merging job is a plain `vtlift
//! reproduce` of the same preset and folder: it finds every unit done, checks each by its
//! provenance or file hashes, and writes the merged files, byte for byte what a
//! single-machine run writes. A failed or killed task loses only its own unfinished units:
//! run `submit.sh` again and the finished ones are skipped.
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use vtlift_models::Preset;

use vtlift_eval::pipeline::{plan, RunPreset, Stage as StageName};

#[derive(Args)]
pub struct PlanArgs {
    /// The preset to run (as `vtlift reproduce --preset`).
    #[arg(long, default_value = "headline", value_parser = crate::args::run_preset)]
    pub preset: RunPreset,
    /// The scheduler: `slurm` (the only one written and tested).
    #[arg(long, default_value = "slurm")]
    pub engine: String,
    /// Where the job scripts go.
    #[arg(long)]
    pub out: PathBuf,
    /// The shared run folder every job writes into (default `OUT/run`); must be on a file
    /// system all nodes see.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// The vtlift binary the jobs run (default: this one).
    #[arg(long)]
    pub vtlift: Option<PathBuf>,
    /// Tasks of the collect and evaluate arrays (each takes every N-th episode).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub shards: u32,
    /// CPUs per task (`--cpus-per-task`; the job's `--threads`).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub cpus: u32,
    /// Slurm partition (default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
}

/// One array job.
struct Job {
    file: &'static str,
    stage: Option<StageName>,
    /// Array size (`None`: a single task).
    tasks: Option<usize>,
    /// Wall-time limit (minutes) and memory (MiB) per task.
    minutes: u64,
    mem_mib: u64,
    /// Jobs (by file) that must finish first.
    after: Vec<&'static str>,
}

/// Per-unit costs measured on one AMD EPYC (Zen 4) core at 2.6 GHz with AVX-512 (the
/// headline run's `stages.json`): a collection episode 0.25 core-s, a study-budget world
/// model 11 core-min, an evaluated execution 0.3 core-s (learned policies up to ~2 core-s).
/// The imagined actors and reactive learners at the study budget were never timed alone:
/// they get 4× and 2× a world model's estimate. Limits are 4× the estimate (an AVX2-only
/// core), at least 10 minutes; a task killed by its limit loses only its unfinished unit.
fn minutes(core_s: f64, cpus: u32) -> u64 {
    ((4.0 * core_s / cpus as f64 / 60.0).ceil() as u64).max(10)
}

fn jobs(preset: RunPreset, shards: usize, cpus: u32) -> Result<Vec<Job>> {
    let p = plan(preset);
    let study = p.learner_preset == Preset::Study;
    let collect_eps = vtlift_eval::collect::collection_conditions(p.collect_preset).len();
    let wm = p.world_models.len();
    let wm_core_s = if study { 660.0 } else { 60.0 };
    let per_exec = if p.learners { 2.0 } else { 0.5 };
    let evals = 4 * p.per_domain * if p.learners { 34 } else { 4 };
    let mut v = vec![
        Job {
            file: "00_collect.sbatch",
            stage: Some(StageName::Collect),
            tasks: Some(shards.min(collect_eps)),
            minutes: minutes(0.25 * collect_eps as f64 / shards as f64, cpus),
            mem_mib: 2048,
            after: vec![],
        },
        Job {
            file: "01_world_models.sbatch",
            stage: Some(StageName::WorldModels),
            tasks: Some(wm),
            minutes: minutes(wm_core_s, cpus),
            mem_mib: 8192,
            after: vec!["00_collect.sbatch"],
        },
    ];
    let mut eval_after = vec!["01_world_models.sbatch"];
    if p.learners {
        v.push(Job {
            file: "02_actors.sbatch",
            stage: Some(StageName::Actors),
            tasks: Some(wm),
            minutes: minutes(4.0 * wm_core_s, cpus),
            mem_mib: 8192,
            after: vec!["01_world_models.sbatch"],
        });
        v.push(Job {
            file: "03_reactive.sbatch",
            stage: Some(StageName::Reactive),
            tasks: Some(wm),
            minutes: minutes(2.0 * wm_core_s, cpus),
            mem_mib: 8192,
            after: vec!["00_collect.sbatch"],
        });
        eval_after = vec![
            "01_world_models.sbatch",
            "02_actors.sbatch",
            "03_reactive.sbatch",
        ];
    }
    let stress_after = eval_after.clone();
    v.push(Job {
        file: "04_evaluate.sbatch",
        stage: Some(StageName::Evaluate),
        tasks: Some(shards.min(evals)),
        minutes: minutes(per_exec * evals as f64 / shards as f64, cpus),
        mem_mib: 4096,
        after: eval_after,
    });
    let mut merge_after = vec!["04_evaluate.sbatch"];
    if p.branch_conditions > 0 {
        // Per branch condition: a replayed reference and 27 branches of 5 actions.
        v.push(Job {
            file: "05_branches.sbatch",
            stage: Some(StageName::Branches),
            tasks: Some(shards.min(p.branch_conditions)),
            minutes: minutes(60.0 * p.branch_conditions as f64 / shards as f64, cpus),
            mem_mib: 4096,
            after: vec!["01_world_models.sbatch"],
        });
        merge_after.push("05_branches.sbatch");
    }
    if p.stress {
        let execs = 2 * 11 * p.per_domain;
        v.push(Job {
            file: "06_stress.sbatch",
            stage: Some(StageName::Stress),
            tasks: Some(shards.min(11 * p.per_domain)),
            minutes: minutes(per_exec * execs as f64 / shards as f64, cpus),
            mem_mib: 4096,
            after: stress_after.clone(),
        });
        merge_after.push("06_stress.sbatch");
    }
    v.push(Job {
        file: "07_merge.sbatch",
        stage: None,
        tasks: None,
        minutes: minutes(0.1 * collect_eps as f64 + 120.0, cpus),
        mem_mib: 8192,
        after: merge_after,
    });
    Ok(v)
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

fn script(j: &Job, a: &PlanArgs, bin: &Path, run: &Path, logs: &Path) -> String {
    let mut s = String::from("#!/usr/bin/env bash\n");
    let name = j.file.trim_end_matches(".sbatch");
    s += &format!("#SBATCH --job-name=vtlift-{name}\n");
    if let Some(n) = j.tasks {
        s += &format!("#SBATCH --array=0-{}\n", n - 1);
    }
    s += &format!("#SBATCH --cpus-per-task={}\n", a.cpus);
    s += &format!("#SBATCH --mem={}M\n", j.mem_mib);
    s += &format!(
        "#SBATCH --time={:02}:{:02}:00\n",
        j.minutes / 60,
        j.minutes % 60
    );
    if let Some(p) = &a.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    let log = if j.tasks.is_some() {
        "%x-%A_%a.out"
    } else {
        "%x-%j.out"
    };
    s += &format!("#SBATCH --output={}/{log}\n", logs.display());
    s += "set -euo pipefail\n";
    let stage = match j.stage {
        Some(st) => format!(" --stage {} --shard slurm", st.arg()),
        None => String::new(),
    };
    s += &format!(
        "exec {} reproduce --preset {} --out {}{stage} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --quiet\n",
        quote(bin),
        a.preset,
        quote(run),
        a.cpus
    );
    s
}

fn submit_sh(jobs: &[Job]) -> String {
    let var = |f: &str| {
        format!("j{}", f.trim_end_matches(".sbatch"))
            .replace(|c: char| !c.is_ascii_alphanumeric(), "_")
    };
    let mut s = String::from(
        "#!/usr/bin/env bash\n\
         # Submits the vtlift jobs in order, each after the ones it reads (afterok), and prints\n\
         # `stage job-id` lines. Safe to run again after a failure: finished units are skipped.\n\
         set -euo pipefail\n\
         cd \"$(dirname \"${BASH_SOURCE[0]}\")\"\n",
    );
    for j in jobs {
        let dep = if j.after.is_empty() {
            String::new()
        } else {
            let ids: Vec<String> = j.after.iter().map(|f| format!("${}", var(f))).collect();
            format!(" --dependency=afterok:{}", ids.join(":"))
        };
        s += &format!(
            "{}=$(sbatch --parsable{dep} {})\n{}=${{{}%%;*}}\necho \"{} ${}\"\n",
            var(j.file),
            j.file,
            var(j.file),
            var(j.file),
            j.file.trim_end_matches(".sbatch"),
            var(j.file)
        );
    }
    s
}

pub fn run(a: PlanArgs) -> Result<()> {
    if a.engine != "slurm" {
        bail!(
            "unknown --engine `{}`: only `slurm` is written (and tested against a real Slurm)",
            a.engine
        );
    }
    let jobs = jobs(a.preset, a.shards as usize, a.cpus)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let abs = |p: &Path| -> Result<PathBuf> {
        std::fs::create_dir_all(p).with_context(|| format!("creating {}", p.display()))?;
        p.canonicalize()
            .with_context(|| format!("resolving {}", p.display()))
    };
    let out = abs(&a.out)?;
    let run = abs(&a.run_dir.clone().unwrap_or_else(|| out.join("run")))?;
    let logs = abs(&out.join("logs"))?;
    let bin = match &a.vtlift {
        Some(b) => b
            .canonicalize()
            .with_context(|| format!("--vtlift {}", b.display()))?,
        None => std::env::current_exe().context("locating this vtlift binary")?,
    };
    for j in &jobs {
        vtlift_files::write_atomic(
            out.join(j.file),
            script(j, &a, &bin, &run, &logs).as_bytes(),
        )?;
    }
    let submit = out.join("submit.sh");
    vtlift_files::write_atomic(&submit, submit_sh(&jobs).as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&submit, std::fs::Permissions::from_mode(0o755))?;
    }
    println!(
        "{} jobs for preset `{}` in {} (run folder {}, logs {}):",
        jobs.len(),
        a.preset,
        out.display(),
        run.display(),
        logs.display()
    );
    for j in &jobs {
        println!(
            "  {:<24} {:>5} task(s), {} CPU(s), {} MiB, {} min, after {}",
            j.file,
            j.tasks.unwrap_or(1),
            a.cpus,
            j.mem_mib,
            j.minutes,
            if j.after.is_empty() {
                "-".to_string()
            } else {
                j.after.join(", ")
            }
        );
    }
    println!("Submit with: bash {}", submit.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_chains_its_stages_and_ends_in_one_merge() {
        for preset in [RunPreset::Smoke, RunPreset::Headline, RunPreset::Study] {
            let js = jobs(preset, 8, 2).unwrap();
            let files: Vec<&str> = js.iter().map(|j| j.file).collect();
            assert_eq!(files.last(), Some(&"07_merge.sbatch"));
            assert!(js.last().unwrap().tasks.is_none());
            // Every dependency names an earlier job.
            for (i, j) in js.iter().enumerate() {
                for d in &j.after {
                    assert!(files[..i].contains(d), "{preset}: {} after {d}", j.file);
                }
            }
            for f in ["02_actors.sbatch", "05_branches.sbatch", "06_stress.sbatch"] {
                assert_eq!(
                    files.contains(&f),
                    preset != RunPreset::Headline,
                    "{preset}: {f}"
                );
            }
        }
        let sh = submit_sh(&jobs(RunPreset::Smoke, 2, 1).unwrap());
        assert!(sh.contains("--dependency=afterok:$j00_collect"), "{sh}");
    }
}
