//! Run-time selection of the CPU's vector instruction set.
//!
//! Hot loops are written once as plain Rust and compiled several times by
//! [`multiversion!`](crate::multiversion): for AVX-512, for AVX2+FMA and for the baseline
//! target. The variant is picked at run time from the CPU's features, so one binary runs
//! everywhere and uses what the machine has. The choice is fixed for a machine, so results
//! are reproducible on it.

/// The vector instruction level the current CPU supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// No usable wide vectors (scalar or SSE2 code).
    Baseline,
    /// AVX2 and FMA (x86-64-v3).
    Avx2,
    /// AVX-512 F/VL/DQ/BW (x86-64-v4).
    Avx512,
}

static LEVEL: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// The level of this CPU (detected once, then cached).
pub fn level() -> Level {
    match LEVEL.load(std::sync::atomic::Ordering::Relaxed) {
        1 => return Level::Baseline,
        2 => return Level::Avx2,
        3 => return Level::Avx512,
        _ => {}
    }
    let l = detect();
    let code = match l {
        Level::Baseline => 1,
        Level::Avx2 => 2,
        Level::Avx512 => 3,
    };
    LEVEL.store(code, std::sync::atomic::Ordering::Relaxed);
    l
}

fn detect() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("fma")
        {
            return Level::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Level::Avx2;
        }
    }
    Level::Baseline
}

/// Defines a function whose body is compiled for AVX-512, AVX2+FMA and the baseline target,
/// dispatching at run time. Arguments must have concrete types.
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
                    // SAFETY: the CPU has the features these variants were compiled for.
                    $crate::kernels::simd::Level::Avx512 => return unsafe { v4($($arg),*) },
                    // SAFETY: as above.
                    $crate::kernels::simd::Level::Avx2 => return unsafe { v3($($arg),*) },
                    $crate::kernels::simd::Level::Baseline => {}
                }
            }
            imp($($arg),*)
        }
    };
}
