//! `vtlift tables RUN_DIR`: Tables 1 and 3, the seed table and the imagined table rebuilt
//! from a run's `eval/episodes.jsonl` (and its imagined actors' scores), as the pipeline
//! writes them (a published run is checked this way).
//! `vtlift publish RUN_DIR --out DIR`: a finished run's results as a folder to commit — its
//! tables, figures, per-execution records, stage log and report, and a README naming the
//! commit, the command, the machines and the time.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use vtlift_eval::pipeline::{self, StagesFile};
use vtlift_eval::report::format::fmt_duration;
use vtlift_eval::report::write_atomic;

#[derive(Args)]
pub struct TablesArgs {
    /// A `vtlift reproduce` folder (or a published one): its `stages.json` names the preset,
    /// `eval/episodes.jsonl` holds the records.
    pub run_dir: PathBuf,
    /// Where the tables go (default `RUN_DIR/eval`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn tables(a: TablesArgs) -> Result<()> {
    let plan = pipeline::plan_of(&a.run_dir)?;
    let out = a.out.unwrap_or_else(|| a.run_dir.join("eval"));
    vtlift_files::check_output_dir(&out)?;
    let headline = pipeline::write_tables(&plan, &a.run_dir, &out)?;
    println!("{}", std::fs::read_to_string(out.join("table1.md"))?);
    for l in headline {
        println!("{l}");
    }
    eprintln!(
        "wrote table1, contrasts, seeds, (for a run beside the study) table1_vs_study and findings, and (for a run with imagined actors) imagined (md, csv, tex; imagined.json) to {}",
        out.display()
    );
    Ok(())
}

#[derive(Args)]
pub struct PublishArgs {
    /// A finished `vtlift reproduce` folder.
    pub run_dir: PathBuf,
    /// The folder to write (e.g. `results/study`); files of the same name are replaced.
    #[arg(long)]
    pub out: PathBuf,
    /// The command that made the run, as the README should show it (default: `vtlift
    /// reproduce --preset <its preset>`).
    #[arg(long)]
    pub command: Option<String>,
    /// A Markdown file appended to the README as its "Notes" (what the log cannot say, e.g.
    /// sittings of an older program that kept no sitting log).
    #[arg(long)]
    pub notes: Option<PathBuf>,
}

/// The files of a run folder that a publication carries (relative paths; directories are
/// copied one level deep). Models and recordings are not: rerun the command to get them.
const PUBLISHED: [&str; 9] = [
    "summary.md",
    "stages.json",
    "eval",
    "forecast",
    "branches",
    "stress",
    "stress_bank.json",
    "report",
    "report/episodes",
];

pub fn publish(a: PublishArgs) -> Result<()> {
    if let Some(n) = a.notes.as_ref().filter(|n| !n.is_file()) {
        bail!("--notes {}: no such file", n.display());
    }
    let stages = pipeline::read_stages(&a.run_dir)?;
    let plan = pipeline::plan_of_log(&a.run_dir, &stages)?;
    if let Some(s) = stages.stages.iter().find(|s| !s.complete) {
        bail!(
            "{}: stage `{}` is not complete; finish the run first (`vtlift reproduce --preset {} --out {}`)",
            a.run_dir.display(),
            s.name,
            plan.preset,
            a.run_dir.display()
        );
    }
    if !a.run_dir.join("summary.md").exists() {
        bail!(
            "{}: no summary.md, the run did not finish",
            a.run_dir.display()
        );
    }
    vtlift_files::check_output_dir(&a.out)?;
    // The tables must follow from the records: rebuild them and compare before copying.
    let check = std::env::temp_dir().join(format!("vtlift-publish-{}", std::process::id()));
    pipeline::write_tables(&plan, &a.run_dir, &check)?;
    for f in table_files() {
        let (built, kept) = (check.join(&f), a.run_dir.join("eval").join(&f));
        // A table this run's kind does not make (the study's comparisons for a run that is
        // not comparable) is absent from both.
        if !built.exists() && !kept.exists() {
            continue;
        }
        if std::fs::read(&built).unwrap_or_default() != std::fs::read(&kept).unwrap_or_default() {
            bail!(
                "{}: eval/{f} does not follow from eval/episodes.jsonl (run `vtlift tables {}`)",
                a.run_dir.display(),
                a.run_dir.display()
            );
        }
    }
    let _ = std::fs::remove_dir_all(&check);
    let mut copied = Vec::new();
    for rel in PUBLISHED {
        let src = a.run_dir.join(rel);
        if src.is_file() {
            copy(&src, &a.out.join(rel))?;
            copied.push(rel.to_string());
        } else if src.is_dir() {
            for e in sorted_files(&src)? {
                let name = e
                    .file_name()
                    .expect("a file")
                    .to_string_lossy()
                    .into_owned();
                copy(&e, &a.out.join(rel).join(&name))?;
                copied.push(format!("{rel}/{name}"));
            }
        }
    }
    let command = a
        .command
        .unwrap_or_else(|| format!("vtlift reproduce --preset {}", plan.preset));
    let mut readme = readme(&a.run_dir, &stages, &command, &copied)?;
    if let Some(n) = &a.notes {
        let text =
            std::fs::read_to_string(n).with_context(|| format!("reading {}", n.display()))?;
        readme += &format!("\n## Notes\n\n{}\n", text.trim_end());
    }
    write_atomic(a.out.join("README.md"), readme.as_bytes())?;
    println!(
        "published {} files of {} into {} (README.md names the commit, machines and time)",
        copied.len(),
        a.run_dir.display(),
        a.out.display()
    );
    Ok(())
}

