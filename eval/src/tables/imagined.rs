//! Imagined against executed: each imagined actor (WM-BC, WM-RL) as its world model scored it
//! beside what it did in the simulator, so that an actor that exploits its model shows (a
//! high imagined return, few executed contacts).
//!
//! The imagined scores come from the actors' sidecars (`models/<method>/actor.json`, the final
//! imagined evaluation over every training start) and are kept beside the records as
//! `eval/imagined.json`, so that a published run without its models rebuilds the table.
use std::collections::BTreeMap;
use std::path::Path;

use vtlift_models::imagination::{read_actor_sidecar, ImaginedEval, Stage, SIDECAR};
use vtlift_sim::episode::EpisodeRecord;

use super::{label, study_order};
use crate::pipeline::BoxError;
use crate::report::table::Table;
use crate::report::write_atomic;

type Result<T> = std::result::Result<T, BoxError>;

/// The file of imagined scores beside `episodes.jsonl`.
pub const IMAGINED_FILE: &str = "imagined.json";

/// True for the methods an imagined actor runs (`wm-bc-*`, `wm-rl-*`).
fn is_imagined(method: &str) -> bool {
    method.starts_with("wm-bc-") || method.starts_with("wm-rl-")
}

/// The imagined score of every imagined actor in `records` from `models/<method>/actor.json`:
/// WM-RL's after RL, WM-BC's of its BC actor. An actor without a sidecar is an error (the
/// records name a policy the models folder does not hold).
pub fn imagined_scores(
    records: &[EpisodeRecord],
    models: &Path,
) -> Result<BTreeMap<String, ImaginedEval>> {
    let mut out = BTreeMap::new();
    for r in records.iter().filter(|r| is_imagined(&r.method)) {
        if out.contains_key(&r.method) {
            continue;
        }
        let dir = models.join(&r.method);
        let side = read_actor_sidecar(&dir)?;
        let eval = match side.stage {
            Stage::Rl => side.eval_rl,
            Stage::Bc => side.eval_bc,
        }
        .ok_or_else(|| format!("{}: no imagined evaluation", dir.join(SIDECAR).display()))?;
        out.insert(r.method.clone(), eval);
    }
    Ok(out)
}

/// Imagined and executed outcomes per imagined actor, pooled over the domains it ran.
pub fn imagined_table(records: &[EpisodeRecord], scores: &BTreeMap<String, ImaginedEval>) -> Table {
    let mut t = Table::new(
        "Imagined against executed outcomes of the imagined actors",
        "Imagined: the final evaluation in the actor's own world model over every training start (mean discounted return, height term and force penalty; no bootstrap), the score WM-RL maximises. Executed: the same actor's episodes, pooled over the domains it ran: the share in which a finger touched the box at all (episode peak above 0 N), strict lift, joint success and force violation (%). A high imagined return beside few contacts is an actor that exploits its model.",
        [
            "Method",
            "policy",
            "imagined return",
            "imagined height",
            "imagined force",
            "touched %",
            "L %",
            "J %",
            "V %",
            "n",
        ],
    );
    t.label = "tab:imagined".into();
    // group → method → [touched, lift, joint, violation, n]
    let mut acc: BTreeMap<&str, BTreeMap<&str, [usize; 5]>> = BTreeMap::new();
    for r in records.iter().filter(|r| scores.contains_key(&r.method)) {
        let e = acc
            .entry(r.group.as_str())
            .or_default()
            .entry(r.method.as_str())
            .or_default();
        let o = &r.outcome;
        for (k, v) in [
            o.peak_n > 0.0,
            o.strict_lift,
            o.joint_success,
            o.force_violation,
            true,
        ]
        .into_iter()
        .enumerate()
        {
            e[k] += v as usize;
        }
    }
    let mut groups: Vec<&str> = acc.keys().copied().collect();
    groups.sort_by_key(|g| (study_order(g), g.to_string()));
    for g in groups {
        for (i, (m, e)) in acc[g].iter().enumerate() {
            let s = &scores[*m];
            let pct = |k: usize| format!("{:.1}", 100.0 * e[k] as f64 / e[4] as f64);
            t.push_row([
                if i == 0 { label(g) } else { String::new() },
                m.to_string(),
                format!("{:+.3}", s.discounted_return),
                format!("{:.3}", s.height),
                format!("{:.3}", s.force),
                pct(0),
                pct(1),
                pct(2),
                pct(3),
                e[4].to_string(),
            ]);
        }
    }
    t
}

