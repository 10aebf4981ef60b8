//! Files of a branch run: `branches.csv`, `summary.json`, `figure2.svg`, `figure2_height.svg`
//! and `comparison.md` (the study's numbers beside ours). Every file is written atomically.
use super::candidates::{BRANCH_STEPS, CENTRE};
use super::error::{BranchError, Result};
use super::evaluate::PredictorScores;
use super::execute::BranchData;
use super::metrics::executed_utility;
use super::summary::{Contrast, ScoreSummary, Summary};
use crate::report::format::{fmt_contrast, fmt_estimate, fmt_fixed, fmt_pct};
use crate::report::plot::BarChart;
use crate::report::{write_atomic, Table};
use crate::stats::Estimate;
use std::fmt::Write as _;
use std::path::Path;

fn opt(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

/// `branches.csv`: one row per branch and predictor (units in the column names).
pub fn branches_csv(data: &BranchData, scores: &[PredictorScores]) -> String {
    let mut head: Vec<String> = [
        "env",
        "episode_id",
        "seed",
        "geometry",
        "prefix",
        "candidate",
        "dz",
        "dg",
        "a2",
        "a6",
        "duplicate_of",
        "predictor",
        "group",
        "privileged",
        "exec_worst_peak_n",
        "exec_h5_m",
        "exec_utility",
        "pred_worst_peak_n",
        "pred_h5_m",
        "abs_peak_err_n",
        "abs_normal_err_n",
        "abs_height_err_mm",
        "effect_peak_err_n",
        "effect_height_err_mm",
        "chosen",
        "replay_max_abs_diff",
    ]
    .map(String::from)
    .to_vec();
    for who in ["exec", "pred"] {
        for f in 1..=2 {
            for k in 1..=BRANCH_STEPS {
                head.push(format!("{who}_peak{f}_s{k}_n"));
            }
        }
        for k in 1..=BRANCH_STEPS {
            head.push(format!("{who}_h_s{k}_m"));
        }
    }
    let mut out = head.join(",");
    out.push('\n');
    for p in scores {
        for (s, st) in data.states.iter().enumerate() {
            let sc = &p.states[s];
            for (k, x) in data.branches_of(s).iter().enumerate() {
                let c = &st.grid[k];
                let f = &p.forecasts[s][k];
                let e = &sc.branches[k];
                let chosen = sc
                    .selection
                    .map(|sel| ((sel.selection.chosen == k) as u8).to_string())
                    .unwrap_or_default();
                let mut row: Vec<String> = vec![
                    st.env.to_string(),
                    st.condition.episode_id.clone(),
                    st.condition.seed.to_string(),
                    st.condition.geometry.clone(),
                    st.prefix.to_string(),
                    k.to_string(),
                    format!("{}", c.dz),
                    format!("{}", c.dg),
                    format!("{}", c.action[2]),
                    format!("{}", c.action[6]),
                    c.duplicate_of.map(|d| d.to_string()).unwrap_or_default(),
                    p.name.clone(),
                    p.group.clone(),
                    (p.privileged as u8).to_string(),
                    format!("{}", x.worst_peak()),
                    format!("{}", x.heights[BRANCH_STEPS - 1]),
                    format!("{}", executed_utility(x)),
                    opt(f.worst_peak()),
                    opt(f.height.map(|h| h[BRANCH_STEPS - 1])),
                    opt(e.abs_peak),
                    opt(e.abs_normal),
                    opt(e.abs_height_mm),
                    if k == CENTRE {
                        String::new()
                    } else {
                        opt(e.effect_peak)
                    },
                    if k == CENTRE {
                        String::new()
                    } else {
                        opt(e.effect_height_mm)
                    },
                    chosen,
                    format!("{}", x.replay_max_abs_difference),
                ];
                for fi in 0..2 {
                    row.extend(x.peaks.iter().map(|p| format!("{}", p[fi])));
                }
                row.extend(x.heights.iter().map(|h| format!("{h}")));
                for fi in 0..2 {
                    row.extend((0..BRANCH_STEPS).map(|st| opt(f.peak.map(|p| p[st][fi]))));
                }
                row.extend((0..BRANCH_STEPS).map(|st| opt(f.height.map(|h| h[st]))));
                out.push_str(&row.join(","));
                out.push('\n');
            }
        }
    }
    out
}

fn nan_est() -> Estimate {
    Estimate {
        point: f64::NAN,
        lo: f64::NAN,
        hi: f64::NAN,
    }
}

/// Figure 2: absolute interval-peak error and force action-effect error per predictor group
/// (groups with force forecasts), with 95 % intervals.
pub fn figure2(summary: &Summary) -> String {
    let gs: Vec<&ScoreSummary> = summary
        .groups
        .iter()
        .filter(|g| g.abs_peak_mae_n.is_some())
        .collect();
    let mut chart = BarChart::new(
        "Executed branches: absolute vs action-effect force error",
        "Interval-peak MAE (N)",
        gs.iter().map(|g| g.name.clone()).collect(),
    );
    chart.x_label =
        "Predictor (model bars average their seeds; 95 % environment-bootstrap CIs)".into();
    chart.width = 720.0;
    chart.push_series(
        "Absolute peak error",
        gs.iter()
            .map(|g| g.abs_peak_mae_n.unwrap_or_else(nan_est))
            .collect(),
    );
    chart.push_series(
        "Action-effect error (candidate − centre)",
        gs.iter()
            .map(|g| g.force_effect_mae_n.unwrap_or_else(nan_est))
            .collect(),
    );
    chart.to_svg()
}

/// The height counterpart of Figure 2 (groups with height forecasts), in mm.
pub fn figure2_height(summary: &Summary) -> String {
    let gs: Vec<&ScoreSummary> = summary
        .groups
        .iter()
        .filter(|g| g.abs_height_mae_mm.is_some())
        .collect();
    let mut chart = BarChart::new(
        "Executed branches: absolute vs action-effect height error",
        "Height MAE (mm)",
        gs.iter().map(|g| g.name.clone()).collect(),
    );
    chart.x_label = "Predictor (95 % environment-bootstrap CIs)".into();
    chart.width = 720.0;
    chart.push_series(
        "Absolute height error",
        gs.iter()
            .map(|g| g.abs_height_mae_mm.unwrap_or_else(nan_est))
            .collect(),
    );
    chart.push_series(
        "Height action-effect error",
        gs.iter()
            .map(|g| g.height_effect_mae_mm.unwrap_or_else(nan_est))
            .collect(),
    );
    chart.to_svg()
}

fn group<'a>(s: &'a Summary, name: &str) -> Option<&'a ScoreSummary> {
    s.groups.iter().find(|g| g.name == name)
}

