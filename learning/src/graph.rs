//! The computation graph (tape) and reverse-mode differentiation.
//!
//! A [`Graph`] records every operation applied to its [`Var`]s, in order. Because a node
//! can only use earlier nodes, the record is already topologically sorted and
//! [`Graph::backward`] is one reverse sweep that accumulates gradients into the inputs that
//! require them. Parameters enter through [`Graph::param`] (one node per parameter, however
//! often it is used), constants through [`Graph::constant`], and leaves whose gradient you
//! want back through [`Graph::variable`].
//!
//! A graph made by [`Graph::no_grad`] keeps only forward values: no backward operation is
//! recorded and nothing is saved for one (the analogue of `torch.inference_mode`).

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;

use faer::Par;

use crate::nn::param::{ParamId, ParamStore};
use crate::tensor::Tensor;

/// Identifies a parameter across stores: (store uid, index).
pub(crate) type ParamKey = (u64, usize);

/// What a backward operation sees.
pub(crate) struct BackwardCtx<'a> {
    /// Values of the operation's inputs, in order.
    pub inputs: Vec<&'a Tensor>,
    /// The operation's output value.
    pub output: &'a Tensor,
    /// Gradient of the loss with respect to the output (same shape as the output).
    pub grad: Tensor,
    /// Whether input `i` needs a gradient; others may be returned as `None`.
    pub needs: Vec<bool>,
    /// Parallelism of the graph.
    pub par: Par,
}

/// The backward rule of one recorded operation.
pub(crate) trait Op {
    /// Gradients with respect to each input (`None` where not needed or zero).
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>>;
}

struct Node {
    value: Tensor,
    op: Option<Box<dyn Op>>,
    inputs: Vec<usize>,
    requires_grad: bool,
    param: Option<ParamKey>,
}

/// A tape of tensor operations supporting reverse-mode differentiation.
///
/// `Graph` uses interior mutability, so operations take `&self` and nest freely. It is
/// meant to live for one forward/backward pass: build it, compute a loss, call
/// [`Graph::backward`], move the gradients into the parameter store, drop it.
pub struct Graph {
    nodes: RefCell<Vec<Node>>,
    params: RefCell<BTreeMap<ParamKey, usize>>,
    record: Cell<bool>,
    par: Par,
}

/// A handle to a value in a [`Graph`]: cheap to copy, valid while the graph lives.
#[derive(Clone, Copy)]
pub struct Var<'g> {
    pub(crate) g: &'g Graph,
    pub(crate) id: usize,
}

impl std::fmt::Debug for Var<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Var(#{} {:?})", self.id, self.shape())
    }
}

/// Which leaf a gradient belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum GradKey {
    Param(ParamKey),
    Node(usize),
}

/// Gradients produced by one backward pass, keyed by parameter or leaf variable.
#[derive(Default)]
pub struct Gradients {
    entries: BTreeMap<GradKey, Tensor>,
}

impl Gradients {
    /// Gradient of a parameter of `store`, if the loss depended on it.
    pub fn param(&self, store: &ParamStore, id: ParamId) -> Option<&Tensor> {
        self.entries.get(&GradKey::Param((store.uid(), id.index())))
    }

    /// Gradient of a leaf made by [`Graph::variable`].
    pub fn of(&self, var: Var<'_>) -> Option<&Tensor> {
        self.entries.get(&GradKey::Node(var.id))
    }

    /// Number of gradients held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no gradient is held.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Removes and returns the gradients of `store`'s parameters, by parameter index.
    pub(crate) fn take_store(&mut self, uid: u64) -> Vec<(usize, Tensor)> {
        let keys: Vec<GradKey> = self
            .entries
            .keys()
            .filter(|k| matches!(k, GradKey::Param((u, _)) if *u == uid))
            .copied()
            .collect();
        keys.into_iter()
            .filter_map(|k| {
                let t = self.entries.remove(&k)?;
                match k {
                    GradKey::Param((_, i)) => Some((i, t)),
                    GradKey::Node(_) => None,
                }
            })
            .collect()
    }
}

/// Adds `g` into `slot` (moving it in when the slot is empty).
pub(crate) fn accumulate(slot: &mut Option<Tensor>, g: Tensor) {
    match slot {
        None => *slot = Some(g),
        Some(acc) => {
            debug_assert_eq!(acc.shape(), g.shape());
            for (a, b) in acc.data_mut().iter_mut().zip(g.data()) {
                *a += b;
            }
        }
    }
}

