//! `vtlift calibrate`: sweep rapier's settings against MuJoCo on a condition set and tabulate
//! how well each setting agrees, the table `sim/CALIBRATION.md` quotes.
//!
//! MuJoCo (robosuite's scene, nothing to tune) runs every method × condition once; each grid
//! row then runs the same pairs on rapier. Metrics per row, as in [`crate::diff`]: outcome
//! agreement (L, V and J all equal), median and 90th percentile of |Δ episode peak|, median
//! relative error of hold-phase normal forces, and rapier's L and V rates beside MuJoCo's.
//! Meant for the collection conditions or fresh `sample:` sets, never the study test set.
use crate::diff::{hold_errors, hold_profile, lvj, HoldProfile};
use crate::methods::Method;
use crate::progress::Progress;
use crate::report::write_atomic;
use crate::stats::describe::percentile;
use crate::Error;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use vtlift_sim::backend::rapier::RapierParams;
use vtlift_sim::backend::{BackendKind, Engine};
use vtlift_sim::condition::Condition;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, EpisodeRecord, RunOptions};

/// A sweep: `base` settings (any subset of [`RapierParams`]) and, per field, the values to
/// try; the rows are the Cartesian product over the fields in alphabetical order, the last
/// field fastest.
///
/// ```json
/// {"base": {"solver_iterations": 1},
///  "vary": {"hull_mount": ["pad", "finger"], "pad_damping": [150, 300, 600]}}
/// ```
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Settings every row starts from.
    #[serde(default)]
    pub base: serde_json::Map<String, serde_json::Value>,
    /// Field → values.
    pub vary: serde_json::Map<String, serde_json::Value>,
}

impl Grid {
    /// Parses and expands a grid file into checked settings, each with the varied values
    /// that label its row. Every row is validated before anything runs.
    pub fn expand(text: &str, origin: &str) -> Result<Vec<(String, RapierParams)>, Error> {
        let bad = |reason: String| Error::Grid {
            origin: origin.to_string(),
            reason,
        };
        let g: Grid = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let mut rows = vec![(Vec::<String>::new(), g.base.clone())];
        for (field, values) in &g.vary {
            let vals = values
                .as_array()
                .filter(|v| !v.is_empty())
                .ok_or_else(|| bad(format!("vary.{field} must be a non-empty list")))?;
            rows = rows
                .into_iter()
                .flat_map(|(label, map)| {
                    vals.iter().map(move |v| {
                        let mut m = map.clone();
                        m.insert(field.clone(), v.clone());
                        let mut l = label.clone();
                        l.push(format!("{field}={}", v.to_string().trim_matches('"')));
                        (l, m)
                    })
                })
                .collect();
        }
        if rows.len() > 1000 {
            return Err(bad(format!("{} rows; at most 1,000", rows.len())));
        }
        rows.into_iter()
            .map(|(label, map)| {
                let text = serde_json::Value::Object(map).to_string();
                let p = RapierParams::from_json(&text, origin)?;
                Ok((label.join(" "), p))
            })
            .collect()
    }
}

/// One row of the calibration table.
#[derive(Clone, Debug, Serialize)]
pub struct CalibrationRow {
    /// The varied values (`field=value` pairs).
    pub label: String,
    /// The full settings.
    pub params: RapierParams,
    /// rapier's strict-lift and force-violation rates (%).
    pub lift_pct: f64,
    /// rapier force-violation rate (%).
    pub violation_pct: f64,
    /// Fraction of pairs whose L, V and J agree with MuJoCo.
    pub outcome_agreement: f64,
    /// Median |Δ episode peak| (N).
    pub peak_abs_diff_median_n: f64,
    /// 90th percentile |Δ episode peak| (N).
    pub peak_abs_diff_p90_n: f64,
    /// Median relative error of hold-phase normal forces.
    pub hold_normal_rel_err_median: f64,
}

/// What the sweep wrote.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// Pairs per engine run.
    pub pairs: usize,
    /// MuJoCo's strict-lift and force-violation rates (%).
    pub mujoco_lift_violation_pct: [f64; 2],
    /// One row per grid setting, in grid order.
    pub rows: Vec<CalibrationRow>,
    /// Index of the best row: highest agreement, then lowest p90 |Δpeak|, then grid order.
    pub best: usize,
}

