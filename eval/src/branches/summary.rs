//! Aggregates with 95 % environment-bootstrap intervals.
//!
//! The resampling unit is the environment (condition): every statistic is first summed per
//! environment over all its prefixes, branches, horizons, fingers and (for a seed group)
//! model seeds, and the plan resamples environments, so all of those stay together. A mean
//! is the ratio of the resampled sums to the resampled counts
//! ([`BootstrapPlan::ratio_ci`]); with the study's balanced design (every environment has the
//! same number of entries) this equals the mean of per-environment means. Paired contrasts
//! use per-environment means ([`BootstrapPlan::diff_ci`]).
use super::evaluate::PredictorScores;
use super::execute::BranchData;
use super::metrics::{executed_utility, Acc, StateScores};
use crate::stats::{BootstrapPlan, Estimate};
use serde::Serialize;
use vtlift_sim::protocol::FORCE_BUDGET_N;

/// Interval level.
pub const LEVEL: f64 = 0.95;

/// The mean rank correlation with its defined fraction.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RankSummary {
    /// Mean of the defined correlations with its interval (`None` if none is defined).
    pub mean: Option<Estimate>,
    /// States with a defined correlation.
    pub defined: usize,
    /// States ranked (those whose peaks are forecast).
    pub total: usize,
    /// `defined / total` (0 when nothing is ranked).
    pub defined_fraction: f64,
}

/// All aggregates of one predictor or seed group. `None`: the quantity is not forecast.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ScoreSummary {
    /// Predictor name or group label.
    pub name: String,
    /// Member predictors (one, or the seeds of a group).
    pub members: Vec<String>,
    /// Reads privileged state.
    pub privileged: bool,
    /// Absolute interval-peak MAE (N).
    pub abs_peak_mae_n: Option<Estimate>,
    /// Absolute endpoint-normal MAE (N).
    pub abs_normal_mae_n: Option<Estimate>,
    /// Absolute height MAE (mm).
    pub abs_height_mae_mm: Option<Estimate>,
    /// Force action-effect MAE (N).
    pub force_effect_mae_n: Option<Estimate>,
    /// Height action-effect MAE (mm).
    pub height_effect_mae_mm: Option<Estimate>,
    /// Terminal-peak rank correlation.
    pub peak_rank: RankSummary,
    /// Mean local selection regret over non-violated states.
    pub regret: Option<Estimate>,
    /// Mean executed utility of the chosen candidates.
    pub chosen_utility: Option<Estimate>,
    /// States (× members) where no candidate was forecast feasible.
    pub none_feasible: usize,
}

/// A paired contrast between two groups.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Contrast {
    /// `A − B`.
    pub name: String,
    /// Quantity, e.g. `force_effect_mae_n`.
    pub metric: String,
    /// Mean difference of per-environment means with its interval.
    pub estimate: Estimate,
}

/// Prefix replay verification totals.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ReplaySummary {
    /// Observations compared across all branch replays.
    pub compared_observations: usize,
    /// Largest absolute numeric difference (0 when every replay was bit-identical).
    pub max_abs_difference: f64,
    /// Tolerance.
    pub tolerance: f64,
    /// RGB frames compared byte for byte (all identical, or the run would have stopped).
    pub rgb_frames_identical: usize,
}

/// Everything `summary.json` holds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Environments.
    pub conditions: usize,
    /// Prefix lengths.
    pub prefixes: Vec<usize>,
    /// Prefix states.
    pub states: usize,
    /// Executed branches (states × 9).
    pub branches: usize,
    /// Distinct state–action branches after clipping duplicates.
    pub distinct_branches: usize,
    /// States whose prefix already exceeded 8 N (excluded from selection).
    pub prebranch_violations: usize,
    /// Executed branches whose own worst peak is ≤ 8 N.
    pub branches_within_budget: usize,
    /// Largest executed interval peak over all branches (N).
    pub max_executed_peak_n: f64,
    /// Replay verification.
    pub replay: ReplaySummary,
    /// Mean best executed utility per state.
    pub oracle_utility: Estimate,
    /// `(prefix, mean oracle utility)`.
    pub oracle_utility_by_prefix: Vec<(usize, f64)>,
    /// Per predictor.
    pub predictors: Vec<ScoreSummary>,
    /// Per group (seed replicates averaged within environments).
    pub groups: Vec<ScoreSummary>,
    /// Paired contrasts that the present predictors allow.
    pub contrasts: Vec<Contrast>,
    /// Bootstrap resamples.
    pub bootstrap_resamples: usize,
    /// Bootstrap seed.
    pub bootstrap_seed: u64,
}

