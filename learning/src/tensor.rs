//! Dense row-major f32 tensors and u8 image batches.
//!
//! A [`Tensor`] is a shape plus a shared, reference-counted buffer: cloning is cheap and
//! writing goes through copy-on-write ([`Tensor::data_mut`]). Shapes are batch-first
//! (`[N, features]`, `[N, C, H, W]`).

use std::sync::Arc;

use crate::error::{Error, Result};

/// Number of elements of a shape (1 for the scalar shape `[]`).
pub fn numel(shape: &[usize]) -> usize {
    shape.iter().product()
}

/// A dense, row-major (last index fastest) f32 tensor.
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    shape: Vec<usize>,
    data: Arc<Vec<f32>>,
}

impl Tensor {
    /// A tensor from a shape and row-major data; the lengths must agree.
    pub fn new(shape: &[usize], data: Vec<f32>) -> Result<Self> {
        let expected = numel(shape);
        if expected != data.len() {
            return Err(Error::DataLength {
                shape: shape.to_vec(),
                expected,
                got: data.len(),
            });
        }
        Ok(Self {
            shape: shape.to_vec(),
            data: Arc::new(data),
        })
    }

    /// Like [`Tensor::new`] for internal callers that computed matching lengths.
    pub(crate) fn from_parts(shape: Vec<usize>, data: Vec<f32>) -> Self {
        debug_assert_eq!(numel(&shape), data.len(), "shape {shape:?}");
        Self {
            shape,
            data: Arc::new(data),
        }
    }

    /// A tensor filled with `value`.
    pub fn full(shape: &[usize], value: f32) -> Self {
        Self::from_parts(shape.to_vec(), vec![value; numel(shape)])
    }

    /// A tensor of zeros.
    pub fn zeros(shape: &[usize]) -> Self {
        Self::full(shape, 0.0)
    }

    /// A tensor of ones.
    pub fn ones(shape: &[usize]) -> Self {
        Self::full(shape, 1.0)
    }

    /// A 0-dimensional tensor holding one value.
    pub fn scalar(value: f32) -> Self {
        Self::from_parts(Vec::new(), vec![value])
    }

    /// A tensor whose element at flat (row-major) index `i` is `f(i)`.
    pub fn from_fn(shape: &[usize], f: impl FnMut(usize) -> f32) -> Self {
        Self::from_parts(shape.to_vec(), (0..numel(shape)).map(f).collect())
    }

    /// The shape.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Number of dimensions.
    pub fn rank(&self) -> usize {
        self.shape.len()
    }

    /// Number of elements.
    pub fn numel(&self) -> usize {
        self.data.len()
    }

    /// The row-major data.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Mutable access to the data; copies the buffer first if it is shared.
    pub fn data_mut(&mut self) -> &mut [f32] {
        Arc::make_mut(&mut self.data).as_mut_slice()
    }

    /// The data as an owned vector (no copy when the buffer is not shared).
    pub fn into_vec(self) -> Vec<f32> {
        Arc::try_unwrap(self.data).unwrap_or_else(|shared| (*shared).clone())
    }

    /// The same data with another shape of equal element count.
    pub fn reshape(&self, shape: &[usize]) -> Result<Self> {
        if numel(shape) != self.numel() {
            return Err(Error::Shape {
                op: "reshape",
                expected: format!("{} elements", numel(shape)),
                got: self.shape.clone(),
            });
        }
        Ok(Self {
            shape: shape.to_vec(),
            data: Arc::clone(&self.data),
        })
    }

    pub(crate) fn reshaped(&self, shape: Vec<usize>) -> Self {
        debug_assert_eq!(numel(&shape), self.numel());
        Self {
            shape,
            data: Arc::clone(&self.data),
        }
    }

    /// The value of a one-element tensor (any rank), or `None`.
    pub fn item(&self) -> Option<f32> {
        (self.data.len() == 1).then(|| self.data[0])
    }

    /// True when both tensors share one buffer (no copy was made).
    pub fn shares_buffer(&self, other: &Tensor) -> bool {
        Arc::ptr_eq(&self.data, &other.data)
    }

    /// True when every element is finite.
    pub fn all_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }

    /// Element at a multi-index.
    ///
    /// # Panics
    /// If the index has the wrong rank or is out of bounds.
    pub fn at(&self, index: &[usize]) -> f32 {
        assert_eq!(index.len(), self.rank(), "index rank");
        let mut flat = 0;
        for (i, (&ix, &n)) in index.iter().zip(&self.shape).enumerate() {
            assert!(ix < n, "index {ix} out of bounds for dim {i} of size {n}");
            flat = flat * n + ix;
        }
        self.data[flat]
    }
}

/// A batch of u8 images, `[N, C, H, W]` row-major (PyTorch's NCHW), e.g. stacked RGB frames.
///
/// Images enter a graph through [`crate::Graph::conv2d_pixels`], which converts them to
/// f32 on the fly; they never carry gradients.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageBatch {
    shape: [usize; 4],
    data: Arc<Vec<u8>>,
}

impl ImageBatch {
    /// A batch from a shape `[N, C, H, W]` and row-major bytes.
    pub fn new(shape: [usize; 4], data: Vec<u8>) -> Result<Self> {
        let expected = numel(&shape);
        if expected != data.len() {
            return Err(Error::DataLength {
                shape: shape.to_vec(),
                expected,
                got: data.len(),
            });
        }
        Ok(Self {
            shape,
            data: Arc::new(data),
        })
    }

    /// `[N, C, H, W]`.
    pub fn shape(&self) -> [usize; 4] {
        self.shape
    }

    /// The bytes, row-major.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// Images `start..start + len` as a new batch (copies those bytes).
    ///
    /// # Panics
    /// If the range exceeds the batch.
    pub fn narrow(&self, start: usize, len: usize) -> Self {
        let [n, c, h, w] = self.shape;
        assert!(
            start + len <= n,
            "image range {start}..{} exceeds batch {n}",
            start + len
        );
        let per = c * h * w;
        Self {
            shape: [len, c, h, w],
            data: Arc::new(self.data[start * per..(start + len) * per].to_vec()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn construction_checks_lengths_and_reshape_shares() {
        assert!(matches!(
            Tensor::new(&[2, 3], vec![0.0; 5]),
            Err(Error::DataLength { .. })
        ));
        let t = Tensor::new(&[2, 3], (0..6).map(|v| v as f32).collect()).unwrap();
        assert_eq!(t.at(&[1, 2]), 5.0);
        let r = t.reshape(&[3, 2]).unwrap();
        assert!(r.shares_buffer(&t));
        assert!(t.reshape(&[4]).is_err());
        let mut c = t.clone();
        c.data_mut()[0] = 9.0;
        assert_eq!(t.data()[0], 0.0, "copy on write");
        assert_eq!(Tensor::scalar(2.5).item(), Some(2.5));
        assert!(ImageBatch::new([1, 1, 2, 2], vec![0; 3]).is_err());
    }
}
