//! Table 2: aggregation over seeds and environments, bootstrap intervals, conformal
//! coverage, and the Markdown / CSV / JSON outputs.

use std::path::Path;

use serde::{Deserialize, Serialize};
use vtlift_sim::condition::Domain;

use super::score::EpisodeScore;
use super::{ForecastConfig, ModelSet, Result, Scores};
use crate::report::format::{fmt_contrast, fmt_estimate, fmt_fixed, fmt_pct, fmt_slash};
use crate::report::{write_atomic, Table};
use crate::stats::{conformal_radius, empirical_joint_coverage, BootstrapPlan, Estimate};

/// One row of the study's Table 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyRow {
    /// Domain.
    pub domain: Domain,
    /// Vision endpoint / peak MAE (N).
    pub vision: [f64; 2],
    /// VT endpoint / peak MAE (N).
    pub vt: [f64; 2],
    /// Persistence endpoint / peak MAE (N).
    pub persistence: [f64; 2],
    /// VT joint coverage (%).
    pub vt_joint_pct: f64,
}

const fn row(
    domain: Domain,
    vision: [f64; 2],
    vt: [f64; 2],
    persistence: [f64; 2],
    pct: f64,
) -> StudyRow {
    StudyRow {
        domain,
        vision,
        vt,
        persistence,
        vt_joint_pct: pct,
    }
}

/// The study's Table 2.
pub const STUDY_TABLE2: [StudyRow; 4] = [
    row(
        Domain::Id,
        [0.939, 2.567],
        [0.189, 0.448],
        [0.106, 0.444],
        90.0,
    ),
    row(
        Domain::GeometryOod,
        [1.159, 2.508],
        [0.631, 1.134],
        [0.293, 1.195],
        55.6,
    ),
    row(
        Domain::PhysicsOod,
        [1.230, 2.977],
        [0.402, 0.789],
        [0.133, 0.788],
        68.9,
    ),
    row(
        Domain::CombinedOod,
        [0.772, 1.690],
        [0.361, 0.668],
        [0.132, 0.704],
        65.6,
    ),
];

/// The exact columns of `table2.csv`.
pub const CSV_COLUMNS: [&str; 10] = [
    "domain",
    "vision_endpoint_mae_n",
    "vision_peak_mae_n",
    "vt_endpoint_mae_n",
    "vt_peak_mae_n",
    "persistence_endpoint_mae_n",
    "persistence_peak_mae_n",
    "shuffled_endpoint_mae_n",
    "shuffled_peak_mae_n",
    "vt_joint_coverage",
];

/// One evaluated model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// Its directory.
    pub dir: String,
    /// `vt` or `v`.
    pub modality: String,
    /// Training seed.
    pub seed: u64,
    /// Training preset.
    pub preset: String,
    /// Selected epoch and its validation loss without the latent term.
    pub best_epoch: usize,
    /// Validation loss (without the latent term) of the selected epoch.
    pub best_val_selection: f64,
    /// Training-data hash.
    pub data_hash: String,
    /// Conformal force radius (N): upper peak margin.
    pub force_radius_n: f64,
    /// Conformal height radius (m).
    pub height_radius_m: f64,
}

