//! The stress tables (Markdown, CSV, LaTeX) and `summary.json`.
//!
//! * `stress_table.*`: one row per group — clean and stressed J/L/V (%), stress − clean
//!   ΔJ/ΔL/ΔV in percentage points with 95 % intervals, clipped finger-observations and
//!   synthetic contacts, episodes changed, and the study's result beside ours.
//! * `stress_policies.*`: one row per policy (training-seed variation), points only.
use super::analysis::{GroupDelta, StressSummary};
use super::run::StressError;
use crate::report::format::{fmt_contrast_pp, fmt_fixed, fmt_jlv, fmt_signed};
use crate::report::{write_atomic, Table};
use crate::stats::bootstrap::Estimate;
use std::path::Path;

fn share(n: usize, of: usize) -> String {
    if of == 0 {
        format!("{n}")
    } else {
        format!("{n} ({}%)", fmt_fixed(100.0 * n as f64 / of as f64, 1))
    }
}

/// The study's result for a group, as a cell.
fn study_cell(g: &GroupDelta) -> String {
    match (g.study_joint_pp, g.study_retains_clean) {
        (Some([p, lo, hi]), _) => format!(
            "ΔJ {} [{}, {}]",
            fmt_signed(p, 1),
            fmt_signed(lo, 1),
            fmt_signed(hi, 1)
        ),
        (None, true) => "J and V retained".into(),
        (None, false) => "–".into(),
    }
}

/// Whether our result agrees with the study's statement: the intervals overlap, or (for
/// groups the study reports as retained) ΔJ and ΔV are exactly zero on every resample.
fn consistent(g: &GroupDelta) -> String {
    let zero = |e: &Estimate| e.point == 0.0 && e.lo == 0.0 && e.hi == 0.0;
    match (g.study_joint_pp, g.study_retains_clean) {
        (Some([_, lo, hi]), _) => {
            let d = g.delta[0].scaled(100.0);
            if d.lo <= hi + 1e-9 && lo <= d.hi + 1e-9 {
                "overlap".into()
            } else {
                "no overlap".into()
            }
        }
        (None, true) => {
            if zero(&g.delta[0]) && zero(&g.delta[2]) {
                "retained".into()
            } else {
                "changed".into()
            }
        }
        (None, false) => "–".into(),
    }
}

/// The group table.
pub fn stress_table(s: &StressSummary) -> Table {
    let bank = if s.bank.synthetic {
        "a SYNTHETIC residual bank (generated, not measured sensor error)"
    } else {
        "the residual bank"
    };
    let mut t = Table::new(
        format!(
            "Tactile residual stress, {}: stress − clean (pp) on {} conditions",
            s.backend, s.n_conditions
        ),
        format!(
            "{} stressed and {} clean executions with {bank} ({} trajectories, {} frames, {} eligible, {} starts; fingerprint {}). Observations 42–134, channels 0 and 3 ← max(0, F + e); independent blocks per finger shared by all methods. Paired environment bootstrap ({} resamples, seed {}), conditional on the fitted policies and the bank. Clipped: finger-observations with F + e < 0; synthetic contacts: true F = 0 but injected > 0 (share of the finger-observations at zero true force). The study column is its result with its real (TacBench) bank.",
            s.executions,
            s.executions,
            s.bank.trajectories,
            s.bank.frames,
            s.bank.eligible,
            s.bank.starts,
            s.bank.fingerprint,
            s.resamples,
            s.bootstrap_seed
        ),
        [
            "Method",
            "n",
            "clean J/L/V",
            "stress J/L/V",
            "ΔJ",
            "ΔL",
            "ΔV",
            "clipped",
            "synthetic contacts",
            "changed outcomes / trajectories",
            "study",
            "vs study",
        ],
    );
    t.label = "tab:stress".into();
    for g in &s.groups {
        let [cj, cl, cv] = g.clean;
        let [sj, sl, sv] = g.stress;
        t.push_row([
            g.label.clone(),
            g.policies.len().to_string(),
            fmt_jlv(cj, cl, cv),
            fmt_jlv(sj, sl, sv),
            fmt_contrast_pp(&g.delta[0]),
            fmt_contrast_pp(&g.delta[1]),
            fmt_contrast_pp(&g.delta[2]),
            share(g.counts.clipped, g.counts.injected),
            share(g.counts.synthetic_contacts, g.counts.zero_true_force),
            format!("{} / {}", g.changed_outcomes, g.changed_trajectories),
            study_cell(g),
            consistent(g),
        ]);
    }
    t
}

/// The per-policy table.
pub fn policy_table(s: &StressSummary) -> Table {
    let mut t = Table::new(
        "Tactile residual stress per policy: stress − clean (pp, points)",
        "One row per policy (training seed); no intervals. Guard acts and fallbacks are sums over episodes, clean → stressed.",
        [
            "Policy",
            "group",
            "clean J/L/V",
            "stress J/L/V",
            "ΔJ/ΔL/ΔV",
            "changed outcomes / trajectories",
            "clipped",
            "synthetic contacts",
        ],
    );
    t.label = "tab:stress-policies".into();
    for p in &s.policies {
        let [cj, cl, cv] = p.clean;
        let [sj, sl, sv] = p.stress;
        t.push_row([
            p.method.clone(),
            p.group.clone(),
            fmt_jlv(cj, cl, cv),
            fmt_jlv(sj, sl, sv),
            p.delta
                .iter()
                .map(|d| fmt_signed(100.0 * d, 1))
                .collect::<Vec<_>>()
                .join("/"),
            format!("{} / {}", p.changed_outcomes, p.changed_trajectories),
            share(p.counts.clipped, p.counts.injected),
            share(p.counts.synthetic_contacts, p.counts.zero_true_force),
        ]);
    }
    t
}

/// Writes `stress_table.{md,csv,tex}`, `stress_policies.{md,csv}` and `summary.json` into
/// `out`, atomically.
pub fn write_all(s: &StressSummary, out: &Path) -> Result<(), StressError> {
    let put = |name: &str, bytes: &[u8]| {
        let path = out.join(name);
        write_atomic(&path, bytes).map_err(|e| StressError::Io {
            path,
            message: e.to_string(),
        })
    };
    let (g, p) = (stress_table(s), policy_table(s));
    put("stress_table.md", g.to_markdown().as_bytes())?;
    put("stress_table.csv", g.to_csv().as_bytes())?;
    put("stress_table.tex", g.to_latex().as_bytes())?;
    put("stress_policies.md", p.to_markdown().as_bytes())?;
    put("stress_policies.csv", p.to_csv().as_bytes())?;
    let json = serde_json::to_string_pretty(s).expect("summary serialises");
    put("summary.json", json.as_bytes())
}
