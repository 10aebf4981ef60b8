//! `summary.md` of a run, and the warning of presets that are not evidence.
use std::path::Path;

use super::log::RunDir;
use super::{BoxError, Plan};

/// The warning a preset too small to mean anything prints first.
pub fn not_evidence(plan: &Plan) -> Option<String> {
    (!plan.comparable).then(|| {
        format!(
            "NOT EVIDENCE: this preset ({} training budgets, {} test condition(s) per domain) \
             checks that every stage runs; its numbers say nothing about the study, and the \
             study's are not shown beside them. Run `--preset headline` or `--preset study` \
             for results.",
            plan.learner_preset, plan.per_domain
        )
    })
}

/// `summary.md`: the headline, the stage table and every table the plan made.
pub(super) fn markdown(
    ctx: &RunDir,
    plan: &Plan,
    headline: &[String],
    eval_dir: &Path,
    forecast_dir: &Path,
    this_run_s: f64,
) -> Result<String, BoxError> {
    let mut s = format!("# vtlift reproduce --preset {}\n\n", plan.preset);
    if let Some(w) = not_evidence(plan) {
        s += &format!("> **{w}**\n\n");
    }
    if !headline.is_empty() {
        s += "## Headline\n\n";
        for l in headline {
            s += &format!("- {l}\n");
        }
        s += "\n";
    }
    s += &format!(
        "Policies: {}; {} study test condition(s) per domain; world models {}.\n\n",
        plan.methods,
        plan.per_domain,
        plan.world_models
            .iter()
            .map(|(m, k)| format!("{m}-s{k}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s += "## Stages\n\n| stage | wall s | produced | reused |\n|---|---:|---:|---:|\n";
    let mut total = 0.0;
    for st in &ctx.stages.stages {
        total += st.wall_s;
        s += &format!(
            "| {} | {:.1} | {} | {} |\n",
            st.name, st.wall_s, st.produced, st.reused
        );
    }
    s += &format!(
        "| total (runs that finished each stage) | {total:.1} | | |\n\nThis invocation: {this_run_s:.1} s.\n\n"
    );
    // (title, file, whether every run writes it). The others come from stages a preset may
    // not run, or carry the study's numbers, which a preset that is not evidence does not show.
    let eval_file = |f: &str| eval_dir.join(f);
    let forecast_file = |f: &str| forecast_dir.join(f);
    for (title, path, always) in [
        ("Table 1", eval_file("table1.md"), true),
        (
            "Table 1 against the study",
            eval_file("table1_vs_study.md"),
            false,
        ),
        ("Table 3", eval_file("contrasts.md"), true),
        ("The study's findings here", eval_file("findings.md"), false),
        ("Training-seed variation", eval_file("seeds.md"), true),
        (
            "Imagined against executed (the imagined actors)",
            eval_file("imagined.md"),
            false,
        ),
        ("Table 2", forecast_file("table2.md"), true),
        (
            "Figure 2: executed branches (figure2.svg beside it)",
            ctx.out.join("branches").join("comparison.md"),
            false,
        ),
        (
            "Stress test on a synthetic residual bank (labelled: the study's bank is not public)",
            ctx.out.join("stress").join("stress_table.md"),
            false,
        ),
        (
            "Stress test per policy",
            ctx.out.join("stress").join("stress_policies.md"),
            false,
        ),
    ] {
        if !always && (!path.exists() || !plan.comparable) {
            continue;
        }
        let body = std::fs::read_to_string(&path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        // A table without rows (e.g. seed variation with one seed per group) is left out.
        let rows = body.lines().filter(|l| l.starts_with('|')).count();
        if rows <= 2 {
            continue;
        }
        s += &format!("## {title}\n\n{}\n\n", body.trim_end());
    }
    if !plan.comparable && plan.branch_conditions > 0 {
        s += "Figure 2 and the stress test are in `branches/` and `stress/` (beside the study's numbers, which a run that is not evidence does not show here).\n";
    }
    Ok(s)
}
