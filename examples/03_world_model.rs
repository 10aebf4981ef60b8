//! Tutorial 3 — a tiny world model and its forecasts against persistence.
//!
//! The study's world model encodes three frames of camera, touch and proprioception and
//! rolls its latent forward under candidate actions, decoding forces and height. Its
//! question: do forecasts of touch beat holding the last reading (persistence)? This
//! tutorial records 24 training, 6 validation and 6 calibration episodes, trains a
//! visuotactile and a vision model for five short epochs (the quick budget: about a
//! minute, not the study's), runs the forecast evaluation on two test conditions per domain
//! and plots the endpoint force errors of both models and of persistence.
//!
//! Run: `cargo run --release --example 03_world_model` → `target/tutorials/03_world_model.svg`.
use vtlift_eval::forecast::{run_forecast, ForecastConfig};
use vtlift_eval::report::plot::{LinePlot, XySeries};
use vtlift_models::data::{Dataset, LoadOptions};
use vtlift_models::world_model::{
    save_world_model, train_world_model, Modality, TrainOptions, WmConfig,
};
use vtlift_sim::backend::BackendKind;

fn main() -> anyhow::Result<()> {
    let root = std::path::Path::new("target/tutorials/03");
    let data = root.join("data");
    let all = vtlift_sim::condition::study_collection_conditions();
    let conds: Vec<_> = [("train", 24), ("val", 6), ("calibration", 6)]
        .iter()
        .flat_map(|(s, n)| all.iter().filter(move |c| c.split == *s).take(*n).cloned())
        .collect();
    vtlift_eval::collect::collect(
        &conds,
        &data,
        BackendKind::Rapier,
        2,
        &Default::default(),
        true,
        None,
    )
    .map_err(anyhow::Error::msg)?;
    let ds = Dataset::load_dir(&data, &LoadOptions::default())?;
    println!("recorded {} episodes", ds.len());
    for (m, name) in [(Modality::Vt, "vt-s0"), (Modality::V, "v-s0")] {
        let opts = TrainOptions {
            modality: m,
            seed: 0,
            config: WmConfig::quick(),
            threads: 2,
            profile_updates: None,
        };
        let t = train_world_model(&ds, &opts, &mut |_| {})?;
        println!(
            "{name}: {} updates, validation loss {:.4}",
            t.sidecar.updates, t.sidecar.best_val_selection
        );
        save_world_model(&root.join("models").join(name), &t)?;
    }
    let cfg = ForecastConfig {
        per_domain: Some(2),
        max_calibration: Some(6),
        threads: 2,
        ..ForecastConfig::quick()
    };
    let report = run_forecast(
        &root.join("models"),
        &data,
        &root.join("test"),
        &root.join("table"),
        &cfg,
        &Default::default(),
    )?;
    let rows = report.csv_rows();
    let mut plot = LinePlot::new(
        "Endpoint normal-force error of 5-step forecasts (quick budget)",
        "Domain (0 ID, 1 geometry OOD, 2 physics OOD, 3 combined OOD)",
        "MAE (N)",
    );
    for (name, col) in [("vision", 0), ("visuotactile", 2), ("persistence", 4)] {
        let pts = rows
            .iter()
            .enumerate()
            .map(|(k, r)| (k as f64, r.values[col]))
            .collect();
        plot.series.push(XySeries::new(name, pts));
    }
    println!("domain        | vision F | VT F   | persistence F");
    for r in &rows {
        println!(
            "{:<13} | {:>8.3} | {:>6.3} | {:>8.3}",
            r.domain, r.values[0], r.values[2], r.values[4]
        );
    }
    let path = std::path::Path::new("target/tutorials/03_world_model.svg");
    vtlift_files::write_atomic(path, plot.to_svg().as_bytes())?;
    let mean = |col: usize| rows.iter().map(|r| r.values[col]).sum::<f64>() / rows.len() as f64;
    let (v, vt, p) = (mean(0), mean(2), mean(4));
    println!(
        "mean endpoint MAE: vision {v:.3} N, visuotactile {vt:.3} N, persistence {p:.3} N — {}; {}",
        if vt < v {
            "touch beats vision"
        } else {
            "touch does not beat vision at this budget"
        },
        if p < vt {
            "persistence is hard to beat at the endpoint (the study finds so too)"
        } else {
            "the model beats persistence"
        }
    );
    println!("(`cargo run --release -- reproduce` trains at the study's budget.)");
    println!("wrote {}", path.display());
    Ok(())
}
