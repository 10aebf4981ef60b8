//! Which of the study's findings hold here: each of its ten Table 3 contrasts, ID and
//! pooled, beside ours with a verdict from one fixed rule ([`findings_table`]), and every
//! Table 1 cell as a difference from the study's with our interval ([`table1_vs_study`]).
//!
//! The study reads a contrast by whether its 95% interval excludes zero (e.g. "+3.9 [−4.5,
//! +11.7] pp includes zero"), so the verdict does too. An interval *excludes zero* when
//! `lo > 0` (above) or `hi < 0` (below); a bound at exactly 0 includes it. Then:
//!
//! | study | here | verdict |
//! |---|---|---|
//! | above (below) | above (below) | `holds` |
//! | above (below) | below (above) | `reversed` |
//! | excludes 0 | includes 0 | `not resolved here` |
//! | includes 0 | excludes 0 | `excludes 0 here only` |
//! | includes 0 | includes 0 | `both include 0` (`both exactly 0` when all six numbers are 0) |
//!
//! Beside it: the difference of the point estimates (ours − study, pp) and whether the
//! study's point lies in our interval, widened by 0.05 pp for the study's one-decimal
//! rounding.
use std::collections::BTreeMap;

use vtlift_sim::condition::Domain;

use super::{contrast, label, study_order, study_row, GroupOutcomes, STUDY_CONTRASTS};
use crate::report::format::{fmt_contrast, fmt_signed};
use crate::report::table::{Align, Table};
use crate::stats::bootstrap::{BootstrapPlan, Estimate};

/// Half the last printed digit of the study's numbers (pp): its values are rounded to 0.1.
const STUDY_ROUNDING: f64 = 0.05;

/// Which side of zero a 95% interval lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Above,
    Below,
    Includes,
}

fn side(lo: f64, hi: f64) -> Side {
    if lo > 0.0 {
        Side::Above
    } else if hi < 0.0 {
        Side::Below
    } else {
        Side::Includes
    }
}

/// The verdict of the module docs for the study's `[point, lo, hi]` and our estimate (pp).
pub fn verdict(study: [f64; 3], ours: &Estimate) -> &'static str {
    match (side(study[1], study[2]), side(ours.lo, ours.hi)) {
        (Side::Includes, Side::Includes) => {
            let zero = |v: f64| v == 0.0;
            if study.iter().all(|&v| zero(v))
                && [ours.point, ours.lo, ours.hi].iter().all(|&v| zero(v))
            {
                "both exactly 0"
            } else {
                "both include 0"
            }
        }
        (Side::Includes, _) => "excludes 0 here only",
        (_, Side::Includes) => "not resolved here",
        (s, o) if s == o => "holds",
        _ => "reversed",
    }
}

/// The findings table: one row per study contrast and scope (ID, pooled) whose groups both
/// ran. Empty when none did.
pub fn findings_table(
    groups: &BTreeMap<String, GroupOutcomes>,
    resamples: usize,
    seed: u64,
) -> Table {
    let mut t = Table::new(
        "The study's Table 3 findings here: joint-success contrasts, percentage points [95% CI]",
        format!(
            "Verdict: whether each interval excludes zero, as the study reads it (`holds`: both exclude it on the same side; `not resolved here`: the study's excludes it, ours does not; `excludes 0 here only`: the reverse; `reversed`: opposite sides). Δ: our point minus the study's. In CI: the study's point lies in our interval (±0.05 pp for its rounding). Ours: paired environment bootstrap, {resamples} resamples, seed {seed}; not multiplicity adjusted."
        ),
        ["Contrast", "scope", "study", "vtlift", "Δ (pp)", "in CI", "verdict"],
    );
    t.label = "tab:findings".into();
    t.align = vec![
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Center,
        Align::Left,
    ];
    for sc in STUDY_CONTRASTS {
        let Some(c) = contrast(groups, sc.a, sc.b, resamples, seed) else {
            continue;
        };
        for (scope, study, ours, n) in [
            ("ID", sc.id, c.id, c.n.0),
            ("pooled", sc.pooled, c.pooled, c.n.1),
        ] {
            let Some(ours) = ours.map(|e| e.scaled(100.0)) else {
                continue;
            };
            let inside = within(&ours, study[0]);
            t.push_row([
                sc.label.to_string(),
                format!("{scope} ({n})"),
                format!("{:+.1} [{:+.1}, {:+.1}]", study[0], study[1], study[2]),
                fmt_contrast(&ours, 1),
                fmt_signed(ours.point - study[0], 1),
                if inside { "yes" } else { "no" }.into(),
                verdict(study, &ours).into(),
            ]);
        }
    }
    t
}

/// Whether the study's rounded value `x` lies in our interval (pp).
fn within(ours: &Estimate, x: f64) -> bool {
    ours.lo - STUDY_ROUNDING <= x && x <= ours.hi + STUDY_ROUNDING
}

