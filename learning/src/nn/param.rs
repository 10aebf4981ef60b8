//! Named parameter sets: values, accumulated gradients, frozen flags and buffers.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};
use crate::graph::{accumulate, Gradients};
use crate::tensor::Tensor;

/// Index of a parameter in its [`ParamStore`]. Stores cloned from one another share ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ParamId(usize);

impl ParamId {
    /// Position in the store.
    pub fn index(self) -> usize {
        self.0
    }
}

/// Index of a buffer (a saved, non-trained tensor such as normalisation statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BufferId(usize);

/// Identity of a store, so that a graph can route gradients to the right one. Purely an
/// identity: it never influences numbers.
static NEXT_UID: AtomicU64 = AtomicU64::new(1);

/// A set of named parameters (trained tensors) and buffers (saved, not trained), in
/// registration order, with PyTorch-style hierarchical names (`encoder.fusion.0.weight`).
///
/// Modules hold [`ParamId`]s, not tensors, so one module structure works with any store of
/// the same layout: a `clone()` of the store is an independent copy (a target network or
/// an EMA) usable with the same module.
#[derive(Debug)]
pub struct ParamStore {
    uid: u64,
    names: Vec<String>,
    values: Vec<Tensor>,
    grads: Vec<Option<Tensor>>,
    frozen: Vec<bool>,
    buffer_names: Vec<String>,
    buffers: Vec<Tensor>,
    index: BTreeMap<String, Slot>,
}

#[derive(Clone, Copy, Debug)]
enum Slot {
    Param(usize),
    Buffer(usize),
}

impl Default for ParamStore {
    fn default() -> Self {
        Self::new()
    }
}

impl Clone for ParamStore {
    /// An independent copy of values, buffers and frozen flags (gradients are not copied).
    /// Buffers share memory until either copy writes (copy-on-write).
    fn clone(&self) -> Self {
        Self {
            uid: NEXT_UID.fetch_add(1, Ordering::Relaxed),
            names: self.names.clone(),
            values: self.values.clone(),
            grads: vec![None; self.values.len()],
            frozen: self.frozen.clone(),
            buffer_names: self.buffer_names.clone(),
            buffers: self.buffers.clone(),
            index: self.index.clone(),
        }
    }
}

impl ParamStore {
    /// An empty store.
    pub fn new() -> Self {
        Self {
            uid: NEXT_UID.fetch_add(1, Ordering::Relaxed),
            names: Vec::new(),
            values: Vec::new(),
            grads: Vec::new(),
            frozen: Vec::new(),
            buffer_names: Vec::new(),
            buffers: Vec::new(),
            index: BTreeMap::new(),
        }
    }

    pub(crate) fn uid(&self) -> u64 {
        self.uid
    }

    /// Registers a parameter, or fails if the name is taken.
    pub fn try_add(&mut self, name: &str, value: Tensor) -> Result<ParamId> {
        if self.index.contains_key(name) {
            return Err(Error::DuplicateName(name.to_string()));
        }
        let i = self.values.len();
        self.index.insert(name.to_string(), Slot::Param(i));
        self.names.push(name.to_string());
        self.values.push(value);
        self.grads.push(None);
        self.frozen.push(false);
        Ok(ParamId(i))
    }

    /// Registers a parameter.
    ///
    /// # Panics
    /// If the name is taken (a bug in the model definition).
    #[track_caller]
    pub fn add(&mut self, name: &str, value: Tensor) -> ParamId {
        match self.try_add(name, value) {
            Ok(id) => id,
            Err(e) => panic!("{e}"),
        }
    }

    /// Registers a buffer, or fails if the name is taken.
    pub fn try_add_buffer(&mut self, name: &str, value: Tensor) -> Result<BufferId> {
        if self.index.contains_key(name) {
            return Err(Error::DuplicateName(name.to_string()));
        }
        let i = self.buffers.len();
        self.index.insert(name.to_string(), Slot::Buffer(i));
        self.buffer_names.push(name.to_string());
        self.buffers.push(value);
        Ok(BufferId(i))
    }

