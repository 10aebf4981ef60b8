//! Builds the MuJoCo C shim, only with `--features mujoco`; the default build compiles no native
//! code and does not even build `cc`.
//!
//! # Finding MuJoCo
//!
//! The library folder (the unpacked wheel's unmodified `mujoco/` folder, holding
//! `libmujoco.so.3.3.7` and `include/mujoco/*.h`) is, in order: `$MUJOCO_DIR`;
//! `$MUJOCO_HOME/mujoco`; `<workspace>/.mujoco/mujoco`, where `scripts/get_mujoco.sh` puts it by
//! default, so after running the script once no environment variable is needed at all. If none
//! exists the build stops with the hint `run: eval "$(bash scripts/get_mujoco.sh)"`.
//!
//! # Finding it again at run time, without `LD_LIBRARY_PATH`
//!
//! The obvious recipe (link `libmujoco.so.3.3.7` from this crate and print
//! `cargo:rustc-link-arg=-Wl,-rpath,$MUJOCO_DIR`) is not enough in a workspace: cargo applies
//! `rustc-link-arg` only to the targets of the package whose build script prints it, so the test
//! binaries of `vtlift-models`, `vtlift-eval`, the root package's `vtlift` binary and its
//! `tests/` would all get no RUNPATH and fail with "error while loading shared libraries". The
//! usual fixes need files outside this crate (a build.rs in every linking package reading
//! `DEP_<links>_*` metadata, or an absolute path in `.cargo/config.toml` that cannot follow
//! `MUJOCO_DIR`).
//!
//! Instead the shim is linked as its **own small shared library**, `libvtlift_mjshim.so` in this
//! build script's `OUT_DIR`, with two properties set on *that* library:
//!
//! * its SONAME is its own absolute path. A binary linked against it records that SONAME as
//!   `DT_NEEDED`, and the dynamic loader opens a `DT_NEEDED` entry containing a `/` directly as a
//!   path, with no search (ld.so(8)); so every binary of every package that links `vtlift-sim`
//!   finds the shim, because `rustc-link-lib` and `rustc-link-search` (unlike `rustc-link-arg`)
//!   do propagate to all dependents;
//! * its RUNPATH is the MuJoCo folder, and it links `libmujoco.so.3.3.7` by that exact file
//!   name (`-l:libmujoco.so.3.3.7`, the C-linker spelling of Rust's
//!   `dylib:+verbatim=libmujoco.so.3.3.7`; no unversioned `libmujoco.so` symlink needed). A
//!   library's own RUNPATH is what the loader uses for that library's dependencies, so
//!   `libmujoco.so.3.3.7` is found from the shim no matter which binary loaded it.
//!
//! Rust code calls only the shim's functions, never libmujoco directly, so the final binaries
//! need nothing but the shim. `cargo test`, `cargo run` and running `target/*/vtlift` by hand
//! all work, in any package, with no build.rs elsewhere and no environment. The price: a binary
//! refers to files in its target folder and in the MuJoCo folder by absolute path, so moving or
//! cleaning either needs a rebuild (and `cargo install --features mujoco`, which builds in a
//! temporary folder, is not supported). That suits a developer/CI-only reference backend.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // The feature is visible both as a cfg (so `cc` is only referenced when it is a dependency)
    // and as CARGO_FEATURE_MUJOCO; without it nothing native is built.
    #[cfg(feature = "mujoco")]
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_some() {
        mujoco::build();
    }
}

#[cfg(feature = "mujoco")]
mod mujoco {
    use std::env;
    use std::path::{Path, PathBuf};
    use std::process::Command;

    const LIB: &str = "libmujoco.so.3.3.7";
    const SHIM: &str = "libvtlift_mjshim.so";
    const HINT: &str =
        "run: eval \"$(bash scripts/get_mujoco.sh)\" (or just `bash scripts/get_mujoco.sh`, \
                        which installs into <workspace>/.mujoco where this build looks by default)";

