//! The process's allocator, set for training: freed memory is kept for the next step.
//!
//! A training step allocates and frees the same large buffers (activations, gradients,
//! batches of 1–20 MB) every update. glibc's malloc serves such sizes by `mmap` and returns
//! them on `free` (its threshold for that grows at run time, differently from run to run
//! as the worker threads interleave), and trims a heap's top back to the kernel beyond
//! 128 KiB. Each returned page is faulted in again on the next step; in a virtual machine
//! with two worker threads that costs a TLB shootdown per fault. Measured on an AMD EPYC
//! Zen 5 KVM guest, 150 IQL updates of `vtlift train reactive` at batch 256 on 2 threads:
//! 0.19–0.26 M page faults and 31–33 s in some runs, 2.5–7.3 M faults and up to 62 s in
//! others; with [`retain_freed_memory`] 0.19–0.20 M faults and 30–34 s in every run. A
//! world-model update (`train wm --profile-updates 60`) went from 0.050–0.051 s to
//! 0.043–0.047 s. The bits of every result are unchanged (only where memory comes from
//! changes).

/// Serves allocations up to 32 MiB (glibc's largest `mmap` threshold) from the heap and
/// keeps up to 1 GiB of freed heap memory instead of trimming it. Call once at the start
/// of a process that trains; does nothing where the C library is not glibc.
pub fn retain_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only sets allocator parameters; both values are in range.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
        }
    }
}