    /// Registers a buffer.
    ///
    /// # Panics
    /// If the name is taken.
    #[track_caller]
    pub fn add_buffer(&mut self, name: &str, value: Tensor) -> BufferId {
        match self.try_add_buffer(name, value) {
            Ok(id) => id,
            Err(e) => panic!("{e}"),
        }
    }

    /// Number of parameter tensors.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when the store has no parameters.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Total number of parameter elements (PyTorch's `sum(p.numel() for p in parameters())`);
    /// buffers are not counted.
    pub fn num_params(&self) -> usize {
        self.values.iter().map(Tensor::numel).sum()
    }

    /// Total elements of the parameters whose name starts with `prefix`.
    pub fn num_params_under(&self, prefix: &str) -> usize {
        self.names
            .iter()
            .zip(&self.values)
            .filter(|(n, _)| n.starts_with(prefix))
            .map(|(_, v)| v.numel())
            .sum()
    }

    /// All parameter ids in registration order.
    pub fn ids(&self) -> impl Iterator<Item = ParamId> + '_ {
        (0..self.values.len()).map(ParamId)
    }

    /// All buffer ids in registration order.
    pub fn buffer_ids(&self) -> impl Iterator<Item = BufferId> + '_ {
        (0..self.buffers.len()).map(BufferId)
    }

    /// The parameter called `name`.
    pub fn id(&self, name: &str) -> Option<ParamId> {
        match self.index.get(name) {
            Some(Slot::Param(i)) => Some(ParamId(*i)),
            _ => None,
        }
    }

    /// The buffer called `name`.
    pub fn buffer_id(&self, name: &str) -> Option<BufferId> {
        match self.index.get(name) {
            Some(Slot::Buffer(i)) => Some(BufferId(*i)),
            _ => None,
        }
    }

    /// A parameter's name.
    pub fn name(&self, id: ParamId) -> &str {
        &self.names[id.0]
    }

    /// A buffer's name.
    pub fn buffer_name(&self, id: BufferId) -> &str {
        &self.buffer_names[id.0]
    }

    /// A parameter's value.
    pub fn value(&self, id: ParamId) -> &Tensor {
        &self.values[id.0]
    }

    /// Mutable access to a parameter's value (shape changes are the caller's business;
    /// prefer [`ParamStore::set_value`]).
    pub fn value_mut(&mut self, id: ParamId) -> &mut Tensor {
        &mut self.values[id.0]
    }

    /// Replaces a parameter's value; the shape must stay the same.
    pub fn set_value(&mut self, id: ParamId, value: Tensor) -> Result<()> {
        let old = &self.values[id.0];
        if old.shape() != value.shape() {
            return Err(Error::Shape {
                op: "ParamStore::set_value",
                expected: format!("{:?}", old.shape()),
                got: value.shape().to_vec(),
            });
        }
        self.values[id.0] = value;
        Ok(())
    }

    /// A buffer's value.
    pub fn buffer(&self, id: BufferId) -> &Tensor {
        &self.buffers[id.0]
    }

    /// Replaces a buffer's value; the shape must stay the same.
    pub fn set_buffer(&mut self, id: BufferId, value: Tensor) -> Result<()> {
        let old = &self.buffers[id.0];
        if old.shape() != value.shape() {
            return Err(Error::Shape {
                op: "ParamStore::set_buffer",
                expected: format!("{:?}", old.shape()),
                got: value.shape().to_vec(),
            });
        }
        self.buffers[id.0] = value;
        Ok(())
    }

    /// The accumulated gradient of a parameter (`None` if no backward reached it since the
    /// last [`ParamStore::zero_grad`]).
    pub fn grad(&self, id: ParamId) -> Option<&Tensor> {
        self.grads[id.0].as_ref()
    }

    /// Mutable access to an accumulated gradient.
    pub fn grad_mut(&mut self, id: ParamId) -> Option<&mut Tensor> {
        self.grads[id.0].as_mut()
    }

    /// Forgets all accumulated gradients (PyTorch's `zero_grad(set_to_none=True)`).
    pub fn zero_grad(&mut self) {
        self.grads.iter_mut().for_each(|g| *g = None);
    }

    /// Moves this store's gradients out of `grads` and adds them to the accumulated ones
    /// (so several backward passes sum, as in PyTorch). Returns how many were taken.
    pub fn accumulate(&mut self, grads: &mut Gradients) -> usize {
        let taken = grads.take_store(self.uid);
        let n = taken.len();
        for (i, g) in taken {
            accumulate(&mut self.grads[i], g);
        }
        n
    }

    /// True when a parameter is frozen (enters graphs as a constant, gets no gradient).
    pub fn is_frozen(&self, id: ParamId) -> bool {
        self.frozen[id.0]
    }

    /// Freezes or unfreezes one parameter.
    pub fn set_frozen(&mut self, id: ParamId, frozen: bool) {
        self.frozen[id.0] = frozen;
    }

    /// Freezes or unfreezes every parameter (`requires_grad_(False)` on a module).
    pub fn set_all_frozen(&mut self, frozen: bool) {
        self.frozen.iter_mut().for_each(|f| *f = frozen);
    }

    /// Number of trainable (not frozen) parameter elements.
    pub fn num_trainable(&self) -> usize {
        self.values
            .iter()
            .zip(&self.frozen)
            .filter(|(_, &f)| !f)
            .map(|(v, _)| v.numel())
            .sum()
    }

    /// Checks that `other` has the same parameter names and shapes, in the same order.
    pub fn check_same_layout(&self, other: &ParamStore) -> Result<()> {
        if self.names != other.names {
            return Err(Error::LayoutMismatch("parameter names differ".into()));
        }
        for ((n, a), b) in self.names.iter().zip(&self.values).zip(&other.values) {
            if a.shape() != b.shape() {
                return Err(Error::LayoutMismatch(format!(
                    "`{n}`: {:?} vs {:?}",
                    a.shape(),
                    b.shape()
                )));
            }
        }
        Ok(())
    }

    /// Polyak/EMA update towards `source`: `p ← p + w·(s − p)` for every parameter (PyTorch's
    /// `torch.lerp`/`_foreach_lerp_(self, source, w)`, including its formula for w ≥ 0.5).
    /// Buffers are copied from `source`.
    pub fn lerp_from(&mut self, source: &ParamStore, weight: f32) -> Result<()> {
        self.check_same_layout(source)?;
        for (p, s) in self.values.iter_mut().zip(&source.values) {
            let pd = p.data_mut();
            if weight < 0.5 {
                for (a, &b) in pd.iter_mut().zip(s.data()) {
                    *a += weight * (b - *a);
                }
            } else {
                for (a, &b) in pd.iter_mut().zip(s.data()) {
                    *a = b - (b - *a) * (1.0 - weight);
                }
            }
        }
        self.buffers.clone_from(&source.buffers);
        Ok(())
    }

    /// Copies all values and buffers from a store of the same layout.
    pub fn copy_from(&mut self, source: &ParamStore) -> Result<()> {
        self.check_same_layout(source)?;
        self.values.clone_from(&source.values);
        self.buffers.clone_from(&source.buffers);
        Ok(())
    }

    /// (name, value) of every parameter then every buffer, in registration order.
    pub fn named_tensors(&self) -> impl Iterator<Item = (&str, &Tensor)> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(&self.values)
            .chain(
                self.buffer_names
                    .iter()
                    .map(String::as_str)
                    .zip(&self.buffers),
            )
    }

    /// Mutable access to the value under `name` (parameter or buffer).
    pub(crate) fn tensor_mut(&mut self, name: &str) -> Option<&mut Tensor> {
        match self.index.get(name)? {
            Slot::Param(i) => Some(&mut self.values[*i]),
            Slot::Buffer(i) => Some(&mut self.buffers[*i]),
        }
    }

    /// Parameter values and gradients for optimisers.
    pub(crate) fn values_and_grads(
        &mut self,
    ) -> impl Iterator<Item = (usize, &mut Tensor, Option<&mut Tensor>)> {
        self.values
            .iter_mut()
            .zip(self.grads.iter_mut())
            .enumerate()
            .map(|(i, (v, g))| (i, v, g.as_mut()))
    }
}
