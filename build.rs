//! Tells the binary which git commit it was built from (recorded in every result's
//! provenance for the reader; not part of any reuse key), with `-dirty` when the sources
//! differed from that commit. Outside a git checkout: nothing.
fn main() {
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/refs/heads");
    // A change to any source makes the tree dirty (directories are watched recursively).
    for dir in [
        "src",
        "sim",
        "eval",
        "models",
        "learning",
        "files",
        "rng",
        "assets",
        "Cargo.toml",
        "Cargo.lock",
    ] {
        println!("cargo:rerun-if-changed={dir}");
    }
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let mut commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_default();
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    if dirty && !commit.is_empty() {
        commit += "-dirty";
    }
    println!("cargo:rustc-env=VTLIFT_GIT_COMMIT={commit}");
}