impl Graph {
    /// A recording graph; `par` is used by the large kernels (GEMM, convolution).
    pub fn new(par: Par) -> Self {
        Self {
            nodes: RefCell::new(Vec::new()),
            params: RefCell::default(),
            record: Cell::new(true),
            par,
        }
    }

    /// A graph that records nothing for backward (inference).
    pub fn no_grad(par: Par) -> Self {
        let g = Self::new(par);
        g.record.set(false);
        g
    }

    /// The graph's parallelism.
    pub fn par(&self) -> Par {
        self.par
    }

    /// True while operations are recorded for backward.
    pub fn is_recording(&self) -> bool {
        self.record.get()
    }

    /// Number of nodes so far.
    pub fn len(&self) -> usize {
        self.nodes.borrow().len()
    }

    /// True when the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn push_node(&self, node: Node) -> Var<'_> {
        let mut nodes = self.nodes.borrow_mut();
        nodes.push(node);
        Var {
            g: self,
            id: nodes.len() - 1,
        }
    }

    /// A constant (never differentiated).
    pub fn constant(&self, value: Tensor) -> Var<'_> {
        self.push_node(Node {
            value,
            op: None,
            inputs: Vec::new(),
            requires_grad: false,
            param: None,
        })
    }

    /// A leaf whose gradient [`Graph::backward`] returns (see [`Gradients::of`]).
    pub fn variable(&self, value: Tensor) -> Var<'_> {
        let rg = self.is_recording();
        self.push_node(Node {
            value,
            op: None,
            inputs: Vec::new(),
            requires_grad: rg,
            param: None,
        })
    }

    /// The node of parameter `id` of `store` (created on first use, then reused).
    /// Frozen parameters, and all parameters in a no-grad graph, enter as constants.
    pub fn param(&self, store: &ParamStore, id: ParamId) -> Var<'_> {
        let key = (store.uid(), id.index());
        if let Some(&nid) = self.params.borrow().get(&key) {
            return Var { g: self, id: nid };
        }
        let rg = self.is_recording() && !store.is_frozen(id);
        let v = self.push_node(Node {
            value: store.value(id).clone(),
            op: None,
            inputs: Vec::new(),
            requires_grad: rg,
            param: Some(key),
        });
        self.params.borrow_mut().insert(key, v.id);
        v
    }

    /// True when an operation on these inputs must be recorded.
    pub(crate) fn needs_record(&self, inputs: &[Var<'_>]) -> bool {
        if !self.is_recording() {
            return false;
        }
        let nodes = self.nodes.borrow();
        inputs.iter().any(|v| nodes[v.id].requires_grad)
    }

    /// Appends the result of an operation. `op` is only called (and kept) when some input
    /// requires a gradient.
    pub(crate) fn push_op<O: Op + 'static>(
        &self,
        value: Tensor,
        inputs: &[Var<'_>],
        op: impl FnOnce() -> O,
    ) -> Var<'_> {
        for v in inputs {
            assert!(
                std::ptr::eq(v.g, self),
                "operands belong to different graphs"
            );
        }
        if self.needs_record(inputs) {
            self.push_node(Node {
                value,
                op: Some(Box::new(op())),
                inputs: inputs.iter().map(|v| v.id).collect(),
                requires_grad: true,
                param: None,
            })
        } else {
            self.constant(value)
        }
    }

    /// Runs `f` with the value of a node.
    pub(crate) fn with_value<R>(&self, id: usize, f: impl FnOnce(&Tensor) -> R) -> R {
        f(&self.nodes.borrow()[id].value)
    }

    /// A clone (shared buffer) of a node's value.
    pub(crate) fn value(&self, id: usize) -> Tensor {
        self.nodes.borrow()[id].value.clone()
    }

    fn requires_grad(&self, id: usize) -> bool {
        self.nodes.borrow()[id].requires_grad
    }

    /// Back-propagates from a one-element `loss` (seed gradient 1).
    ///
    /// # Panics
    /// If `loss` has more than one element or the graph was already back-propagated.
    pub fn backward(&self, loss: Var<'_>) -> Gradients {
        let shape = loss.shape();
        assert_eq!(
            loss.value().numel(),
            1,
            "backward needs a one-element loss, got {shape:?}"
        );
        self.backward_with(loss, Tensor::full(&shape, 1.0))
    }

    /// Back-propagates from `root` with an explicit output gradient `seed` (same shape as
    /// `root`), i.e. computes the vector–Jacobian product `seed · d root / d leaves`.
    ///
    /// Afterwards the graph stops recording and releases what backward needed, including
    /// its references to parameter values (so optimisers update them in place); forward
    /// values of other nodes stay readable.
    ///
    /// # Panics
    /// If the seed's shape differs from the root's, or on a second call.
    pub fn backward_with(&self, root: Var<'_>, seed: Tensor) -> Gradients {
        assert!(
            self.is_recording(),
            "backward on a no-grad or already back-propagated graph"
        );
        assert_eq!(seed.shape(), root.shape().as_slice(), "seed shape");
        let mut out = Gradients::default();
        {
            let nodes = self.nodes.borrow();
            let mut grads: Vec<Option<Tensor>> = vec![None; root.id + 1];
            if nodes[root.id].requires_grad {
                grads[root.id] = Some(seed);
            }
            for i in (0..=root.id).rev() {
                let Some(gy) = grads[i].take() else { continue };
                let node = &nodes[i];
                if let Some(key) = node.param {
                    out.entries.insert(GradKey::Param(key), gy);
                    continue;
                }
                let Some(op) = &node.op else {
                    if node.requires_grad {
                        out.entries.insert(GradKey::Node(i), gy);
                    }
                    continue;
                };
                let ctx = BackwardCtx {
                    inputs: node.inputs.iter().map(|&j| &nodes[j].value).collect(),
                    output: &node.value,
                    grad: gy,
                    needs: node
                        .inputs
                        .iter()
                        .map(|&j| nodes[j].requires_grad)
                        .collect(),
                    par: self.par,
                };
                let gin = op.backward(ctx);
                debug_assert_eq!(gin.len(), node.inputs.len());
                for (&j, g) in node.inputs.iter().zip(gin) {
                    if let Some(g) = g {
                        if nodes[j].requires_grad {
                            debug_assert_eq!(
                                g.shape(),
                                nodes[j].value.shape(),
                                "grad shape of node {j}"
                            );
                            accumulate(&mut grads[j], g);
                        }
                    }
                }
            }
        }
        self.record.set(false);
        let mut nodes = self.nodes.borrow_mut();
        for n in nodes.iter_mut() {
            n.op = None;
            n.inputs = Vec::new();
            if n.param.is_some() {
                n.value = Tensor::zeros(&[0]);
            }
        }
        self.params.borrow_mut().clear();
        out
    }
}

