//! Throughput benchmark of the learning stack on the study's network shapes.

/// Runs the learning benchmark and returns its JSON report.
pub fn learning_bench(_steps: usize, _threads: usize) -> Result<serde_json::Value, String> {
    Err("learning benchmark not implemented yet".into())
}