type Run = (EpisodeRecord, HoldProfile);

fn run_all(
    engine: &Engine,
    pairs: &[(&Method, &Condition)],
    pool: &rayon::ThreadPool,
    bar: &Progress,
) -> Result<Vec<Run>, Error> {
    pool.install(|| {
        pairs
            .par_iter()
            .map_init(
                || LiftEnv::new(engine.clone(), false).map_err(|e| e.to_string()),
                |env, (m, c)| {
                    let failed = |e: String| Error::Episode {
                        episode: c.episode_id.clone(),
                        reason: format!("{} on {}: {e}", m.name, engine.name()),
                    };
                    let env = env.as_mut().map_err(|e| failed(e.clone()))?;
                    let ep = run_episode(
                        env,
                        m.policy()?.as_mut(),
                        c,
                        RunOptions {
                            trajectory: true,
                            no_images: true,
                            group: Some(m.group.clone()),
                            ..Default::default()
                        },
                    )
                    .map_err(|e| failed(e.to_string()))?;
                    bar.inc();
                    let t = ep.trajectory.as_ref().expect("trajectory requested");
                    Ok((ep.record, hold_profile(t)))
                },
            )
            .collect()
    })
}

fn rates(runs: &[Run]) -> [f64; 2] {
    let n = runs.len().max(1) as f64;
    let pct = |k: usize| 100.0 * runs.iter().filter(|(r, _)| lvj(r)[k]).count() as f64 / n;
    [pct(0), pct(1)]
}

fn compare(label: String, params: RapierParams, rapier: &[Run], mujoco: &[Run]) -> CalibrationRow {
    let (mut peaks, mut hold, mut agree) = (Vec::new(), Vec::new(), 0usize);
    for ((a, ha), (b, hb)) in rapier.iter().zip(mujoco) {
        agree += (lvj(a) == lvj(b)) as usize;
        peaks.push((a.outcome.peak_n - b.outcome.peak_n).abs());
        hold_errors(ha, hb, &mut hold);
    }
    let [lift_pct, violation_pct] = rates(rapier);
    CalibrationRow {
        label,
        params,
        lift_pct,
        violation_pct,
        outcome_agreement: agree as f64 / rapier.len().max(1) as f64,
        peak_abs_diff_median_n: percentile(&peaks, 50.0),
        peak_abs_diff_p90_n: percentile(&peaks, 90.0),
        hold_normal_rel_err_median: percentile(&hold, 50.0),
    }
}

/// The calibration table as Markdown.
pub fn table_md(c: &Calibration, command: &str) -> String {
    let mut s = format!(
        "rapier settings against MuJoCo 3.3.7 on {} method × condition pairs (MuJoCo: L {:.1} %, V {:.1} %).\n\
         Made by `{command}`.\n\n\
         | rapier settings | L % | V % | outcome agreement | median \\|Δpeak\\| (N) | p90 (N) | hold error (median) |\n\
         |---|---|---|---|---|---|---|\n",
        c.pairs, c.mujoco_lift_violation_pct[0], c.mujoco_lift_violation_pct[1]
    );
    for (i, r) in c.rows.iter().enumerate() {
        let label = if r.label.is_empty() { "base" } else { &r.label };
        let bold = |x: String| if i == c.best { format!("**{x}**") } else { x };
        s.push_str(&format!(
            "| {} | {:.1} | {:.1} | {} | {:.2} | {:.2} | {:.2} % |\n",
            bold(label.to_string()),
            r.lift_pct,
            r.violation_pct,
            bold(format!("{:.1} %", 100.0 * r.outcome_agreement)),
            r.peak_abs_diff_median_n,
            r.peak_abs_diff_p90_n,
            100.0 * r.hold_normal_rel_err_median
        ));
    }
    s.push_str("\nBold: the best row (highest agreement, then lowest p90 |Δpeak|).\n");
    s
}