/// One domain's numbers (or `all`, stratified by domain).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DomainSummary {
    /// `id`, `geometry_ood`, `physics_ood`, `combined_ood` or `all`.
    pub domain: String,
    /// Environments.
    pub n: usize,
    /// Vision endpoint / peak MAE (N); `None` without vision models.
    pub vision_endpoint: Option<Estimate>,
    /// Vision peak MAE (N).
    pub vision_peak: Option<Estimate>,
    /// VT endpoint MAE (N).
    pub vt_endpoint: Estimate,
    /// VT peak MAE (N).
    pub vt_peak: Estimate,
    /// Measured-endpoint persistence MAE (N).
    pub persistence_endpoint: Estimate,
    /// Decoded-peak persistence MAE (N).
    pub persistence_peak: Estimate,
    /// Shuffled-touch endpoint MAE (N).
    pub shuffled_endpoint: Estimate,
    /// Shuffled-touch peak MAE (N).
    pub shuffled_peak: Estimate,
    /// VT height-rollout MAE (m).
    pub vt_height: Estimate,
    /// Decoded-height persistence MAE (m).
    pub persistence_height: Estimate,
    /// Paired VT − vision endpoint MAE (N).
    pub vt_minus_vision_endpoint: Option<Estimate>,
    /// Paired VT − vision peak MAE (N).
    pub vt_minus_vision_peak: Option<Estimate>,
    /// Paired VT − persistence endpoint MAE (N).
    pub vt_minus_persistence_endpoint: Estimate,
    /// Paired VT − persistence peak MAE (N).
    pub vt_minus_persistence_peak: Estimate,
    /// Paired shuffled − VT endpoint MAE (N).
    pub shuffled_minus_vt_endpoint: Estimate,
    /// Paired shuffled − VT peak MAE (N).
    pub shuffled_minus_vt_peak: Estimate,
    /// Paired VT rollout − decoded persistence height MAE (m).
    pub vt_minus_persistence_height: Estimate,
    /// VT joint coverage (fraction), mean over seeds.
    pub vt_joint_coverage: f64,
    /// VT joint coverage per seed.
    pub vt_joint_coverage_per_seed: Vec<f64>,
    /// Vision joint coverage (fraction), mean over seeds.
    pub vision_joint_coverage: Option<f64>,
}

/// One test episode's scores.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Episode id.
    pub id: String,
    /// Domain.
    pub domain: Domain,
    /// Per VT seed.
    pub vt: Vec<EpisodeScore>,
    /// Per vision seed.
    pub v: Vec<EpisodeScore>,
    /// Per VT seed, shuffled touch.
    pub shuffled: Vec<EpisodeScore>,
}

/// A row of `table2.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CsvRow {
    /// Domain name.
    pub domain: String,
    /// The nine numbers after the domain, in `CSV_COLUMNS` order (MAE in N, coverage in %).
    pub values: [f64; 9],
}

/// Everything the evaluation computed (`forecast.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForecastReport {
    /// Settings.
    pub config: ForecastConfig,
    /// Where the test recordings are.
    pub test_dir: String,
    /// Where the calibration recordings are.
    pub calibration_dir: String,
    /// Calibration episodes used.
    pub calibration_episodes: usize,
    /// VT models then vision models.
    pub models: Vec<ModelInfo>,
    /// The four domains present, then `all`.
    pub domains: Vec<DomainSummary>,
    /// Per test episode.
    pub episodes: Vec<EpisodeRow>,
}

fn seed_mean(per_seed: &[Vec<EpisodeScore>], e: usize, f: impl Fn(&EpisodeScore) -> f64) -> f64 {
    per_seed.iter().map(|s| f(&s[e])).sum::<f64>() / per_seed.len() as f64
}

fn radii(cal: &[EpisodeScore], alpha: f64) -> (f64, f64) {
    let f: Vec<f64> = cal.iter().map(|s| s.force_score).collect();
    let h: Vec<f64> = cal.iter().map(|s| s.height_score).collect();
    (
        conformal_radius(&f, alpha / 2.0),
        conformal_radius(&h, alpha / 2.0),
    )
}

fn coverage(test: &[EpisodeScore], envs: &[usize], r: (f64, f64)) -> f64 {
    let f: Vec<f64> = envs.iter().map(|&e| test[e].force_score).collect();
    let h: Vec<f64> = envs.iter().map(|&e| test[e].height_score).collect();
    empirical_joint_coverage(&[f, h], &[r.0, r.1])
}

