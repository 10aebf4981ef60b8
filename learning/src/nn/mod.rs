//! Modules: parameter stores, initialisation, and the layers built from them.
//!
//! A module is a plain struct of [`ParamId`]s plus sizes; its `forward` takes the
//! [`ParamStore`] holding the values and a [`Var`](crate::Var) input. Parameter names
//! follow PyTorch (`<prefix>.weight`, `<prefix>.bias`, `<prefix>.ln.weight`, …) and shapes
//! follow PyTorch (Linear weight `[out, in]`, Conv2d weight `[out, in, kh, kw]`).

pub mod activation;
pub mod conv;
pub mod init;
pub mod linear;
pub mod mlp;
pub mod norm;
pub mod param;

pub use activation::Activation;
pub use conv::Conv2d;
pub use linear::Linear;
pub use mlp::{dense, mlp, Dense, Mlp, MlpLayer, NormedLinear};
pub use norm::LayerNorm;
pub use param::{BufferId, ParamId, ParamStore};

/// `prefix.leaf`, or `leaf` for an empty prefix.
pub fn join(prefix: &str, leaf: &str) -> String {
    if prefix.is_empty() {
        leaf.to_string()
    } else {
        format!("{prefix}.{leaf}")
    }
}
