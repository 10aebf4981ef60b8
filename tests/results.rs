//! Every published run under `results/` is internally consistent: its tables are what
//! `vtlift tables` rebuilds from its committed per-execution records, byte for byte.
use std::path::Path;
use std::process::Command;

#[test]
fn published_tables_follow_from_their_committed_records() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let mut checked = Vec::new();
    for e in std::fs::read_dir(&root).unwrap().flatten() {
        let dir = e.path();
        if !dir.join("stages.json").exists() || !dir.join("eval/episodes.jsonl").exists() {
            continue;
        }
        let out = std::env::temp_dir().join(format!(
            "vtlift-results-{}-{}",
            dir.file_name().unwrap().to_string_lossy(),
            std::process::id()
        ));
        let o = Command::new(env!("CARGO_BIN_EXE_vtlift"))
            .arg("tables")
            .arg(&dir)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "vtlift tables {}: {}",
            dir.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            dir.join("eval/table1.md").exists(),
            "{}: no Table 1",
            dir.display()
        );
        for t in vtlift_eval::tables::TABLE_NAMES {
            for x in ["md", "csv", "tex"] {
                let kept = dir.join("eval").join(format!("{t}.{x}"));
                if !kept.exists() {
                    continue;
                }
                let built = std::fs::read(out.join(format!("{t}.{x}"))).unwrap();
                assert!(
                    built == std::fs::read(&kept).unwrap(),
                    "{} does not follow from its episodes.jsonl",
                    kept.display()
                );
                checked.push(kept);
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        !checked.is_empty(),
        "no published run under {}",
        root.display()
    );
    println!("checked {} table files", checked.len());
}

#[test]
fn an_unfinished_run_is_not_published() {
    let dir = std::env::temp_dir().join(format!("vtlift-unfinished-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("stages.json"),
        r#"{"preset":"study","stages":[{"name":"collect","wall_s":1.0,"produced":336,"reused":0,"complete":true},{"name":"world models","wall_s":9.0,"produced":2,"reused":0,"complete":false}]}"#,
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vtlift"))
        .arg("publish")
        .arg(&dir)
        .arg("--out")
        .arg(dir.join("pub"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("stage `world models` is not complete"),
        "{err}"
    );
    assert!(
        !dir.join("pub").exists(),
        "nothing written for an unfinished run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
