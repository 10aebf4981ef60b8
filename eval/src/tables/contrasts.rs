//! Table 3: paired environment-bootstrap contrasts of joint success between groups, and the
//! headline comparisons.
use std::collections::BTreeMap;
use vtlift_sim::condition::Domain;

use super::{domain_mean, label, GroupOutcomes, STUDY_CONTRASTS};
use crate::report::format::fmt_contrast_pp;
use crate::report::table::Table;
use crate::stats::bootstrap::{BootstrapPlan, Estimate};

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
