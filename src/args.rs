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
    }
}
