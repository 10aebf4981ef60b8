use super::*;

fn traj(id: &str, n: usize, v: f64) -> ResidualTrajectory {
    ResidualTrajectory {
        id: id.into(),
        residuals: vec![v; n],
    }
}

fn bank() -> ResidualBank {
    ResidualBank::new(
        true,
        "unit test",
        None,
        vec![traj("a", 93, 0.1), traj("b", 40, -0.2), traj("c", 100, 0.0)],
    )
    .unwrap()
}

/// The error message of loading `text` as `bank.json`.
fn load_err(text: &str) -> String {
    let e = ResidualBank::from_json_str(text, "bank.json").unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with("bank.json: "), "{s}");
    s
}

fn doc(trajectories: &str) -> String {
    format!(
        r#"{{"format": "vtlift-residual-bank", "version": 1, "synthetic": true, "provenance": "t", "units": "N", "trajectories": [{trajectories}]}}"#
    )
}

fn long(id: &str) -> String {
    let r = vec!["0.1"; 93].join(", ");
    format!(r#"{{"id": "{id}", "frames": 93, "residuals": [{r}]}}"#)
}

#[test]
fn round_trips_through_json_and_counts_starts() {
    let b = bank();
    let back = ResidualBank::from_json_str(&b.to_json(), "x").unwrap();
    assert_eq!(back, b);
    assert_eq!(back.fingerprint(), b.fingerprint());
    assert_eq!(b.eligible(), &[0, 2]);
    assert_eq!(b.n_starts(), 1 + 8);
    assert_eq!(b.n_frames(), 233);
    let s = b.stats();
    assert_eq!((s.trajectories, s.eligible, s.starts), (3, 2, 9));
    assert_eq!(s.range_n, [-0.2, 0.1]);
    // A changed residual changes the fingerprint.
    let mut t = b.trajectories().to_vec();
    t[1].residuals[3] = 0.0;
    let c = ResidualBank::new(true, "unit test", None, t).unwrap();
    assert_ne!(c.fingerprint(), b.fingerprint());
}

#[test]
fn a_valid_minimal_file_loads() {
    let b = ResidualBank::from_json_str(&doc(&long("only")), "bank.json").unwrap();
    assert_eq!(b.eligible(), &[0]);
    assert_eq!(b.n_starts(), 1);
}

#[test]
fn nan_and_infinity_tokens_name_the_trajectory_and_residual() {
    let bad = doc(&format!(
        r#"{}, {{"id": "bad_one", "frames": 3, "residuals": [0.1, NaN, 0.2]}}"#,
        long("ok")
    ));
    let s = load_err(&bad);
    assert!(s.contains("`bad_one`"), "{s}");
    assert!(s.contains("entry #1"), "{s}");
    assert!(s.contains("residual #1"), "{s}");
    assert!(s.contains("nan"), "{s}");
    let bad = doc(r#"{"id": "inf_one", "frames": 2, "residuals": [Infinity, 0.2]}"#);
    let s = load_err(&bad);
    assert!(s.contains("`inf_one`") && s.contains("residual #0"), "{s}");
    let bad = doc(r#"{"id": "big", "frames": 2, "residuals": [0.0, 1e999]}"#);
    let s = load_err(&bad);
    assert!(s.contains("`big`") && s.contains("f64 range"), "{s}");
}

#[test]
fn non_finite_values_in_memory_are_rejected() {
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut t = traj("x", 93, 0.0);
        t.residuals[50] = v;
        let e = ResidualBank::new(true, "p", None, vec![t]).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("<memory>: trajectory `x`") && s.contains("#50"),
            "{s}"
        );
    }
}

#[test]
fn shape_errors_name_the_trajectory() {
    let s = load_err(&doc(&format!(
        r#"{}, {{"id": "short", "frames": 4, "residuals": [0.1, 0.2]}}"#,
        long("a")
    )));
    assert!(
        s.contains("`short`") && s.contains("`frames` is 4 but there are 2"),
        "{s}"
    );
    let s = load_err(&doc(r#"{"id": "s", "frames": 1, "residuals": ["x"]}"#));
    assert!(s.contains("`s`") && s.contains("invalid type"), "{s}");
    let s = load_err(&doc(r#"{"id": "s", "frames": 1, "residuals": [[0.1]]}"#));
    assert!(s.contains("`s`"), "{s}");
    let s = load_err(&doc(r#"{"id": "s", "frames": 1}"#));
    assert!(s.contains("`s`") && s.contains("residuals"), "{s}");
    let s = load_err(&doc(
        r#"{"id": "s", "frames": 1, "residuals": [0.1], "extra": 1}"#,
    ));
    assert!(s.contains("`s`") && s.contains("extra"), "{s}");
    let s = load_err(&doc(r#"{"frames": 1, "residuals": [0.1]}"#));
    assert!(s.contains("`?`") && s.contains("id"), "{s}");
}

#[test]
fn empty_duplicate_and_too_short_trajectories_are_rejected() {
    let s = load_err(&doc(&format!(
        r#"{}, {{"id": "e", "frames": 0, "residuals": []}}"#,
        long("a")
    )));
    assert!(s.contains("`e`") && s.contains("empty trajectory"), "{s}");
    let s = load_err(&doc(&format!("{}, {}", long("a"), long("a"))));
    assert!(s.contains("entry #1") && s.contains("duplicate id"), "{s}");
    let s = load_err(&doc(r#"{"id": "", "frames": 1, "residuals": [0.1]}"#));
    assert!(s.contains("empty id"), "{s}");
    // Short trajectories are allowed, but not a bank of only short ones.
    let r = vec!["0.1"; 92].join(",");
    let s = load_err(&doc(&format!(
        r#"{{"id": "a", "frames": 92, "residuals": [{r}]}}"#
    )));
    assert!(s.contains("too short") && s.contains("92 frames"), "{s}");
    let s = load_err(&doc(""));
    assert!(s.contains("no trajectories"), "{s}");
}

#[test]
fn header_errors() {
    let good = doc(&long("a"));
    let s = load_err(&good.replace("\"version\": 1", "\"version\": 2"));
    assert!(s.contains("unsupported version 2"), "{s}");
    let s = load_err(&good.replace("\"version\": 1,", ""));
    assert!(s.contains("missing `version`"), "{s}");
    let s = load_err(&good.replace("vtlift-residual-bank", "something-else"));
    assert!(s.contains("`format` is `something-else`"), "{s}");
    let s = load_err(&good.replace("\"units\": \"N\"", "\"units\": \"mN\""));
    assert!(s.contains("`units` is `mN`"), "{s}");
    let s = load_err(&good.replace("\"synthetic\": true,", ""));
    assert!(s.contains("synthetic"), "{s}");
    let s = load_err(&good.replace("\"provenance\": \"t\"", "\"provenance\": \" \""));
    assert!(s.contains("provenance"), "{s}");
    let s = load_err(&good.replace("\"units\"", "\"unitz\""));
    assert!(s.contains("unitz"), "{s}");
    let s = load_err("{\"format\": ");
    assert!(s.contains("invalid JSON"), "{s}");
    // Issue 15, defect 7: a generated bank cannot be relabelled as measured.
    let s = load_err(
        &good
            .replace("\"synthetic\": true", "\"synthetic\": false")
            .replace(
                "\"provenance\": \"t\"",
                "\"provenance\": \"SYNTHETIC seed 17\"",
            ),
    );
    assert!(s.contains("cannot be declared measured"), "{s}");
}

#[test]
fn implausible_residuals_are_rejected() {
    let r = std::iter::once("1e6")
        .chain(std::iter::repeat_n("0.1", 92))
        .collect::<Vec<_>>()
        .join(", ");
    let s = load_err(&doc(&format!(
        r#"{{"id": "big", "frames": 93, "residuals": [{r}]}}"#
    )));
    assert!(
        s.contains("big") && s.contains("residual #0") && s.contains("100 N"),
        "{s}"
    );
}

#[test]
fn missing_files_name_the_path() {
    let e = ResidualBank::load("/nonexistent/bank.json").unwrap_err();
    assert!(e
        .to_string()
        .starts_with("/nonexistent/bank.json: cannot read"));
}
