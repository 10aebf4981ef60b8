//! Activation functions as values, so layers can be configured with one.

use crate::graph::Var;

/// An element-wise (or group-wise) activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// No activation.
    Identity,
    /// `max(x, 0)`.
    Relu,
    /// ELU, α = 1.
    Elu,
    /// Mish (TD-MPC2's default).
    Mish,
    /// tanh.
    Tanh,
    /// Logistic sigmoid.
    Sigmoid,
    /// TD-MPC2's SimNorm: softmax within groups of the given size (8 in TD-MPC2).
    SimNorm(usize),
}

impl Activation {
    /// Applies the activation.
    pub fn apply<'g>(self, x: Var<'g>) -> Var<'g> {
        match self {
            Activation::Identity => x,
            Activation::Relu => x.relu(),
            Activation::Elu => x.elu(),
            Activation::Mish => x.mish(),
            Activation::Tanh => x.tanh(),
            Activation::Sigmoid => x.sigmoid(),
            Activation::SimNorm(g) => x.softmax_groups(g),
        }
    }
}
