//! Adam and AdamW with PyTorch's arithmetic.
//!
//! Per parameter with a gradient `g` (PyTorch's single-tensor loop, `torch.optim.Adam`/
//! `AdamW`, non-capturable):
//!
//! ```text
//! t ← t + 1
//! Adam:  g ← g + λ·p            AdamW: p ← p·(1 − lr·λ)
//! m ← m + (1 − β1)·(g − m)      (lerp)
//! v ← β2·v + (1 − β2)·g²
//! p ← p − (lr / (1 − β1ᵗ)) · m / (√v / √(1 − β2ᵗ) + ε)
//! ```
//!
//! Bias corrections are computed in f64 and rounded once, as PyTorch does with Python
//! floats. Parameters without a gradient (or frozen) are skipped and keep their step count.

use crate::error::{Error, Result};
use crate::nn::ParamStore;

/// Hyper-parameters of [`Adam`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdamConfig {
    /// Learning rate (default 1e-3).
    pub lr: f32,
    /// First-moment decay β1 (default 0.9).
    pub beta1: f32,
    /// Second-moment decay β2 (default 0.999).
    pub beta2: f32,
    /// Denominator epsilon (default 1e-8).
    pub eps: f32,
    /// Weight decay λ: L2 added to the gradient for Adam, decoupled for AdamW (default 0).
    pub weight_decay: f32,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
        }
    }
}

#[derive(Clone, Debug, Default)]
struct State {
    step: u64,
    m: Vec<f32>,
    v: Vec<f32>,
}

/// Adam or AdamW over the parameters of one [`ParamStore`].
#[derive(Clone, Debug)]
pub struct Adam {
    /// Hyper-parameters; `lr` may be changed at any time (see [`Adam::set_lr`]).
    pub config: AdamConfig,
    decoupled: bool,
    state: Vec<State>,
}

impl Adam {
    /// Adam (L2 weight decay added to the gradient), for a store of `ps`'s size.
    pub fn new(config: AdamConfig, ps: &ParamStore) -> Self {
        Self {
            config,
            decoupled: false,
            state: vec![State::default(); ps.len()],
        }
    }

    /// AdamW (decoupled weight decay).
    pub fn adamw(config: AdamConfig, ps: &ParamStore) -> Self {
        Self {
            config,
            decoupled: true,
            state: vec![State::default(); ps.len()],
        }
    }

    /// The learning rate.
    pub fn lr(&self) -> f32 {
        self.config.lr
    }

    /// Changes the learning rate for the following steps.
    pub fn set_lr(&mut self, lr: f32) {
        self.config.lr = lr;
    }

    /// Step count of parameter `index` (0 before its first update).
    pub fn step_count(&self, index: usize) -> u64 {
        self.state.get(index).map_or(0, |s| s.step)
    }

    /// One update of every parameter of `ps` that has an accumulated gradient. Gradients
    /// are left in place (call [`ParamStore::zero_grad`] before the next accumulation).
    pub fn step(&mut self, ps: &mut ParamStore) -> Result<()> {
        let _t = crate::profile::timer(crate::profile::Phase::Optimizer, 0);
        if ps.len() != self.state.len() {
            return Err(Error::LayoutMismatch(format!(
                "optimiser built for {} parameters, store has {}",
                self.state.len(),
                ps.len()
            )));
        }
        let c = self.config;
        let decoupled = self.decoupled;
        let frozen: Vec<bool> = ps.ids().map(|id| ps.is_frozen(id)).collect();
        for (i, p, g) in ps.values_and_grads() {
            let Some(g) = g else { continue };
            if frozen[i] {
                continue;
            }
            let st = &mut self.state[i];
            if st.m.is_empty() {
                st.m = vec![0.0; p.numel()];
                st.v = vec![0.0; p.numel()];
            }
            st.step += 1;
            let t = st.step as i32;
            let bc1 = 1.0 - (c.beta1 as f64).powi(t);
            let bc2 = 1.0 - (c.beta2 as f64).powi(t);
            let step_size = (c.lr as f64 / bc1) as f32;
            let bc2_sqrt = bc2.sqrt() as f32;
            // Scalars as PyTorch forms them from Python floats (f64), then used in f32.
            let b1w = (1.0 - c.beta1 as f64) as f32;
            let b2 = c.beta2;
            let b2w = (1.0 - c.beta2 as f64) as f32;
            let decay = (1.0 - c.lr as f64 * c.weight_decay as f64) as f32;
            let k = AdamScalars {
                l2: if decoupled { 0.0 } else { c.weight_decay },
                decay: if decoupled && c.weight_decay != 0.0 {
                    decay
                } else {
                    1.0
                },
                b1w,
                b2,
                b2w,
                bc2_sqrt,
                eps: c.eps,
                step_size,
            };
            adam_update(p.data_mut(), g.data(), &mut st.m, &mut st.v, k);
        }
        Ok(())
    }

