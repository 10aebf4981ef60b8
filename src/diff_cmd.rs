//! `vtlift diff` and `vtlift calibrate`: rapier against MuJoCo on the same episodes (both
//! need `--features mujoco`).
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct DiffArgs {
    /// Comma-separated methods.
    #[arg(long, default_value = "script,ffb,reactive")]
    pub methods: String,
    /// Condition set (see `vtlift eval --help`).
    #[arg(long, default_value = "study-test")]
    pub conditions: String,
    /// Output directory (summary.json, rows.csv, episodes_ENGINE.jsonl, traces/*.svg).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Force-trace figures per method (first conditions of the set).
    #[arg(long, default_value_t = 3)]
    pub traces: usize,
    /// rapier settings as JSON (see `vtlift eval --help`); MuJoCo runs robosuite's scene.
    #[arg(long, value_name = "FILE")]
    pub rapier_params: Option<PathBuf>,
    /// Also write an explorer page: every method on `--explore` on both engines, paired,
    /// each drawing the other engine's forces and height faded beneath its own.
    #[arg(long, value_name = "FILE.html")]
    pub html: Option<PathBuf>,
    /// The study test condition of the `--html` page, as DOMAIN:INDEX.
    #[arg(long, default_value = "id:4")]
    pub explore: String,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn needs_mujoco(command: &str) -> Result<()> {
    if !cfg!(feature = "mujoco") {
        anyhow::bail!(
            "`vtlift {command}` compares against MuJoCo: rebuild with `--features mujoco` after `eval \"$(bash scripts/get_mujoco.sh)\"`"
        );
    }
    Ok(())
}

pub fn run(a: DiffArgs) -> Result<()> {
    needs_mujoco("diff")?;
    let rapier = match &a.rapier_params {
        Some(p) => vtlift_sim::backend::rapier::RapierParams::from_file(p)?,
        None => Default::default(),
    };
    vtlift_files::check_output_dir(&a.out)?;
    let ms = vtlift_eval::methods::resolve(&a.methods)?;
    let conds = vtlift_eval::conditions::resolve(&a.conditions)?;
    let explore = match &a.html {
        Some(p) => {
            vtlift_files::check_output_file(p)?;
            Some(crate::sim_cmd::parse_condition_ref(&a.explore)?)
        }
        None => None,
    };
    let t0 = std::time::Instant::now();
    let s = vtlift_eval::diff::run_diff(
        &rapier,
        &ms,
        &conds,
        &a.out,
        a.threads,
        a.traces,
        &crate::progress::bars(a.quiet),
    )?;
    eprintln!(
        "{} pairs in {:.1} s",
        s.episodes,
        t0.elapsed().as_secs_f64()
    );
    if let (Some(path), Some(c)) = (&a.html, &explore) {
        let title = format!("vtlift diff: rapier vs MuJoCo on {}", c.episode_id);
        let html = vtlift_eval::explorer::engines_page(&title, &ms, c, &rapier)?;
        vtlift_files::write_atomic(path, html.as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    println!("{}", serde_json::to_string_pretty(&s)?);
    Ok(())
}

#[derive(Args)]
pub struct CalibrateArgs {
    /// Condition set to calibrate on (see `vtlift eval --help`): the collection conditions or
    /// fresh `sample:` sets, or their union (`study-collection+sample:physics_ood:8100000:30`).
    /// A set holding any of the study's test conditions is refused: they are held out.
    #[arg(long, default_value = "study-collection")]
    pub conditions: String,
    /// Comma-separated fixed controllers to run on every condition.
    #[arg(long, default_value = "script,ffb")]
    pub methods: String,
    /// The sweep, JSON: `{"base": {...}, "vary": {"FIELD": [VALUES], ...}}` over the fields of
    /// the rapier settings (see `sim/calibration/grid.json`).
    #[arg(long, value_name = "FILE")]
    pub grid: PathBuf,
    /// Output directory (calibration.md/csv/json, best.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn calibrate(a: CalibrateArgs) -> Result<()> {
    needs_mujoco("calibrate")?;
    let text = std::fs::read_to_string(&a.grid)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.grid.display()))?;
    let rows = vtlift_eval::calibrate::Grid::expand(&text, &a.grid.display().to_string())?;
    let ms = vtlift_eval::methods::resolve(&a.methods)?;
    let conds = vtlift_eval::conditions::resolve(&a.conditions)?;
    if vtlift_eval::conditions::includes_study_test(&conds) {
        anyhow::bail!(
            "`--conditions {}`: includes the study's test conditions, which are held out; calibrate on study-collection or sample:DOMAIN:SEED:COUNT (join sets with +)",
            a.conditions
        );
    }
    vtlift_files::check_output_dir(&a.out)?;
    let command = format!(
        "vtlift calibrate --conditions {} --methods {} --grid {} --out {}",
        a.conditions,
        a.methods,
        a.grid.display(),
        a.out.display()
    );
    let t0 = std::time::Instant::now();
    let cal = vtlift_eval::calibrate::calibrate(
        rows,
        &ms,
        &conds,
        &a.out,
        a.threads,
        &crate::progress::bars(a.quiet),
        &command,
    )?;
    print!("{}", vtlift_eval::calibrate::table_md(&cal, &command));
    eprintln!(
        "{} settings × {} pairs in {:.1} s; best settings in {}",
        cal.rows.len(),
        cal.pairs,
        t0.elapsed().as_secs_f64(),
        a.out.join("best.json").display()
    );
    Ok(())
}
