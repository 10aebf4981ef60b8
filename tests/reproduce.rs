//! `vtlift reproduce --preset smoke` end to end, as a user runs it: every stage produces its
//! outputs, a rerun reuses them, and the tables are computed from `eval/episodes.jsonl` (one
//! edited record changes Table 1).
use std::path::{Path, PathBuf};
use std::process::Command;

fn reproduce(out: &Path) -> (String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_vtlift"))
        .args(["reproduce", "--preset", "smoke", "--quiet", "--out"])
        .arg(out)
        .output()
        .expect("run vtlift");
    let (so, se) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(o.status.success(), "vtlift reproduce failed:\n{se}");
    (so, se)
}

/// The `| FFB | …` row of a Table 1 in Markdown (the smoke preset shows no study rows).
fn ffb_row(table: &str) -> String {
    table
        .lines()
        .find(|l| l.starts_with("| FFB |"))
        .unwrap_or_else(|| panic!("no FFB row in\n{table}"))
        .to_string()
}

#[test]
fn smoke_preset_runs_every_stage_and_tables_follow_the_records() {
    let out: PathBuf =
        std::env::temp_dir().join(format!("vtlift-reproduce-smoke-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (summary, log) = reproduce(&out);

    // Every stage's outputs.
    assert!(out.join("data/train_0000.mcap").exists());
    for m in ["v", "vt"] {
        for s in 0..3 {
            for (dir, file) in [
                (format!("wm-{m}-s{s}"), "model.json"),
                (format!("wm-bc-{m}-s{s}"), "actor.json"),
                (format!("wm-rl-{m}-s{s}"), "actor.json"),
                (format!("bc-{m}-s{s}"), "reactive.json"),
                (format!("iql-{m}-s{s}"), "reactive.json"),
            ] {
                let p = out.join("models").join(&dir).join(file);
                assert!(p.exists(), "missing {}", p.display());
            }
        }
    }
    let episodes = out.join("eval/episodes.jsonl");
    let text = std::fs::read_to_string(&episodes).unwrap();
    // 34 policies on one condition per domain.
    assert_eq!(text.lines().count(), 34 * 4);
    for f in [
        "eval/table1.md",
        "eval/contrasts.csv",
        "forecast/table2.csv",
        "summary.md",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    for stage in [
        "collect",
        "world models",
        "imagined actors",
        "reactive BC + IQL",
        "branches",
        "stress",
    ] {
        assert!(summary.contains(&format!("| {stage} |")), "{summary}");
    }
    for f in [
        "branches/figure2.svg",
        "branches/summary.json",
        "stress/stress_table.md",
        "stress_bank.json",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    assert!(summary.contains("## Table 2") && summary.contains("WM-RL VT − IQL VT"));
    // Issue 24: a smoke run says it is not evidence and shows no study numbers.
    assert!(summary.contains("NOT EVIDENCE"), "{summary}");
    assert!(!summary.contains("| study |"), "{summary}");
    assert!(
        !log.contains("finished earlier"),
        "nothing to reuse on a fresh run:\n{log}"
    );
    // Issue 19: the run's report and one explorer page of all its method groups.
    let report = std::fs::read_to_string(out.join("report/index.html")).unwrap();
    assert!(report.contains("<h2>Table 1</h2>") && report.contains("class=\"explorer\""));
    let pages: Vec<_> = std::fs::read_dir(out.join("report/episodes"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(pages.len(), 1);
    let page = std::fs::read_to_string(pages[0].path()).unwrap();
    assert!(
        !page.contains("re-run differs"),
        "re-runs reproduce the records"
    );
    assert!(page.contains("\"Model+guard\"") && page.contains("\"WM-RL VT\""));

    // Issue 22: the run published as a folder to commit; its tables rebuild from its
    // records, its README names the program and this sitting.
    let publ = out.with_extension("published");
    let _ = std::fs::remove_dir_all(&publ);
    let vt = |args: &[&std::ffi::OsStr]| {
        let o = Command::new(env!("CARGO_BIN_EXE_vtlift"))
            .args(args)
            .output()
            .expect("run vtlift");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    vt(&[
        "publish".as_ref(),
        out.as_os_str(),
        "--out".as_ref(),
        publ.as_os_str(),
    ]);
    let readme = std::fs::read_to_string(publ.join("README.md")).unwrap();
    assert!(
        readme.contains("136 executions") && readme.contains("## Sittings"),
        "{readme}"
    );
    assert!(readme.contains("(git "), "{readme}");
    for f in [
        "eval/episodes.jsonl",
        "eval/table1.md",
        "forecast/table2.md",
        "branches/figure2.svg",
        "stress/stress_table.md",
        "report/index.html",
    ] {
        assert!(publ.join(f).exists(), "published folder lacks {f}");
    }
    let rebuilt = out.with_extension("rebuilt");
    vt(&[
        "tables".as_ref(),
        publ.as_os_str(),
        "--out".as_ref(),
        rebuilt.as_os_str(),
    ]);
    for f in ["table1.md", "contrasts.csv", "seeds.tex"] {
        assert_eq!(
            std::fs::read(rebuilt.join(f)).unwrap(),
            std::fs::read(publ.join("eval").join(f)).unwrap(),
            "{f}"
        );
    }
    let _ = std::fs::remove_dir_all(&publ);
    let _ = std::fs::remove_dir_all(&rebuilt);

    // Flip the joint success of FFB on the ID condition in the records.
    let table_before = std::fs::read_to_string(out.join("eval/table1.md")).unwrap();
    let mut edited = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            if v["method"] == "ffb" && v["episode_id"].as_str().unwrap().starts_with("id_") {
                let j = v["joint_success"].as_bool().unwrap();
                v["joint_success"] = serde_json::Value::Bool(!j);
                edited += 1;
            }
            serde_json::to_string(&v).unwrap()
        })
        .collect();
    assert_eq!(edited, 1);
    std::fs::write(&episodes, lines.join("\n") + "\n").unwrap();

    // The rerun reuses every stage and rebuilds the tables from the edited records.
    let (_, log2) = reproduce(&out);
    assert_eq!(log2.matches("finished earlier").count(), 8, "{log2}");
    let table_after = std::fs::read_to_string(out.join("eval/table1.md")).unwrap();
    let (before, after) = (ffb_row(&table_before), ffb_row(&table_after));
    assert_ne!(before, after, "Table 1 did not follow the edited record");
    // | Method | n | ID | …
    let id_cell = |row: &str| row.split('|').nth(3).unwrap().trim().to_string();
    let j = |cell: &str| cell.split('/').next().unwrap().parse::<f64>().unwrap();
    assert_eq!((j(&id_cell(&before)) - j(&id_cell(&after))).abs(), 100.0);

    // Issue 15: a deleted model is noticed although `stages.json` says done; only it is
    // trained again, to the same bytes, so the stages that read it stay valid.
    let ckpt = out.join("models/wm-vt-s0/model.safetensors");
    let bytes = std::fs::read(&ckpt).unwrap();
    std::fs::remove_file(&ckpt).unwrap();
    let (_, log3) = reproduce(&out);
    assert!(
        log3.contains("world models: running again (models/wm-vt-s0/model.safetensors is missing)"),
        "{log3}"
    );
    assert!(
        log3.contains("world models: 1 produced, 5 reused"),
        "{log3}"
    );
    assert_eq!(log3.matches("finished earlier").count(), 7, "{log3}");
    assert!(
        std::fs::read(&ckpt).unwrap() == bytes,
        "retraining is deterministic"
    );

    // A stage log from before recordings were logged by content (hash scheme 1: every file
    // by its bytes, no input names) is upgraded in place: every stage is reused and the log
    // becomes the one this build writes.
    let log_path = out.join("stages.json");
    let current: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&log_path).unwrap()).unwrap();
    std::fs::write(&log_path, first_scheme(&out, &current)).unwrap();
    let (_, log4) = reproduce(&out);
    assert_eq!(log4.matches("finished earlier").count(), 8, "{log4}");
    let upgraded: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&log_path).unwrap()).unwrap();
    assert_eq!(upgraded["stages"], current["stages"]);
    assert_eq!(upgraded["hashes"], current["hashes"]);
    assert!(upgraded.get("converted").is_none(), "{upgraded}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `stages.json` as hash scheme 1 wrote it: recordings by their file hash, each stage's
/// inputs digest over those, no `inputs` names, no `hashes`.
fn first_scheme(out: &Path, log: &serde_json::Value) -> String {
    let mut old = log.clone();
    old.as_object_mut().unwrap().remove("hashes");
    let stages = old["stages"].as_array_mut().unwrap();
    for s in stages.iter_mut() {
        for f in s["outputs"].as_array_mut().unwrap() {
            let path = f["path"].as_str().unwrap().to_string();
            if path.ends_with(".mcap") {
                f["sha256"] = vtlift_files::sha256_file(out.join(path)).unwrap().into();
            }
        }
    }
    let outputs: Vec<(String, Vec<(String, String)>)> = stages
        .iter()
        .map(|s| {
            let files = s["outputs"].as_array().unwrap().iter();
            let files = files.map(|f| {
                (
                    f["path"].as_str().unwrap().into(),
                    f["sha256"].as_str().unwrap().into(),
                )
            });
            (s["name"].as_str().unwrap().into(), files.collect())
        })
        .collect();
    for s in stages.iter_mut() {
        let mut text = String::new();
        for n in s["inputs"].as_array().expect("a scheme 2 log names inputs") {
            let n = n.as_str().unwrap();
            let files = outputs
                .iter()
                .find(|(m, _)| m == n)
                .map(|(_, f)| f.as_slice());
            for (p, h) in files.unwrap_or(&[]) {
                text += &format!("{n}\t{p}\t{h}\n");
            }
        }
        s["inputs_sha256"] = vtlift_files::sha256_hex(text.as_bytes()).into();
        s.as_object_mut().unwrap().remove("inputs");
    }
    serde_json::to_string_pretty(&old).unwrap()
}
