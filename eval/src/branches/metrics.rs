//! Per-state scores of one predictor: absolute errors, action-effect errors, the rank
//! correlation of terminal peaks, and local constrained selection with its regret.
//!
//! Definitions (per branch state with its nine candidates; `p` executed, `p̂` forecast,
//! candidate `a`, centre `a0` = index 4; steps k = 1..5, fingers f = 1, 2):
//!
//! * absolute interval-peak error `|p̂_kf(a) − p_kf(a)|` (N), over all 9 × 5 × 2 entries; the
//!   same for endpoint normals (N) and for heights (`|ĥ_k(a) − h_k(a)|`, mm, 9 × 5);
//! * force action-effect error (study Eq. 5)
//!   `E_Δ = |(p̂_kf(a) − p̂_kf(a0)) − (p_kf(a) − p_kf(a0))|` (N) over the 8 non-centre
//!   candidates × 5 × 2 (clipping duplicates of the centre included, as executed); height
//!   effects likewise in mm over 8 × 5;
//! * terminal-peak rank correlation: Spearman between forecast and executed terminal peaks
//!   `max_f p_5f(a)` over the nine candidates; undefined (`None`) when either side is
//!   constant, e.g. every persistence forecast;
//! * selection: among candidates whose forecast worst peak `max_kf p̂_kf ≤ 8 N`, maximise
//!   `clip(ĥ_5 / 0.10, 0, 1)`; exact ties go to the centre first, then ascending index; if
//!   none is feasible, choose the minimum forecast worst peak (same tie order). A predictor
//!   without peak forecasts treats every candidate as feasible; one without height forecasts
//!   scores every candidate 0 (so both fall to the centre). Executed utility is
//!   `clip(h_5 / 0.10, 0, 1)` if the branch's own worst peak ≤ 8 N, else 0; the oracle
//!   utility is the best executed utility among the nine; regret = oracle − chosen. States
//!   whose prefix already exceeded 8 N are excluded from selection.
use super::candidates::{BRANCH_STEPS, CENTRE, N_CANDIDATES};
use super::execute::ExecutedBranch;
use super::predictor::Forecast;
use crate::stats::spearman;
use vtlift_sim::protocol::FORCE_BUDGET_N;

/// Height at which the selection utility saturates (m).
pub const SCORING_TARGET_HEIGHT_M: f64 = 0.10;
/// Candidate preference for exact ties: centre first, then ascending index.
pub const TIE_ORDER: [usize; N_CANDIDATES] = [CENTRE, 0, 1, 2, 3, 5, 6, 7, 8];

/// A running sum with its count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Acc {
    /// Sum of the values.
    pub sum: f64,
    /// Number of values.
    pub n: usize,
}

impl Acc {
    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.sum += x;
        self.n += 1;
    }

    /// Adds another accumulator.
    pub fn merge(&mut self, o: &Acc) {
        self.sum += o.sum;
        self.n += o.n;
    }

    /// Mean, `None` when empty.
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
}

/// Selection utility of a (forecast or executed) final height (m).
pub fn progress(h5: f64) -> f64 {
    (h5 / SCORING_TARGET_HEIGHT_M).clamp(0.0, 1.0)
}

/// Executed utility of a branch: `progress(h5)` if its worst peak respects the budget, else 0.
pub fn executed_utility(b: &ExecutedBranch) -> f64 {
    if b.worst_peak() <= FORCE_BUDGET_N {
        progress(b.heights[BRANCH_STEPS - 1])
    } else {
        0.0
    }
}

/// Which candidate a forecast set selects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selection {
    /// The chosen candidate index.
    pub chosen: usize,
    /// Number of candidates forecast feasible (worst peak ≤ 8 N).
    pub feasible: usize,
}

/// Local constrained selection over `forecasts` (nine, in candidate order); see the module
/// docs for the rules.
///
/// # Panics
/// If there are not nine forecasts.
pub fn select(forecasts: &[Forecast]) -> Selection {
    assert_eq!(forecasts.len(), N_CANDIDATES, "select: nine forecasts");
    let worst: Vec<f64> = forecasts
        .iter()
        .map(|f| f.worst_peak().unwrap_or(0.0))
        .collect();
    let score: Vec<f64> = forecasts
        .iter()
        .map(|f| f.height.map_or(0.0, |h| progress(h[BRANCH_STEPS - 1])))
        .collect();
    let feasible: Vec<usize> = TIE_ORDER
        .iter()
        .copied()
        .filter(|&k| worst[k] <= FORCE_BUDGET_N)
        .collect();
    // First in tie order wins unless a later one is strictly better.
    let pick = |cands: &[usize], better: &dyn Fn(usize, usize) -> bool| {
        let mut best = cands[0];
        for &k in &cands[1..] {
            if better(k, best) {
                best = k;
            }
        }
        best
    };
    let chosen = if feasible.is_empty() {
        pick(&TIE_ORDER, &|k, b| worst[k] < worst[b])
    } else {
        pick(&feasible, &|k, b| score[k] > score[b])
    };
    Selection {
        chosen,
        feasible: feasible.len(),
    }
}

/// Selection outcome at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectionScore {
    /// The selection.
    pub selection: Selection,
    /// Executed utility of the chosen candidate.
    pub chosen_utility: f64,
    /// Best executed utility among the nine.
    pub oracle_utility: f64,
    /// `oracle_utility − chosen_utility` (≥ 0).
    pub regret: f64,
}