impl ForecastReport {
    pub(crate) fn new(
        models: &ModelSet,
        s: &Scores,
        cfg: &ForecastConfig,
        test_dir: &Path,
        cal_dir: &Path,
    ) -> Self {
        let r_vt: Vec<(f64, f64)> = s.cal_vt.iter().map(|c| radii(c, cfg.alpha)).collect();
        let r_v: Vec<(f64, f64)> = s.cal_v.iter().map(|c| radii(c, cfg.alpha)).collect();
        let info = |m: &vtlift_models::world_model::LoadedWorldModel, r: (f64, f64)| ModelInfo {
            dir: m.dir.display().to_string(),
            modality: m.sidecar.modality.name().into(),
            seed: m.sidecar.seed,
            preset: m.sidecar.config.preset.clone(),
            best_epoch: m.sidecar.best_epoch,
            best_val_selection: m.sidecar.best_val_selection,
            data_hash: m.sidecar.data.hash.clone(),
            force_radius_n: r.0,
            height_radius_m: r.1,
        };
        let mut infos: Vec<ModelInfo> = models
            .vt
            .iter()
            .zip(&r_vt)
            .map(|(m, r)| info(m, *r))
            .collect();
        infos.extend(models.v.iter().zip(&r_v).map(|(m, r)| info(m, *r)));
        let mut domains: Vec<DomainSummary> = Domain::ALL
            .iter()
            .filter_map(|&d| {
                let envs: Vec<usize> = (0..s.domains.len())
                    .filter(|&e| s.domains[e] == d)
                    .collect();
                (!envs.is_empty()).then(|| summarise(d.name(), &envs, s, cfg, &r_vt, &r_v))
            })
            .collect();
        let all: Vec<usize> = (0..s.domains.len()).collect();
        if !all.is_empty() {
            domains.push(summarise("all", &all, s, cfg, &r_vt, &r_v));
        }
        let episodes = (0..s.domains.len())
            .map(|e| EpisodeRow {
                id: s.ids[e].clone(),
                domain: s.domains[e],
                vt: s.vt.iter().map(|x| x[e]).collect(),
                v: s.v.iter().map(|x| x[e]).collect(),
                shuffled: s.shuffled.iter().map(|x| x[e]).collect(),
            })
            .collect();
        ForecastReport {
            config: cfg.clone(),
            test_dir: test_dir.display().to_string(),
            calibration_dir: cal_dir.display().to_string(),
            calibration_episodes: s.cal_vt.first().map_or(0, Vec::len),
            models: infos,
            domains,
            episodes,
        }
    }

    /// One line per domain: both models' and the references' scores (what `vtlift
    /// forecast` prints).
    pub fn summary_lines(&self) -> Vec<String> {
        self.csv_rows()
            .iter()
            .map(|row| {
                let v = &row.values;
                format!(
                    "{:<13} vision {:.3}/{:.3}  vt {:.3}/{:.3}  persistence {:.3}/{:.3}  shuffled {:.3}/{:.3}  vt joint {:.1}%",
                    row.domain, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]
                )
            })
            .collect()
    }

    /// The rows of `table2.csv` (the four domains, without `all`).
    pub fn csv_rows(&self) -> Vec<CsvRow> {
        let p = |e: &Option<Estimate>| e.map_or(f64::NAN, |e| e.point);
        self.domains
            .iter()
            .filter(|d| d.domain != "all")
            .map(|d| CsvRow {
                domain: d.domain.clone(),
                values: [
                    p(&d.vision_endpoint),
                    p(&d.vision_peak),
                    d.vt_endpoint.point,
                    d.vt_peak.point,
                    d.persistence_endpoint.point,
                    d.persistence_peak.point,
                    d.shuffled_endpoint.point,
                    d.shuffled_peak.point,
                    100.0 * d.vt_joint_coverage,
                ],
            })
            .collect()
    }
}

