//! The training-seed table: each seed policy's joint success on its own.
use std::collections::BTreeMap;
use vtlift_sim::condition::Domain;
use vtlift_sim::episode::EpisodeRecord;

use super::{label, study_order};
use crate::report::table::Table;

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
    order.sort_by_key(|g| study_order(g));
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