type Pick = fn(&StateScores) -> Acc;

/// Per-environment accumulators of one metric over a set of predictors.
fn per_env(data: &BranchData, members: &[&PredictorScores], pick: Pick) -> Vec<Acc> {
    let mut out = vec![Acc::default(); data.conditions.len()];
    for p in members {
        for (s, st) in p.states.iter().enumerate() {
            out[data.states[s].env].merge(&pick(st));
        }
    }
    out
}

fn ratio(plan: &BootstrapPlan, accs: &[Acc]) -> Option<Estimate> {
    if accs.iter().all(|a| a.n == 0) {
        return None;
    }
    let num: Vec<f64> = accs.iter().map(|a| a.sum).collect();
    let den: Vec<f64> = accs.iter().map(|a| a.n as f64).collect();
    Some(plan.ratio_ci(&num, &den, LEVEL))
}

const METRICS: [(&str, Pick); 5] = [
    ("abs_peak_mae_n", |s| s.abs_peak),
    ("abs_normal_mae_n", |s| s.abs_normal),
    ("abs_height_mae_mm", |s| s.abs_height_mm),
    ("force_effect_mae_n", |s| s.effect_peak),
    ("height_effect_mae_mm", |s| s.effect_height_mm),
];

fn rank_acc(s: &StateScores) -> Acc {
    match s.rank {
        Some(r) => Acc { sum: r, n: 1 },
        None => Acc::default(),
    }
}

fn regret_acc(s: &StateScores) -> Acc {
    s.selection.map_or(Acc::default(), |x| Acc {
        sum: x.regret,
        n: 1,
    })
}

fn chosen_acc(s: &StateScores) -> Acc {
    s.selection.map_or(Acc::default(), |x| Acc {
        sum: x.chosen_utility,
        n: 1,
    })
}

fn summarise(
    data: &BranchData,
    plan: &BootstrapPlan,
    name: &str,
    members: &[&PredictorScores],
) -> ScoreSummary {
    let m = |i: usize| ratio(plan, &per_env(data, members, METRICS[i].1));
    let ranked: usize = members
        .iter()
        .map(|p| p.states.iter().filter(|s| s.ranks_peaks).count())
        .sum();
    let defined: usize = members
        .iter()
        .map(|p| p.states.iter().filter(|s| s.rank.is_some()).count())
        .sum();
    ScoreSummary {
        name: name.to_string(),
        members: members.iter().map(|p| p.name.clone()).collect(),
        privileged: members.iter().any(|p| p.privileged),
        abs_peak_mae_n: m(0),
        abs_normal_mae_n: m(1),
        abs_height_mae_mm: m(2),
        force_effect_mae_n: m(3),
        height_effect_mae_mm: m(4),
        peak_rank: RankSummary {
            mean: ratio(plan, &per_env(data, members, rank_acc)),
            defined,
            total: ranked,
            defined_fraction: if ranked == 0 {
                0.0
            } else {
                defined as f64 / ranked as f64
            },
        },
        regret: ratio(plan, &per_env(data, members, regret_acc)),
        chosen_utility: ratio(plan, &per_env(data, members, chosen_acc)),
        none_feasible: members
            .iter()
            .flat_map(|p| &p.states)
            .filter(|s| s.selection.is_some_and(|x| x.selection.feasible == 0))
            .count(),
    }
}

/// Groups in first-appearance order with their members.
pub fn groups(scores: &[PredictorScores]) -> Vec<(String, Vec<&PredictorScores>)> {
    let mut out: Vec<(String, Vec<&PredictorScores>)> = Vec::new();
    for p in scores {
        match out.iter_mut().find(|(g, _)| *g == p.group) {
            Some((_, v)) => v.push(p),
            None => out.push((p.group.clone(), vec![p])),
        }
    }
    out
}

