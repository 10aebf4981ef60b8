//! The study pipeline as a library: a stage-only run does that stage's units and leaves no
//! stage log, reports through the caller's progress handle, and a folder of another preset
//! is refused before any work.
use std::sync::{Arc, Mutex};

use vtlift_eval::pipeline::{self, PipelineError, RunOptions, RunPreset, Stage};
use vtlift_eval::progress::{Event, Progress};
use vtlift_sim::backend::BackendKind;

fn options(out: &std::path::Path, lines: &Arc<Mutex<Vec<String>>>) -> RunOptions {
    let l = lines.clone();
    RunOptions {
        out: out.to_path_buf(),
        engine: BackendKind::Rapier.into(),
        threads: 2,
        progress: Progress::new(move |e| {
            if let Event::Line(s) = e {
                l.lock().unwrap().push(s.to_string())
            }
        }),
        only: Some(Stage::Collect),
        shard: None,
    }
}

#[test]
fn a_stage_only_run_does_its_units_and_reports_through_the_callers_handle() {
    let out = std::env::temp_dir().join(format!("vtlift-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let lines = Arc::new(Mutex::new(Vec::new()));
    let plan = pipeline::plan(RunPreset::Smoke);
    let done = pipeline::run(&plan, &options(&out, &lines)).unwrap();
    assert!(done.is_none(), "a stage-only run has no tables");
    let mcaps = std::fs::read_dir(out.join("data"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "mcap"))
        .count();
    assert_eq!(
        mcaps, 8,
        "the smoke collection is 4 train, 2 val, 2 calibration"
    );
    assert!(
        !out.join("stages.json").exists(),
        "no stage log in a stage-only run"
    );
    assert!(!out.join("models").exists(), "no other stage ran");
    let log = lines.lock().unwrap().join("\n");
    assert!(
        log.contains("== collect\n") && log.contains("== collect: 8 produced, 0 reused"),
        "{log}"
    );
    assert!(
        log.contains("stage collect done; run `vtlift reproduce --preset smoke"),
        "{log}"
    );

    // A folder that another preset made is refused before anything runs.
    std::fs::write(out.join("stages.json"), r#"{"preset":"study","stages":[]}"#).unwrap();
    let e = pipeline::run(&pipeline::plan(RunPreset::Smoke), &options(&out, &lines)).unwrap_err();
    assert!(matches!(e, PipelineError::Setup(_)), "{e:?}");
    assert!(
        e.to_string()
            .contains("made by preset `study`, not `smoke`"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_full_run_logs_its_sitting_before_its_first_stage() {
    let out = std::env::temp_dir().join(format!("vtlift-sitting-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    // `data` is a file: the collect stage fails at once, after the sitting is logged.
    std::fs::write(out.join("data"), "not a folder").unwrap();
    let lines = Arc::new(Mutex::new(Vec::new()));
    let opts = RunOptions {
        only: None,
        ..options(&out, &lines)
    };
    let e = pipeline::run(&pipeline::plan(RunPreset::Smoke), &opts).unwrap_err();
    assert!(
        matches!(e, PipelineError::Stage { ref stage, .. } if stage == "collect"),
        "{e:?}"
    );
    let log: pipeline::StagesFile =
        serde_json::from_str(&std::fs::read_to_string(out.join("stages.json")).unwrap()).unwrap();
    assert_eq!(log.sittings.len(), 1);
    let s = &log.sittings[0];
    assert!(
        s.program.starts_with("vtlift ") && s.finished.is_empty(),
        "{:?}",
        s.program
    );
    assert!(
        s.started_utc.len() == 20 && s.started_utc.ends_with('Z'),
        "{}",
        s.started_utc
    );
    assert_eq!(s.threads, 2);
    let _ = std::fs::remove_dir_all(&out);
}