/// Runs MuJoCo once and every grid row on rapier over `methods` × `conditions`; writes
/// `calibration.md`, `calibration.csv`, `calibration.json` and `best.json` (the best row's
/// settings, usable as `--rapier-params`) into `out`.
pub fn calibrate(
    rows: Vec<(String, RapierParams)>,
    methods: &[Method],
    conditions: &[Condition],
    out: &Path,
    threads: usize,
    progress: &Progress,
    command: &str,
) -> Result<Calibration, Error> {
    vtlift_files::check_output_dir(out)?;
    let pairs: Vec<(&Method, &Condition)> = methods
        .iter()
        .flat_map(|m| conditions.iter().map(move |c| (m, c)))
        .collect();
    let bar = progress;
    bar.start("calibrate", "episodes", pairs.len() * (rows.len() + 1));
    let pool = vtlift_models::pool(threads)?;
    let mujoco = run_all(&Engine::from(BackendKind::Mujoco), &pairs, &pool, bar)?;
    let mut table = Vec::new();
    for (label, params) in rows {
        let engine = Engine {
            kind: BackendKind::Rapier,
            rapier: params.clone(),
        };
        let rapier = run_all(&engine, &pairs, &pool, bar)?;
        table.push(compare(label, params, &rapier, &mujoco));
    }
    bar.finish();
    let best = (0..table.len())
        .min_by(|&a, &b| {
            let (x, y) = (&table[a], &table[b]);
            y.outcome_agreement
                .total_cmp(&x.outcome_agreement)
                .then(x.peak_abs_diff_p90_n.total_cmp(&y.peak_abs_diff_p90_n))
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    let cal = Calibration {
        pairs: pairs.len(),
        mujoco_lift_violation_pct: rates(&mujoco),
        rows: table,
        best,
    };
    let mut csv = String::from("label,lift_pct,violation_pct,outcome_agreement,peak_abs_diff_median_n,peak_abs_diff_p90_n,hold_normal_rel_err_median,params\n");
    for r in &cal.rows {
        csv.push_str(&format!(
            "\"{}\",{:?},{:?},{:?},{:?},{:?},{:?},\"{}\"\n",
            r.label,
            r.lift_pct,
            r.violation_pct,
            r.outcome_agreement,
            r.peak_abs_diff_median_n,
            r.peak_abs_diff_p90_n,
            r.hold_normal_rel_err_median,
            serde_json::to_string(&r.params)
                .expect("serialise")
                .replace('"', "\"\"")
        ));
    }
    let w = |name: &str, bytes: &[u8]| write_atomic(out.join(name), bytes);
    w("calibration.md", table_md(&cal, command).as_bytes())?;
    w("calibration.csv", csv.as_bytes())?;
    w("calibration.json", pretty(&cal).as_bytes())?;
    if let Some(r) = cal.rows.get(best) {
        w("best.json", pretty(&r.params).as_bytes())?;
    }
    Ok(cal)
}

fn pretty<T: Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).expect("serialise") + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_expands_in_order_and_checks_every_row() {
        let rows = Grid::expand(
            r#"{"base": {"solver_iterations": 2},
                "vary": {"hull_mount": ["pad", "finger"], "pad_damping": [150, 300]}}"#,
            "g.json",
        )
        .unwrap();
        let labels: Vec<&str> = rows.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(
            labels,
            [
                "hull_mount=pad pad_damping=150",
                "hull_mount=pad pad_damping=300",
                "hull_mount=finger pad_damping=150",
                "hull_mount=finger pad_damping=300"
            ]
        );
        assert!(rows.iter().all(|(_, p)| p.solver_iterations == 2));
        assert_eq!(rows[3].1.pad_damping, 300.0);
        // A bad value is the engine's own error; a bad grid is a grid error.
        let e = Grid::expand(r#"{"vary": {"contact_hz": [120, -1]}}"#, "g.json").unwrap_err();
        assert!(matches!(e, Error::Sim(_)), "{e:?}");
        assert!(e.to_string().contains("contact_hz"), "{e}");
        let e = Grid::expand(r#"{"vary": {"pad_damping": []}}"#, "g.json").unwrap_err();
        assert!(matches!(e, Error::Grid { .. }), "{e:?}");
        assert!(
            e.to_string()
                .contains("g.json: vary.pad_damping must be a non-empty list"),
            "{e}"
        );
        let e = Grid::expand(r#"{"vary": {"no_such": [1]}}"#, "g.json").unwrap_err();
        assert!(e.to_string().contains("no_such"), "{e}");
    }
}