/// The contrasts reported when both groups are present: `(A, B, metric index)`.
pub const CONTRASTS: [(&str, &str, usize); 5] = [
    ("VT raw", "Current-normal persistence", 3),
    ("VT raw", "Current-normal persistence", 0),
    ("VT anchored", "Current-normal persistence", 3),
    ("VT raw", "Vision raw", 3),
    ("VT raw", "Privileged height persistence", 4),
];

fn env_means(data: &BranchData, members: &[&PredictorScores], pick: Pick) -> Option<Vec<f64>> {
    per_env(data, members, pick)
        .iter()
        .map(Acc::mean)
        .collect::<Option<Vec<f64>>>()
}

/// Computes the summary of a run (replay totals from the executed branches).
pub fn summarise_run(data: &BranchData, scores: &[PredictorScores], tolerance: f64) -> Summary {
    let plan = BootstrapPlan::study(&vec![0; data.conditions.len()]);
    let mut oracle = vec![Acc::default(); data.conditions.len()];
    let mut by_prefix: Vec<(usize, Acc)> = Vec::new();
    for (s, st) in data.states.iter().enumerate() {
        if st.prebranch_violation(FORCE_BUDGET_N) {
            continue;
        }
        let best = data
            .branches_of(s)
            .iter()
            .map(executed_utility)
            .fold(f64::NEG_INFINITY, f64::max);
        oracle[st.env].add(best);
        match by_prefix.iter_mut().find(|(p, _)| *p == st.prefix) {
            Some((_, a)) => a.add(best),
            None => {
                let mut a = Acc::default();
                a.add(best);
                by_prefix.push((st.prefix, a));
            }
        }
    }
    let mut prefixes: Vec<usize> = data.states.iter().map(|s| s.prefix).collect();
    prefixes.sort_unstable();
    prefixes.dedup();
    let grouped = groups(scores);
    let mut contrasts = Vec::new();
    for (a, b, mi) in CONTRASTS {
        let find = |g: &str| grouped.iter().find(|(n, _)| n == g).map(|(_, m)| m);
        if let (Some(ma), Some(mb)) = (find(a), find(b)) {
            let (name, pick) = METRICS[mi];
            if let (Some(xa), Some(xb)) = (env_means(data, ma, pick), env_means(data, mb, pick)) {
                contrasts.push(Contrast {
                    name: format!("{a} − {b}"),
                    metric: name.to_string(),
                    estimate: plan.diff_ci(&xa, &xb, LEVEL),
                });
            }
        }
    }
    let peaks = data.branches.iter().map(|b| b.worst_peak());
    Summary {
        conditions: data.conditions.len(),
        prefixes,
        states: data.states.len(),
        branches: data.branches.len(),
        distinct_branches: data.distinct_branches(),
        prebranch_violations: data
            .states
            .iter()
            .filter(|s| s.prebranch_violation(FORCE_BUDGET_N))
            .count(),
        branches_within_budget: data
            .branches
            .iter()
            .filter(|b| b.worst_peak() <= FORCE_BUDGET_N)
            .count(),
        max_executed_peak_n: peaks.fold(0.0, f64::max),
        replay: ReplaySummary {
            compared_observations: data.branches.iter().map(|b| b.replay_compared).sum(),
            max_abs_difference: data
                .branches
                .iter()
                .map(|b| b.replay_max_abs_difference)
                .fold(0.0, f64::max),
            tolerance,
            rgb_frames_identical: data.branches.iter().map(|b| b.replay_compared).sum(),
        },
        oracle_utility: ratio(&plan, &oracle).unwrap_or(Estimate {
            point: f64::NAN,
            lo: f64::NAN,
            hi: f64::NAN,
        }),
        oracle_utility_by_prefix: by_prefix
            .into_iter()
            .map(|(p, a)| (p, a.mean().unwrap_or(f64::NAN)))
            .collect(),
        predictors: scores
            .iter()
            .map(|p| summarise(data, &plan, &p.name, &[p]))
            .collect(),
        groups: grouped
            .iter()
            .map(|(g, m)| summarise(data, &plan, g, m))
            .collect(),
        contrasts,
        bootstrap_resamples: plan.n_resamples(),
        bootstrap_seed: plan.seed(),
    }
}