fn summarise(
    name: &str,
    envs: &[usize],
    s: &Scores,
    cfg: &ForecastConfig,
    r_vt: &[(f64, f64)],
    r_v: &[(f64, f64)],
) -> DomainSummary {
    let strata: Vec<usize> = envs.iter().map(|&e| s.domains[e] as usize).collect();
    let plan = BootstrapPlan::new(&strata, cfg.resamples, cfg.bootstrap_seed);
    let col = |per: &[Vec<EpisodeScore>], f: fn(&EpisodeScore) -> f64| -> Vec<f64> {
        envs.iter().map(|&e| seed_mean(per, e, f)).collect()
    };
    let level = 0.95;
    let ci = |x: &[f64]| plan.mean_ci(x, level);
    let diff = |a: &[f64], b: &[f64]| plan.diff_ci(a, b, level);
    let vt_f = col(&s.vt, |x| x.endpoint_mae);
    let vt_p = col(&s.vt, |x| x.peak_mae);
    let vt_h = col(&s.vt, |x| x.height_mae);
    let pe_f = col(&s.vt, |x| x.persistence_endpoint_mae);
    let pe_p = col(&s.vt, |x| x.persistence_peak_mae);
    let pe_h = col(&s.vt, |x| x.persistence_height_mae);
    let sh_f = col(&s.shuffled, |x| x.endpoint_mae);
    let sh_p = col(&s.shuffled, |x| x.peak_mae);
    let (v_f, v_p) = if s.v.is_empty() {
        (None, None)
    } else {
        (
            Some(col(&s.v, |x| x.endpoint_mae)),
            Some(col(&s.v, |x| x.peak_mae)),
        )
    };
    let cov_vt: Vec<f64> =
        s.vt.iter()
            .zip(r_vt)
            .map(|(t, r)| coverage(t, envs, *r))
            .collect();
    let cov_v: Vec<f64> =
        s.v.iter()
            .zip(r_v)
            .map(|(t, r)| coverage(t, envs, *r))
            .collect();
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    DomainSummary {
        domain: name.into(),
        n: envs.len(),
        vision_endpoint: v_f.as_deref().map(ci),
        vision_peak: v_p.as_deref().map(ci),
        vt_endpoint: ci(&vt_f),
        vt_peak: ci(&vt_p),
        persistence_endpoint: ci(&pe_f),
        persistence_peak: ci(&pe_p),
        shuffled_endpoint: ci(&sh_f),
        shuffled_peak: ci(&sh_p),
        vt_height: ci(&vt_h),
        persistence_height: ci(&pe_h),
        vt_minus_vision_endpoint: v_f.as_deref().map(|v| diff(&vt_f, v)),
        vt_minus_vision_peak: v_p.as_deref().map(|v| diff(&vt_p, v)),
        vt_minus_persistence_endpoint: diff(&vt_f, &pe_f),
        vt_minus_persistence_peak: diff(&vt_p, &pe_p),
        shuffled_minus_vt_endpoint: diff(&sh_f, &vt_f),
        shuffled_minus_vt_peak: diff(&sh_p, &vt_p),
        vt_minus_persistence_height: diff(&vt_h, &pe_h),
        vt_joint_coverage: mean(&cov_vt),
        vt_joint_coverage_per_seed: cov_vt,
        vision_joint_coverage: (!cov_v.is_empty()).then(|| mean(&cov_v)),
    }
}

fn slash(a: Option<Estimate>, b: Option<Estimate>) -> String {
    match (a, b) {
        (Some(a), Some(b)) => fmt_slash(&[a.point, b.point], 3),
        _ => "n/a".into(),
    }
}

fn study_row(d: &str) -> Option<&'static StudyRow> {
    STUDY_TABLE2.iter().find(|r| r.domain.name() == d)
}

fn opt(e: &Option<Estimate>, f: impl Fn(&Estimate) -> String) -> String {
    e.as_ref().map_or("n/a".into(), f)
}

/// Which of the study's findings hold, one line each.
fn findings(r: &ForecastReport) -> Vec<String> {
    let ds: Vec<&DomainSummary> = r.domains.iter().filter(|d| d.domain != "all").collect();
    let every = |f: &dyn Fn(&DomainSummary) -> bool| -> String {
        let fails: Vec<&str> = ds
            .iter()
            .filter(|d| !f(d))
            .map(|d| d.domain.as_str())
            .collect();
        if fails.is_empty() {
            "holds in every domain".into()
        } else {
            format!("does not hold in {}", fails.join(", "))
        }
    };
    let below = |e: &Option<Estimate>| e.is_some_and(|e| e.hi < 0.0);
    let mut out = Vec::new();
    if ds.iter().any(|d| d.vt_minus_vision_endpoint.is_some()) {
        out.push(format!(
            "VT below vision on endpoint and peak error, paired 95% CIs excluding zero: {}.",
            every(&|d| below(&d.vt_minus_vision_endpoint) && below(&d.vt_minus_vision_peak))
        ));
    } else {
        out.push("VT below vision: not evaluated (no vision model).".into());
    }
    out.push(format!(
        "Observed endpoint persistence lower than VT endpoint error (CI above zero): {}.",
        every(&|d| d.vt_minus_persistence_endpoint.lo > 0.0)
    ));
    out.push(format!(
        "VT peak vs decoded-peak persistence, CI including zero (study: all include zero): {}.",
        every(&|d| d.vt_minus_persistence_peak.contains(0.0))
    ));
    out.push(format!(
        "Shuffled touch increases both force errors (CIs above zero): {}.",
        every(&|d| d.shuffled_minus_vt_endpoint.lo > 0.0 && d.shuffled_minus_vt_peak.lo > 0.0)
    ));
    out.push(format!(
        "Height rollout better than decoded-height persistence (CI below zero; study: ID, geometry, physics): {}.",
        every(&|d| d.vt_minus_persistence_height.hi < 0.0)
    ));
    out
}

