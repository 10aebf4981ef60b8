//! `vtlift params`: the parameter count of every network the project defines.
use clap::Args;

#[derive(Args)]
pub struct ParamsArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: ParamsArgs) -> anyhow::Result<()> {
    let counts = vtlift_models::param_counts();
    if a.json {
        let map: serde_json::Map<String, serde_json::Value> = counts
            .iter()
            .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::Value::Object(map))?
        );
    } else {
        for (k, v) in counts {
            println!("{k:<24} {v:>9}");
        }
    }
    Ok(())
}