fn table_files() -> Vec<String> {
    vtlift_eval::tables::TABLE_NAMES
        .iter()
        .flat_map(|t| ["md", "csv", "tex"].map(|x| format!("{t}.{x}")))
        .collect()
}

fn sorted_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    Ok(v)
}

fn copy(from: &Path, to: &Path) -> Result<()> {
    let bytes = std::fs::read(from).with_context(|| format!("reading {}", from.display()))?;
    write_atomic(to, &bytes)?;
    Ok(())
}

/// The README of a published run: what made it, where, and how long each part took.
fn readme(run_dir: &Path, stages: &StagesFile, command: &str, files: &[String]) -> Result<String> {
    let records = vtlift_eval::runner::read_episodes(&run_dir.join("eval/episodes.jsonl"))?;
    let mut programs: Vec<&str> = records
        .iter()
        .filter_map(|r| r.provenance.as_ref().map(|p| p.program.as_str()))
        .collect();
    programs.sort();
    programs.dedup();
    let mut versions: Vec<u32> = records
        .iter()
        .filter_map(|r| r.provenance.as_ref().map(|p| p.behaviour_version))
        .collect();
    versions.sort();
    versions.dedup();
    let mut s = format!("# `{command}`\n\n");
    let _ =
        writeln!(
        s,
        "Preset `{}`: {} executions in `eval/episodes.jsonl` (one record per execution with its \
         provenance: program, behaviour version, checkpoint hashes, condition, engine and \
         physics hashes; no trajectories). Behaviour version {}; the records were made by {}.\n",
        stages.preset,
        records.len(),
        join(&versions),
        programs.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        s,
        "Every table here is rebuilt from that file by `vtlift tables <this folder> --out DIR` \
         byte for byte (a test checks it). Models and recordings are not committed: rerun the \
         command (seeded runs give the same bytes on the same machine, SIMD level and thread \
         count).\n"
    );
    if !stages.sittings.is_empty() {
        s += "## Sittings\n\n| started (UTC) | program | CPU | cores | SIMD | threads | wall | stages finished |\n|---|---|---|---:|---|---:|---:|---|\n";
        for t in &stages.sittings {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                t.started_utc,
                t.program,
                t.machine.cpu,
                t.machine.cores,
                t.machine.simd,
                t.threads,
                if t.stopped {
                    format!("{} (stopped; last heartbeat)", fmt_duration(t.wall_s))
                } else {
                    fmt_duration(t.wall_s)
                },
                t.finished.join(", ")
            );
        }
        s += "\n";
    }
    s += "## Stages\n\nWall time of the sitting that finished each stage (a stage resumed \
          across sittings also ran in earlier ones).\n\n| stage | wall | produced | reused |\n|---|---:|---:|---:|\n";
    for st in &stages.stages {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            st.name,
            fmt_duration(st.wall_s),
            st.produced,
            st.reused
        );
    }
    s += "\n## Files\n\n";
    for f in files {
        let _ = writeln!(s, "- `{f}`");
    }
    s += "- `README.md` (this file)\n";
    Ok(s)
}

fn join(v: &[u32]) -> String {
    v.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
}