    fn find_mujoco_dir() -> PathBuf {
        println!("cargo:rerun-if-env-changed=MUJOCO_DIR");
        println!("cargo:rerun-if-env-changed=MUJOCO_HOME");
        if let Some(dir) = env::var_os("MUJOCO_DIR").filter(|s| !s.is_empty()) {
            let dir = PathBuf::from(dir);
            if !dir.join(LIB).is_file() {
                panic!(
                    "feature `mujoco`: MUJOCO_DIR={} does not contain {LIB}; {HINT}",
                    dir.display()
                );
            }
            return dir;
        }
        let manifest =
            PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
        let mut candidates = Vec::new();
        if let Some(home) = env::var_os("MUJOCO_HOME").filter(|s| !s.is_empty()) {
            candidates.push(PathBuf::from(home).join("mujoco"));
        }
        // sim/ sits directly under the workspace root.
        if let Some(ws) = manifest.parent() {
            candidates.push(ws.join(".mujoco").join("mujoco"));
        }
        for c in &candidates {
            if c.join(LIB).is_file() {
                return c.clone();
            }
        }
        let looked: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
        panic!(
            "feature `mujoco` needs MuJoCo 3.3.7: MUJOCO_DIR is not set and {LIB} is not in {}; {HINT}",
            looked.join(" or ")
        );
    }

    fn canonical(p: &Path) -> PathBuf {
        p.canonicalize()
            .unwrap_or_else(|e| panic!("cannot resolve {}: {e}", p.display()))
    }

    pub fn build() {
        let target_os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
        if target_os != "linux" {
            panic!("feature `mujoco` is supported on Linux only (the pinned wheel is manylinux x86_64)");
        }
        let mj = canonical(&find_mujoco_dir());
        let include = mj.join("include");
        if !include.join("mujoco").join("mujoco.h").is_file() {
            panic!("{} lacks include/mujoco/mujoco.h; {HINT}", mj.display());
        }
        println!("cargo:rerun-if-changed={}", mj.join(LIB).display());
        println!(
            "cargo:rerun-if-changed={}",
            include.join("mujoco").join("mujoco.h").display()
        );
        println!("cargo:rerun-if-changed=csrc/mjshim.c");

        let out = canonical(&PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR")));
        let shim = out.join(SHIM);
        let src = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"))
            .join("csrc")
            .join("mjshim.c");

        // cc picks the compiler the way every cc-based crate does (CC, CFLAGS, target).
        let compiler = cc::Build::new()
            .cargo_metadata(false)
            .pic(true)
            .opt_level(2)
            .flag("-std=c11")
            .flag("-Wall")
            .flag("-Wextra")
            .get_compiler();
        let mut cmd: Command = compiler.to_command();
        cmd.arg("-shared")
            .arg("-I")
            .arg(&include)
            .arg(&src)
            .arg("-o")
            .arg(&shim)
            // -Xlinker pairs instead of -Wl,… so paths containing commas survive.
            .args(["-Xlinker", "-soname", "-Xlinker"])
            .arg(&shim)
            .args([
                "-Xlinker",
                "--enable-new-dtags",
                "-Xlinker",
                "-rpath",
                "-Xlinker",
            ])
            .arg(&mj)
            .args(["-Xlinker", "--no-undefined"])
            .arg("-L")
            .arg(&mj)
            .arg(format!("-l:{LIB}"))
            .arg("-lm");
        let status = cmd
            .status()
            .unwrap_or_else(|e| panic!("cannot run the C compiler ({cmd:?}): {e}"));
        if !status.success() {
            panic!("compiling csrc/mjshim.c failed ({status}): {cmd:?}");
        }

        println!("cargo:rustc-link-search=native={}", out.display());
        println!("cargo:rustc-link-lib=dylib:+verbatim={SHIM}");
        // For diagnostics (MjSim::library_paths).
        println!("cargo:rustc-env=VTLIFT_MJSHIM_PATH={}", shim.display());
        println!("cargo:rustc-env=VTLIFT_MUJOCO_DIR={}", mj.display());
    }
}