/// Writes `imagined.{md,csv,tex}` and `imagined.json` into `out` when the records hold
/// imagined actors: the scores from `run_dir/models` when it exists, else from
/// `run_dir/eval/imagined.json` (a published run). Returns whether it wrote anything.
pub fn write_imagined(records: &[EpisodeRecord], run_dir: &Path, out: &Path) -> Result<bool> {
    if !records.iter().any(|r| is_imagined(&r.method)) {
        return Ok(false);
    }
    let models = run_dir.join("models");
    let kept = run_dir.join("eval").join(IMAGINED_FILE);
    let scores = if models.is_dir() {
        imagined_scores(records, &models)?
    } else if kept.is_file() {
        let text = std::fs::read_to_string(&kept)
            .map_err(|e| format!("reading {}: {e}", kept.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", kept.display()))?
    } else {
        return Ok(false);
    };
    let json = serde_json::to_string_pretty(&scores).expect("scores serialise") + "\n";
    write_atomic(out.join(IMAGINED_FILE), json.as_bytes())?;
    let t = imagined_table(records, &scores);
    write_atomic(out.join("imagined.md"), t.to_markdown().as_bytes())?;
    write_atomic(out.join("imagined.csv"), t.to_csv().as_bytes())?;
    write_atomic(out.join("imagined.tex"), t.to_latex().as_bytes())?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vtlift_sim::condition::study_test_conditions;
    use vtlift_sim::protocol::outcome::Outcome;

    fn record(method: &str, index: usize, peak_n: f64, lift: bool) -> EpisodeRecord {
        let c = study_test_conditions()[index].clone();
        EpisodeRecord {
            method: method.into(),
            group: method.rfind("-s").map_or(method, |i| &method[..i]).into(),
            domain: c.domain,
            index: c.index,
            seed: c.seed,
            episode_id: c.episode_id.clone(),
            geometry: c.geometry.clone(),
            backend: "rapier".into(),
            outcome: Outcome {
                strict_lift: lift,
                joint_success: lift && peak_n <= 8.0,
                force_violation: peak_n > 8.0,
                peak_n,
                setup_peak_n: 0.0,
                intervention_peak_n: peak_n,
                lower_peak_n: 0.0,
                strict_longest: if lift { 10 } else { 0 },
                max_height_m: 0.0,
                bilateral_contact_at_takeover: false,
                native_success: false,
                native_return: 0.0,
            },
            guard_interventions: 0,
            model_fallbacks: 0,
            params: c,
            trajectory_hash: String::new(),
            provenance: None,
        }
    }

    fn score(ret: f64) -> ImaginedEval {
        ImaginedEval {
            discounted_return: ret,
            height: 0.5,
            force: 0.04,
            action_cost: 0.0,
            rows: 10,
        }
    }

    #[test]
    fn an_actor_that_never_touches_the_box_shows_beside_its_imagined_return() {
        let mut records = Vec::new();
        for i in 0..4 {
            // s0 touches in every episode and lifts in half; s1 never touches.
            records.push(record("wm-rl-v-s0", i, 5.0, i % 2 == 0));
            records.push(record("wm-rl-v-s1", i, 0.0, false));
            records.push(record("ffb", i, 9.0, true));
        }
        let scores = BTreeMap::from([
            ("wm-rl-v-s0".to_string(), score(2.0)),
            ("wm-rl-v-s1".to_string(), score(2.2)),
        ]);
        let md = imagined_table(&records, &scores).to_markdown();
        let rows: Vec<&str> = md.lines().filter(|l| l.contains("wm-rl-v-s")).collect();
        assert_eq!(rows.len(), 2, "{md}");
        fn cells(r: &str) -> Vec<&str> {
            r.split('|').map(str::trim).collect()
        }
        let (a, b) = (cells(rows[0]), cells(rows[1]));
        // | Method | policy | return | height | force | touched | L | J | V | n |
        assert_eq!(
            &a[2..11],
            [
                "wm-rl-v-s0",
                "+2.000",
                "0.500",
                "0.040",
                "100.0",
                "50.0",
                "50.0",
                "0.0",
                "4"
            ]
        );
        assert_eq!(
            &b[2..11],
            [
                "wm-rl-v-s1",
                "+2.200",
                "0.500",
                "0.040",
                "0.0",
                "0.0",
                "0.0",
                "0.0",
                "4"
            ]
        );
        assert!(!md.contains("ffb"), "only imagined actors: {md}");
    }

    #[test]
    fn a_published_run_rebuilds_the_table_from_its_kept_scores() {
        let dir = std::env::temp_dir().join(format!("vtlift-imagined-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("eval")).unwrap();
        let records: Vec<EpisodeRecord> = (0..3)
            .map(|i| record("wm-bc-vt-s2", i, 1.0, true))
            .collect();
        // No models and no kept scores: nothing to write.
        assert!(!write_imagined(&records, &dir, &dir.join("eval")).unwrap());
        let scores = BTreeMap::from([("wm-bc-vt-s2".to_string(), score(0.7))]);
        std::fs::write(
            dir.join("eval").join(IMAGINED_FILE),
            serde_json::to_string(&scores).unwrap(),
        )
        .unwrap();
        let out = dir.join("out");
        assert!(write_imagined(&records, &dir, &out).unwrap());
        let md = std::fs::read_to_string(out.join("imagined.md")).unwrap();
        assert!(md.contains("| WM-BC VT | wm-bc-vt-s2 | +0.700 |"), "{md}");
        let kept: BTreeMap<String, ImaginedEval> =
            serde_json::from_str(&std::fs::read_to_string(out.join(IMAGINED_FILE)).unwrap())
                .unwrap();
        assert_eq!(kept, scores);
        // A models folder without the actor's sidecar is an error naming the file.
        std::fs::create_dir_all(dir.join("models")).unwrap();
        let e = write_imagined(&records, &dir, &out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("wm-bc-vt-s2") && e.contains(SIDECAR), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
