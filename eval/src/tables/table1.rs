//! Table 1: J/L/V (%) per method group and domain.
use std::collections::BTreeMap;
use vtlift_sim::condition::Domain;

use super::{domain_mean, label, study_order, study_row, GroupOutcomes};
use crate::report::format::fmt_jlv;
use crate::report::table::Table;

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
    order.sort_by_key(|g| study_order(g));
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
