//! Tutorial 2 — one protocol episode, end to end.
//!
//! An episode is 150 actions at 20 Hz: a common scripted approach (actions 0–43), the
//! method's intervention (44–134: it sets only the vertical motion and the gripper rate),
//! and a common scripted lowering. Its outcome: a strict lift (10 observations at ≥ 0.10 m)
//! and, for joint success, a whole-episode peak normal force within the 8 N budget. This
//! tutorial runs force feedback (FFB) on study condition id_004 (12 N cap) with the camera
//! on, prints the outcome and writes the episode-explorer page.
//!
//! Run: `cargo run --release --example 02_episode` → `target/tutorials/02_episode.html`.
use vtlift_eval::explorer::{explorer_html, ExplorerEpisode};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};

fn main() -> anyhow::Result<()> {
    let c = vtlift_sim::condition::study_test_conditions()
        .into_iter()
        .find(|c| c.episode_id == "id_004")
        .expect("a study condition");
    let mut env = LiftEnv::new(BackendKind::Rapier, true)?;
    let mut policy = vtlift_sim::policy::fixed("ffb").expect("ffb");
    let ep = run_episode(
        &mut env,
        policy.as_mut(),
        &c,
        RunOptions {
            trajectory: true,
            teaching_view: true,
            ..Default::default()
        },
    )?;
    let o = &ep.record.outcome;
    println!(
        "{} on {} ({}, cap {} N): strict lift {}, peak {:.2} N (budget 8 N), joint success {}",
        ep.record.method,
        c.episode_id,
        c.geometry,
        c.actuator_cap,
        o.strict_lift,
        o.peak_n,
        o.joint_success
    );
    let t = ep.trajectory.as_ref().expect("trajectory requested");
    println!(
        "{} observations, {} actions, {} substeps of forces",
        t.observations.len(),
        t.actions.len(),
        t.substeps.iter().map(Vec::len).sum::<usize>()
    );
    let page = explorer_html(
        "Tutorial 2: FFB on id_004",
        &[ExplorerEpisode {
            label: "FFB".into(),
            trajectory: t,
            record: &ep.record,
            ghost: None,
        }],
    )
    .map_err(anyhow::Error::msg)?;
    let path = std::path::Path::new("target/tutorials/02_episode.html");
    vtlift_files::check_output_dir(path.parent().expect("a folder"))?;
    vtlift_files::write_atomic(path, page.as_bytes())?;
    println!("wrote {} (open it in a browser)", path.display());
    Ok(())
}
