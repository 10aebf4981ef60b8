//! Run-time selection of the CPU's vector instruction set.
//!
//! Hot loops are written once as plain Rust and compiled several times by
//! [`multiversion!`](crate::multiversion): for AVX-512, for AVX2+FMA and for the baseline
//! target; the convolution kernels have hand-written AVX-512 and AVX2 forms. The level is
//! picked once per process from the CPU's features, or forced with the environment variable
//! `VTLIFT_SIMD=avx512|avx2|portable` (so the slower paths can be tested and benchmarked on
//! a machine that has the faster ones). [`with_level`] forces a level on one thread, for
//! tests.
//!
//! Results are bit-for-bit reproducible for a given level (and thread count). Different
//! levels may give different bits: the portable path multiplies and adds separately where
//! the others fuse, and the GEMM micro-kernels of each level sum in their own order. The
//! AVX2 and AVX-512 convolution kernels sum in the same order and agree bit for bit.

use std::cell::Cell;
use std::sync::OnceLock;

/// A vector instruction level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Code compiled for the baseline target (SSE2 on x86-64, NEON on AArch64).
    Portable,
    /// AVX2 and FMA (x86-64-v3).
    Avx2,
    /// AVX-512 F/VL/DQ/BW (x86-64-v4).
    Avx512,
}

impl Level {
    /// Every level, slowest first.
    pub const ALL: [Level; 3] = [Level::Portable, Level::Avx2, Level::Avx512];

    /// The name used by `VTLIFT_SIMD`.
    pub fn name(self) -> &'static str {
        match self {
            Level::Portable => "portable",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }

    /// True when this CPU can run the level.
    pub fn supported(self) -> bool {
        self <= detect()
    }
}

impl std::str::FromStr for Level {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Level::ALL
            .into_iter()
            .find(|l| l.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("unknown SIMD level {s:?}: expected avx512, avx2 or portable"))
    }
}

static GLOBAL: OnceLock<Level> = OnceLock::new();

thread_local! {
    static FORCED: Cell<Option<Level>> = const { Cell::new(None) };
}

/// The level in use: [`with_level`]'s on this thread, else `VTLIFT_SIMD`'s, else the best
/// the CPU has (read once, then cached).
///
/// # Panics
/// If `VTLIFT_SIMD` names an unknown level or one this CPU lacks.
pub fn level() -> Level {
    if let Some(l) = FORCED.with(Cell::get) {
        return l;
    }
    *GLOBAL.get_or_init(
        || match from_env(std::env::var("VTLIFT_SIMD").ok().as_deref()) {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        },
    )
}

/// The level `VTLIFT_SIMD` selects (`None`, empty or `auto`: the CPU's best).
pub fn from_env(value: Option<&str>) -> Result<Level, String> {
    let best = detect();
    let Some(v) = value.filter(|v| !v.trim().is_empty() && !v.trim().eq_ignore_ascii_case("auto"))
    else {
        return Ok(best);
    };
    let l: Level = v.parse().map_err(|e| format!("VTLIFT_SIMD: {e}"))?;
    if l.supported() {
        Ok(l)
    } else {
        Err(format!(
            "VTLIFT_SIMD={v}: this CPU lacks {} (best level here: {})",
            l.name(),
            best.name()
        ))
    }
}

/// Runs `f` with `level` forced on the current thread (work that `f` hands to other threads
/// uses the process-wide level).
///
/// # Panics
/// If this CPU lacks `level`.
pub fn with_level<R>(level: Level, f: impl FnOnce() -> R) -> R {
    assert!(
        level.supported(),
        "SIMD level {} is not supported by this CPU (best: {})",
        level.name(),
        detect().name()
    );
    struct Restore(Option<Level>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FORCED.with(|c| c.replace(Some(level))));
    f()
}

/// Forces `level` on the current thread from now on (`None`: back to the process-wide
/// level), e.g. in a thread pool's start handler so that its workers follow
/// [`with_level`].
///
/// # Panics
/// If this CPU lacks `level`.
pub fn set_thread_level(level: Option<Level>) {
    if let Some(l) = level {
        assert!(
            l.supported(),
            "SIMD level {} is not supported by this CPU",
            l.name()
        );
    }
    FORCED.with(|c| c.set(level));
}

/// The best level of this CPU.
pub fn detect() -> Level {
    static BEST: OnceLock<Level> = OnceLock::new();
    *BEST.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512bw")
                && std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Level::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Level::Avx2;
            }
        }
        Level::Portable
    })
}

/// The levels this CPU supports, slowest first.
pub fn supported_levels() -> Vec<Level> {
    Level::ALL.into_iter().filter(|l| l.supported()).collect()
}

/// For tests of one level: true when this CPU has it (the test runs), else prints why the
/// test is skipped and returns false.
pub fn runs_here(level: Level, test: &str) -> bool {
    if level.supported() {
        return true;
    }
    println!(
        "SKIPPED {test}: this CPU lacks {} (best level: {})",
        level.name(),
        detect().name()
    );
    false
}

/// Defines a function whose body is compiled for AVX-512, AVX2+FMA and the baseline target,
/// dispatching at run time on [`level`]. Arguments must have concrete types.
#[macro_export]
#[doc(hidden)]
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn imp($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
                fn v4($($arg: $ty),*) { imp($($arg),*) }
                #[target_feature(enable = "avx2,fma")]
                fn v3($($arg: $ty),*) { imp($($arg),*) }
                match $crate::kernels::simd::level() {
                    // SAFETY: level() only returns levels the CPU supports.
                    $crate::kernels::simd::Level::Avx512 => return unsafe { v4($($arg),*) },
                    // SAFETY: as above.
                    $crate::kernels::simd::Level::Avx2 => return unsafe { v3($($arg),*) },
                    $crate::kernels::simd::Level::Portable => {}
                }
            }
            imp($($arg),*)
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn env_values_parse_and_unsupported_levels_are_refused() {
        assert_eq!(from_env(None), Ok(detect()));
        assert_eq!(from_env(Some("")), Ok(detect()));
        assert_eq!(from_env(Some("auto")), Ok(detect()));
        assert_eq!(from_env(Some("portable")), Ok(Level::Portable));
        assert_eq!(from_env(Some(" AVX2 ")).is_ok(), Level::Avx2.supported());
        let e = from_env(Some("sse9")).unwrap_err();
        assert!(
            e.contains("unknown SIMD level") && e.contains("avx512, avx2 or portable"),
            "{e}"
        );
        for l in Level::ALL {
            let r = from_env(Some(l.name()));
            if l.supported() {
                assert_eq!(r, Ok(l));
            } else {
                assert!(r.unwrap_err().contains("this CPU lacks"));
            }
        }
    }

    #[test]
    fn with_level_forces_this_thread_only_and_restores() {
        let before = level();
        with_level(Level::Portable, || {
            assert_eq!(level(), Level::Portable);
            let other = std::thread::spawn(level).join().unwrap();
            assert_eq!(other, before);
        });
        assert_eq!(level(), before);
    }

    #[test]
    fn with_level_refuses_what_the_cpu_lacks() {
        for l in Level::ALL.into_iter().filter(|l| !l.supported()) {
            let r = std::panic::catch_unwind(|| with_level(l, || ()));
            assert!(r.is_err(), "{l:?}");
        }
        if Level::ALL.iter().all(|l| l.supported()) {
            println!("SKIPPED refusal case: this CPU supports every level");
        }
    }
}
