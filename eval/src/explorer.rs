//! The episode explorer: one self-contained HTML page (inline JS and CSS, no network) that
//! plays recorded episodes side by side — the policy's camera frame, per-finger normal forces
//! at every 0.002 s substep against the force budget with the protocol's phases and the
//! running peak, the box height against the strict-lift threshold, and the two controlled
//! actions — under one time slider.
//!
//! Opening the page with `?selftest` runs a built-in check (every canvas drew, moving the
//! slider to step 100 moves the cursor and changes the frame, no script error) and writes
//! its verdict into an element `id="selftest"`: `pass` or `fail: <what failed>`.
use crate::frames::png_bytes;
use serde_json::{json, Value};
use vtlift_sim::episode::{EpisodeRecord, Trajectory};
use vtlift_sim::protocol::{phase, FORCE_BUDGET_N, LIFT_HEIGHT_M};

/// One episode on the page: a label (e.g. the method), its trajectory (rendered, with
/// substeps) and its record (outcomes).
pub struct ExplorerEpisode<'a> {
    /// Heading of the episode's panel.
    pub label: String,
    /// The recorded trajectory (observations with camera images, substep forces, actions).
    pub trajectory: &'a Trajectory,
    /// Its outcomes.
    pub record: &'a EpisodeRecord,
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

fn episode_json(e: &ExplorerEpisode<'_>) -> Result<Value, String> {
    let t = e.trajectory;
    let frames = t
        .observations
        .iter()
        .map(|o| {
            o.rgb
                .as_deref()
                .ok_or_else(|| format!("{}: observation {} has no camera image", e.label, o.i))
                .and_then(png_bytes)
                .map(|png| base64(&png))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (mut f1, mut f2) = (Vec::new(), Vec::new());
    for step in &t.substeps {
        for s in step {
            f1.push(r(s.tactile[0], 3));
            f2.push(r(s.tactile[3], 3));
        }
    }
    let o = &e.record.outcome;
    let c = &t.condition;
    Ok(json!({
        "label": e.label,
        "frames": frames,
        "f1": f1,
        "f2": f2,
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
pub fn explorer_html(title: &str, episodes: &[ExplorerEpisode<'_>]) -> Result<String, String> {
    if episodes.is_empty() {
        return Err("the explorer needs at least one episode".into());
    }
    let data: Vec<Value> = episodes
        .iter()
        .map(episode_json)
        .collect::<Result<_, _>>()?;
    let page = json!({
        "title": title,
        "lift_m": LIFT_HEIGHT_M,
        "budget_default": FORCE_BUDGET_N,
        "phases": ["approach", "grasp", "probe", "lift", "hold", "lowering"],
        "episodes": data,
    });
    // `</` cannot appear inside the script element.
    let data = serde_json::to_string(&page)
        .map_err(|e| e.to_string())?
        .replace("</", "<\\/");
    Ok(TEMPLATE
        .replace("{{TITLE}}", &html_escape(title))
        .replace("{{DATA}}", &data))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

const TEMPLATE: &str = include_str!("explorer.html");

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
