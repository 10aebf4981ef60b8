//! Differential runs: the same episodes on rapier and MuJoCo, compared outcome by outcome and
//! substep by substep.
//!
//! Metrics of [`DiffSummary`]:
//! - `outcome_agreement`: fraction of method × condition pairs whose strict lift, force
//!   violation and joint success all agree;
//! - `hold_normal_rel_err_median`: median over fingers and hold-phase observations (actions
//!   112–134) with contact in both engines of |F_rapier − F_mujoco| / F_mujoco (normal force);
//! - `substep_normal_abs_err_median_n`: median over every substep and finger where either engine
//!   has contact of |F_rapier − F_mujoco| (N);
//! - peak differences, and both engines' Table 1 rows.
use crate::methods::Method;
use crate::report::plot::{LinePlot, Marker, XySeries};
use crate::report::write_atomic;
use crate::stats::describe::percentile;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::Condition;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, Episode, EpisodeRecord, RunOptions, Trajectory};

/// One method × condition compared.
#[derive(Clone, Debug, Serialize)]
pub struct DiffRow {
    /// Method.
    pub method: String,
    /// Condition.
    pub episode_id: String,
    /// Outcomes agree (L, V and J).
    pub agree: bool,
    /// rapier (L, V, J).
    pub rapier: [bool; 3],
    /// MuJoCo (L, V, J).
    pub mujoco: [bool; 3],
    /// Whole-episode peaks (N): rapier, MuJoCo.
    pub peak_n: [f64; 2],
    /// Max heights (m): rapier, MuJoCo.
    pub max_height_m: [f64; 2],
}

/// The summary written to `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct DiffSummary {
    /// Executions per engine.
    pub episodes: usize,
    /// Fraction of pairs whose L, V and J agree.
    pub outcome_agreement: f64,
    /// Median relative error of hold-phase normal forces.
    pub hold_normal_rel_err_median: f64,
    /// Median absolute error of substep normal forces while in contact (N).
    pub substep_normal_abs_err_median_n: f64,
    /// 90th percentile of the same (N).
    pub substep_normal_abs_err_p90_n: f64,
    /// Median |peak difference| (N).
    pub peak_abs_diff_median_n: f64,
    /// 90th percentile |peak difference| (N).
    pub peak_abs_diff_p90_n: f64,
    /// Per method and engine: J/L/V (%) per domain, e.g. `{"ffb": {"rapier": {"id": [73.3, 100, 26.7]}}}`.
    pub table1: serde_json::Value,
    /// rapier backend settings used.
    pub rapier_params: vtlift_sim::backend::rapier::RapierParams,
}

/// Strict lift, force violation and joint success of a record.
pub fn lvj(r: &EpisodeRecord) -> [bool; 3] {
    [
        r.outcome.strict_lift,
        r.outcome.force_violation,
        r.outcome.joint_success,
    ]
}

fn table1_json(records: &[EpisodeRecord]) -> serde_json::Map<String, serde_json::Value> {
    let groups = crate::tables::group_outcomes(records);
    let mut out = serde_json::Map::new();
    for (g, o) in &groups {
        let mut d = serde_json::Map::new();
        for dom in vtlift_sim::condition::Domain::ALL {
            let v: Vec<&[f64; 3]> = o
                .by_condition
                .iter()
                .filter(|((dd, _), _)| *dd == dom)
                .map(|(_, v)| v)
                .collect();
            if v.is_empty() {
                continue;
            }
            let n = v.len() as f64;
            let m = [0, 1, 2]
                .map(|k| (1000.0 * v.iter().map(|x| x[k]).sum::<f64>() / n).round() / 10.0);
            d.insert(dom.name().into(), serde_json::json!(m));
        }
        out.insert(g.clone(), serde_json::Value::Object(d));
    }
    out
}

/// Hold-phase normal forces (observations 113–135), per finger `Some(N)` while in contact.
pub type HoldProfile = Vec<[Option<f64>; 2]>;

/// The hold-phase normal forces of a trajectory.
pub fn hold_profile(t: &Trajectory) -> HoldProfile {
    t.observations
        .iter()
        .filter(|o| (113..=135).contains(&o.i))
        .map(|o| [0, 1].map(|k| o.contact[k].then_some(o.tactile[3 * k])))
        .collect()
}

