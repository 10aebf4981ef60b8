//! Issue 15: random mutations (bit flips, truncations, splices, insertions) of every input
//! format, fed through the real loaders. None may panic, and every error must name the file.
//! Seeded, so a failure names a reproducible case.
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use vtlift_rng::Rng;

/// Cases per format.
const CASES: usize = 600;

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One random mutation of `good`.
fn mutate(good: &[u8], rng: &mut Rng) -> (Vec<u8>, String) {
    let mut b = good.to_vec();
    let n = b.len().max(1);
    match rng.below(5) {
        0 => {
            let flips = 1 + rng.index(4);
            for _ in 0..flips {
                let i = rng.index(n.min(b.len()).max(1));
                if let Some(x) = b.get_mut(i) {
                    *x ^= 1 << rng.below(8);
                }
            }
            (b, format!("{flips} bit flip(s)"))
        }
        1 => {
            let at = rng.index(n);
            b.truncate(at);
            (b, format!("truncated to {at} bytes"))
        }
        2 => {
            // Splice: a chunk of the file copied over another place.
            let len = 1 + rng.index(64.min(n));
            let from = rng.index(n.saturating_sub(len).max(1));
            let to = rng.index(n.saturating_sub(len).max(1));
            let chunk: Vec<u8> = b.iter().skip(from).take(len).copied().collect();
            for (k, c) in chunk.iter().enumerate() {
                if let Some(x) = b.get_mut(to + k) {
                    *x = *c;
                }
            }
            (b, format!("{len} bytes from {from} spliced at {to}"))
        }
        3 => {
            let at = rng.index(n);
            let len = 1 + rng.index(16);
            let junk: Vec<u8> = (0..len).map(|_| rng.below(256) as u8).collect();
            b.splice(at.min(b.len())..at.min(b.len()), junk);
            (b, format!("{len} random bytes inserted at {at}"))
        }
        _ => {
            // A structural byte (digit, quote, comma, brace) replaced by another.
            const BYTES: &[u8] = b"0123456789-.,:\"{}[]eE \n";
            let i = rng.index(n.min(b.len()).max(1));
            let c = BYTES[rng.index(BYTES.len())];
            if let Some(x) = b.get_mut(i) {
                *x = c;
            }
            (b, format!("byte {i} set to {:?}", c as char))
        }
    }
}

/// Runs `load` on `CASES` mutations of `good` written to `path`; asserts no panic and that
/// every error names `file` (the file, or for a sidecar its model folder: a sidecar may
/// point at another file, whose error names that one). Returns (errors, accepted).
fn fuzz<E: std::fmt::Display>(
    name: &str,
    good: &[u8],
    path: &Path,
    seed: u64,
    file: &str,
    load: impl Fn(&Path) -> Result<(), E>,
) -> (usize, usize) {
    load(path).unwrap_or_else(|e| panic!("{name}: the unmutated file must load: {e}"));
    let mut rng = Rng::for_purpose(seed, name);
    let (mut errors, mut accepted) = (0, 0);
    for case in 0..CASES {
        let (bytes, what) = mutate(good, &mut rng);
        std::fs::write(path, &bytes).unwrap();
        let result = catch_unwind(AssertUnwindSafe(|| load(path).map_err(|e| e.to_string())));
        match result {
            Err(_) => panic!("{name} case {case} ({what}): the loader panicked"),
            Ok(Ok(())) => accepted += 1,
            Ok(Err(msg)) => {
                assert!(
                    msg.contains(file),
                    "{name} case {case} ({what}): the error does not name {file}: {msg}"
                );
                errors += 1;
            }
        }
    }
    std::fs::write(path, good).unwrap();
    println!(
        "{name}: {CASES} mutations, {errors} refused with the file named, {accepted} still valid"
    );
    assert!(errors > CASES / 4, "{name}: most mutations must be caught");
    (errors, accepted)
}

