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
use vtlift_learning::Par;
use vtlift_models::data::{Dataset, Episode, Window, WindowBatch};
use vtlift_models::imagination::load_actor_dir;
use vtlift_models::world_model::forecast;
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

    // The actor's world model (resolved and fingerprint-checked as the policy does) and its
    // imagination horizon.
    let actor = load_actor_dir(&models.join(method))?;
    let wm = actor.sidecar.world_model.load(&actor.dir)?;
    let horizon = actor.sidecar.config.horizon;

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
        wm.dir.display()
    );
    let data = Episode::from_trajectory(&ep.trajectory.ok_or("no trajectory")?, method)?;

    // One window per intervention step t: the history at t and the executed actions
    // t .. t + horizon, with the executed heights as targets (the forecast table's batches).
    let ds = Dataset::from_episodes(vec![data]);
    let starts: Vec<usize> = (TAKEOVER..ds.episodes[0].n_actions() - horizon + 1).collect();
    let windows: Vec<Window> = starts.iter().map(|&t| Window { episode: 0, t }).collect();
    let batch = WindowBatch::build(&ds, &windows, horizon, false)?;
    let f = forecast(
        &wm.wm,
        &wm.ps,
        (&batch.rgb0, &batch.tactile_at(0)?, &batch.proprio_at(0)?),
        &batch.action,
        Par::rayon(2),
    )?;

    // Height `horizon` steps ahead (the last rolled state): forecast against executed.
    let n = starts.len();
    let ahead = |h: &[f32]| -> Vec<f64> { h[horizon * n..].iter().map(|&v| v as f64).collect() };
    let (imagined, executed) = (ahead(&f.height), ahead(batch.height.data()));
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
    let wm_name = wm.dir.file_name().unwrap_or_default().to_string_lossy();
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
