//! Tutorial 1 — squeezing a box at each actuator cap.
//!
//! The Panda's fingers are position actuators whose force is clipped to a cap (6, 12 or 20 N
//! in the study). Closing at full rate on a box, each finger pushes until the actuator
//! saturates, so the normal force a finger reports should settle at the cap. This tutorial
//! approaches the box of the first study condition, closes at rate 1 for 30 actions (1.5 s)
//! at each cap, prints the settled normal forces beside the cap and draws them over time.
//! With `--features mujoco` it runs both engines.
//!
//! Run: `cargo run --release --example 01_squeeze` → `target/tutorials/01_squeeze.svg`.
use vtlift_eval::report::plot::{LinePlot, Marker, XySeries};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::{experiments, Sim};

fn main() -> anyhow::Result<()> {
    let out = std::path::Path::new("target/tutorials");
    std::fs::create_dir_all(out)?;
    let base = vtlift_sim::condition::study_test_conditions().remove(0);
    let mut plot = LinePlot::new(
        "Finger 1 normal force while squeezing, per actuator cap",
        "Time since closing started (s)",
        "Normal force (N)",
    );
    println!("cap N | engine | settled F1 N | settled F2 N | F1 / cap");
    for kind in [BackendKind::Rapier, BackendKind::Mujoco] {
        let mut sim = match Sim::new(kind) {
            Ok(s) => s,
            Err(e) => {
                println!("(skipping {}: {e})", kind.name());
                continue;
            }
        };
        for cap in [6.0, 12.0, 20.0] {
            let mut c = base.clone();
            c.actuator_cap = cap;
            c.validate()?;
            let trace = experiments::hold(&mut sim, &c, 1.0, 30)?;
            let mut points = Vec::new();
            for (k, a) in trace.iter().enumerate() {
                for (j, s) in a.substep_tactile_n.iter().enumerate() {
                    points.push(((k * 25 + j) as f64 * 0.002, s[0]));
                }
            }
            let last = trace
                .last()
                .and_then(|a| a.substep_tactile_n.last())
                .copied();
            let [f1, f2] = last.map_or([0.0; 2], |s| [s[0], s[3]]);
            println!(
                "{cap:>5} | {:>6} | {f1:>12.3} | {f2:>12.3} | {:>8.3}",
                kind.name(),
                f1 / cap
            );
            plot.series.push(XySeries::new(
                format!("{} cap {cap} N", kind.name()),
                points,
            ));
            plot.h_markers.push(Marker::new(cap, format!("{cap} N")));
        }
    }
    let path = out.join("01_squeeze.svg");
    vtlift_files::write_atomic(&path, plot.to_svg().as_bytes())?;
    println!("The fingers settle at their cap: the actuator, not the contact, sets the squeeze.");
    println!("wrote {}", path.display());
    Ok(())
}
