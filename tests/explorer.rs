//! Issue 19: `vtlift demo` writes a self-contained explorer page, and in a real headless
//! browser its built-in self-check passes (canvases drew, the slider moves the cursor and the
//! frame, no script error). Skipped, with the reason printed, where no headless Chromium is
//! installed (`.ci/run` installs Debian's `chromium-headless-shell`).
use std::path::PathBuf;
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

#[test]
fn the_demo_page_is_self_contained_and_passes_its_selftest_in_a_browser() {
    let out: PathBuf = std::env::temp_dir().join(format!("vtlift-explorer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_vtlift"))
        .args(["demo", "--per-domain", "1", "--out"])
        .arg(&out)
        .output()
        .expect("run vtlift demo");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let page = out.join("index.html");
    assert!(
        stdout
            .trim_end()
            .ends_with("in a browser (offline, one file)."),
        "the page's path is the last line: {stdout}"
    );
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
    for offline in ["http://", "https://", "<link", "src=\"http"] {
        assert!(
            !html.contains(offline),
            "the page must not load `{offline}`"
        );
    }
    assert!(html.contains("id=\"selftest\"") && html.contains("\"Reactive+guard\""));
    let Some(b) = browser() else {
        println!("SKIPPED the browser check: no headless Chromium on this machine (apt-get install chromium-headless-shell)");
        std::fs::remove_dir_all(&out).unwrap();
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
    assert_eq!(verdict, "pass", "selftest in {b}");
    std::fs::remove_dir_all(&out).unwrap();
}
