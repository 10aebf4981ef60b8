//! `vtlift demo`: the teaching entry point. Script, FFB and reactive+guard on one study
//! condition, written as one episode-explorer page (camera, a close-up with force arrows,
//! per-finger substep forces against the 8 N budget, height, actions), plus the fixed
//! controllers' outcomes on the first study conditions of each domain as a table. With
//! `--backend mujoco` the page shows every controller on both engines, paired.
use anyhow::Result;
use clap::Args;
use vtlift_eval::explorer::{episodes_page, run_for_page};
use vtlift_sim::condition::study_test_conditions;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::policy;

#[derive(Args)]
pub struct DemoArgs {
    /// Conditions per domain (from index 0; 1 to 30).
    #[arg(long, default_value_t = 1, value_parser = crate::args::per_domain)]
    pub per_domain: usize,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
    /// The condition the explorer page shows, as DOMAIN:INDEX (id:4: a 12 N cap, where the
    /// script squeezes to the cap and force feedback stays under the budget).
    #[arg(long, default_value = "id:4")]
    pub explore: String,
    /// Trained models: adds Model+guard (`model-guard-s0`, needs `wm-vt-s0`) to the page.
    #[arg(long)]
    pub models: Option<std::path::PathBuf>,
    /// Folder of the explorer page (`index.html`).
    #[arg(long, default_value = "vtlift-demo")]
    pub out: std::path::PathBuf,
}

/// The explorer's three controllers: no touch, force feedback, reactive with the guard.
const EXPLORED: [&str; 3] = ["script", "ffb", "reactive-guard"];

pub fn run(args: DemoArgs) -> Result<()> {
    let kind = args.engine.engine()?;
    // The page's inputs and output are checked before anything runs.
    let c = crate::sim_cmd::parse_condition_ref(&args.explore)?;
    let mut list = EXPLORED.join(",");
    if args.models.is_some() {
        list.push_str(",model-guard-s0");
    }
    let methods = vtlift_eval::methods::resolve_with(&list, args.models.as_deref())?;
    vtlift_files::check_output_dir(&args.out)?;
    let mut env = LiftEnv::new(kind.clone(), false)?;
    let conds: Vec<_> = study_test_conditions()
        .into_iter()
        .filter(|c| c.index < args.per_domain)
        .collect();
    println!(
        "vtlift demo: {} study test condition(s) x {} fixed controllers on {}",
        conds.len(),
        policy::FIXED_METHODS.len(),
        kind.name()
    );
    println!(
        "{:<18} {:<15} {:>5} {:>5} {:>5} | {:<15} {:>4} {:>4} {:>4} {:>8} {:>8} {:>8} {:>8} {:>7}",
        "condition",
        "box",
        "m kg",
        "mu",
        "cap N",
        "method",
        "J",
        "L",
        "V",
        "peak N",
        "setup N",
        "interv N",
        "lower N",
        "max h m"
    );
    for c in &conds {
        for m in policy::FIXED_METHODS {
            let mut p = policy::fixed(m).expect("fixed method");
            let e = run_episode(&mut env, p.as_mut(), c, RunOptions::default())?;
            let o = &e.record.outcome;
            let yn = |b: bool| if b { "yes" } else { "no" };
            println!("{:<18} {:<15} {:>5} {:>5} {:>5} | {:<15} {:>4} {:>4} {:>4} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>7.3}",
                c.episode_id, c.geometry, c.mass, c.friction, c.actuator_cap, m,
                yn(o.joint_success), yn(o.strict_lift), yn(o.force_violation), o.peak_n, o.setup_peak_n, o.intervention_peak_n, o.lower_peak_n, o.max_height_m);
        }
    }
    println!("J: strict lift and whole-episode peak <= 8 N; L: 10 observations at >= 0.10 m before lowering; V: peak > 8 N.");

    // The teaching page: the explored controllers on one condition, in sync; with MuJoCo,
    // each on both engines, the other engine's forces drawn faded beneath.
    let labels: Vec<String> = methods
        .iter()
        .map(|m| vtlift_eval::tables::label(&m.group))
        .collect();
    let html = if kind.kind == vtlift_sim::backend::BackendKind::Mujoco {
        let title = format!(
            "vtlift demo: rapier vs MuJoCo, {} on {}",
            labels.join(", "),
            c.episode_id
        );
        vtlift_eval::explorer::engines_page(&title, &methods, &c, &kind.rapier)
    } else {
        let mut runs = Vec::new();
        for (m, label) in methods.iter().zip(&labels) {
            let mut p = m.policy()?;
            let ep = run_for_page(&mut env, p.as_mut(), &c, &m.group)?;
            runs.push((label.clone(), ep));
        }
        let title = format!(
            "vtlift demo: {} on {} ({})",
            labels.join(" vs "),
            c.episode_id,
            kind.name()
        );
        episodes_page(&title, &runs)
    }?;
    let path = args.out.join("index.html");
    vtlift_files::write_atomic(&path, html.as_bytes())?;
    println!("Open {} in a browser (offline, one file).", path.display());
    Ok(())
}