    /// The moments and step counts as bytes (little-endian: parameter count, then per
    /// parameter its step, element count, first and second moments), so a stopped run can
    /// resume with bit-identical updates ([`Adam::restore_state`]).
    pub fn state_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&(self.state.len() as u64).to_le_bytes());
        for st in &self.state {
            b.extend_from_slice(&st.step.to_le_bytes());
            b.extend_from_slice(&(st.m.len() as u64).to_le_bytes());
            for x in st.m.iter().chain(&st.v) {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b
    }

    /// Restores [`Adam::state_bytes`] of an optimiser of the same store; on a mismatch the
    /// state is left unchanged.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let bad = |why: &str| Error::LayoutMismatch(format!("optimiser state: {why}"));
        let mut at = 0usize;
        let word = |at: &mut usize| -> Result<u64> {
            let w = bytes
                .get(*at..*at + 8)
                .ok_or_else(|| bad("truncated"))?
                .try_into()
                .expect("8 bytes");
            *at += 8;
            Ok(u64::from_le_bytes(w))
        };
        let n = word(&mut at)? as usize;
        if n != self.state.len() {
            return Err(bad(&format!(
                "{n} parameters, optimiser has {}",
                self.state.len()
            )));
        }
        let mut heads = Vec::with_capacity(n);
        for _ in 0..n {
            let (step, len) = (word(&mut at)?, word(&mut at)? as usize);
            heads.push((step, len, at));
            at += 8 * len;
            if at > bytes.len() {
                return Err(bad("truncated"));
            }
        }
        if at != bytes.len() {
            return Err(bad("trailing bytes"));
        }
        let floats = |from: usize, len: usize| -> Vec<f32> {
            bytes[from..from + 4 * len]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect()
        };
        self.state = heads
            .into_iter()
            .map(|(step, len, from)| State {
                step,
                m: floats(from, len),
                v: floats(from + 4 * len, len),
            })
            .collect();
        Ok(())
    }
}

/// Per-step scalars of one parameter's update.
#[derive(Clone, Copy)]
struct AdamScalars {
    /// L2 coefficient added to the gradient (Adam), 0 for AdamW.
    l2: f32,
    /// Decoupled decay factor `1 − lr·λ` (AdamW), 1 for Adam.
    decay: f32,
    b1w: f32,
    b2: f32,
    b2w: f32,
    bc2_sqrt: f32,
    eps: f32,
    step_size: f32,
}

crate::multiversion! {
    /// The element-wise Adam/AdamW update (see the module documentation). Multiplying by a
    /// decay of exactly 1 and adding an L2 term of exactly 0 leave values unchanged, so one
    /// loop serves both variants.
    fn adam_update(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], k: AdamScalars) {
        for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            let pd = *p * k.decay;
            let gj = g + k.l2 * pd;
            let mn = *m + k.b1w * (gj - *m);
            let vn = k.b2 * *v + k.b2w * gj * gj;
            *m = mn;
            *v = vn;
            let denom = vn.sqrt() / k.bc2_sqrt + k.eps;
            *p = pd - k.step_size * (mn / denom);
        }
    }
}