fn contrast<'a>(s: &'a Summary, name: &str, metric: &str) -> Option<&'a Contrast> {
    s.contrasts
        .iter()
        .find(|c| c.name == name && c.metric == metric)
}

const NONE: &str = "— (no model)";

fn est3(e: Option<Estimate>) -> String {
    e.map(|e| fmt_estimate(&e, 3))
        .unwrap_or_else(|| NONE.into())
}

/// `comparison.md`: the study's reported numbers beside this run's.
pub fn comparison_markdown(s: &Summary) -> String {
    let g = |n: &str| group(s, n);
    let metric = |n: &str, f: fn(&ScoreSummary) -> Option<Estimate>| est3(g(n).and_then(f));
    let mut caption = "95 % intervals from 2,000 environment resamples (seed 20401010) keeping \
                       all prefixes, branches, horizons and seeds of an environment."
        .to_string();
    if g("VT raw").is_none() {
        caption += " Model rows are blank until world-model checkpoints are given with --models.";
    }
    let mut t = Table::new(
        "Executed alternative-action diagnostic: study vs this run",
        caption,
        ["Quantity", "Study", "This run"],
    );
    let mut row = |q: &str, study: &str, ours: String| {
        t.push_row([q.to_string(), study.to_string(), ours]);
    };
    row(
        "Absolute peak MAE, raw VT (N)",
        "0.371",
        metric("VT raw", |x| x.abs_peak_mae_n),
    );
    row(
        "Absolute peak MAE, current-normal persistence (N)",
        "0.371",
        metric("Current-normal persistence", |x| x.abs_peak_mae_n),
    );
    row(
        "Absolute peak MAE, previous-peak persistence (N)",
        "—",
        metric("Previous-peak persistence", |x| x.abs_peak_mae_n),
    );
    row(
        "Force action-effect MAE, raw VT (N)",
        "0.338",
        metric("VT raw", |x| x.force_effect_mae_n),
    );
    row(
        "Force action-effect MAE, persistence (N)",
        "0.413",
        metric("Current-normal persistence", |x| x.force_effect_mae_n),
    );
    row(
        "Force-effect paired difference, raw VT − persistence (N)",
        "-0.074 [-0.087, -0.062]",
        contrast(
            s,
            "VT raw − Current-normal persistence",
            "force_effect_mae_n",
        )
        .map(|c| fmt_contrast(&c.estimate, 3))
        .unwrap_or_else(|| NONE.into()),
    );
    row(
        "Height action-effect MAE, raw VT (mm)",
        "0.396",
        metric("VT raw", |x| x.height_effect_mae_mm),
    );
    row(
        "Height action-effect MAE, persistence (mm)",
        "0.864",
        metric("Privileged height persistence", |x| x.height_effect_mae_mm),
    );
    row(
        "Absolute height MAE, privileged height persistence (mm)",
        "—",
        metric("Privileged height persistence", |x| x.abs_height_mae_mm),
    );
    row(
        "Force action-effect MAE, raw vision (N)",
        "1.408",
        metric("Vision raw", |x| x.force_effect_mae_n),
    );
    row(
        "Anchored VT absolute / effect peak MAE (N)",
        "0.364 / 0.336",
        match g("VT anchored") {
            Some(x) => format!(
                "{} / {}",
                est3(x.abs_peak_mae_n),
                est3(x.force_effect_mae_n)
            ),
            None => NONE.into(),
        },
    );
    let rank = |n: &str| match g(n) {
        Some(x) => match x.peak_rank.mean {
            Some(m) => format!(
                "{} (defined on {} %)",
                fmt_estimate(&m, 3),
                fmt_pct(x.peak_rank.defined_fraction)
            ),
            None => format!(
                "undefined (defined on {} %)",
                fmt_pct(x.peak_rank.defined_fraction)
            ),
        },
        None => NONE.into(),
    };
    row(
        "Peak-rank correlation, raw VT",
        "0.894 (defined on 66.7 %)",
        rank("VT raw"),
    );
    row(
        "Peak-rank correlation, persistence",
        "undefined",
        rank("Current-normal persistence"),
    );
    row(
        "Mean oracle local utility",
        "0.358",
        fmt_estimate(&s.oracle_utility, 3),
    );
    row(
        "Oracle utility by prefix",
        "0 / 0.073 / 1",
        s.oracle_utility_by_prefix
            .iter()
            .map(|(p, u)| format!("{} ({p})", fmt_fixed(*u, 3)))
            .collect::<Vec<_>>()
            .join(" / "),
    );
    let regret = |n: &str| {
        g(n).and_then(|x| x.regret)
            .map(|e| format!("{:.5} [{:.5}, {:.5}]", e.point, e.lo, e.hi))
            .unwrap_or_else(|| NONE.into())
    };
    row(
        "Local regret, persistence",
        "0.01080",
        regret("Current-normal persistence"),
    );
    row("Local regret, raw VT", "< 1e-5", regret("VT raw"));
    row("Local regret, raw vision", "< 1e-5", regret("Vision raw"));
    row(
        "Executed branches respecting 8 N",
        "324 of 324",
        format!("{} of {}", s.branches_within_budget, s.branches),
    );
    row(
        "Distinct state–action branches",
        "288 of 324",
        format!("{} of {}", s.distinct_branches, s.branches),
    );
    row(
        "Prefix replay differences",
        "all zero",
        format!(
            "max |diff| {:e} over {} observations; RGB identical",
            s.replay.max_abs_difference, s.replay.compared_observations
        ),
    );
    let mut md = t.to_markdown();
    let mut all = Table::new(
        "All predictors",
        "Means with 95 % intervals; blank: the predictor does not forecast that quantity.",
        [
            "Predictor",
            "Abs peak (N)",
            "Force effect (N)",
            "Abs height (mm)",
            "Height effect (mm)",
            "Rank (defined %)",
            "Regret",
        ],
    );
    for x in s.groups.iter() {
        let e = |v: Option<Estimate>| v.map(|e| fmt_estimate(&e, 3)).unwrap_or_default();
        all.push_row([
            format!(
                "{}{}",
                x.name,
                if x.privileged { " (privileged)" } else { "" }
            ),
            e(x.abs_peak_mae_n),
            e(x.force_effect_mae_n),
            e(x.abs_height_mae_mm),
            e(x.height_effect_mae_mm),
            match x.peak_rank.mean {
                Some(m) => format!(
                    "{} ({})",
                    fmt_fixed(m.point, 3),
                    fmt_pct(x.peak_rank.defined_fraction)
                ),
                None if x.peak_rank.total > 0 => "undefined (0.0)".into(),
                None => String::new(),
            },
            x.regret
                .map(|r| format!("{:.5}", r.point))
                .unwrap_or_default(),
        ]);
    }
    let _ = write!(md, "\n{}", all.to_markdown());
    md
}

/// Writes all outputs into `out`.
pub fn write_outputs(
    out: &Path,
    data: &BranchData,
    scores: &[PredictorScores],
    summary: &Summary,
) -> Result<()> {
    let io = |name: &str| {
        let path = out.join(name);
        move |e: crate::report::ReportError| BranchError::Io {
            path,
            message: e.to_string(),
        }
    };
    write_atomic(
        out.join("branches.csv"),
        branches_csv(data, scores).as_bytes(),
    )
    .map_err(io("branches.csv"))?;
    let json = serde_json::to_string_pretty(summary).expect("summary serialises");
    write_atomic(out.join("summary.json"), json.as_bytes()).map_err(io("summary.json"))?;
    write_atomic(out.join("figure2.svg"), figure2(summary).as_bytes())
        .map_err(io("figure2.svg"))?;
    write_atomic(
        out.join("figure2_height.svg"),
        figure2_height(summary).as_bytes(),
    )
    .map_err(io("figure2_height.svg"))?;
    write_atomic(
        out.join("comparison.md"),
        comparison_markdown(summary).as_bytes(),
    )
    .map_err(io("comparison.md"))?;
    Ok(())
}
