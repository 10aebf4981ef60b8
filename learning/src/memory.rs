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

/// A buffer of `len` floats built chunk by chunk: `f(i, chunk)` gets chunk `i` (of `chunk`
/// floats, the last one shorter) zeroed just before, on the current rayon pool's workers
/// (`parallel`) or on this thread; returns the buffer and the results in chunk order.
///
/// `vec![0.0; len]` is `calloc`, which zeroes a reused heap block on this thread alone and
/// leaves fresh memory untouched, so that a kernel's first *read* of a page (`dx += …`)
/// maps the shared zero page and its first write then takes a copy-on-write fault, a TLB
/// flush on every core (see the module docs). Here each page is first touched by a write,
/// by the worker that uses it, right before it does (the chunk is still in its cache).
pub(crate) fn zeroed_chunks<R: Send>(
    len: usize,
    chunk: usize,
    parallel: bool,
    f: impl Fn(usize, &mut [f32]) -> R + Sync + Send,
) -> (Vec<f32>, Vec<R>) {
    use rayon::prelude::*;
    use std::mem::MaybeUninit;
    let mut v: Vec<MaybeUninit<f32>> = Vec::with_capacity(len);
    // SAFETY: `MaybeUninit` needs no initialisation and the capacity is `len`.
    unsafe { v.set_len(len) };
    let run = |(i, c): (usize, &mut [MaybeUninit<f32>])| {
        c.fill(MaybeUninit::new(0.0));
        // SAFETY: every element of the chunk was just written; `MaybeUninit<f32>` has the
        // layout of `f32`.
        f(i, unsafe {
            &mut *(c as *mut [MaybeUninit<f32>] as *mut [f32])
        })
    };
    let chunk = chunk.max(1);
    let results = if parallel {
        v.par_chunks_mut(chunk).enumerate().map(run).collect()
    } else {
        v.chunks_mut(chunk).enumerate().map(run).collect()
    };
    let mut v = std::mem::ManuallyDrop::new(v);
    // SAFETY: the chunks cover the buffer, so every element was written; the pointer,
    // length and capacity are the vector's own.
    let v = unsafe { Vec::from_raw_parts(v.as_mut_ptr().cast::<f32>(), len, v.capacity()) };
    (v, results)
}

#[cfg(test)]
mod tests {
    #[test]
    fn chunks_are_zeroed_in_order_and_cover_the_buffer() {
        for parallel in [false, true] {
            for (len, chunk) in [(0, 4), (1, 4), (1000, 7), (4096, 4096), (10_000, 333)] {
                let (v, seen) = super::zeroed_chunks(len, chunk, parallel, |i, c| {
                    assert!(c.iter().all(|x| x.to_bits() == 0));
                    c.iter_mut().for_each(|x| *x = i as f32);
                    (i, c.len())
                });
                assert_eq!(v.len(), len);
                assert_eq!(seen.len(), len.div_ceil(chunk));
                for (k, &(i, n)) in seen.iter().enumerate() {
                    assert_eq!((i, n), (k, chunk.min(len - k * chunk)));
                }
                assert!(v.iter().enumerate().all(|(j, &x)| x == (j / chunk) as f32));
            }
        }
    }
}
