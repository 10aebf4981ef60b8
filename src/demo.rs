//! `vtlift demo`: the fixed controllers on a few study test conditions, with outcomes and a
//! force summary.
use anyhow::Result;
use clap::Args;
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::study_test_conditions;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::policy;

#[derive(Args)]
pub struct DemoArgs {
    /// Conditions per domain (from index 0; 1 to 30).
    #[arg(long, default_value_t = 1, value_parser = crate::args::per_domain)]
    pub per_domain: usize,
    /// Physics engine: rapier or mujoco.
    #[arg(long, default_value = "rapier")]
    pub backend: String,
}

pub fn run(args: DemoArgs) -> Result<()> {
    let kind = BackendKind::parse(&args.backend)
        .ok_or_else(|| anyhow::anyhow!("unknown backend `{}`", args.backend))?;
    let mut env = LiftEnv::new(kind, false)?;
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
    Ok(())
}
