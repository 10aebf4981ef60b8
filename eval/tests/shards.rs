//! Shards (`--shard I/N`): disjoint parts of a stage that run into one folder; an unsharded
//! run afterwards merges them into the same bytes a single run writes, whatever order the
//! shards ran in.
use std::path::{Path, PathBuf};
use vtlift_eval::runner::{self, RunConfig, Shard};
use vtlift_sim::backend::BackendKind;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-shards-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cfg(out: &Path, shard: Option<Shard>) -> RunConfig {
    RunConfig {
        threads: 2,
        shard,
        ..RunConfig::new(BackendKind::Rapier, out)
    }
}

#[test]
fn shards_in_any_order_merge_to_the_bytes_of_one_run() {
    let methods = vtlift_eval::methods::resolve("ffb,reactive").unwrap();
    let conds = vtlift_eval::conditions::resolve("study-test:id").unwrap()[..3].to_vec();
    let one = scratch("one");
    runner::run_protocol(&methods, &conds, &cfg(&one, None)).unwrap();
    let want = std::fs::read(one.join("episodes.jsonl")).unwrap();
    for order in [[0, 1, 2], [2, 0, 1]] {
        let out = scratch(&format!("order-{}", order[0]));
        let mut seen = 0;
        for i in order {
            let part = runner::run_protocol(
                &methods,
                &conds,
                &cfg(&out, Some(Shard::new(i, 3).unwrap())),
            )
            .unwrap();
            seen += part.len();
            assert!(
                !out.join("episodes.jsonl").exists(),
                "a shard wrote the merged file"
            );
        }
        assert_eq!(
            seen,
            methods.len() * conds.len(),
            "the shards cover every execution once"
        );
        // The merge reuses every record and writes the same bytes.
        let (_, reuse) = runner::run_protocol_counted(&methods, &conds, &cfg(&out, None)).unwrap();
        assert_eq!((reuse.reused, reuse.new), (6, 0));
        assert_eq!(std::fs::read(out.join("episodes.jsonl")).unwrap(), want);
        std::fs::remove_dir_all(&out).unwrap();
    }
    std::fs::remove_dir_all(&one).unwrap();
}

#[test]
fn collect_shards_merge_to_one_collection_list() {
    let conds = vtlift_eval::conditions::resolve("study-train").unwrap()[..3].to_vec();
    let one = scratch("collect-one");
    vtlift_eval::collect::collect(
        &conds,
        &one,
        BackendKind::Rapier,
        2,
        &Default::default(),
        false,
        None,
    )
    .unwrap();
    let out = scratch("collect-sharded");
    for i in [1, 0] {
        let s = Some(Shard::new(i, 2).unwrap());
        let part = vtlift_eval::collect::collect(
            &conds,
            &out,
            BackendKind::Rapier,
            2,
            &Default::default(),
            false,
            s,
        )
        .unwrap();
        assert_eq!(part.len(), if i == 0 { 2 } else { 1 });
    }
    assert!(!out.join("collection.jsonl").exists());
    vtlift_eval::collect::collect(
        &conds,
        &out,
        BackendKind::Rapier,
        2,
        &Default::default(),
        false,
        None,
    )
    .unwrap();
    assert_eq!(
        std::fs::read(one.join("collection.jsonl")).unwrap(),
        std::fs::read(out.join("collection.jsonl")).unwrap()
    );
    for c in &conds {
        let p = |d: &Path| vtlift_eval::collect::recording_path(d, c);
        assert_eq!(
            std::fs::read(p(&one)).unwrap(),
            std::fs::read(p(&out)).unwrap(),
            "{}",
            c.episode_id
        );
    }
    std::fs::remove_dir_all(&one).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}
