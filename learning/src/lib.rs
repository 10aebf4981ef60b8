//! The vtlift neural-network engine: f32 tensors, a tape for reverse-mode autodiff,
//! linear/convolution/normalisation layers, losses, Adam/AdamW, EMA copies and safetensors
//! checkpoints, on faer's GEMM and direct AVX-512 convolution kernels. Generic: nothing here
//! knows about robots.
//!
//! # The pieces
//!
//! * [`Tensor`]: a shape and a shared row-major f32 buffer (batch-first).
//! * [`ParamStore`]: named parameters (PyTorch names and shapes), their accumulated
//!   gradients, frozen flags, and buffers; save/load with [`ParamStore::save`] /
//!   [`ParamStore::load`]; `clone()` is an independent copy (a target network).
//! * Modules ([`nn::Linear`], [`nn::Conv2d`], [`nn::LayerNorm`], [`nn::NormedLinear`],
//!   [`nn::mlp`](fn@nn::mlp), [`nn::dense`]) are plain structs of [`ParamId`]s; `forward` takes the
//!   store and a [`Var`].
//! * [`Graph`]: one forward/backward pass. Ops are methods on [`Var`] (`x.linear(w, b)`,
//!   `x.mish()`, `a + b`, `x.mse_loss(t)`, …); [`Graph::backward`] returns [`Gradients`],
//!   which [`ParamStore::accumulate`] moves into the store. [`Graph::no_grad`] records
//!   nothing (inference).
//! * [`Adam`] (Adam or AdamW), [`clip_grad_norm`], [`optim::ema_update`].
//! * Parallelism is explicit: the graph's [`Par`] is used by GEMM and convolution; the
//!   kernels split work so that results do not depend on the thread count.
//!
//! # A complete training loop
//!
//! ```
//! use vtlift_learning::nn::{mlp, Activation};
//! use vtlift_learning::{clip_grad_norm, optim, Adam, AdamConfig, Graph, Par, ParamStore, Tensor};
//! use vtlift_rng::Rng;
//!
//! // A TD-MPC2 mlp 1 → [32] → 1 (NormedLinear with Mish, then Linear).
//! let mut rng = Rng::for_purpose(0, "example/init");
//! let mut params = ParamStore::new();
//! let net = mlp(&mut params, "net", 1, &[32], 1, None, &mut rng);
//! let mut target = params.clone(); // an EMA copy
//! target.set_all_frozen(true);
//! let mut opt = Adam::adamw(AdamConfig { lr: 3e-3, weight_decay: 1e-4, ..Default::default() }, &params);
//!
//! let x = Tensor::from_fn(&[64, 1], |i| i as f32 / 32.0 - 1.0);
//! let y = Tensor::from_fn(&[64, 1], |i| (3.0 * x.data()[i]).sin());
//! let mut first = None;
//! let mut last = 0.0;
//! for step in 0..300 {
//!     let g = Graph::new(Par::Seq);
//!     let pred = net.forward(&params, g.constant(x.clone()));
//!     let loss = pred.mse_loss(g.constant(y.clone()));
//!     last = loss.item();
//!     first.get_or_insert(last);
//!     let mut grads = g.backward(loss);
//!     drop(g); // release the graph's references before updating in place
//!     params.zero_grad();
//!     params.accumulate(&mut grads);
//!     clip_grad_norm(&mut params, 10.0, true).unwrap();
//!     if step == 200 {
//!         opt.set_lr(1e-3);
//!     }
//!     opt.step(&mut params).unwrap();
//!     optim::ema_update(&mut target, &params, 0.01).unwrap();
//! }
//! assert!(last < 0.1 * first.unwrap());
//!
//! // Inference records nothing; the same module runs on the EMA copy.
//! let g = Graph::no_grad(Par::Seq);
//! let z = net.forward(&target, g.constant(x.clone()));
//! assert_eq!(z.shape(), vec![64, 1]);
//!
//! // Checkpoints by parameter name.
//! let path = std::env::temp_dir().join(format!("vtlift-doc-{}.safetensors", std::process::id()));
//! params.save(&path, &Default::default()).unwrap();
//! let mut restored = params.clone();
//! restored.load(&path).unwrap();
//! std::fs::remove_file(&path).unwrap();
//! ```
#![warn(missing_docs)]

pub mod checkpoint;
pub mod error;
pub mod gradcheck;
pub mod graph;
pub mod kernels;
pub mod memory;
pub mod nn;
pub mod ops;
pub mod optim;
pub mod profile;
pub mod tensor;

pub use error::{Error, Result};
pub use faer::Par;
pub use graph::{Gradients, Graph, Var};
pub use nn::{Activation, ParamId, ParamStore};
pub use ops::conv::{ImageShift, PixelMap};
pub use ops::loss::gaussian_log_prob;
pub use optim::{clip_grad_norm, Adam, AdamConfig};
pub use tensor::{ImageBatch, Tensor};
