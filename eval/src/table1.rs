//! Table 1 (J/L/V per method group and domain) and paired contrasts (Table 3), computed only
//! from episode records, with the study's numbers beside ours.
//!
//! Group estimates average the seed policies of a group within each condition, then average
//! conditions. Intervals are paired environment-bootstrap percentiles (2,000 resamples, seed
//! 20401010, the same draws for every method), within a domain for per-domain numbers and
//! stratified by domain for pooled numbers.
use crate::report::format::{fmt_contrast_pp, fmt_jlv};
use crate::report::table::Table;
use crate::stats::bootstrap::{BootstrapPlan, Estimate};
use std::collections::BTreeMap;
use vtlift_sim::condition::Domain;
use vtlift_sim::episode::EpisodeRecord;

/// One row of the study's Table 1.
#[derive(Clone, Copy, Debug)]
pub struct StudyRow {
    /// Our group name.
    pub group: &'static str,
    /// The study's label.
    pub label: &'static str,
    /// Policies in the group.
    pub n: usize,
    /// J/L/V (%) per domain (ID, geometry, physics, combined).
    pub jlv: [[f64; 3]; 4],
}

const fn row(group: &'static str, label: &'static str, n: usize, jlv: [[f64; 3]; 4]) -> StudyRow {
    StudyRow {
        group,
        label,
        n,
        jlv,
    }
}

/// The study's Table 1.
pub const STUDY_TABLE1: [StudyRow; 14] = [
    row(
        "wm-bc-v",
        "WM-BC V",
        3,
        [
            [27.8, 56.7, 28.9],
            [5.6, 21.1, 15.6],
            [14.4, 38.9, 34.4],
            [4.4, 11.1, 11.1],
        ],
    ),
    row(
        "wm-bc-vt",
        "WM-BC VT",
        3,
        [
            [23.3, 45.6, 35.6],
            [7.8, 31.1, 32.2],
            [6.7, 25.6, 40.0],
            [4.4, 15.6, 32.2],
        ],
    ),
    row(
        "wm-rl-v",
        "WM-RL V",
        3,
        [
            [20.0, 76.7, 75.6],
            [23.3, 54.4, 50.0],
            [1.1, 80.0, 97.8],
            [1.1, 47.8, 76.7],
        ],
    ),
    row(
        "wm-rl-vt",
        "WM-RL VT",
        3,
        [
            [27.8, 83.3, 57.8],
            [18.9, 70.0, 66.7],
            [1.1, 50.0, 85.6],
            [0.0, 45.6, 93.3],
        ],
    ),
    row(
        "bc-v",
        "BC V",
        3,
        [
            [15.6, 56.7, 57.8],
            [5.6, 11.1, 27.8],
            [2.2, 13.3, 63.3],
            [1.1, 8.9, 42.2],
        ],
    ),
    row(
        "bc-vt",
        "BC VT",
        3,
        [
            [15.6, 46.7, 41.1],
            [11.1, 26.7, 17.8],
            [6.7, 45.6, 53.3],
            [4.4, 16.7, 28.9],
        ],
    ),
    row(
        "iql-v",
        "IQL V",
        3,
        [
            [27.8, 72.2, 54.4],
            [15.6, 42.2, 34.4],
            [15.6, 36.7, 60.0],
            [5.6, 31.1, 51.1],
        ],
    ),
    row(
        "iql-vt",
        "IQL VT",
        3,
        [
            [35.6, 82.2, 56.7],
            [33.3, 72.2, 41.1],
            [17.8, 61.1, 63.3],
            [13.3, 61.1, 52.2],
        ],
    ),
    row(
        "script",
        "Script",
        1,
        [
            [16.7, 73.3, 56.7],
            [23.3, 76.7, 53.3],
            [6.7, 90.0, 83.3],
            [3.3, 53.3, 50.0],
        ],
    ),
    row(
        "ffb",
        "FFB",
        1,
        [
            [73.3, 100.0, 26.7],
            [56.7, 100.0, 43.3],
            [60.0, 96.7, 40.0],
            [56.7, 83.3, 40.0],
        ],
    ),
    row(
        "model-guard",
        "Model+guard",
        3,
        [
            [93.3, 100.0, 6.7],
            [73.3, 100.0, 26.7],
            [55.6, 67.8, 38.9],
            [53.3, 56.7, 38.9],
        ],
    ),
    row(
        "model",
        "Model",
        3,
        [
            [93.3, 100.0, 6.7],
            [73.3, 100.0, 26.7],
            [55.6, 67.8, 38.9],
            [53.3, 56.7, 38.9],
        ],
    ),
    row(
        "reactive-guard",
        "Reactive+guard",
        1,
        [
            [73.3, 100.0, 26.7],
            [56.7, 100.0, 43.3],
            [60.0, 96.7, 40.0],
            [70.0, 93.3, 26.7],
        ],
    ),
    row(
        "reactive",
        "Reactive",
        1,
        [
            [73.3, 100.0, 26.7],
            [56.7, 100.0, 43.3],
            [60.0, 96.7, 40.0],
            [70.0, 93.3, 26.7],
        ],
    ),
];

