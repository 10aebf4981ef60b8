//! How far an engine's outcomes move when a condition moves by almost nothing: the box's
//! start is shifted along x by 1 nm, 1 µm and 0.1 mm, and every fixed-controller episode is
//! run again on the same engine. Outcomes that flip under a 1 nm shift are the engine's own
//! noise floor: no comparison with another engine (or with the study) can agree better on
//! them. Outcomes that do not flip make a disagreement with the study a difference of
//! model, not of round-off; the 0.1 mm row shows the scale at which a model difference
//! starts to flip outcomes. The last row changes no condition but when observations are
//! made: the default, robosuite's `lite_physics` timing (one substep stale,
//! `LiftEnv::set_lite_observations`), against observations of the current state (behaviour
//! versions 1 and 2). Results: `sim/CALIBRATION.md`, "How sensitive the outcomes are".
//!
//! Usage (the MuJoCo rows need `--features mujoco` after `eval "$(bash scripts/get_mujoco.sh)"`):
//! `cargo run --release --features mujoco -p vtlift-eval --example sensitivity -- \
//!  [CONDITIONS] [METHODS]` (defaults `sample:combined_ood:4242:30` and `ffb,reactive`; the
//! study's test conditions are refused, as for calibration).
use vtlift_sim::backend::BackendKind;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::policy;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// (J, L, V, peak N) of every (method, condition) episode, in order.
fn run(
    kind: BackendKind,
    conds: &[vtlift_sim::condition::Condition],
    methods: &[&str],
    dx: f64,
    current_state_observations: bool,
) -> Result<Vec<([bool; 3], f64)>> {
    let mut env = LiftEnv::new(kind, false)?;
    env.set_lite_observations(!current_state_observations);
    let mut out = Vec::new();
    for m in methods {
        for c in conds {
            let mut c = c.clone();
            c.cube_init[0] += dx;
            let mut p = policy::fixed(m).ok_or_else(|| format!("no fixed method `{m}`"))?;
            let o = run_episode(&mut env, p.as_mut(), &c, RunOptions::default())?
                .record
                .outcome;
            out.push((
                [o.joint_success, o.strict_lift, o.force_violation],
                o.peak_n,
            ));
        }
    }
    Ok(out)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spec = args
        .first()
        .map_or("sample:combined_ood:4242:30", String::as_str);
    let methods: Vec<&str> = args
        .get(1)
        .map_or("ffb,reactive", String::as_str)
        .split(',')
        .collect();
    let conds = vtlift_eval::conditions::resolve(spec)?;
    if vtlift_eval::conditions::includes_study_test(&conds) {
        return Err(
            "the study's test conditions are held out; use sample: or collection conditions".into(),
        );
    }
    println!(
        "{} conditions ({spec}) × {} methods; box start shifted along x",
        conds.len(),
        methods.len()
    );
    println!("| engine | change | J flips | L flips | V flips | median \\|Δpeak\\| (N) | max \\|Δpeak\\| (N) |");
    println!("|---|---|---:|---:|---:|---:|---:|");
    for kind in [BackendKind::Rapier, BackendKind::Mujoco] {
        let base = match run(kind, &conds, &methods, 0.0, false) {
            Ok(b) => b,
            Err(e) => {
                println!("| {} | SKIPPED: {e} | | | | | |", kind.name());
                continue;
            }
        };
        for (label, dx, current) in [
            ("1 nm", 1e-9, false),
            ("1 µm", 1e-6, false),
            ("0.1 mm", 1e-4, false),
            ("current-state observations", 0.0, true),
        ] {
            let moved = run(kind, &conds, &methods, dx, current)?;
            let mut flips = [0usize; 3];
            let mut dpeak: Vec<f64> = Vec::new();
            for (a, b) in base.iter().zip(&moved) {
                for k in 0..3 {
                    flips[k] += (a.0[k] != b.0[k]) as usize;
                }
                dpeak.push((a.1 - b.1).abs());
            }
            dpeak.sort_by(f64::total_cmp);
            let n = base.len();
            println!(
                "| {} | {label} | {}/{n} | {}/{n} | {}/{n} | {:.1e} | {:.1e} |",
                kind.name(),
                flips[0],
                flips[1],
                flips[2],
                dpeak[n / 2],
                dpeak[n - 1]
            );
        }
    }
    Ok(())
}
