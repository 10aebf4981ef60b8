//! safetensors checkpoints of a [`ParamStore`] (parameters and buffers by name, f32).
//!
//! Writing goes to a temporary file in the target's directory, is flushed to disk and then
//! renamed over the target, so a crash never leaves a half-written checkpoint. Reading is
//! strict: every parameter and buffer must be present with dtype F32 and the model's shape,
//! every value finite, and the file may hold nothing else. The bytes written are a function of
//! the parameters and metadata alone. Truncated or foreign files are reported as
//! [`Error::Format`]; nothing here panics on bad input.

use std::collections::BTreeMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors};

use crate::error::{Error, Result};
use crate::nn::ParamStore;
use crate::tensor::Tensor;

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl ParamStore {
    /// Writes every parameter and buffer to `path` (safetensors, F32, little-endian) with
    /// optional string `metadata`, atomically (temporary file + rename).
    pub fn save(&self, path: impl AsRef<Path>, metadata: &BTreeMap<String, String>) -> Result<()> {
        vtlift_files::write_atomic(path, &self.to_safetensors(metadata))?;
        Ok(())
    }

    /// The safetensors bytes of this store: the same parameters and metadata always give
    /// the same bytes (tensors in name order, header keys sorted), so two identical
    /// trainings write identical files.
    pub fn to_safetensors(&self, metadata: &BTreeMap<String, String>) -> Vec<u8> {
        let mut tensors: Vec<(&str, &Tensor)> = self.named_tensors().collect();
        tensors.sort_by(|a, b| a.0.cmp(b.0));
        // serde_json's Map is ordered by key, so the header is canonical.
        let mut header = serde_json::Map::new();
        if !metadata.is_empty() {
            header.insert("__metadata__".into(), serde_json::json!(metadata));
        }
        let mut offset = 0usize;
        for (name, t) in &tensors {
            let end = offset + t.numel() * 4;
            header.insert(
                name.to_string(),
                serde_json::json!({"dtype": "F32", "shape": t.shape(), "data_offsets": [offset, end]}),
            );
            offset = end;
        }
        let mut head = serde_json::Value::Object(header).to_string().into_bytes();
        // The data starts 8-byte aligned, as the format's reference writer pads it.
        while !head.len().is_multiple_of(8) {
            head.push(b' ');
        }
        let mut bytes = Vec::with_capacity(8 + head.len() + offset);
        bytes.extend_from_slice(&(head.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&head);
        for (_, t) in &tensors {
            for v in t.data() {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        bytes
    }

    /// Reads `path` into this store's parameters and buffers (matched by name; shapes must
    /// agree; no extra or missing tensors) and returns the file's metadata. On any error the
    /// store is left unchanged.
    pub fn load(&mut self, path: impl AsRef<Path>) -> Result<BTreeMap<String, String>> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(io(path))?;
        let st = SafeTensors::deserialize(&bytes).map_err(|e| Error::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let file_names: std::collections::BTreeSet<String> =
            st.names().into_iter().map(str::to_string).collect();
        let mut staged: Vec<(String, Vec<f32>)> = Vec::new();
        for (name, t) in self.named_tensors() {
            let view = st.tensor(name).map_err(|_| Error::MissingTensor {
                path: path.to_path_buf(),
                name: name.to_string(),
            })?;
            if view.dtype() != Dtype::F32 {
                return Err(Error::Dtype {
                    path: path.to_path_buf(),
                    name: name.to_string(),
                    dtype: format!("{:?}", view.dtype()),
                });
            }
            if view.shape() != t.shape() {
                return Err(Error::TensorShape {
                    path: path.to_path_buf(),
                    name: name.to_string(),
                    expected: t.shape().to_vec(),
                    found: view.shape().to_vec(),
                });
            }
            let data: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            if data.len() != t.numel() {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    reason: format!("tensor `{name}` has a short buffer"),
                });
            }
            if let Some(k) = data.iter().position(|v| !v.is_finite()) {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    reason: format!(
                        "tensor `{name}` holds a non-finite value ({}) at element {k}",
                        data[k]
                    ),
                });
            }
            staged.push((name.to_string(), data));
        }
        if let Some(extra) = file_names
            .iter()
            .find(|n| self.id(n).is_none() && self.buffer_id(n).is_none())
        {
            return Err(Error::UnexpectedTensor {
                path: path.to_path_buf(),
                name: extra.clone(),
            });
        }
        let metadata = match SafeTensors::read_metadata(&bytes) {
            Ok((_, m)) => m
                .metadata()
                .clone()
                .unwrap_or_default()
                .into_iter()
                .collect(),
            Err(e) => {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                })
            }
        };
        for (name, data) in staged {
            if let Some(t) = self.tensor_mut(&name) {
                let shape = t.shape().to_vec();
                *t = Tensor::from_parts(shape, data);
            }
        }
        Ok(metadata)
    }
}

/// The string metadata of a checkpoint file, without loading tensors.
pub fn read_metadata(path: impl AsRef<Path>) -> Result<BTreeMap<String, String>> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(io(path))?;
    SafeTensors::deserialize(&bytes).map_err(|e| Error::Format {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let (_, m) = SafeTensors::read_metadata(&bytes).map_err(|e| Error::Format {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok(m.metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .collect())
}