/// One of the study's fixed contrasts (Table 3), in percentage points.
#[derive(Clone, Copy, Debug)]
pub struct StudyContrast {
    /// Minuend group.
    pub a: &'static str,
    /// Subtrahend group.
    pub b: &'static str,
    /// The study's label.
    pub label: &'static str,
    /// ID (point, lo, hi).
    pub id: [f64; 3],
    /// Pooled (point, lo, hi).
    pub pooled: [f64; 3],
}

const fn contrast_row(
    a: &'static str,
    b: &'static str,
    label: &'static str,
    id: [f64; 3],
    pooled: [f64; 3],
) -> StudyContrast {
    StudyContrast {
        a,
        b,
        label,
        id,
        pooled,
    }
}

/// The study's ten fixed contrasts (Table 3).
pub const STUDY_CONTRASTS: [StudyContrast; 10] = [
    contrast_row(
        "wm-rl-vt",
        "wm-rl-v",
        "WM-RL VT − V",
        [7.8, 1.1, 14.4],
        [0.6, -2.5, 3.6],
    ),
    contrast_row(
        "iql-vt",
        "iql-v",
        "IQL VT − V",
        [7.8, -2.2, 17.8],
        [8.9, 4.7, 13.3],
    ),
    contrast_row(
        "wm-rl-vt",
        "iql-vt",
        "WM-RL VT − IQL VT",
        [-7.8, -22.2, 5.6],
        [-13.1, -18.9, -7.8],
    ),
    contrast_row(
        "model-guard",
        "reactive-guard",
        "Model+G − Reactive+G",
        [20.0, 6.7, 33.4],
        [3.9, -4.5, 11.7],
    ),
    contrast_row(
        "model-guard",
        "model",
        "Model+G − Model",
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ),
    contrast_row(
        "reactive-guard",
        "reactive",
        "Reactive+G − Reactive",
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ),
    contrast_row(
        "model-guard",
        "ffb",
        "Model+G − FFB",
        [20.0, 6.7, 33.4],
        [7.2, -0.3, 15.0],
    ),
    contrast_row(
        "wm-rl-v",
        "wm-bc-v",
        "WM-RL V − WM-BC V",
        [-7.8, -20.0, 5.6],
        [-1.7, -6.4, 3.3],
    ),
    contrast_row(
        "wm-rl-vt",
        "wm-bc-vt",
        "WM-RL VT − WM-BC VT",
        [4.4, -13.3, 20.0],
        [1.4, -3.9, 6.4],
    ),
    contrast_row(
        "wm-bc-vt",
        "bc-vt",
        "WM-BC VT − BC VT",
        [7.8, -4.4, 22.2],
        [1.1, -3.1, 5.6],
    ),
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

/// Table 1: one row per group, J/L/V (%) per domain, with the study's row beneath when known.
pub fn table1(groups: &BTreeMap<String, GroupOutcomes>, backend: &str) -> Table {
    let per_domain: Vec<String> = Domain::ALL
        .iter()
        .map(|&d| {
            let mut ns: Vec<usize> = groups
                .values()
                .map(|g| g.by_condition.keys().filter(|k| k.0 == d).count())
                .collect();
            ns.sort_unstable();
            ns.dedup();
            let ns: Vec<String> = ns.iter().map(|n| n.to_string()).collect();
            format!("{} {}", d.name(), ns.join("/"))
        })
        .collect();
    let mut t = Table::new(
        format!("Executed outcomes (%), {backend}: J/L/V (joint success / strict lift / force violation)"),
        format!("Each vtlift cell averages the conditions run in its domain ({}); the study's rows average 30 per domain. Learned groups average their seed policies within each condition, then conditions. Rows marked `study` are the study's Table 1 (MuJoCo 3.3.7, robosuite 1.5.1).", per_domain.join(", ")),
        ["Method", "source", "n", "ID", "Geometry OOD", "Physics OOD", "Combined OOD"],
    );
    t.label = "tab:control".into();
    let mut order: Vec<&String> = groups.keys().collect();
    order.sort_by_key(|g| {
        STUDY_TABLE1
            .iter()
            .position(|r| r.group == g.as_str())
            .unwrap_or(usize::MAX)
    });
    for g in order {
        let o = &groups[g];
        let mut row = vec![label(g), "vtlift".to_string(), o.n_policies.to_string()];
        for d in Domain::ALL {
            row.push(
                domain_mean(o, d)
                    .map(|[j, l, v]| fmt_jlv(j, l, v))
                    .unwrap_or_else(|| "–".into()),
            );
        }
        t.push_row(row);
        if let Some(s) = study_row(g) {
            let mut row = vec![String::new(), "study".to_string(), s.n.to_string()];
            for v in s.jlv {
                row.push(format!("{:.1}/{:.1}/{:.1}", v[0], v[1], v[2]));
            }
            t.push_row(row);
        }
    }
    t
}

/// A contrast's ID and pooled joint-success differences (fractions).
#[derive(Clone, Debug)]
pub struct Contrast {
    /// Minuend group.
    pub a: String,
    /// Subtrahend group.
    pub b: String,
    /// ID estimate (None if ID conditions are missing).
    pub id: Option<Estimate>,
    /// Pooled estimate over the domains both groups cover, stratified by domain.
    pub pooled: Option<Estimate>,
    /// Shared conditions: (ID, pooled).
    pub n: (usize, usize),
}

/// Paired bootstrap contrast of joint success between two groups on their shared conditions.
pub fn contrast(
    groups: &BTreeMap<String, GroupOutcomes>,
    a: &str,
    b: &str,
    resamples: usize,
    seed: u64,
) -> Option<Contrast> {
    let (ga, gb) = (groups.get(a)?, groups.get(b)?);
    let keys: Vec<(Domain, usize)> = ga
        .by_condition
        .keys()
        .filter(|k| gb.by_condition.contains_key(k))
        .copied()
        .collect();
    if keys.is_empty() {
        return None;
    }
    let est = |ks: &[(Domain, usize)]| -> Option<Estimate> {
        if ks.is_empty() {
            return None;
        }
        let strata: Vec<usize> = ks.iter().map(|k| k.0 as usize).collect();
        let plan = BootstrapPlan::new(&strata, resamples, seed);
        let va: Vec<f64> = ks.iter().map(|k| ga.by_condition[k][0]).collect();
        let vb: Vec<f64> = ks.iter().map(|k| gb.by_condition[k][0]).collect();
        Some(plan.diff_ci(&va, &vb, 0.95))
    };
    let id: Vec<_> = keys.iter().filter(|k| k.0 == Domain::Id).copied().collect();
    Some(Contrast {
        a: a.into(),
        b: b.into(),
        id: est(&id),
        pooled: est(&keys),
        n: (id.len(), keys.len()),
    })
}

/// Table 3: the study's ten contrasts where both groups were run, plus any extra pairs.
pub fn contrast_table(
    groups: &BTreeMap<String, GroupOutcomes>,
    extra: &[(String, String)],
    resamples: usize,
    seed: u64,
) -> Table {
    let mut t = Table::new(
        "Joint-success contrasts: difference in percentage points [95% CI]",
        format!("Paired environment bootstrap, {resamples} resamples, seed {seed}, identical draws across methods; pooled numbers stratified by domain. Not multiplicity adjusted."),
        ["Contrast", "conditions (ID/pooled)", "ID", "study ID", "Pooled", "study pooled"],
    );
    t.label = "tab:contrasts".into();
    let fmt_study = |v: [f64; 3]| format!("{:+.1} [{:+.1}, {:+.1}]", v[0], v[1], v[2]);
    for sc in STUDY_CONTRASTS {
        let (a, b, name, sid, spool) = (sc.a, sc.b, sc.label, sc.id, sc.pooled);
        if let Some(c) = contrast(groups, a, b, resamples, seed) {
            t.push_row([
                name.to_string(),
                format!("{}/{}", c.n.0, c.n.1),
                c.id.as_ref()
                    .map(fmt_contrast_pp)
                    .unwrap_or_else(|| "–".into()),
                fmt_study(sid),
                c.pooled
                    .as_ref()
                    .map(fmt_contrast_pp)
                    .unwrap_or_else(|| "–".into()),
                fmt_study(spool),
            ]);
        }
    }
    for (a, b) in extra {
        if STUDY_CONTRASTS.iter().any(|c| c.a == a && c.b == b) {
            continue;
        }
        if let Some(c) = contrast(groups, a, b, resamples, seed) {
            t.push_row([
                format!("{} − {}", label(a), label(b)),
                format!("{}/{}", c.n.0, c.n.1),
                c.id.as_ref()
                    .map(fmt_contrast_pp)
                    .unwrap_or_else(|| "–".into()),
                "–".into(),
                c.pooled
                    .as_ref()
                    .map(fmt_contrast_pp)
                    .unwrap_or_else(|| "–".into()),
                "–".into(),
            ]);
        }
    }
    t
}

/// The headline in words: for each of the study's model-assisted contrasts whose groups ran
/// (Model+G − Reactive+G, Model+G − FFB), one line with both groups' in-distribution joint
/// success, the difference with its 95% interval, and the study's.
pub fn headline(
    groups: &BTreeMap<String, GroupOutcomes>,
    resamples: usize,
    seed: u64,
) -> Vec<String> {
    let id_j = |g: &str| {
        groups
            .get(g)
            .and_then(|o| domain_mean(o, Domain::Id))
            .map(|v| 100.0 * v[0])
    };
    let mut lines = Vec::new();
    for (a, b) in [("model-guard", "reactive-guard"), ("model-guard", "ffb")] {
        let (Some(ja), Some(jb)) = (id_j(a), id_j(b)) else {
            continue;
        };
        let Some(c) = contrast(groups, a, b, resamples, seed) else {
            continue;
        };
        let (Some(d), n) = (c.id, c.n.0) else {
            continue;
        };
        let d = d.scaled(100.0);
        let study = STUDY_CONTRASTS
            .iter()
            .find(|c| c.a == a && c.b == b)
            .map(|c| {
                format!(
                    "; the study: {:+.1} [{:+.1}, {:+.1}]",
                    c.id[0], c.id[1], c.id[2]
                )
            })
            .unwrap_or_default();
        lines.push(format!(
            "{} {ja:.1} % vs {} {jb:.1} % joint success in distribution ({:+.1} pp [{:+.1}, {:+.1}], {n} conditions){study}",
            label(a),
            label(b),
            d.point,
            d.lo,
            d.hi
        ));
    }
    lines
}

/// Training-seed variation: per group with several policies, each policy's ID and pooled
/// joint success (%) and the ID span, computed from the same records as Table 1.
pub fn seed_table(records: &[EpisodeRecord]) -> Table {
    let mut t = Table::new(
        "Training-seed variation of joint success (%)",
        "Each seed policy on its own: ID and pooled over the domains it ran. The bootstrap intervals of Tables 1 and 3 condition on these fitted policies.",
        ["Method", "policy", "ID J", "pooled J", "ID span over seeds"],
    );
    t.label = "tab:seeds".into();
    // group → method → (ID successes, ID n, all successes, all n)
    let mut acc: BTreeMap<String, BTreeMap<String, [usize; 4]>> = BTreeMap::new();
    for r in records {
        let e = acc
            .entry(r.group.clone())
            .or_default()
            .entry(r.method.clone())
            .or_default();
        let j = r.outcome.joint_success as usize;
        if r.domain == Domain::Id {
            e[0] += j;
            e[1] += 1;
        }
        e[2] += j;
        e[3] += 1;
    }
    let pct = |s: usize, n: usize| (n > 0).then(|| 100.0 * s as f64 / n as f64);
    let cell = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.1}"));
    let mut order: Vec<&String> = acc.keys().filter(|g| acc[*g].len() > 1).collect();
    order.sort_by_key(|g| {
        STUDY_TABLE1
            .iter()
            .position(|r| r.group == g.as_str())
            .unwrap_or(usize::MAX)
    });
    for g in order {
        let ids: Vec<f64> = acc[g].values().filter_map(|e| pct(e[0], e[1])).collect();
        let span = match (
            ids.iter().copied().reduce(f64::min),
            ids.iter().copied().reduce(f64::max),
        ) {
            (Some(lo), Some(hi)) => format!("{lo:.1}–{hi:.1}"),
            _ => "–".into(),
        };
        for (i, (m, e)) in acc[g].iter().enumerate() {
            t.push_row([
                if i == 0 { label(g) } else { String::new() },
                m.clone(),
                cell(pct(e[0], e[1])),
                cell(pct(e[2], e[3])),
                if i == 0 { span.clone() } else { String::new() },
            ]);
        }
    }
    t
}

