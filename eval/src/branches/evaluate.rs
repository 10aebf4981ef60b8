//! Running predictors on the executed branches and scoring them state by state.
use super::candidates::N_CANDIDATES;
use super::error::{BranchError, Result};
use super::execute::{BranchData, BranchState};
use super::metrics::{score_state, StateScores};
use super::predictor::{
    ActionSequence, BranchContext, BranchPredictor, Forecast, PredictError, Privileged,
};
use rayon::prelude::*;
use std::sync::Arc;
use vtlift_sim::protocol::FORCE_BUDGET_N;

/// One predictor's forecasts and scores on every state.
#[derive(Clone, Debug)]
pub struct PredictorScores {
    /// [`BranchPredictor::name`].
    pub name: String,
    /// [`BranchPredictor::group`].
    pub group: String,
    /// [`BranchPredictor::privileged`].
    pub privileged: bool,
    /// Nine forecasts per state, in state order.
    pub forecasts: Vec<Vec<Forecast>>,
    /// Scores per state, in state order.
    pub states: Vec<StateScores>,
}

fn check_shape(f: &Forecast) -> std::result::Result<(), String> {
    let bad = |q: &str| Err(format!("non-finite forecast {q}"));
    if f.peak
        .is_some_and(|p| !p.iter().flatten().all(|v| v.is_finite()))
    {
        return bad("peak");
    }
    if f.normals
        .is_some_and(|p| !p.iter().flatten().all(|v| v.is_finite()))
    {
        return bad("normals");
    }
    if f.height.is_some_and(|h| !h.iter().all(|v| v.is_finite())) {
        return bad("height");
    }
    Ok(())
}

/// Forecasts every state's nine candidates with each predictor (states in parallel on
/// the current rayon pool) and scores them.
pub fn evaluate(
    data: &BranchData,
    predictors: &[Arc<dyn BranchPredictor>],
) -> Result<Vec<PredictorScores>> {
    let mut names: Vec<String> = predictors.iter().map(|p| p.name()).collect();
    names.sort();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(BranchError::Config(format!(
            "two predictors are named `{}`",
            w[0]
        )));
    }
    predictors
        .iter()
        .map(|p| {
            let name = p.name();
            let err = |st: &BranchState, source: PredictError| BranchError::Predictor {
                predictor: name.clone(),
                at: format!("{} prefix {}", st.condition.episode_id, st.prefix),
                source,
            };
            let per_state: Vec<(Vec<Forecast>, StateScores)> = data
                .states
                .par_iter()
                .enumerate()
                .map(|(s, st)| {
                    let ctx = BranchContext {
                        t: st.prefix,
                        frames: &st.frames,
                        previous_peak: st.current.substep_normal_peak,
                        privileged: Privileged {
                            height_m: st.current.height,
                        },
                    };
                    let seqs: Vec<ActionSequence> = st.grid.iter().map(|c| c.sequence()).collect();
                    let fs = p.predict(&ctx, &seqs).map_err(|e| err(st, e))?;
                    if fs.len() != N_CANDIDATES {
                        let m = format!("{} forecasts for {N_CANDIDATES} candidates", fs.len());
                        return Err(err(st, m.into()));
                    }
                    for f in &fs {
                        check_shape(f).map_err(|m| err(st, m.into()))?;
                    }
                    let scores = score_state(
                        &fs,
                        data.branches_of(s),
                        st.prebranch_violation(FORCE_BUDGET_N),
                    );
                    Ok((fs, scores))
                })
                .collect::<Result<_>>()?;
            let (forecasts, states) = per_state.into_iter().unzip();
            Ok(PredictorScores {
                name: name.clone(),
                group: p.group(),
                privileged: p.privileged(),
                forecasts,
                states,
            })
        })
        .collect()
}
