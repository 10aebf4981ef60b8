//! Value parsers shared by the subcommands' arguments: bounds that fail at parse time, before
//! any work starts.

/// Most worker threads a command accepts (far above any machine's cores; a typo such as
/// `--threads 100000` must not start a runaway pool).
pub const MAX_THREADS: usize = 1024;
/// Most bootstrap resamples a command accepts.
pub const MAX_RESAMPLES: usize = 1_000_000;

fn bounded(s: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if n < lo || n > hi {
        return Err(format!("{what} must be between {lo} and {hi}, got {n}"));
    }
    Ok(n)
}

/// `--threads`: 0 (all cores) to [`MAX_THREADS`].
pub fn threads(s: &str) -> Result<usize, String> {
    bounded(s, 0, MAX_THREADS, "threads (0: all cores)")
}

/// `--resamples`: 1 to [`MAX_RESAMPLES`].
pub fn resamples(s: &str) -> Result<usize, String> {
    bounded(s, 1, MAX_RESAMPLES, "resamples")
}

fn bounded_f64(s: &str, lo: f64, hi: f64, what: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if !(x.is_finite() && lo <= x && x <= hi) {
        return Err(format!("{what} must be between {lo} and {hi}, got {s}"));
    }
    Ok(x)
}

/// `--per-domain`: 1 to 30 (a study domain has 30 test conditions).
pub fn per_domain(s: &str) -> Result<usize, String> {
    bounded(s, 1, 30, "conditions per domain")
}

/// A gripper rate command: −1 (open) to 1 (close at full rate).
pub fn gripper_rate(s: &str) -> Result<f64, String> {
    bounded_f64(s, -1.0, 1.0, "the gripper rate")
}

/// A lift height of the grip site: up to 0.25 m (the arm's reach above the table in the
/// lift scene; the study lifts 0.12–0.18 m).
pub fn lift_height(s: &str) -> Result<f64, String> {
    bounded_f64(s, 0.001, 0.25, "the lift height (m)")
}

#[cfg(test)]
mod tests {
    #[test]
    fn bounds_are_enforced_with_the_value_named() {
        assert_eq!(super::threads("0"), Ok(0));
        assert_eq!(super::threads("1024"), Ok(1024));
        assert!(super::threads("100000").unwrap_err().contains("100000"));
        assert!(super::threads("-1")
            .unwrap_err()
            .contains("not a whole number"));
        assert!(super::resamples("0").unwrap_err().contains("between 1"));
        assert_eq!(super::resamples("2000"), Ok(2000));
        assert!(super::per_domain("31")
            .unwrap_err()
            .contains("between 1 and 30"));
        assert!(super::gripper_rate("5").unwrap_err().contains("got 5"));
        assert!(super::gripper_rate("NaN").is_err());
        assert_eq!(super::gripper_rate("-0.5"), Ok(-0.5));
        assert!(super::lift_height("5").unwrap_err().contains("0.25"));
    }
}
