//! Pairing clean and stressed executions: stress-minus-clean J/L/V per method group with
//! paired environment-bootstrap intervals, per-policy deltas (training-seed variation), and
//! injection counts.
//!
//! Per group, each condition's J, L and V are averaged over the group's policies (as in
//! Table 1), clean and stressed separately; the contrast is `mean_e(stress_e − clean_e)`
//! with a percentile interval from a [`BootstrapPlan`] over the group's conditions
//! (stratified by domain; one stratum for the study's 30 ID conditions). Every group with
//! the same conditions uses the same draws. The intervals are conditional on the fitted
//! policies and on the residual bank.
use super::bank::BankStats;
use super::inject::InjectionCounts;
use super::run::{StressError, StressRecord};
use super::study::{study_stress, StudyStress, STUDY_STRESS};
use crate::stats::bootstrap::{BootstrapPlan, Estimate};
use crate::tables::{group_outcomes, label};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use vtlift_sim::condition::Domain;
use vtlift_sim::episode::EpisodeRecord;

/// Stress-minus-clean results of one method group.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupDelta {
    /// Group name.
    pub group: String,
    /// Display label.
    pub label: String,
    /// Its policies (methods).
    pub policies: Vec<String>,
    /// Conditions (environments).
    pub n_conditions: usize,
    /// Clean J, L, V (fractions).
    pub clean: [f64; 3],
    /// Stressed J, L, V (fractions).
    pub stress: [f64; 3],
    /// Stress − clean J, L, V (fractions) with 95 % paired-bootstrap intervals.
    pub delta: [Estimate; 3],
    /// Injection counts summed over the group's stressed episodes.
    pub counts: InjectionCounts,
    /// Episodes whose J, L or V changed under stress.
    pub changed_outcomes: usize,
    /// Episodes whose trajectory (hash) changed under stress.
    pub changed_trajectories: usize,
    /// Guard interventions, clean and stressed (sums over episodes).
    pub guard_interventions: [usize; 2],
    /// Model fallbacks, clean and stressed (sums over episodes).
    pub model_fallbacks: [usize; 2],
    /// The study's stressed result, when it reports this group.
    pub study_joint_pp: Option<[f64; 3]>,
    /// The study reports the clean J and V as retained for this group.
    pub study_retains_clean: bool,
}

/// Stress-minus-clean results of one policy (no interval: one training seed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyDelta {
    /// Method name.
    pub method: String,
    /// Its group.
    pub group: String,
    /// Clean J, L, V (fractions).
    pub clean: [f64; 3],
    /// Stressed J, L, V (fractions).
    pub stress: [f64; 3],
    /// Stress − clean J, L, V (fractions).
    pub delta: [f64; 3],
    /// Injection counts summed over its stressed episodes.
    pub counts: InjectionCounts,
    /// Episodes whose J, L or V changed.
    pub changed_outcomes: usize,
    /// Episodes whose trajectory changed.
    pub changed_trajectories: usize,
}

/// The experiment's results (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressSummary {
    /// The bank used.
    pub bank: BankStats,
    /// Physics engine.
    pub backend: String,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Bootstrap seed.
    pub bootstrap_seed: u64,
    /// Conditions (environments).
    pub n_conditions: usize,
    /// Executions per arm (methods × conditions).
    pub executions: usize,
    /// Per group, in the study's order then by name.
    pub groups: Vec<GroupDelta>,
    /// Per policy, in run order.
    pub policies: Vec<PolicyDelta>,
    /// Injection counts over all stressed executions.
    pub totals: InjectionCounts,
}

fn jlv(r: &EpisodeRecord) -> [bool; 3] {
    let o = &r.outcome;
    [o.joint_success, o.strict_lift, o.force_violation]
}

fn mean3(rows: &[[bool; 3]]) -> [f64; 3] {
    let n = rows.len().max(1) as f64;
    [0, 1, 2].map(|k| rows.iter().filter(|r| r[k]).count() as f64 / n)
}

