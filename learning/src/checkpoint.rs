//! safetensors checkpoints of a [`ParamStore`] (parameters and buffers by name, f32).
//!
//! Writing goes to a temporary file in the target's directory, is flushed to disk and then
//! renamed over the target, so a crash never leaves a half-written checkpoint. Reading is
//! strict: every parameter and buffer must be present with dtype F32 and the model's shape,
//! and the file may hold nothing else. Truncated or foreign files are reported as
//! [`Error::Format`]; nothing here panics on bad input.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, SafeTensors, View};

use crate::error::{Error, Result};
use crate::nn::ParamStore;
use crate::tensor::Tensor;

struct F32View<'a>(&'a Tensor);

impl View for F32View<'_> {
    fn dtype(&self) -> Dtype {
        Dtype::F32
    }
    fn shape(&self) -> &[usize] {
        self.0.shape()
    }
    fn data(&self) -> Cow<'_, [u8]> {
        let mut bytes = Vec::with_capacity(self.0.numel() * 4);
        for v in self.0.data() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        Cow::Owned(bytes)
    }
    fn data_len(&self) -> usize {
        self.0.numel() * 4
    }
}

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
        let path = path.as_ref();
        let tensors: Vec<(String, F32View<'_>)> = self
            .named_tensors()
            .map(|(n, t)| (n.to_string(), F32View(t)))
            .collect();
        let meta: Option<HashMap<String, String>> = if metadata.is_empty() {
            None
        } else {
            Some(
                metadata
                    .iter()
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
            )
        };
        let bytes = safetensors::tensor::serialize(tensors, meta).map_err(|e| Error::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "checkpoint".into());
        let tmp = dir.join(format!(".{file_name}.tmp-{}", std::process::id()));
        let write = || -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            Ok(())
        };
        if let Err(e) = write() {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&tmp)(e));
        }
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io(path)(e)
        })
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