/// Relative errors |F_a − F_b| / F_b of two hold profiles where both touch and F_b > 0.1 N.
pub fn hold_errors(a: &HoldProfile, b: &HoldProfile, out: &mut Vec<f64>) {
    for (x, y) in a.iter().zip(b) {
        for k in 0..2 {
            if let (Some(fa), Some(fb)) = (x[k], y[k]) {
                if fb > 0.1 {
                    out.push((fa - fb).abs() / fb);
                }
            }
        }
    }
}

fn force_errors(a: &Trajectory, b: &Trajectory, substep: &mut Vec<f64>, hold: &mut Vec<f64>) {
    for (sa, sb) in a.substeps.iter().zip(&b.substeps) {
        for (x, y) in sa.iter().zip(sb) {
            for k in [0, 3] {
                if x.tactile[k] > 0.0 || y.tactile[k] > 0.0 {
                    substep.push((x.tactile[k] - y.tactile[k]).abs());
                }
            }
        }
    }
    hold_errors(&hold_profile(a), &hold_profile(b), hold);
}

/// A force-trace figure (both fingers' normal force per substep, both engines) for one pair.
pub fn trace_svg(a: &Trajectory, b: &Trajectory) -> String {
    let pts = |t: &Trajectory, k: usize| -> Vec<(f64, f64)> {
        t.substeps
            .iter()
            .enumerate()
            .flat_map(|(i, s)| {
                s.iter()
                    .enumerate()
                    .map(move |(j, f)| ((i as f64 * 25.0 + j as f64 + 1.0) * 0.002, f.tactile[k]))
            })
            .collect()
    };
    let mut p = LinePlot::new(
        format!(
            "{} on {}: finger normal forces per 2 ms substep",
            a.method, a.condition.episode_id
        ),
        "time (s)",
        "normal force (N)",
    );
    p.series.push(XySeries::new("rapier finger 1", pts(a, 0)));
    p.series.push(XySeries::new("MuJoCo finger 1", pts(b, 0)));
    p.series.push(XySeries::new("rapier finger 2", pts(a, 3)));
    p.series.push(XySeries::new("MuJoCo finger 2", pts(b, 3)));
    p.h_markers.push(Marker::new(8.0, "8 N budget"));
    for (t, name) in [(2.2, "takeover"), (6.75, "lowering")] {
        p.v_markers.push(Marker::new(t, name));
    }
    p.to_svg()
}