/// Table 1 against the study: for every group with a study row and every domain it ran,
/// ours − study in J/L/V (pp), each marked `*` where the study's value lies outside our 95%
/// interval (paired environment bootstrap over the domain's conditions, percentile). The
/// caption counts the cells inside.
pub fn table1_vs_study(
    groups: &BTreeMap<String, GroupOutcomes>,
    resamples: usize,
    seed: u64,
) -> Table {
    let mut rows = Vec::new();
    let (mut inside, mut cells) = (0, 0);
    let mut order: Vec<&String> = groups.keys().collect();
    order.sort_by_key(|g| study_order(g));
    for g in order {
        let Some(study) = study_row(g) else {
            continue;
        };
        let o = &groups[g];
        let mut row = vec![label(g)];
        for (d, sv) in Domain::ALL.iter().zip(study.jlv) {
            let keys: Vec<_> = o.by_condition.keys().filter(|k| k.0 == *d).collect();
            if keys.is_empty() {
                row.push("–".into());
                continue;
            }
            let plan = BootstrapPlan::new(&vec![*d as usize; keys.len()], resamples, seed);
            let columns: Vec<Vec<f64>> = (0..3)
                .map(|m| keys.iter().map(|k| o.by_condition[*k][m]).collect())
                .collect();
            let refs: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
            let cell: Vec<String> = plan
                .mean_cis(&refs, 0.95)
                .into_iter()
                .zip(sv)
                .map(|(e, x)| {
                    let e = e.scaled(100.0);
                    cells += 1;
                    let ok = within(&e, x);
                    inside += ok as usize;
                    format!(
                        "{}{}",
                        fmt_signed(e.point - x, 1),
                        if ok { "" } else { "*" }
                    )
                })
                .collect();
            row.push(cell.join("/"));
        }
        rows.push(row);
    }
    let mut t = Table::new(
        "Table 1 against the study: ours − study (pp), J/L/V",
        format!(
            "`*`: the study's value lies outside our 95% interval (±0.05 pp for its rounding); {inside} of {cells} cells lie inside. Ours: per domain, environment bootstrap over its conditions, {resamples} resamples, seed {seed}; not multiplicity adjusted."
        ),
        ["Method", "ID", "Geometry OOD", "Physics OOD", "Combined OOD"],
    );
    t.label = "tab:control-vs-study".into();
    t.rows = rows;
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(point: f64, lo: f64, hi: f64) -> Estimate {
        Estimate { point, lo, hi }
    }

    #[test]
    fn the_verdict_reads_each_interval_against_zero() {
        let study_up = [20.0, 6.7, 33.4];
        assert_eq!(verdict(study_up, &est(20.0, 6.7, 36.7)), "holds");
        assert_eq!(
            verdict(study_up, &est(3.3, -5.0, 11.7)),
            "not resolved here"
        );
        assert_eq!(verdict(study_up, &est(-10.0, -20.0, -1.0)), "reversed");
        // A bound at exactly zero includes it.
        assert_eq!(verdict(study_up, &est(5.0, 0.0, 10.0)), "not resolved here");
        let study_null = [0.6, -2.5, 3.6];
        assert_eq!(
            verdict(study_null, &est(5.0, 1.0, 9.0)),
            "excludes 0 here only"
        );
        assert_eq!(verdict(study_null, &est(1.0, -2.0, 4.0)), "both include 0");
        let study_zero = [0.0; 3];
        assert_eq!(verdict(study_zero, &est(0.0, 0.0, 0.0)), "both exactly 0");
        assert_eq!(verdict(study_zero, &est(0.8, -0.8, 2.5)), "both include 0");
        let study_down = [-13.1, -18.9, -7.8];
        assert_eq!(verdict(study_down, &est(-9.0, -15.0, -3.0)), "holds");
        assert_eq!(verdict(study_down, &est(4.0, 1.0, 7.0)), "reversed");
    }

    #[test]
    fn the_table_has_a_row_per_scope_of_every_contrast_that_ran() {
        use vtlift_sim::condition::Domain;
        // Model+G succeeds on every condition, Reactive+G on none: +100 pp everywhere.
        let mut groups = BTreeMap::new();
        for (g, j) in [("model-guard", 1.0), ("reactive-guard", 0.0)] {
            let mut o = GroupOutcomes {
                n_policies: 1,
                ..Default::default()
            };
            for d in [Domain::Id, Domain::GeometryOod] {
                for i in 0..5 {
                    o.by_condition.insert((d, i), [j, 1.0, 0.0]);
                }
            }
            groups.insert(g.to_string(), o);
        }
        let t = findings_table(&groups, 200, 7);
        assert_eq!(t.rows.len(), 2, "{t:?}");
        assert_eq!(t.rows[0][1], "ID (5)");
        assert_eq!(t.rows[1][1], "pooled (10)");
        assert_eq!(t.rows[0][3], "+100.0 [+100.0, +100.0]");
        assert_eq!(t.rows[0][4], "+80.0");
        assert_eq!(t.rows[0][5], "no");
        assert_eq!(t.rows[0][6], "holds");
        assert_eq!(t.rows[1][6], "excludes 0 here only");

        // Table 1: Model+G at J 100 % against the study's 93.3 % ID: +6.7, outside a
        // degenerate interval; L 100 against 100: inside. Domains not run print `–`.
        let t1 = table1_vs_study(&groups, 200, 7);
        assert_eq!(t1.rows.len(), 2, "{t1:?}");
        assert_eq!(t1.rows[0][0], "Model+guard");
        assert_eq!(t1.rows[0][1], "+6.7*/0.0/-6.7*");
        assert_eq!(t1.rows[0][3], "–");
        assert!(
            t1.caption.contains("4 of 12 cells lie inside"),
            "{}",
            t1.caption
        );
    }
}