/// Table 2 in Markdown, with the study's numbers beside ours.
pub fn markdown(r: &ForecastReport) -> String {
    let seeds = |m: &str| {
        r.models
            .iter()
            .filter(|x| x.modality == m)
            .map(|x| x.seed.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let n_test: usize = r
        .domains
        .iter()
        .filter(|d| d.domain != "all")
        .map(|d| d.n)
        .sum();
    let mut t = Table::new(
        "Table 2: common script-trajectory forecasts (ours | study)",
        format!(
            "{n_test} test environments, K = {} steps, history 3, stride {}. F/P: endpoint / interval-peak MAE (N), averaged over models (VT seeds {}; vision seeds {}), then environments. Persistence holds observed endpoint forces but the VT models' decoded current peaks. Shuffled: VT with the next same-domain episode's touch. VT joint coverage (%) of nominal {:.0}% split-conformal radii from {} calibration episodes; empirical under policy/domain shift.",
            r.config.horizon,
            r.config.stride,
            seeds("vt"),
            if seeds("v").is_empty() { "none".into() } else { seeds("v") },
            100.0 * (1.0 - r.config.alpha),
            r.calibration_episodes
        ),
        [
            "Domain", "n", "Vision F/P", "VT F/P", "Persistence F/P", "Shuffled F/P", "VT joint (%)",
            "Study vision F/P", "Study VT F/P", "Study persistence F/P", "Study VT joint (%)",
        ],
    );
    for d in &r.domains {
        let st = study_row(&d.domain);
        let s2 = |f: fn(&StudyRow) -> [f64; 2]| st.map_or("".into(), |s| fmt_slash(&f(s), 3));
        t.push_row([
            d.domain.clone(),
            d.n.to_string(),
            slash(d.vision_endpoint, d.vision_peak),
            slash(Some(d.vt_endpoint), Some(d.vt_peak)),
            slash(Some(d.persistence_endpoint), Some(d.persistence_peak)),
            slash(Some(d.shuffled_endpoint), Some(d.shuffled_peak)),
            fmt_pct(d.vt_joint_coverage),
            s2(|s| s.vision),
            s2(|s| s.vt),
            s2(|s| s.persistence),
            st.map_or("".into(), |s| fmt_fixed(s.vt_joint_pct, 1)),
        ]);
    }
    // The study's columns only beside a run of the study's own evaluation.
    if r.config.preset != "study" {
        t.drop_columns("Study");
        t.title = "Table 2: common script-trajectory forecasts (not comparable with the study: smaller evaluation)".into();
    }
    let mut ci = Table::new(
        "MAE with 95% environment-bootstrap intervals (N)",
        format!(
            "{} paired resamples within each domain (all: stratified), seed {}.",
            r.config.resamples, r.config.bootstrap_seed
        ),
        [
            "Domain",
            "Vision F",
            "Vision P",
            "VT F",
            "VT P",
            "Persistence F",
            "Persistence P",
            "Shuffled F",
            "Shuffled P",
        ],
    );
    let mut contrasts = Table::new(
        "Paired contrasts with 95% intervals",
        "Forces in N, height in mm. Negative VT − X: VT is better.",
        [
            "Domain",
            "VT − vision F",
            "VT − vision P",
            "VT − persistence F",
            "VT − persistence P",
            "Shuffled − VT F",
            "Shuffled − VT P",
            "Height: rollout − persistence (mm)",
        ],
    );
    for d in &r.domains {
        let e = |x: &Estimate| fmt_estimate(x, 3);
        ci.push_row([
            d.domain.clone(),
            opt(&d.vision_endpoint, e),
            opt(&d.vision_peak, e),
            e(&d.vt_endpoint),
            e(&d.vt_peak),
            e(&d.persistence_endpoint),
            e(&d.persistence_peak),
            e(&d.shuffled_endpoint),
            e(&d.shuffled_peak),
        ]);
        let c = |x: &Estimate| fmt_contrast(x, 3);
        contrasts.push_row([
            d.domain.clone(),
            opt(&d.vt_minus_vision_endpoint, c),
            opt(&d.vt_minus_vision_peak, c),
            c(&d.vt_minus_persistence_endpoint),
            c(&d.vt_minus_persistence_peak),
            c(&d.shuffled_minus_vt_endpoint),
            c(&d.shuffled_minus_vt_peak),
            fmt_contrast(&d.vt_minus_persistence_height.scaled(1000.0), 2),
        ]);
    }
    let mut height = Table::new(
        "Height forecasts (mm)",
        "VT rollout vs the VT models' decoded current height held.",
        ["Domain", "VT rollout", "Decoded-height persistence"],
    );
    for d in &r.domains {
        height.push_row([
            d.domain.clone(),
            fmt_estimate(&d.vt_height.scaled(1000.0), 2),
            fmt_estimate(&d.persistence_height.scaled(1000.0), 2),
        ]);
    }
    let mut models = Table::new(
        "Models and conformal radii",
        format!(
            "Radii at miscoverage α/2 = {} each (rank ⌈(n+1)(1−α/2)⌉; inf when n is too small). Study: VT force margins 6.855–8.699 N, vision 14.679–15.479 N.",
            r.config.alpha / 2.0
        ),
        ["Model", "Preset", "Best epoch", "Val loss w/o latent", "Force radius (N)", "Height radius (mm)", "Data hash"],
    );
    for m in &r.models {
        models.push_row([
            format!("{} seed {}", m.modality, m.seed),
            m.preset.clone(),
            m.best_epoch.to_string(),
            fmt_fixed(m.best_val_selection, 4),
            fmt_fixed(m.force_radius_n, 3),
            fmt_fixed(1000.0 * m.height_radius_m, 2),
            m.data_hash.clone(),
        ]);
    }
    let mut cov = Table::new(
        "Joint coverage per seed (%)",
        "",
        ["Domain", "VT per seed", "VT mean", "Vision mean"],
    );
    for d in &r.domains {
        cov.push_row([
            d.domain.clone(),
            d.vt_joint_coverage_per_seed
                .iter()
                .map(|c| fmt_pct(*c))
                .collect::<Vec<_>>()
                .join(" / "),
            fmt_pct(d.vt_joint_coverage),
            d.vision_joint_coverage.map_or("n/a".into(), fmt_pct),
        ]);
    }
    let mut md = String::new();
    for table in [&t, &ci, &contrasts, &height, &models, &cov] {
        md.push_str(&table.to_markdown());
        md.push('\n');
    }
    md.push_str("**The study's findings here**\n\n");
    for f in findings(r) {
        md.push_str(&format!("- {f}\n"));
    }
    md
}

/// `table2.csv`: the columns of [`CSV_COLUMNS`], one row per domain.
pub fn csv(r: &ForecastReport) -> String {
    let mut t = Table::new("", "", CSV_COLUMNS);
    for row in r.csv_rows() {
        let mut cells = vec![row.domain];
        cells.extend(row.values[..8].iter().map(|v| fmt_fixed(*v, 3)));
        cells.push(fmt_fixed(row.values[8], 1));
        t.push_row(cells);
    }
    t.to_csv()
}

/// Writes `table2.md`, `table2.csv` and `forecast.json` into `out` (atomically).
pub fn write_outputs(r: &ForecastReport, out: &Path) -> Result<()> {
    write_atomic(out.join("table2.md"), markdown(r).as_bytes())?;
    write_atomic(out.join("table2.csv"), csv(r).as_bytes())?;
    let json = serde_json::to_string_pretty(r)
        .map_err(|e| super::ForecastError::Input(format!("forecast.json: {e}")))?;
    write_atomic(out.join("forecast.json"), json.as_bytes())?;
    Ok(())
}
