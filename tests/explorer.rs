//! Issue 19: `vtlift demo` (and, with MuJoCo, `demo --backend mujoco` and `diff --html`)
//! writes a self-contained explorer page, and in a real headless browser its built-in
//! self-check passes (canvases and close-ups drew, the slider moves the cursor and the frames,
//! no script error). The browser part is skipped, with the reason printed, where no headless
//! Chromium is installed (`.ci/run` installs Debian's `chromium-headless-shell`).
use std::path::{Path, PathBuf};
use std::process::Command;

fn browser() -> Option<&'static str> {
    ["chromium-headless-shell", "chromium", "chromium-browser"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

fn vtlift(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_vtlift"))
        .args(args)
        .output()
        .expect("run vtlift");
    assert!(
        o.status.success(),
        "vtlift {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-explorer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The page is one offline file within `max_bytes`; in a browser (if there is one) its
/// `?selftest` says `pass`.
fn check_page(page: &Path, max_bytes: usize) {
    let html = std::fs::read_to_string(page).unwrap();
    assert!(html.len() < max_bytes, "{} bytes", html.len());
    for offline in ["http://", "https://", "<link", "src=\"http"] {
        assert!(
            !html.contains(offline),
            "the page must not load `{offline}`"
        );
    }
    assert!(html.contains("id=\"selftest\""));
    let Some(b) = browser() else {
        println!("SKIPPED the browser check of {}: no headless Chromium on this machine (apt-get install chromium-headless-shell)", page.display());
        return;
    };
    let url = format!("file://{}?selftest", page.display());
    let o = Command::new(b)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=20000",
            "--dump-dom",
            &url,
        ])
        .output()
        .expect("run the browser");
    let dom = String::from_utf8_lossy(&o.stdout);
    let verdict = dom
        .split("<div id=\"selftest\">")
        .nth(1)
        .and_then(|s| s.split("</div>").next())
        .unwrap_or("(no verdict)");
    assert_eq!(verdict, "pass", "selftest of {} in {b}", page.display());
}

#[test]
fn the_demo_page_is_self_contained_and_passes_its_selftest_in_a_browser() {
    let out = temp("demo");
    let stdout = vtlift(&["demo", "--per-domain", "1", "--out", out.to_str().unwrap()]);
    assert!(
        stdout
            .trim_end()
            .ends_with("in a browser (offline, one file)."),
        "the page's path is the last line: {stdout}"
    );
    let page = out.join("index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("\"Reactive+guard\""));
    // Three episodes, each with its 151 close-ups.
    assert_eq!(html.matches("\"teach_size\":144").count(), 3);
    check_page(&page, 5_000_000);
    std::fs::remove_dir_all(&out).unwrap();
}

/// With MuJoCo: `demo --backend mujoco` pairs every controller across the engines, and
/// `diff --html` writes the same kind of page for its methods.
#[test]
#[cfg_attr(
    not(feature = "mujoco"),
    ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\""
)]
fn engine_pair_pages_overlay_rapier_and_mujoco() {
    let out = temp("pairs");
    let demo = out.join("demo");
    vtlift(&[
        "demo",
        "--backend",
        "mujoco",
        "--out",
        demo.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(demo.join("index.html")).unwrap();
    for label in [
        "\"FFB (rapier)\"",
        "\"FFB (mujoco)\"",
        "\"Script (mujoco)\"",
    ] {
        assert!(html.contains(label), "{label} missing");
    }
    // Runs 2k and 2k + 1 are each other's ghost.
    assert!(html.contains("\"ghost\":1") && html.contains("\"ghost\":0"));
    check_page(&demo.join("index.html"), 7_000_000);

    let page = out.join("diff.html");
    vtlift(&[
        "diff",
        "--methods",
        "ffb",
        "--conditions",
        "sample:id:7000000:1",
        "--traces",
        "0",
        "--quiet",
        "--out",
        out.join("diff").to_str().unwrap(),
        "--html",
        page.to_str().unwrap(),
        "--explore",
        "geometry_ood:3",
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("\"FFB (rapier)\"") && html.contains("\"FFB (mujoco)\""));
    assert!(html.contains("geometry_ood_003"));
    check_page(&page, 5_000_000);
    std::fs::remove_dir_all(&out).unwrap();
}