/// Runs every method on every condition on both engines and writes `summary.json`,
/// `rows.csv`, both engines' `episodes_<engine>.jsonl` and `traces/*.svg` into `out`.
pub fn run_diff(
    rapier: &vtlift_sim::backend::rapier::RapierParams,
    methods: &[Method],
    conditions: &[Condition],
    out: &Path,
    threads: usize,
    traces: usize,
    progress: &crate::progress::Progress,
) -> Result<DiffSummary, crate::Error> {
    use crate::Error;
    let jobs: Vec<(usize, usize)> = (0..methods.len())
        .flat_map(|m| (0..conditions.len()).map(move |c| (m, c)))
        .collect();
    let bar = progress;
    bar.start("rapier vs MuJoCo", "pairs", jobs.len());
    let pool = vtlift_models::pool(threads)?;
    type Pair = (Episode, Episode);
    let results: Vec<Result<Pair, Error>> = pool.install(|| {
        jobs.par_iter()
            .map_init(
                || -> Result<(LiftEnv, LiftEnv), String> {
                    Ok((
                        LiftEnv::new(
                            vtlift_sim::backend::Engine {
                                kind: BackendKind::Rapier,
                                rapier: rapier.clone(),
                            },
                            false,
                        )
                        .map_err(|e| e.to_string())?,
                        LiftEnv::new(BackendKind::Mujoco, false).map_err(|e| e.to_string())?,
                    ))
                },
                |envs, &(mi, ci)| {
                    let (m, c) = (&methods[mi], &conditions[ci]);
                    let failed = |engine: &str, e: String| Error::Episode {
                        episode: c.episode_id.clone(),
                        reason: format!("{} on {engine}: {e}", m.name),
                    };
                    let (er, em) = envs.as_mut().map_err(|e| failed("both", e.clone()))?;
                    let opts = || RunOptions {
                        trajectory: true,
                        no_images: true,
                        group: Some(m.group.clone()),
                        ..Default::default()
                    };
                    let a = run_episode(er, m.policy()?.as_mut(), c, opts())
                        .map_err(|e| failed("rapier", e.to_string()))?;
                    let b = run_episode(em, m.policy()?.as_mut(), c, opts())
                        .map_err(|e| failed("mujoco", e.to_string()))?;
                    bar.inc();
                    Ok((a, b))
                },
            )
            .collect()
    });
    bar.finish();
    let pairs: Vec<Pair> = results.into_iter().collect::<Result<_, _>>()?;
    let (mut sub, mut hold, mut peaks) = (Vec::new(), Vec::new(), Vec::new());
    let mut rows = Vec::new();
    let (mut rec_r, mut rec_m) = (Vec::new(), Vec::new());
    vtlift_files::check_output_dir(out.join("traces"))?;
    for (k, (a, b)) in pairs.iter().enumerate() {
        let (ta, tb) = (
            a.trajectory.as_ref().expect("trajectory"),
            b.trajectory.as_ref().expect("trajectory"),
        );
        force_errors(ta, tb, &mut sub, &mut hold);
        peaks.push((a.record.outcome.peak_n - b.record.outcome.peak_n).abs());
        rows.push(DiffRow {
            method: a.record.method.clone(),
            episode_id: a.record.episode_id.clone(),
            agree: lvj(&a.record) == lvj(&b.record),
            rapier: lvj(&a.record),
            mujoco: lvj(&b.record),
            peak_n: [a.record.outcome.peak_n, b.record.outcome.peak_n],
            max_height_m: [a.record.outcome.max_height_m, b.record.outcome.max_height_m],
        });
        if k % conditions.len().max(1) < traces {
            let name = format!("{}_{}.svg", a.record.method, a.record.episode_id);
            write_atomic(out.join("traces").join(name), trace_svg(ta, tb).as_bytes())?;
        }
        rec_r.push(a.record.clone());
        rec_m.push(b.record.clone());
    }
    let med = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            percentile(v, 50.0)
        }
    };
    let p90 = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            percentile(v, 90.0)
        }
    };
    let mut t1 = serde_json::Map::new();
    let (tr, tm) = (table1_json(&rec_r), table1_json(&rec_m));
    for (g, v) in tr {
        t1.insert(
            g.clone(),
            serde_json::json!({"rapier": v, "mujoco": tm.get(&g).cloned().unwrap_or_default()}),
        );
    }
    let summary = DiffSummary {
        episodes: pairs.len(),
        outcome_agreement: rows.iter().filter(|r| r.agree).count() as f64
            / rows.len().max(1) as f64,
        hold_normal_rel_err_median: med(&hold),
        substep_normal_abs_err_median_n: med(&sub),
        substep_normal_abs_err_p90_n: p90(&sub),
        peak_abs_diff_median_n: med(&peaks),
        peak_abs_diff_p90_n: p90(&peaks),
        table1: serde_json::Value::Object(t1),
        rapier_params: rapier.clone(),
    };
    let mut csv = String::from("method,episode_id,agree,rapier_L,rapier_V,rapier_J,mujoco_L,mujoco_V,mujoco_J,rapier_peak_n,mujoco_peak_n,rapier_max_height_m,mujoco_max_height_m\n");
    for r in &rows {
        let b = |x: bool| x as u8;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:?},{:?},{:?},{:?}\n",
            r.method,
            r.episode_id,
            b(r.agree),
            b(r.rapier[0]),
            b(r.rapier[1]),
            b(r.rapier[2]),
            b(r.mujoco[0]),
            b(r.mujoco[1]),
            b(r.mujoco[2]),
            r.peak_n[0],
            r.peak_n[1],
            r.max_height_m[0],
            r.max_height_m[1]
        ));
    }
    let jsonl = |rs: &[EpisodeRecord]| {
        rs.iter()
            .map(|r| serde_json::to_string(r).expect("serialise") + "\n")
            .collect::<String>()
    };
    let w = |name: &str, bytes: &[u8]| write_atomic(out.join(name), bytes);
    w("rows.csv", csv.as_bytes())?;
    w("episodes_rapier.jsonl", jsonl(&rec_r).as_bytes())?;
    w("episodes_mujoco.jsonl", jsonl(&rec_m).as_bytes())?;
    w(
        "summary.json",
        serde_json::to_string_pretty(&summary)
            .expect("the summary serialises")
            .as_bytes(),
    )?;
    Ok(summary)
}
