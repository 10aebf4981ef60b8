//! `vtlift forecast`: Table 2, the world models' forecasts of the script trajectories of the
//! test conditions against persistence and shuffled touch, with conformal coverage.
use std::path::PathBuf;

use clap::Args;
use vtlift_eval::forecast::{run_forecast, ForecastConfig};

#[derive(Args)]
pub struct ForecastArgs {
    /// Directory of trained world models (`DIR/*/model.json`, vt and v, any seeds).
    #[arg(long)]
    pub models: PathBuf,
    /// Collection recordings (`calibration_*.mcap` give the conformal radii).
    #[arg(long)]
    pub data: PathBuf,
    /// Cache of the script test trajectories (recorded when missing; default DATA/test).
    #[arg(long)]
    pub test_data: Option<PathBuf>,
    /// Output directory for table2.md, table2.csv and forecast.json.
    #[arg(long)]
    pub out: PathBuf,
    /// study: 120 test and 48 calibration episodes; quick: 4 per domain and 6; smoke: 2 and 4.
    #[arg(long, default_value = "study", value_parser = crate::args::preset)]
    pub preset: vtlift_models::Preset,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: ForecastArgs) -> anyhow::Result<()> {
    let mut cfg = ForecastConfig::of(a.preset);
    cfg.threads = vtlift_models::threads(a.threads);
    let test_dir = a.test_data.clone().unwrap_or_else(|| a.data.join("test"));
    let t0 = std::time::Instant::now();
    let report = run_forecast(
        &a.models,
        &a.data,
        &test_dir,
        &a.out,
        &cfg,
        &crate::progress::bars(a.quiet),
    )?;
    for line in report.summary_lines() {
        eprintln!("{line}");
    }
    eprintln!(
        "wrote {}/table2.md, table2.csv, forecast.json in {:.1} s",
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
