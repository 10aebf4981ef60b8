//! Where an imagined actor and its world model part ways: one executed episode of a WM-BC or
//! WM-RL actor, and at every intervention step the world model's forecast of the box height
//! over the actor's imagination horizon under the actions the actor then executed, beside the
//! height the simulator gave. An actor that exploits its model shows as imagined height that
//! rises while the box stays on the table.
//!
//! Run (a study run's models; `wm-rl-v-s2` is the seed that never touches the box):
//! `cargo run --release -p vtlift-eval --example imagined_gap -- runs/study/models wm-rl-v-s2 id 0`
//! → prints the forecast beside the executed height and writes
//! `target/imagined_gap/<method>_<episode>.svg`.
use std::path::Path;

use vtlift_eval::methods;
use vtlift_eval::report::plot::{LinePlot, Marker, XySeries};
use vtlift_learning::{ImageBatch, Par, Tensor};
use vtlift_models::data::Episode;
use vtlift_models::imagination::{ActorSidecar, SIDECAR};
use vtlift_models::nets::{HISTORY, IMG_C, IMG_HW, PROP, TACT, WM_ACT};
use vtlift_models::world_model::{forecast, load_world_model};
use vtlift_sim::backend::{rapier::RapierParams, BackendKind, Engine};
use vtlift_sim::condition::{study_test_conditions, Domain};
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::protocol::TAKEOVER;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        return Err("usage: MODELS_DIR METHOD [DOMAIN INDEX] (METHOD: wm-bc-* or wm-rl-*)".into());
    }
    let (models, method) = (Path::new(&args[0]), args[1].as_str());
    let domain = Domain::parse(args.get(2).map_or("id", String::as_str)).ok_or("unknown domain")?;
    let index: usize = args.get(3).map_or(Ok(0), |s| s.parse())?;
    let condition = study_test_conditions()
        .into_iter()
        .find(|c| c.domain == domain && c.index == index)
        .ok_or("no such study test condition")?;

    // The actor's world model and imagination horizon, from its sidecar.
    let side_path = models.join(method).join(SIDECAR);
    let side: ActorSidecar =
        serde_json::from_value(vtlift_models::sidecar::read_sidecar(&side_path)?)?;
    let wm_dir = side
        .world_model
        .dir_name
        .as_ref()
        .map_or_else(|| side.world_model.path.clone().into(), |d| models.join(d));
    let wm = load_world_model(&wm_dir)?;
    let horizon = side.config.horizon;

    // The executed episode, with its camera (the world model reads it).
    let m = methods::resolve_with(method, Some(models))?
        .pop()
        .ok_or("no method")?;
    let engine = Engine {
        kind: BackendKind::Rapier,
        rapier: RapierParams::default(),
    };
    let mut env = LiftEnv::new(engine, false)?;
    let mut policy = m.policy()?;
    let opts = RunOptions {
        trajectory: true,
        group: Some(m.group.clone()),
        ..Default::default()
    };
    let ep = run_episode(&mut env, policy.as_mut(), &condition, opts)?;
    let o = &ep.record.outcome;
    println!(
        "{method} on {} (rapier): strict lift {}, peak {:.2} N; world model {} (horizon {horizon})",
        condition.episode_id,
        o.strict_lift,
        o.peak_n,
        wm_dir.display()
    );
    let data = Episode::from_trajectory(&ep.trajectory.ok_or("no trajectory")?, method)?;

    // One forecast per intervention step t: the history at t, then the executed actions
    // t .. t + horizon.
    let starts: Vec<usize> = (TAKEOVER..data.n_actions() - horizon + 1).collect();
    let n = starts.len();
    let (mut rgb, mut tac, mut pro) = (
        vec![0u8; n * IMG_C * IMG_HW * IMG_HW],
        vec![0f32; n * HISTORY * TACT],
        vec![0f32; n * HISTORY * PROP],
    );
    let mut actions = vec![0f32; horizon * n * WM_ACT];
    for (b, &t) in starts.iter().enumerate() {
        let (ri, ti, pi) = (IMG_C * IMG_HW * IMG_HW, HISTORY * TACT, HISTORY * PROP);
        data.write_history(
            t,
            0,
            &mut rgb[b * ri..(b + 1) * ri],
            &mut tac[b * ti..(b + 1) * ti],
            &mut pro[b * pi..(b + 1) * pi],
        );
        for k in 0..horizon {
            let at = (k * n + b) * WM_ACT;
            actions[at..at + WM_ACT].copy_from_slice(data.action(t + k));
        }
    }
    let f = forecast(
        &wm.wm,
        &wm.ps,
        (
            &ImageBatch::new([n, IMG_C, IMG_HW, IMG_HW], rgb)?,
            &Tensor::new(&[n, HISTORY, TACT], tac)?,
            &Tensor::new(&[n, HISTORY, PROP], pro)?,
        ),
        &Tensor::new(&[horizon, n, WM_ACT], actions)?,
        Par::rayon(2),
    )?;

    // Height `horizon` steps ahead: forecast (last rolled state) against executed.
    let imagined: Vec<f64> = (0..n).map(|b| f.height[horizon * n + b] as f64).collect();
    let executed: Vec<f64> = starts
        .iter()
        .map(|&t| data.height[t + horizon] as f64)
        .collect();
    println!("obs t | executed height at t+{horizon} (mm) | imagined (mm)");
    for (b, &t) in starts.iter().enumerate().step_by(10) {
        println!(
            "{t:5} | {:8.1} | {:8.1}",
            1e3 * executed[b],
            1e3 * imagined[b]
        );
    }
    let gap = imagined
        .iter()
        .zip(&executed)
        .map(|(i, e)| i - e)
        .sum::<f64>()
        / n as f64;
    println!(
        "mean imagined − executed height over {n} steps: {:+.1} mm",
        1e3 * gap
    );

    let x: Vec<f64> = starts.iter().map(|&t| (t + horizon) as f64).collect();
    let points = |v: &[f64]| x.iter().zip(v).map(|(t, h)| (*t, 1e3 * h)).collect();
    let mut plot = LinePlot::new(
        format!(
            "{method} on {}: box height {horizon} steps ahead",
            condition.episode_id
        ),
        "Observation",
        "Height above reset (mm)",
    );
    let wm_name = wm_dir.file_name().unwrap_or_default().to_string_lossy();
    plot.series = vec![
        XySeries::new("executed (rapier)", points(&executed)),
        XySeries::new(format!("imagined by {wm_name}"), points(&imagined)),
    ];
    plot.v_markers = vec![Marker::new(TAKEOVER as f64, "takeover")];
    let out =
        Path::new("target/imagined_gap").join(format!("{method}_{}.svg", condition.episode_id));
    vtlift_eval::report::write_atomic(&out, plot.to_svg().as_bytes())?;
    println!("wrote {}", out.display());
    Ok(())
}
