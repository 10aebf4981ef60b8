//! An opt-in per-phase profile of the engine's dense work: wall time and FLOPs of
//! forward products, input gradients, weight gradients and the optimiser (Adam, gradient
//! clipping, EMA), summed over the whole process while enabled.
//!
//! Times are wall-clock on the thread that drives the graph. A convolution's backward pass
//! computes both gradients together, per block of images and in parallel; its wall time is
//! split between them in the ratio of the time the workers spent on each. FLOPs are 2 ×
//! MACs of every convolution and linear/matmul product (as the bench counts them), zero for
//! the optimiser.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// A phase of a training step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Forward convolutions and products.
    Forward = 0,
    /// Gradients with respect to the inputs of convolutions and products.
    InputGrad = 1,
    /// Gradients with respect to the weights (and biases).
    WeightGrad = 2,
    /// Optimiser steps, gradient clipping and EMA updates.
    Optimizer = 3,
}

impl Phase {
    /// Every phase, in order.
    pub const ALL: [Phase; 4] = [
        Phase::Forward,
        Phase::InputGrad,
        Phase::WeightGrad,
        Phase::Optimizer,
    ];

    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Forward => "forward",
            Phase::InputGrad => "input_grad",
            Phase::WeightGrad => "weight_grad",
            Phase::Optimizer => "optimizer",
        }
    }
}

static ENABLED: AtomicBool = AtomicBool::new(false);
static NANOS: [AtomicU64; 4] = [const { AtomicU64::new(0) }; 4];
static FLOPS: [AtomicU64; 4] = [const { AtomicU64::new(0) }; 4];

/// Turns recording on or off (off by default).
pub fn enable(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
}

/// True while recording.
pub fn enabled() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

/// Clears the totals.
pub fn reset() {
    for a in NANOS.iter().chain(&FLOPS) {
        a.store(0, Ordering::Relaxed);
    }
}

/// Totals of one phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTotal {
    /// Wall seconds.
    pub seconds: f64,
    /// FLOPs done.
    pub flops: u64,
}

/// The totals since the last [`reset`], indexed like [`Phase::ALL`].
pub fn totals() -> [PhaseTotal; 4] {
    std::array::from_fn(|i| PhaseTotal {
        seconds: NANOS[i].load(Ordering::Relaxed) as f64 * 1e-9,
        flops: FLOPS[i].load(Ordering::Relaxed),
    })
}

/// Adds `seconds` and `flops` to `phase` (when enabled).
pub fn add(phase: Phase, seconds: f64, flops: u64) {
    if enabled() {
        NANOS[phase as usize].fetch_add((seconds * 1e9) as u64, Ordering::Relaxed);
        FLOPS[phase as usize].fetch_add(flops, Ordering::Relaxed);
    }
}

/// Records the time until it is dropped into a phase (nothing when disabled).
pub(crate) struct Timer {
    phase: Phase,
    flops: u64,
    start: Option<Instant>,
}

impl Drop for Timer {
    fn drop(&mut self) {
        if let Some(t) = self.start {
            add(self.phase, t.elapsed().as_secs_f64(), self.flops);
        }
    }
}

/// A [`Timer`] for `flops` FLOPs of `phase`.
pub(crate) fn timer(phase: Phase, flops: u64) -> Timer {
    Timer {
        phase,
        flops,
        start: enabled().then(Instant::now),
    }
}

/// Seconds since `t` when profiling (for per-worker splits), else 0.
pub(crate) fn since(t: Option<Instant>) -> f64 {
    t.map_or(0.0, |t| t.elapsed().as_secs_f64())
}

/// `Some(now)` when profiling.
pub(crate) fn now() -> Option<Instant> {
    enabled().then(Instant::now)
}