impl<'g> Var<'g> {
    /// The graph this variable lives in.
    pub fn graph(&self) -> &'g Graph {
        self.g
    }

    /// The value (shares the buffer; no copy).
    pub fn value(&self) -> Tensor {
        self.g.value(self.id)
    }

    /// The shape.
    pub fn shape(&self) -> Vec<usize> {
        self.g.with_value(self.id, |t| t.shape().to_vec())
    }

    /// Size of dimension `d` (negative counts from the end).
    pub fn dim(&self, d: isize) -> usize {
        self.g.with_value(self.id, |t| {
            let r = t.rank() as isize;
            let i = if d < 0 { r + d } else { d };
            assert!(
                (0..r).contains(&i),
                "dimension {d} out of range for rank {r}"
            );
            t.shape()[i as usize]
        })
    }

    /// Number of elements.
    pub fn numel(&self) -> usize {
        self.g.with_value(self.id, |t| t.numel())
    }

    /// The values as a vector.
    pub fn to_vec(&self) -> Vec<f32> {
        self.g.with_value(self.id, |t| t.data().to_vec())
    }

    /// The value of a one-element variable.
    ///
    /// # Panics
    /// If the variable has more than one element.
    pub fn item(&self) -> f32 {
        self.g.with_value(self.id, |t| {
            t.item()
                .expect("item() of a tensor with more than one element")
        })
    }

    /// True when gradients flow through this variable.
    pub fn requires_grad(&self) -> bool {
        self.g.requires_grad(self.id)
    }

    /// The same value as a constant: gradients stop here (stop-gradient).
    pub fn detach(self) -> Var<'g> {
        self.g.constant(self.value())
    }
}
