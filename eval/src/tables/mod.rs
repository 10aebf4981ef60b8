//! The tables of the evaluation, computed only from episode records, with the study's
//! numbers beside ours: Table 1 (J/L/V per method group and domain, [`table1()`]), the
//! paired contrasts of Table 3 ([`contrasts`]), the training-seed table ([`seeds`]), which of
//! the study's contrast findings hold ([`findings`]); the study's own numbers are in
//! [`study`].
//!
//! Group estimates average the seed policies of a group within each condition, then average
//! conditions. Intervals are paired environment-bootstrap percentiles (2,000 resamples, seed
//! 20401010, the same draws for every method), within a domain for per-domain numbers and
//! stratified by domain for pooled numbers.

use std::collections::BTreeMap;
use vtlift_sim::condition::Domain;
use vtlift_sim::episode::EpisodeRecord;

use crate::report::table::Table;

pub mod contrasts;
pub mod findings;
pub mod imagined;
pub mod seeds;
pub mod study;
mod table1;

pub use contrasts::{contrast, contrast_table, headline, Contrast};
pub use findings::{findings_table, table1_vs_study};
pub use seeds::seed_table;
pub use study::{StudyContrast, StudyRow, STUDY_CONTRASTS, STUDY_TABLE1};
pub use table1::table1;

/// The stem of every table file [`write_table_files`] may write (each as md, csv and tex);
/// `table1_vs_study` and `findings` only for a run comparable with the study; `imagined`
/// ([`imagined::write_imagined`]) for a run with imagined actors.
pub const TABLE_NAMES: [&str; 6] = [
    "table1",
    "table1_vs_study",
    "contrasts",
    "seeds",
    "findings",
    "imagined",
];

/// Per-condition seed-averaged outcomes of one group.
#[derive(Clone, Debug, Default)]
pub struct GroupOutcomes {
    /// Number of seed policies.
    pub n_policies: usize,
    /// Per condition key (domain, index): mean J, L, V over the group's policies.
    pub by_condition: BTreeMap<(Domain, usize), [f64; 3]>,
}

/// Groups the records: group → per-condition mean (J, L, V) over its policies.
pub fn group_outcomes(records: &[EpisodeRecord]) -> BTreeMap<String, GroupOutcomes> {
    /// Per group: its policies, and per condition the outcome sums and count.
    #[derive(Default)]
    struct Acc {
        methods: std::collections::BTreeSet<String>,
        conds: BTreeMap<(Domain, usize), ([f64; 3], usize)>,
    }
    let mut sums: BTreeMap<String, Acc> = BTreeMap::new();
    for r in records {
        let e = sums.entry(r.group.clone()).or_default();
        e.methods.insert(r.method.clone());
        let s = e.conds.entry((r.domain, r.index)).or_insert(([0.0; 3], 0));
        let o = &r.outcome;
        for (k, v) in [o.joint_success, o.strict_lift, o.force_violation]
            .into_iter()
            .enumerate()
        {
            s.0[k] += v as u8 as f64;
        }
        s.1 += 1;
    }
    sums.into_iter()
        .map(|(g, acc)| {
            let by_condition = acc
                .conds
                .into_iter()
                .map(|(k, (s, n))| (k, s.map(|v| v / n as f64)))
                .collect();
            (
                g,
                GroupOutcomes {
                    n_policies: acc.methods.len(),
                    by_condition,
                },
            )
        })
        .collect()
}

/// Where a group's row stands in the study's Table 1 (groups it lacks go last).
fn study_order(group: &str) -> usize {
    STUDY_TABLE1
        .iter()
        .position(|r| r.group == group)
        .unwrap_or(usize::MAX)
}

fn study_row(group: &str) -> Option<&'static StudyRow> {
    STUDY_TABLE1.iter().find(|r| r.group == group)
}

/// Display label of a group (the study's when it has one).
pub fn label(group: &str) -> String {
    study_row(group)
        .map(|r| r.label.to_string())
        .unwrap_or_else(|| group.to_string())
}

fn domain_mean(g: &GroupOutcomes, d: Domain) -> Option<[f64; 3]> {
    let v: Vec<&[f64; 3]> = g
        .by_condition
        .iter()
        .filter(|((dd, _), _)| *dd == d)
        .map(|(_, v)| v)
        .collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    Some([0, 1, 2].map(|k| v.iter().map(|x| x[k]).sum::<f64>() / n))
}

/// Table 1 and the contrasts (Table 3) from records, written as `table1.*` and
/// `contrasts.*` (md, csv, tex) into `out` with the seed table (`seeds.*`) and, when
/// `comparable`, the study's findings (`findings.*`) and Table 1's differences from the
/// study (`table1_vs_study.*`, both [`findings`]); returns Tables 1 and 3. The contrasts are
/// the study's ten where both groups ran, and with `extra` every method against script, FFB and the
/// reactive bases too. The study's rows and columns are shown beside ours only when
/// `comparable` (the study's conditions and training budgets).
pub fn write_table_files(
    records: &[vtlift_sim::episode::EpisodeRecord],
    out: &std::path::Path,
    backend: &str,
    resamples: usize,
    extra: bool,
    comparable: bool,
) -> crate::report::Result<(Table, Table)> {
    let groups = group_outcomes(records);
    let mut t1 = table1(&groups, backend);
    let names: Vec<String> = groups.keys().cloned().collect();
    let mut pairs = Vec::new();
    for i in 0..names.len() {
        for j in 0..names.len() {
            if extra
                && i != j
                && (names[i] != "script")
                && (names[j] == "script" || names[j] == "ffb" || names[j].starts_with("reactive"))
            {
                pairs.push((names[i].clone(), names[j].clone()));
            }
        }
    }
    let mut t3 = contrast_table(
        &groups,
        &pairs,
        resamples,
        crate::stats::bootstrap::STUDY_BOOTSTRAP_SEED,
    );
    if !comparable {
        t1.rows.retain(|r| r.get(1).is_none_or(|s| s != "study"));
        t1.drop_columns("source");
        t1.caption = format!("{} Not comparable with the study (smaller budgets or other conditions): its rows are left out.", t1.caption);
        t3.drop_columns("study");
    }
    let seeds = seed_table(records);
    // The findings compare with the study, so only a comparable run computes them.
    let mut beside_study = Vec::new();
    if comparable {
        let seed = crate::stats::bootstrap::STUDY_BOOTSTRAP_SEED;
        beside_study.push(("findings", findings_table(&groups, resamples, seed)));
        beside_study.push(("table1_vs_study", table1_vs_study(&groups, resamples, seed)));
        beside_study.retain(|(_, t)| !t.rows.is_empty());
    }
    let files = [("table1", &t1), ("contrasts", &t3), ("seeds", &seeds)]
        .into_iter()
        .chain(beside_study.iter().map(|(n, t)| (*n, t)));
    for (name, t) in files {
        crate::report::write_atomic(out.join(format!("{name}.md")), t.to_markdown().as_bytes())?;
        crate::report::write_atomic(out.join(format!("{name}.csv")), t.to_csv().as_bytes())?;
        crate::report::write_atomic(out.join(format!("{name}.tex")), t.to_latex().as_bytes())?;
    }
    Ok((t1, t3))
}

#[cfg(test)]
mod tests;