/// Scores the selection from `forecasts` against the executed branches.
pub fn selection_score(forecasts: &[Forecast], executed: &[ExecutedBranch]) -> SelectionScore {
    let selection = select(forecasts);
    let utils: Vec<f64> = executed.iter().map(executed_utility).collect();
    let oracle_utility = utils.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let chosen_utility = utils[selection.chosen];
    SelectionScore {
        selection,
        chosen_utility,
        oracle_utility,
        regret: oracle_utility - chosen_utility,
    }
}

/// Per-branch errors of one forecast (means over steps and fingers; `None` where the
/// quantity is not forecast; effects are `None` for the centre).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BranchErrors {
    /// Mean absolute interval-peak error (N).
    pub abs_peak: Option<f64>,
    /// Mean absolute endpoint-normal error (N).
    pub abs_normal: Option<f64>,
    /// Mean absolute height error (mm).
    pub abs_height_mm: Option<f64>,
    /// Mean force action-effect error E_Δ (N).
    pub effect_peak: Option<f64>,
    /// Mean height action-effect error (mm).
    pub effect_height_mm: Option<f64>,
}

/// All scores of one predictor at one state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateScores {
    /// Absolute interval-peak errors (N).
    pub abs_peak: Acc,
    /// Absolute endpoint-normal errors (N).
    pub abs_normal: Acc,
    /// Absolute height errors (mm).
    pub abs_height_mm: Acc,
    /// Force action-effect errors (N).
    pub effect_peak: Acc,
    /// Height action-effect errors (mm).
    pub effect_height_mm: Acc,
    /// Terminal-peak rank correlation; `None` when undefined or peaks are not forecast.
    pub rank: Option<f64>,
    /// Whether peaks are forecast (so `rank` counts towards the defined fraction).
    pub ranks_peaks: bool,
    /// Selection; `None` when the prefix already violated the budget.
    pub selection: Option<SelectionScore>,
    /// Per-branch errors, in candidate order.
    pub branches: Vec<BranchErrors>,
}

/// Scores the nine `forecasts` of one state against its nine `executed` branches.
/// `prebranch_violation` excludes the state from selection.
///
/// # Panics
/// If either slice does not have nine entries.
pub fn score_state(
    forecasts: &[Forecast],
    executed: &[ExecutedBranch],
    prebranch_violation: bool,
) -> StateScores {
    assert_eq!(forecasts.len(), N_CANDIDATES, "score_state: nine forecasts");
    assert_eq!(executed.len(), N_CANDIDATES, "score_state: nine branches");
    let mut s = StateScores::default();
    let centre_f = &forecasts[CENTRE];
    let centre_x = &executed[CENTRE];
    for (k, (f, x)) in forecasts.iter().zip(executed).enumerate() {
        let mut e = BranchErrors::default();
        // Absolute peak, normal, height; effect peak, height.
        let [mut ap, mut an, mut ah, mut ep, mut eh] = [Acc::default(); 5];
        if let (Some(p), Some(pc)) = (&f.peak, &centre_f.peak) {
            for st in 0..BRANCH_STEPS {
                for fi in 0..2 {
                    ap.add((p[st][fi] - x.peaks[st][fi]).abs());
                    if k != CENTRE {
                        let pred = p[st][fi] - pc[st][fi];
                        let exec = x.peaks[st][fi] - centre_x.peaks[st][fi];
                        ep.add((pred - exec).abs());
                    }
                }
            }
        }
        if let Some(n) = &f.normals {
            let xn = x.normals();
            for st in 0..BRANCH_STEPS {
                for fi in 0..2 {
                    an.add((n[st][fi] - xn[st][fi]).abs());
                }
            }
        }
        if let (Some(h), Some(hc)) = (&f.height, &centre_f.height) {
            for st in 0..BRANCH_STEPS {
                ah.add(1e3 * (h[st] - x.heights[st]).abs());
                if k != CENTRE {
                    let pred = h[st] - hc[st];
                    let exec = x.heights[st] - centre_x.heights[st];
                    eh.add(1e3 * (pred - exec).abs());
                }
            }
        }
        e.abs_peak = ap.mean();
        e.abs_normal = an.mean();
        e.abs_height_mm = ah.mean();
        e.effect_peak = ep.mean();
        e.effect_height_mm = eh.mean();
        s.abs_peak.merge(&ap);
        s.abs_normal.merge(&an);
        s.abs_height_mm.merge(&ah);
        s.effect_peak.merge(&ep);
        s.effect_height_mm.merge(&eh);
        s.branches.push(e);
    }
    if forecasts.iter().all(|f| f.peak.is_some()) {
        s.ranks_peaks = true;
        let terminal = |p: &[f64; 2]| p[0].max(p[1]);
        let pred: Vec<f64> = forecasts
            .iter()
            .map(|f| terminal(&f.peak.expect("checked")[BRANCH_STEPS - 1]))
            .collect();
        let exec: Vec<f64> = executed
            .iter()
            .map(|x| terminal(&x.peaks[BRANCH_STEPS - 1]))
            .collect();
        s.rank = spearman(&pred, &exec);
    }
    if !prebranch_violation {
        s.selection = Some(selection_score(forecasts, executed));
    }
    s
}
