//! Which contacts make an episode's force peak: runs one method on one condition, finds the
//! substep with the largest finger normal force, replays the same actions and prints every
//! box contact (partner, geometry class, normal force, point) for the substeps around it.
//!
//! This is how the rapier hull spikes of issue 18 were found: a tilting box swings its edge
//! into a finger hull, the contact starts millimetres deep, and rapier pushes it out within
//! one substep (see `RapierParams::max_corrective_velocity`).
//!
//! Usage: `cargo run --release --features mujoco -p vtlift-eval --example peak_contacts --
//! CONDITIONS INDEX METHOD [rapier|mujoco] [RAPIER_PARAMS.json]`, e.g.
//! `-- sample:physics_ood:8100000:30 10 ffb rapier`.
use vtlift_sim::backend::{rapier::RapierParams, BackendKind, Engine};
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::scene::{SUBSTEPS, TIMESTEP_S};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: CONDITIONS INDEX METHOD [rapier|mujoco] [RAPIER_PARAMS.json]".into());
    }
    let index: usize = args[1].parse()?;
    let condition = vtlift_eval::conditions::resolve(&args[0])?
        .into_iter()
        .nth(index)
        .ok_or("INDEX is past the end of the set")?;
    let kind = match args.get(3).map(String::as_str) {
        None | Some("rapier") => BackendKind::Rapier,
        Some("mujoco") => BackendKind::Mujoco,
        Some(other) => return Err(format!("unknown engine `{other}`").into()),
    };
    let rapier = match args.get(4) {
        Some(path) => RapierParams::from_file(std::path::Path::new(path))?,
        None => RapierParams::default(),
    };
    let engine = || Engine {
        kind,
        rapier: rapier.clone(),
    };
    let policy = || vtlift_sim::policy::fixed(&args[2]).ok_or("METHOD: a fixed controller");
    println!(
        "{} on {} ({}): {condition:?}",
        args[2],
        condition.episode_id,
        kind.name()
    );

    let mut env = LiftEnv::new(engine(), false)?;
    let opts = RunOptions {
        trajectory: true,
        no_images: true,
        ..Default::default()
    };
    let ep = run_episode(&mut env, policy()?.as_mut(), &condition, opts)?;
    let tr = ep.trajectory.ok_or("no trajectory")?;
    let (peak, at) = tr.peak_substep();
    println!(
        "peak finger normal {peak:.2} N at substep {at} ({:.3} s)",
        at as f64 * TIMESTEP_S
    );

    // Replay the executed actions substep by substep (`Sim::begin_action`, then each substep), checking
    // that the replay is the recorded episode.
    let mut env = LiftEnv::new(engine(), false)?;
    env.reset(&condition)?;
    for (t, action) in tr.actions.iter().enumerate() {
        let sim = env.sim_mut();
        sim.begin_action(action)?;
        for j in 0..SUBSTEPS {
            let s = sim.substep(j)?;
            let k = t * SUBSTEPS + j;
            if s.tactile.values != tr.substeps[t][j].tactile {
                return Err(format!("replay left the recorded episode at substep {k}").into());
            }
            if k + 3 >= at && k <= at + 2 {
                println!(
                    "substep {k}: box z {:.4} m, actuator forces {:.2} / {:.2} N",
                    s.cube_z_m, s.finger_forces_n[0], s.finger_forces_n[1]
                );
                for c in sim.contacts() {
                    println!(
                        "    {:?} {:?}: normal {:.2} N at ({:.4}, {:.4}, {:.4})",
                        c.partner, c.geom, c.normal_force, c.point.x, c.point.y, c.point.z
                    );
                }
            }
        }
    }
    Ok(())
}
