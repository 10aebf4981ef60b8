//! The vtlift command line: each subcommand is a thin call into a library crate.
use clap::{Parser, Subcommand};

mod args;
mod bench;
mod branches_cmd;
mod demo;
mod diff_cmd;
mod forecast_cmd;
mod params_cmd;
mod plan_cmd;
mod progress;
mod protocol_cmd;
mod publish_cmd;
mod report_cmd;
mod reproduce;
mod sim_cmd;
mod stress_cmd;
mod train_actor;
mod train_cmd;
mod train_reactive;
mod train_wm;

#[derive(Parser)]
#[command(
    name = "vtlift",
    version,
    about = "A pure-Rust laboratory for visuotactile robot lifting"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Teaching demo: Script, FFB and reactive+guard on one condition as an episode-explorer
    /// page, and the fixed controllers' outcomes on the first study conditions.
    Demo(demo::DemoArgs),
    /// Poke the physics: close on a box, lift it, print the MuJoCo scene.
    Sim(sim_cmd::SimArgs),
    /// Run methods on a condition set; writes episodes.jsonl and Table 1 / contrasts.
    Eval(protocol_cmd::EvalArgs),
    /// Run one protocol episode (optionally record it as MCAP and dump its frames).
    Episode(protocol_cmd::EpisodeArgs),
    /// Record the collection episodes (script / force feedback) as MCAP files.
    Collect(protocol_cmd::CollectArgs),
    /// The same episodes on rapier and MuJoCo, compared (needs `--features mujoco`).
    Diff(diff_cmd::DiffArgs),
    /// Sweep rapier's settings against MuJoCo on calibration conditions; writes the table
    /// `sim/CALIBRATION.md` quotes (needs `--features mujoco`)
    Calibrate(diff_cmd::CalibrateArgs),
    /// The study as cluster jobs: one Slurm job array per stage, chained, a merging job and a
    /// `submit.sh` (`--engine slurm`)
    Plan(plan_cmd::PlanArgs),
    /// Train the study's learners (world models, reactive BC + IQL, imagined actors).
    Train(train_cmd::TrainArgs),
    /// Table 2: world-model forecasts vs persistence and shuffled touch, conformal coverage.
    Forecast(forecast_cmd::ForecastArgs),
    /// The whole study in one command: collect, train, evaluate 34 policies, forecast,
    /// Tables 1–3 (`--preset smoke|quick|study`).
    Reproduce(reproduce::ReproduceArgs),
    /// The run as one self-contained HTML page: tables, stage times, episode explorers.
    Report(report_cmd::ReportArgs),
    /// Tables 1 and 3, the seed table and the imagined-against-executed table rebuilt from a
    /// run's `eval/episodes.jsonl`.
    Tables(publish_cmd::TablesArgs),
    /// A finished run's results as a folder to commit (tables, figures, records, stage log,
    /// report) with a README naming the commit, command, machines and time.
    Publish(publish_cmd::PublishArgs),
    /// Parameter counts of every network.
    Params(params_cmd::ParamsArgs),
    /// Executed alternative-action branches: action-effect accuracy (study Figure 2).
    Branches(branches_cmd::BranchesArgs),
    /// Benchmarks that print JSON objects of rates and ratios.
    Bench(bench::BenchArgs),
    /// Tactile residual stress test: empirical normal-force errors injected into every
    /// tactile consumer, stressed vs clean (also writes a synthetic residual bank).
    Stress(stress_cmd::StressArgs),
}

fn main() -> anyhow::Result<()> {
    vtlift_sim::provenance::set_commit(env!("VTLIFT_GIT_COMMIT"));
    vtlift_learning::memory::retain_freed_memory();
    let cli = Cli::parse();
    match cli.command {
        Command::Demo(args) => demo::run(args),
        Command::Sim(args) => sim_cmd::run(args),
        Command::Eval(args) => protocol_cmd::eval(args),
        Command::Episode(args) => protocol_cmd::episode(args),
        Command::Collect(args) => protocol_cmd::collect_cmd(args),
        Command::Diff(args) => diff_cmd::run(args),
        Command::Calibrate(args) => diff_cmd::calibrate(args),
        Command::Plan(args) => plan_cmd::run(args),
        Command::Train(args) => train_cmd::run(args),
        Command::Forecast(args) => forecast_cmd::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Report(args) => report_cmd::run(args),
        Command::Tables(args) => publish_cmd::tables(args),
        Command::Publish(args) => publish_cmd::publish(args),
        Command::Params(args) => params_cmd::run(args),
        Command::Branches(args) => branches_cmd::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Stress(args) => stress_cmd::run(args),
    }
}