/// Pairs clean and stressed records (one each per method × condition) and computes the
/// summary.
pub fn analyze(
    clean: &[EpisodeRecord],
    stress: &[StressRecord],
    bank: BankStats,
    backend: &str,
    resamples: usize,
    bootstrap_seed: u64,
) -> Result<StressSummary, StressError> {
    type Key = (String, Domain, usize);
    let key = |r: &EpisodeRecord| (r.method.clone(), r.domain, r.index);
    let mut clean_by: BTreeMap<Key, &EpisodeRecord> = BTreeMap::new();
    for r in clean {
        if clean_by.insert(key(r), r).is_some() {
            return Err(StressError::Pairing(format!(
                "two clean records of `{}` on {}",
                r.method, r.episode_id
            )));
        }
    }
    let mut pairs: Vec<(&EpisodeRecord, &StressRecord)> = Vec::new();
    let mut seen = BTreeSet::new();
    for s in stress {
        let k = key(&s.record);
        if !seen.insert(k.clone()) {
            return Err(StressError::Pairing(format!(
                "two stressed records of `{}` on {}",
                s.record.method, s.record.episode_id
            )));
        }
        let c = clean_by.get(&k).ok_or_else(|| {
            StressError::Pairing(format!(
                "stressed `{}` on {} has no clean record",
                s.record.method, s.record.episode_id
            ))
        })?;
        if c.seed != s.record.seed || c.group != s.record.group {
            return Err(StressError::Pairing(format!(
                "clean and stressed `{}` on {} differ in seed or group",
                s.record.method, s.record.episode_id
            )));
        }
        pairs.push((c, s));
    }
    if let Some(k) = clean_by.keys().find(|k| !seen.contains(*k)) {
        return Err(StressError::Pairing(format!(
            "clean `{}` on {:?} {} has no stressed record",
            k.0, k.1, k.2
        )));
    }
    if pairs.is_empty() {
        return Err(StressError::Pairing("no records to compare".into()));
    }

    // Per policy, in run order.
    let mut methods: Vec<(String, String)> = Vec::new();
    for (c, _) in &pairs {
        if !methods.iter().any(|(m, _)| *m == c.method) {
            methods.push((c.method.clone(), c.group.clone()));
        }
    }
    let policies: Vec<PolicyDelta> = methods
        .iter()
        .map(|(m, g)| {
            let mine: Vec<_> = pairs.iter().filter(|(c, _)| c.method == *m).collect();
            policy_delta(m, g, &mine)
        })
        .collect();

    let clean_groups = group_outcomes(clean);
    let stress_recs: Vec<EpisodeRecord> = stress.iter().map(|s| s.record.clone()).collect();
    let stress_groups = group_outcomes(&stress_recs);
    let mut names: Vec<String> = clean_groups.keys().cloned().collect();
    names.sort_by_key(|g| {
        (
            STUDY_STRESS
                .iter()
                .position(|s| s.group == g.as_str())
                .unwrap_or(usize::MAX),
            g.clone(),
        )
    });
    let mut groups = Vec::new();
    let mut conditions = BTreeSet::new();
    for g in names {
        let (cg, sg) = (&clean_groups[&g], &stress_groups[&g]);
        let keys: Vec<(Domain, usize)> = cg.by_condition.keys().copied().collect();
        conditions.extend(keys.iter().copied());
        let strata: Vec<usize> = keys.iter().map(|k| k.0 as usize).collect();
        let plan = BootstrapPlan::new(&strata, resamples, bootstrap_seed);
        let col = |m: &crate::tables::GroupOutcomes, j: usize| -> Vec<f64> {
            keys.iter().map(|k| m.by_condition[k][j]).collect()
        };
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let delta = [0, 1, 2].map(|j| plan.diff_ci(&col(sg, j), &col(cg, j), 0.95));
        let mine: Vec<&PolicyDelta> = policies.iter().filter(|p| p.group == g).collect();
        let gp: Vec<_> = pairs.iter().filter(|(c, _)| c.group == g).collect();
        let study: Option<&StudyStress> = study_stress(&g);
        groups.push(GroupDelta {
            label: study
                .map(|s| s.label.to_string())
                .unwrap_or_else(|| label(&g)),
            policies: mine.iter().map(|p| p.method.clone()).collect(),
            n_conditions: keys.len(),
            clean: [0, 1, 2].map(|j| mean(&col(cg, j))),
            stress: [0, 1, 2].map(|j| mean(&col(sg, j))),
            delta,
            counts: sum_counts(mine.iter().map(|p| p.counts)),
            changed_outcomes: mine.iter().map(|p| p.changed_outcomes).sum(),
            changed_trajectories: mine.iter().map(|p| p.changed_trajectories).sum(),
            guard_interventions: [
                gp.iter().map(|(c, _)| c.guard_interventions).sum(),
                gp.iter().map(|(_, s)| s.record.guard_interventions).sum(),
            ],
            model_fallbacks: [
                gp.iter().map(|(c, _)| c.model_fallbacks).sum(),
                gp.iter().map(|(_, s)| s.record.model_fallbacks).sum(),
            ],
            study_joint_pp: study.and_then(|s| s.joint_pp),
            study_retains_clean: study.is_some_and(|s| s.retains_clean),
            group: g,
        });
    }
    Ok(StressSummary {
        bank,
        backend: backend.into(),
        resamples,
        bootstrap_seed,
        n_conditions: conditions.len(),
        executions: pairs.len(),
        totals: sum_counts(policies.iter().map(|p| p.counts)),
        groups,
        policies,
    })
}

fn sum_counts(it: impl Iterator<Item = InjectionCounts>) -> InjectionCounts {
    let mut t = InjectionCounts::default();
    for c in it {
        t += c;
    }
    t
}

fn policy_delta(
    method: &str,
    group: &str,
    pairs: &[&(&EpisodeRecord, &StressRecord)],
) -> PolicyDelta {
    let c: Vec<[bool; 3]> = pairs.iter().map(|(c, _)| jlv(c)).collect();
    let s: Vec<[bool; 3]> = pairs.iter().map(|(_, s)| jlv(&s.record)).collect();
    let (clean, stress) = (mean3(&c), mean3(&s));
    PolicyDelta {
        method: method.into(),
        group: group.into(),
        clean,
        stress,
        delta: [0, 1, 2].map(|k| stress[k] - clean[k]),
        counts: sum_counts(pairs.iter().map(|(_, s)| s.stress.counts)),
        changed_outcomes: c.iter().zip(&s).filter(|(a, b)| a != b).count(),
        changed_trajectories: pairs
            .iter()
            .filter(|(c, s)| c.trajectory_hash != s.record.trajectory_hash)
            .count(),
    }
}

impl StressSummary {
    /// A group's results.
    pub fn group(&self, name: &str) -> Option<&GroupDelta> {
        self.groups.iter().find(|g| g.group == name)
    }
}
