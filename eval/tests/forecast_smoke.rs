//! End to end at smoke size: collect one training, validation and calibration episode,
//! train a visuotactile and a vision world model (smoke preset), and run the forecast
//! evaluation on one test condition per domain; checks the Table 2 outputs.

use std::path::Path;

use vtlift_eval::forecast::{run_forecast, ForecastConfig};
use vtlift_models::data::{Dataset, LoadOptions};
use vtlift_models::world_model::{
    load_world_model, save_world_model, train_world_model, Modality, TrainOptions, WmConfig,
};
use vtlift_sim::backend::BackendKind;

fn train(data: &Dataset, modality: Modality, out: &Path) {
    let opts = TrainOptions {
        modality,
        seed: 0,
        config: WmConfig::smoke(),
        threads: 2,
        profile_updates: None,
    };
    let t = train_world_model(data, &opts, &mut |_| {}).unwrap();
    save_world_model(out, &t).unwrap();
}

#[test]
fn collect_train_forecast_smoke() {
    let root = std::env::temp_dir().join(format!("vtlift-forecast-smoke-{}", std::process::id()));
    let data = root.join("data");
    let all = vtlift_sim::condition::study_collection_conditions();
    let conds: Vec<_> = ["train", "val", "calibration"]
        .iter()
        .map(|s| all.iter().find(|c| c.split == *s).unwrap().clone())
        .collect();
    vtlift_eval::collect::collect(
        &conds,
        &data,
        BackendKind::Rapier,
        2,
        &Default::default(),
        false,
        None,
    )
    .unwrap();
    let ds = Dataset::load_dir(&data, &LoadOptions::default()).unwrap();
    assert_eq!(ds.len(), 3);
    let models = root.join("models");
    train(&ds, Modality::Vt, &models.join("vt-s0"));
    train(&ds, Modality::V, &models.join("v-s0"));
    assert!(
        load_world_model(&models.join("v-s0"))
            .unwrap()
            .wm
            .vision_only
    );

    let cfg = ForecastConfig {
        per_domain: Some(1),
        max_calibration: Some(1),
        threads: 2,
        ..ForecastConfig::smoke()
    };
    let out = root.join("table");
    let report = run_forecast(
        &models,
        &data,
        &root.join("test"),
        &out,
        &cfg,
        &Default::default(),
    )
    .unwrap();
    assert_eq!(report.models.len(), 2);
    assert_eq!(report.calibration_episodes, 1);
    assert_eq!(report.episodes.len(), 4, "one test condition per domain");
    let csv = std::fs::read_to_string(out.join("table2.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "domain,vision_endpoint_mae_n,vision_peak_mae_n,vt_endpoint_mae_n,vt_peak_mae_n,persistence_endpoint_mae_n,persistence_peak_mae_n,shuffled_endpoint_mae_n,shuffled_peak_mae_n,vt_joint_coverage"
    );
    let rows: Vec<&str> = lines.collect();
    let domains: Vec<&str> = rows.iter().map(|r| r.split(',').next().unwrap()).collect();
    assert_eq!(
        domains,
        ["id", "geometry_ood", "physics_ood", "combined_ood"]
    );
    for r in &rows {
        let v: Vec<f64> = r.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 9);
        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{r}");
        // One calibration episode: the radii are infinite and everything is covered.
        assert_eq!(v[8], 100.0);
    }
    // A smoke evaluation is not comparable with the study: its columns are left out of the
    // main table (issue 24), and the title says why.
    let md = std::fs::read_to_string(out.join("table2.md")).unwrap();
    assert!(md.contains("not comparable with the study"), "{md}");
    let main = md.split("MAE with 95%").next().unwrap();
    for study in ["0.939/2.567", "0.189/0.448", "0.106/0.444", "0.772/1.690"] {
        assert!(
            !main.contains(study),
            "study number {study} beside a smoke run"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("forecast.json")).unwrap()).unwrap();
    assert_eq!(
        json["domains"].as_array().unwrap().len(),
        5,
        "four domains and all"
    );
    // The test trajectories are cached: a second run records nothing and agrees exactly.
    let again = run_forecast(
        &models,
        &data,
        &root.join("test"),
        &out,
        &cfg,
        &Default::default(),
    )
    .unwrap();
    assert_eq!(again.domains, report.domains);
    std::fs::remove_dir_all(&root).unwrap();
}
