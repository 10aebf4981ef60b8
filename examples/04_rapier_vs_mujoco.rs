//! Tutorial 4 — rapier and MuJoCo contact forces on one condition.
//!
//! vtlift builds the same scene in both engines from one robot description and sends them
//! identical torques for identical states, so their contact forces can be compared
//! directly. This tutorial closes on the first study condition's box in both and draws both
//! engines' finger-1 normal force at every substep, printing the settled difference. It
//! needs the MuJoCo backend: `eval "$(bash scripts/get_mujoco.sh)"`, then
//! `cargo run --release --features mujoco --example 04_rapier_vs_mujoco`; without it, it
//! says so and exits.
//!
//! Output: `target/tutorials/04_rapier_vs_mujoco.svg`.
use vtlift_eval::report::plot::{LinePlot, Marker, XySeries};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::{experiments, Sim};

fn main() -> anyhow::Result<()> {
    let c = vtlift_sim::condition::study_test_conditions().remove(0);
    let mut plot = LinePlot::new(
        "Finger 1 normal force while closing and holding",
        "Time since closing started (s)",
        "Normal force (N)",
    );
    plot.h_markers.push(Marker::new(c.actuator_cap, "cap"));
    let mut settled = Vec::new();
    for kind in [BackendKind::Rapier, BackendKind::Mujoco] {
        let mut sim = match Sim::new(kind) {
            Ok(s) => s,
            Err(e) => {
                println!("SKIPPED: {} is not available in this build ({e}); rebuild with --features mujoco", kind.name());
                return Ok(());
            }
        };
        let trace = experiments::hold(&mut sim, &c, 1.0, 30)?;
        let mut pts = Vec::new();
        for (k, a) in trace.iter().enumerate() {
            for (j, s) in a.substep_tactile_n.iter().enumerate() {
                pts.push(((k * 25 + j) as f64 * 0.002, s[0]));
            }
        }
        settled.push(pts.last().map_or(0.0, |p| p.1));
        plot.series.push(XySeries::new(kind.name(), pts));
    }
    println!(
        "settled finger-1 normal force: rapier {:.3} N, MuJoCo {:.3} N (difference {:+.3} N)",
        settled[0],
        settled[1],
        settled[0] - settled[1]
    );
    let path = std::path::Path::new("target/tutorials/04_rapier_vs_mujoco.svg");
    vtlift_files::check_output_dir(path.parent().expect("a folder"))?;
    vtlift_files::write_atomic(path, plot.to_svg().as_bytes())?;
    println!("wrote {}", path.display());
    Ok(())
}