/// Table 1 and the contrasts (Table 3) from records, written as `table1.*` and
/// `contrasts.*` (md, csv, tex) into `out`; returns both. The contrasts are the study's ten
/// where both groups ran, and with `extra` every method against script, FFB and the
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
    for (name, t) in [("table1", &t1), ("contrasts", &t3), ("seeds", &seeds)] {
        crate::report::write_atomic(out.join(format!("{name}.md")), t.to_markdown().as_bytes())?;
        crate::report::write_atomic(out.join(format!("{name}.csv")), t.to_csv().as_bytes())?;
        crate::report::write_atomic(out.join(format!("{name}.tex")), t.to_latex().as_bytes())?;
    }
    Ok((t1, t3))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(successes: usize) -> GroupOutcomes {
        GroupOutcomes {
            n_policies: 1,
            by_condition: (0..30)
                .map(|i| {
                    let j = if i < successes { 1.0 } else { 0.0 };
                    ((Domain::Id, i), [j, 1.0, 0.0])
                })
                .collect(),
        }
    }

    #[test]
    fn the_headline_states_both_rates_the_difference_and_the_study() {
        let groups = BTreeMap::from([
            ("model-guard".to_string(), group(28)),
            ("reactive-guard".to_string(), group(22)),
        ]);
        let lines = headline(&groups, 2000, 20_401_010);
        assert_eq!(lines.len(), 1, "FFB did not run: one contrast");
        let l = &lines[0];
        assert!(
            l.starts_with("Model+guard 93.3 % vs Reactive+guard 73.3 % joint success in distribution (+20.0 pp ["),
            "{l}"
        );
        assert!(
            l.contains("30 conditions") && l.ends_with("the study: +20.0 [+6.7, +33.4]"),
            "{l}"
        );
        assert!(headline(&BTreeMap::new(), 2000, 1).is_empty());
    }
}