#[test]
fn mutated_inputs_never_panic_and_errors_name_the_file() {
    let d = scratch();

    // Condition CSV (the study's first five test rows).
    let csv: String = vtlift_sim::assets::TEST_ENVS_CSV
        .lines()
        .take(6)
        .map(|l| format!("{l}\n"))
        .collect();
    let path = d.join("conditions.csv");
    std::fs::write(&path, &csv).unwrap();
    fuzz(
        "conditions.csv",
        csv.as_bytes(),
        &path,
        1,
        "conditions.csv",
        |p| vtlift_eval::conditions::resolve(p.to_str().unwrap()).map(drop),
    );

    // Residual bank.
    let bank = vtlift_eval::stress::SyntheticSpec::study_like(3)
        .generate()
        .unwrap();
    let path = d.join("bank.json");
    bank.save(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // The full bank is large; fuzz a three-trajectory one so every byte region is hit.
    let small = {
        let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        let mut v = v;
        let t = v["trajectories"].as_array_mut().unwrap();
        t.retain(|t| t["frames"].as_u64().unwrap() >= 93);
        t.truncate(3);
        serde_json::to_vec_pretty(&v).unwrap()
    };
    std::fs::write(&path, &small).unwrap();
    fuzz("bank.json", &small, &path, 2, "bank.json", |p| {
        vtlift_eval::stress::ResidualBank::load(p).map(drop)
    });

    // MCAP recording of one unrendered episode.
    let mut env =
        vtlift_sim::env::LiftEnv::new(vtlift_sim::backend::BackendKind::Rapier, false).unwrap();
    let c = vtlift_sim::condition::study_test_conditions().remove(0);
    let mut p = vtlift_sim::policy::fixed("script").unwrap();
    let ep = vtlift_sim::episode::run_episode(
        &mut env,
        p.as_mut(),
        &c,
        vtlift_sim::episode::RunOptions {
            trajectory: true,
            ..Default::default()
        },
    )
    .unwrap();
    let path = d.join("episode.mcap");
    vtlift_sim::record::write_mcap(ep.trajectory.as_ref().unwrap(), &path).unwrap();
    let mcap = std::fs::read(&path).unwrap();
    fuzz("episode.mcap", &mcap, &path, 3, "episode.mcap", |p| {
        vtlift_sim::record::read_mcap(p).map(drop)
    });

    // safetensors (a small store: header and data regions both get hit).
    let mut ps = vtlift_learning::ParamStore::new();
    ps.add(
        "encoder.fusion.0.weight",
        vtlift_learning::Tensor::from_fn(&[4, 3], |i| i as f32 * 0.25),
    );
    ps.add_buffer(
        "tactile_mean",
        vtlift_learning::Tensor::from_fn(&[6], |i| i as f32),
    );
    let meta = BTreeMap::from([("format".to_string(), "fuzz".to_string())]);
    let path = d.join("weights.safetensors");
    ps.save(&path, &meta).unwrap();
    let st = std::fs::read(&path).unwrap();
    fuzz(
        "weights.safetensors",
        &st,
        &path,
        4,
        "weights.safetensors",
        |p| {
            let mut fresh = ps.clone();
            fresh.load(p).map(drop)
        },
    );

    // model.json of a (freshly initialised) world model.
    let wm_dir = d.join("wm-vt-s0");
    write_world_model(&wm_dir);
    let path = wm_dir.join("model.json");
    let side = std::fs::read(&path).unwrap();
    fuzz("model.json", &side, &path, 5, "wm-vt-s0", |p| {
        vtlift_models::world_model::load_world_model(p).map(drop)
    });

    std::fs::remove_dir_all(&d).unwrap();
}

/// A loadable world-model directory: initial weights and a sidecar describing them.
fn write_world_model(dir: &Path) {
    use vtlift_models::world_model::{Modality, WmConfig};
    std::fs::create_dir_all(dir).unwrap();
    let (_, ps) = vtlift_models::nets::WorldModel::new(0, false);
    ps.save(dir.join("model.safetensors"), &BTreeMap::new())
        .unwrap();
    let (zeros, ones) = (|n: usize| vec![0.0; n], |n: usize| vec![1.0; n]);
    let stats = serde_json::json!({
        "tactile_mean": zeros(6), "tactile_std": ones(6),
        "proprio_mean": zeros(9), "proprio_std": ones(9),
        "height_mean": 0.0, "height_std": 1.0, "reward_mean": 0.0, "reward_std": 1.0,
        "peak_mean": zeros(2), "peak_std": ones(2), "episodes": 1
    });
    let side = serde_json::json!({
        "format": "vtlift-world-model", "version": 1, "modality": Modality::Vt,
        "seed": 0, "config": WmConfig::smoke(), "stats": stats,
        "data": {"dir": "data", "hash": "0", "train_episodes": 1, "val_episodes": 1,
                 "train_windows": 1, "val_windows": 1},
        "params": ps.num_params(), "threads": 1, "updates": 0, "best_epoch": 0,
        "best_val_selection": 0.0, "curve": [], "checkpoint": "model.safetensors"
    });
    std::fs::write(
        dir.join("model.json"),
        serde_json::to_vec_pretty(&side).unwrap(),
    )
    .unwrap();
}
