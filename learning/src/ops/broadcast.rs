//! NumPy-style broadcasting: shapes are aligned at their last dimension and a dimension of
//! size 1 (or a missing one) stretches to match.

use crate::tensor::{numel, Tensor};

/// The broadcast shape of `a` and `b`, or `None` when they are incompatible.
pub fn broadcast_shape(a: &[usize], b: &[usize]) -> Option<Vec<usize>> {
    let r = a.len().max(b.len());
    let mut out = vec![0; r];
    for i in 0..r {
        let da = if i + a.len() >= r {
            a[i + a.len() - r]
        } else {
            1
        };
        let db = if i + b.len() >= r {
            b[i + b.len() - r]
        } else {
            1
        };
        out[i] = match (da, db) {
            (x, y) if x == y => x,
            (1, y) => y,
            (x, 1) => x,
            _ => return None,
        };
    }
    Some(out)
}

/// How an operand's flat index follows the output's flat index.
#[derive(Clone, Debug)]
enum Index {
    /// Same shape: identical index.
    Same,
    /// One element.
    Scalar,
    /// The operand is the trailing `len` elements' pattern repeated (`i % len`).
    Suffix(usize),
    /// The operand repeats each element `rep` times (`i / rep`), e.g. `[N, 1]` vs `[N, D]`.
    Prefix(usize),
    /// General strides over the output dimensions (0 on broadcast ones).
    General(Vec<usize>),
}

fn index_mode(in_shape: &[usize], out: &[usize]) -> Index {
    let n_in = numel(in_shape);
    let n_out = numel(out);
    if n_in == n_out {
        return Index::Same;
    }
    if n_in == 1 {
        return Index::Scalar;
    }
    // Pad to the output rank.
    let r = out.len();
    let mut s = vec![1; r];
    s[r - in_shape.len()..].copy_from_slice(in_shape);
    // Suffix: leading dims all 1, trailing equal.
    if let Some(first) = s.iter().position(|&d| d != 1) {
        if s[first..] == out[first..] {
            return Index::Suffix(n_in);
        }
        // Prefix: trailing dims all 1, leading equal.
        if let Some(last) = s.iter().rposition(|&d| d != 1) {
            if s[..=last] == out[..=last] && s[last + 1..].iter().all(|&d| d == 1) {
                return Index::Prefix(numel(&out[last + 1..]));
            }
        }
    }
    let mut strides = vec![0; r];
    let mut st = 1;
    for i in (0..r).rev() {
        strides[i] = if s[i] == 1 { 0 } else { st };
        st *= s[i];
    }
    Index::General(strides)
}

/// Flat operand indices for every output index.
fn indices(mode: &Index, out: &[usize]) -> Option<Vec<usize>> {
    match mode {
        Index::Same | Index::Scalar | Index::Suffix(_) | Index::Prefix(_) => None,
        Index::General(strides) => {
            let n = numel(out);
            let mut idx = Vec::with_capacity(n);
            let r = out.len();
            let mut counter = vec![0usize; r];
            let mut flat = 0usize;
            for _ in 0..n {
                idx.push(flat);
                for d in (0..r).rev() {
                    counter[d] += 1;
                    flat += strides[d];
                    if counter[d] < out[d] {
                        break;
                    }
                    flat -= strides[d] * out[d];
                    counter[d] = 0;
                }
            }
            Some(idx)
        }
    }
}

/// Operand access for broadcast loops.
pub(crate) struct Bcast<'a> {
    data: &'a [f32],
    mode: Index,
    idx: Option<Vec<usize>>,
}

impl<'a> Bcast<'a> {
    pub(crate) fn new(t: &'a Tensor, out: &[usize]) -> Self {
        let mode = index_mode(t.shape(), out);
        let idx = indices(&mode, out);
        Self {
            data: t.data(),
            mode,
            idx,
        }
    }

    /// True when the operand is used element for element.
    pub(crate) fn is_same(&self) -> bool {
        matches!(self.mode, Index::Same)
    }

    /// The operand's slice (meaningful with [`Bcast::is_same`]).
    pub(crate) fn data(&self) -> &'a [f32] {
        self.data
    }

    #[inline]
    pub(crate) fn get(&self, i: usize) -> f32 {
        match &self.mode {
            Index::Same => self.data[i],
            Index::Scalar => self.data[0],
            Index::Suffix(n) => self.data[i % n],
            Index::Prefix(rep) => self.data[i / rep],
            Index::General(_) => self.data[self.idx.as_ref().map_or(0, |v| v[i])],
        }
    }

    #[inline]
    fn flat(&self, i: usize) -> usize {
        match &self.mode {
            Index::Same => i,
            Index::Scalar => 0,
            Index::Suffix(n) => i % n,
            Index::Prefix(rep) => i / rep,
            Index::General(_) => self.idx.as_ref().map_or(0, |v| v[i]),
        }
    }
}

/// Sums `g` (of the broadcast output shape) down to `shape`: the gradient of a broadcast.
pub fn reduce_to(g: &Tensor, shape: &[usize]) -> Tensor {
    if g.shape() == shape {
        return g.clone();
    }
    let n = numel(shape);
    let mut out = vec![0.0f32; n];
    let b = Bcast {
        data: &[],
        mode: index_mode(shape, g.shape()),
        idx: None,
    };
    let b = Bcast {
        idx: indices(&b.mode, g.shape()),
        ..b
    };
    match b.mode {
        Index::Scalar => {
            out[0] = g.data().iter().sum();
        }
        Index::Suffix(len) => {
            for chunk in g.data().chunks(len) {
                for (o, v) in out.iter_mut().zip(chunk) {
                    *o += v;
                }
            }
        }
        Index::Prefix(rep) => {
            for (o, chunk) in out.iter_mut().zip(g.data().chunks(rep)) {
                *o = chunk.iter().sum();
            }
        }
        _ => {
            for (i, v) in g.data().iter().enumerate() {
                out[b.flat(i)] += v;
            }
        }
    }
    Tensor::from_parts(shape.to_vec(), out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_reductions() {
        assert_eq!(broadcast_shape(&[4, 1, 3], &[2, 1]), Some(vec![4, 2, 3]));
        assert_eq!(broadcast_shape(&[3], &[2, 3]), Some(vec![2, 3]));
        assert_eq!(broadcast_shape(&[2, 3], &[3, 2]), None);
        let g = Tensor::from_fn(&[2, 3, 2], |i| i as f32);
        let r = reduce_to(&g, &[3, 1]);
        // sum over dims 0 and 2: rows j -> Σ_i Σ_k g[i, j, k]
        let want: Vec<f32> = (0..3)
            .map(|j| {
                (0..2)
                    .flat_map(|i| (0..2).map(move |k| (i * 6 + j * 2 + k) as f32))
                    .sum()
            })
            .collect();
        assert_eq!(r.data(), want.as_slice());
        assert_eq!(reduce_to(&g, &[2]).data(), &[30.0, 36.0]);
        assert_eq!(reduce_to(&g, &[]).data(), &[66.0]);
        assert_eq!(reduce_to(&g, &[2, 1, 1]).data(), &[15.0, 51.0]);
        let b = Tensor::from_fn(&[3, 1], |i| i as f32);
        let bc = Bcast::new(&b, &[2, 3, 2]);
        assert_eq!(bc.get(3), 1.0);
        assert_eq!(bc.get(11), 2.0);
    }
}
