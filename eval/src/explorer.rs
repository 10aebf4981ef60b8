//! The episode explorer: one self-contained HTML page (inline JS and CSS, no network) that
//! plays recorded episodes side by side — the policy's camera frame, a teaching close-up with
//! each finger's force on the box as arrows, per-finger normal and friction forces at every
//! 0.002 s substep against the force budget with the protocol's phases and the running peak,
//! the box height against the strict-lift threshold, the two controlled actions (with the
//! reactive base's replies beside a learned policy), the selector's candidates — under one
//! time slider. Paired pages ([`paired_page`], [`engines_page`]) draw each episode's partner
//! (the same condition on the other engine) faded beneath it.
//!
//! Opening the page with `?selftest` runs a built-in check (every canvas drew, moving the
//! slider to step 100 moves the cursor and changes the frame, no script error) and writes
//! its verdict into an element `id="selftest"`: `pass` or `fail: <what failed>`.
use crate::frames::{png_bytes, png_rgb};
use crate::Error;
use serde_json::{json, Value};
use vtlift_sim::episode::{EpisodeRecord, Trajectory};
use vtlift_sim::protocol::{phase, FORCE_BUDGET_N, LIFT_HEIGHT_M};
use vtlift_sim::view::TEACHING_SIZE;

/// One episode on the page: a label (e.g. the method), its trajectory (rendered, with
/// substeps) and its record (outcomes).
pub struct ExplorerEpisode<'a> {
    /// Heading of the episode's panel.
    pub label: String,
    /// The recorded trajectory (observations with camera images, substep forces, actions).
    pub trajectory: &'a Trajectory,
    /// Its outcomes.
    pub record: &'a EpisodeRecord,
    /// Another episode of the page (by index) whose forces and height this one's charts draw
    /// faded beneath its own: the same condition on the other engine, say.
    pub ghost: Option<usize>,
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// Rounds for the page (forces to mN, heights to 0.1 mm): keeps it small.
fn r(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

fn episode_json(e: &ExplorerEpisode<'_>) -> Result<Value, Error> {
    let t = e.trajectory;
    let frames = t
        .observations
        .iter()
        .map(|o| {
            o.rgb
                .as_deref()
                .ok_or_else(|| {
                    Error::Page(format!(
                        "{}: observation {} has no camera image",
                        e.label, o.i
                    ))
                })
                .and_then(png_bytes)
                .map(|png| base64(&png))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let teach = t
        .teaching_frames
        .iter()
        .map(|rgb| png_rgb(rgb, TEACHING_SIZE, TEACHING_SIZE).map(|png| base64(&png)))
        .collect::<Result<Vec<_>, _>>()?;
    // Per substep: [F1 normal, F1 t1, F1 t2, F2 normal, F2 t1, F2 t2] as six series.
    let mut forces: [Vec<f64>; 6] = Default::default();
    for step in &t.substeps {
        for s in step {
            for (k, series) in forces.iter_mut().enumerate() {
                series.push(r(s.tactile[k], 3));
            }
        }
    }
    let [f1, f1t1, f1t2, f2, f2t1, f2t2] = forces;
    // The shadow policy's replies on the action grid (null where it was not asked).
    let mut shadow = [vec![None; t.actions.len()], vec![None; t.actions.len()]];
    for (step, a) in &t.shadow_actions {
        for k in 0..2 {
            if let Some(slot) = shadow[k].get_mut(*step) {
                *slot = Some(r(a[k], 3));
            }
        }
    }
    // Selector decisions: [t, [[worst peak, 5-step height, feasible], …], chosen, fallback].
    let decisions: Vec<Value> = t
        .decisions
        .iter()
        .map(|(step, d)| {
            let cands: Vec<Value> = d["candidates"]
                .as_array()
                .map(|v| {
                    v.iter()
                        .map(|c| {
                            json!([
                                r(c["worst_peak_n"].as_f64().unwrap_or(f64::NAN), 2),
                                r(c["height_m"].as_f64().unwrap_or(f64::NAN), 4),
                                c["feasible"].as_bool().unwrap_or(false)
                            ])
                        })
                        .collect()
                })
                .unwrap_or_default();
            json!([step, cands, d["chosen"], d["fallback"]])
        })
        .collect();
    let o = &e.record.outcome;
    let c = &t.condition;
    Ok(json!({
        "decisions": decisions,
        "label": e.label,
        "frames": frames,
        "f1": f1,
        "f2": f2,
        "f1t1": f1t1,
        "f1t2": f1t2,
        "f2t1": f2t1,
        "f2t2": f2t2,
        "teach": teach,
        "teach_size": TEACHING_SIZE,
        "shadow": (!t.shadow_actions.is_empty()).then(|| json!({"vertical": shadow[0], "gripper": shadow[1]})),
        "ghost": e.ghost,
        "substeps": t.substeps.first().map_or(0, |s| s.len()),
        "height": t.observations.iter().map(|o| r(o.height, 4)).collect::<Vec<_>>(),
        "vertical": t.actions.iter().map(|a| r(a[2], 3)).collect::<Vec<_>>(),
        "gripper": t.actions.iter().map(|a| r(a[6], 3)).collect::<Vec<_>>(),
        "phase": (0..t.actions.len()).map(phase).collect::<Vec<_>>(),
        "budget": c.force_budget,
        "outcome": format!(
            "joint success {} · strict lift {} · force violation {} · peak {:.2} N · max height {:.3} m",
            yes(o.joint_success), yes(o.strict_lift), yes(o.force_violation), o.peak_n, o.max_height_m
        ),
        "condition": format!(
            "{} ({}): {}, {:.2} kg, μ {:.2}, cap {:.0} N, grip rate {:.2}",
            c.episode_id, t.backend, c.geometry, c.mass, c.friction, c.actuator_cap, c.grip_rate
        ),
    }))
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// The page for `episodes` (at least one, all rendered with substeps), titled `title`.
pub fn explorer_html(title: &str, episodes: &[ExplorerEpisode<'_>]) -> Result<String, Error> {
    if episodes.is_empty() {
        return Err(Error::Page(
            "the explorer needs at least one episode".into(),
        ));
    }
    if let Some(e) = episodes
        .iter()
        .find(|e| e.ghost.is_some_and(|g| g >= episodes.len()))
    {
        return Err(Error::Page(format!(
            "{}: its ghost episode is not on the page",
            e.label
        )));
    }
    let data: Vec<Value> = episodes
        .iter()
        .map(episode_json)
        .collect::<Result<_, _>>()?;
    let page = json!({
        "title": title,
        "lift_m": LIFT_HEIGHT_M,
        "budget_default": FORCE_BUDGET_N,
        "arrow_m_per_n": vtlift_sim::view::ARROW_M_PER_N,
        "friction_arrow_m_per_n": vtlift_sim::view::FRICTION_ARROW_M_PER_N,
        "shadow_label": SHADOW_LABEL,
        "phases": ["approach", "grasp", "probe", "lift", "hold", "lowering"],
        "episodes": data,
    });
    // `</` cannot appear inside the script element.
    let data = serde_json::to_string(&page)
        .map_err(|e| Error::Page(e.to_string()))?
        .replace("</", "<\\/");
    Ok(TEMPLATE
        .replace("{{TITLE}}", &crate::report::html::escape(title))
        .replace("{{DATA}}", &data))
}

const TEMPLATE: &str = include_str!("explorer.html");

/// What a page calls [`vtlift_sim::episode::Trajectory::shadow_actions`]: the fixed reactive
/// controller asked in the learned policy's states.
pub const SHADOW_LABEL: &str = "reactive base in the same state";

/// Runs `policy` on `condition` as an explorer page shows it: with its trajectory, the camera,
/// the teaching close-up and, for a learned policy (group neither fixed nor model-assisted),
/// the reactive base asked in the same states ([`SHADOW_LABEL`]).
pub fn run_for_page(
    env: &mut vtlift_sim::env::LiftEnv,
    policy: &mut dyn vtlift_sim::policy::Policy,
    condition: &vtlift_sim::condition::Condition,
    group: &str,
) -> Result<vtlift_sim::episode::Episode, Error> {
    use vtlift_sim::policy;
    let learned = !policy::FIXED_METHODS.contains(&group) && !group.starts_with("model");
    let mut shadow = learned.then(|| policy::fixed("reactive").expect("a fixed controller"));
    let opts = vtlift_sim::episode::RunOptions {
        trajectory: true,
        teaching_view: true,
        group: Some(group.to_string()),
        shadow: shadow.as_deref_mut().map(|p| p as &mut dyn policy::Policy),
        ..Default::default()
    };
    Ok(vtlift_sim::episode::run_episode(
        env, policy, condition, opts,
    )?)
}

/// Every method of `methods` on `condition` on both engines — rapier with `rapier`'s settings
/// and MuJoCo with robosuite's scene — as one [`paired_page`]: each method's rapier and MuJoCo
/// runs side by side, each drawing the other's forces and height faded beneath its own.
pub fn engines_page(
    title: &str,
    methods: &[crate::methods::Method],
    condition: &vtlift_sim::condition::Condition,
    rapier: &vtlift_sim::backend::rapier::RapierParams,
) -> Result<String, Error> {
    use vtlift_sim::backend::{BackendKind, Engine};
    let engines = [
        Engine {
            kind: BackendKind::Rapier,
            rapier: rapier.clone(),
        },
        Engine::from(BackendKind::Mujoco),
    ];
    let mut envs = engines
        .iter()
        .map(|e| vtlift_sim::env::LiftEnv::new(e.clone(), true))
        .collect::<Result<Vec<_>, _>>()?;
    let mut runs = Vec::new();
    for m in methods {
        for (env, e) in envs.iter_mut().zip(&engines) {
            let mut p = m.policy()?;
            let ep = run_for_page(env, p.as_mut(), condition, &m.group)?;
            let label = format!("{} ({})", crate::tables::label(&m.group), e.kind.name());
            runs.push((label, ep));
        }
    }
    paired_page(title, &runs)
}

/// [`explorer_html`] of labelled episodes run with `trajectory: true` (an episode without
/// its trajectory is an error naming it).
pub fn episodes_page(
    title: &str,
    runs: &[(String, vtlift_sim::episode::Episode)],
) -> Result<String, Error> {
    page_of(title, runs, false)
}

/// [`episodes_page`] of pairs — runs 2k and 2k + 1 are the same policy and condition on two
/// engines — each drawing its partner's forces and height faded beneath its own.
pub fn paired_page(
    title: &str,
    runs: &[(String, vtlift_sim::episode::Episode)],
) -> Result<String, Error> {
    if runs.len() % 2 == 1 {
        return Err(Error::Page(format!("{} runs cannot be paired", runs.len())));
    }
    page_of(title, runs, true)
}

fn page_of(
    title: &str,
    runs: &[(String, vtlift_sim::episode::Episode)],
    paired: bool,
) -> Result<String, Error> {
    let eps = runs
        .iter()
        .enumerate()
        .map(|(k, (label, e))| {
            Ok(ExplorerEpisode {
                ghost: paired.then_some(k ^ 1),
                label: label.clone(),
                trajectory: e.trajectory.as_ref().ok_or_else(|| {
                    Error::Page(format!(
                        "{label}: the episode was run without its trajectory"
                    ))
                })?,
                record: &e.record,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    explorer_html(title, &eps)
}

/// Writes `RUN_DIR/report/index.html` for a `vtlift reproduce` (or `vtlift eval`) folder: the
/// run's `summary.md` (or, for an eval folder, its Table 1 and contrasts) as one page, and
/// explorer pages `report/episodes/<episode_id>.html` for the `n` conditions on which the
/// run's methods disagree most in joint success — one policy per method group, re-run with
/// the camera on from `RUN_DIR/models`. A re-run whose trajectory differs from its stored
/// record is labelled so on the page. Returns the report's path.
pub fn write_run_report(
    run_dir: &std::path::Path,
    backend: impl Into<vtlift_sim::backend::Engine>,
    n: usize,
) -> Result<std::path::PathBuf, Error> {
    use std::collections::BTreeMap;
    let read = |p: std::path::PathBuf| std::fs::read_to_string(&p).ok();
    let (eval_dir, body) = match read(run_dir.join("summary.md")) {
        Some(s) => (run_dir.join("eval"), s),
        None => {
            let t1 = read(run_dir.join("table1.md")).ok_or_else(|| {
                Error::Page(format!(
                    "{}: neither summary.md (a reproduce folder) nor table1.md (an eval folder)",
                    run_dir.display()
                ))
            })?;
            let t3 = read(run_dir.join("contrasts.md")).unwrap_or_default();
            (
                run_dir.to_path_buf(),
                format!("# vtlift eval {}\n\n{t1}\n\n{t3}\n", run_dir.display()),
            )
        }
    };
    let records = crate::runner::read_episodes(&eval_dir.join("episodes.jsonl"))?;
    // One policy per group, in record order.
    let mut methods: Vec<String> = Vec::new();
    let mut groups: Vec<String> = Vec::new();
    for r in &records {
        if !groups.contains(&r.group) {
            groups.push(r.group.clone());
            methods.push(r.method.clone());
        }
    }
    // Conditions by disagreement (variance of joint success across those methods).
    let mut by_cond: BTreeMap<String, Vec<&EpisodeRecord>> = BTreeMap::new();
    for r in records.iter().filter(|r| methods.contains(&r.method)) {
        by_cond.entry(r.episode_id.clone()).or_default().push(r);
    }
    let mut order: Vec<(String, f64, usize)> = by_cond
        .iter()
        .map(|(id, rs)| {
            let j: Vec<f64> = rs
                .iter()
                .map(|r| f64::from(u8::from(r.outcome.joint_success)))
                .collect();
            let m = j.iter().sum::<f64>() / j.len() as f64;
            let var = j.iter().map(|x| (x - m).powi(2)).sum::<f64>();
            let first = records
                .iter()
                .position(|r| &r.episode_id == id)
                .unwrap_or(0);
            (id.clone(), var, first)
        })
        .collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.2.cmp(&b.2)));
    let models = run_dir.join("models");
    let resolved = crate::methods::resolve_with(
        &methods.join(","),
        models.is_dir().then_some(models.as_path()),
    )?;
    let out = run_dir.join("report");
    vtlift_files::check_output_dir(out.join("episodes"))?;
    let engine: vtlift_sim::backend::Engine = backend.into();
    let mut links = Vec::new();
    for (id, _, _) in order.iter().take(n) {
        use rayon::prelude::*;
        let rs = &by_cond[id];
        let c = rs[0].params.clone();
        let jobs: Vec<_> = resolved
            .iter()
            .filter_map(|m| Some((m, rs.iter().find(|r| r.method == m.name)?)))
            .collect();
        // Each policy's re-run on its own environment, in parallel; the page keeps their order.
        let runs = jobs
            .par_iter()
            .map(|(m, stored)| {
                let mut env = vtlift_sim::env::LiftEnv::new(engine.clone(), true)?;
                let mut p = m.policy()?;
                let ep = run_for_page(&mut env, p.as_mut(), &c, &m.group)?;
                let mut label = crate::tables::label(&m.group);
                if ep.record.trajectory_hash != stored.trajectory_hash {
                    label.push_str(" (re-run differs from the stored record)");
                }
                Ok((label, ep))
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let page = episodes_page(&format!("{id}: every method of the run"), &runs)?;
        let rel = format!("episodes/{id}.html");
        vtlift_files::write_atomic(out.join(&rel), page.as_bytes())?;
        links.push((
            rel,
            format!("{id} ({}, {} policies)", c.geometry, runs.len()),
        ));
    }
    let title = body
        .lines()
        .find_map(|l| l.strip_prefix("# "))
        .unwrap_or("vtlift report")
        .to_string();
    let (figures, extra) = run_figures(run_dir, &body)?;
    let body = body + &extra;
    let html = crate::report::html::report_html(&title, &body, &figures, &links);
    let path = out.join("index.html");
    vtlift_files::write_atomic(&path, html.as_bytes())?;
    Ok(path)
}

/// The figures of a reproduce folder (Figure 2 from `branches/`) and the Markdown of the
/// tables the summary leaves out: the stress test's per-policy table (which carries no study
/// column) when the summary, at a preset that is not evidence, shows no stress table.
fn run_figures(
    run_dir: &std::path::Path,
    summary: &str,
) -> Result<(Vec<(String, String)>, String), Error> {
    let read = |rel: &str| {
        let p = run_dir.join(rel);
        p.exists()
            .then(|| std::fs::read_to_string(&p).map_err(Error::read(&p)))
            .transpose()
    };
    let mut figures = Vec::new();
    for (rel, caption) in [
        (
            "branches/figure2.svg",
            "**Figure 2** (`branches/figure2.svg`): executed branches, absolute vs action-effect peak-force error per predictor.",
        ),
        (
            "branches/figure2_height.svg",
            "`branches/figure2_height.svg`: the same for the 5-step height.",
        ),
    ] {
        if let Some(svg) = read(rel)? {
            figures.push((caption.to_string(), svg));
        }
    }
    let mut extra = String::new();
    if !summary.contains("## Stress test") {
        if let Some(t) = read("stress/stress_policies.md")? {
            extra += &format!(
                "\n## Stress test per policy (SYNTHETIC residual bank, `stress/`)\n\n{}\n",
                t.trim_end()
            );
        }
    }
    Ok((figures, extra))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
