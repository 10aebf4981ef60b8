//! Where a convolution's input images come from: an f32 tensor, or u8 images converted
//! (and optionally shifted) one at a time.

use crate::kernels::conv::{self as k, ConvGeom};
use crate::tensor::{ImageBatch, Tensor};

use super::ImageShift;

/// The input of a convolution op.
pub(super) enum Source {
    /// An f32 NCHW tensor.
    F32(Tensor),
    /// u8 NCHW images mapped by `byte / divisor + offset`, optionally shifted.
    Pixels {
        images: ImageBatch,
        divisor: f32,
        offset: f32,
        shift: Option<ImageShift>,
    },
}

/// Per-thread buffers for converted and phase-split images.
#[derive(Default)]
pub(super) struct Scratch {
    /// A converted NCHW image.
    pub image: Vec<f32>,
    /// A phase-split image.
    pub split: Vec<f32>,
    /// One converted row.
    pub row: Vec<f32>,
}

crate::multiversion! {
    /// `dst[i] = src[i] / divisor + offset`.
    fn convert_bytes(src: &[u8], dst: &mut [f32], divisor: f32, offset: f32) {
        for (d, &b) in dst.iter_mut().zip(src) {
            *d = b as f32 / divisor + offset;
        }
    }
}

/// Converts row `y` of channel `c` of one u8 image into `dst` (length w), applying the
/// image's shift: the source column of output column x is clamp(x + dx − pad), i.e. a
/// replicated left edge, a contiguous middle and a replicated right edge.
fn convert_row(
    src: &[u8],
    g: &ConvGeom,
    c: usize,
    y: usize,
    shift: Option<([usize; 2], usize)>,
    div: f32,
    off: f32,
    dst: &mut [f32],
) {
    let (h, w) = (g.h, g.w);
    let Some(([dx, dy], pad)) = shift else {
        convert_bytes(&src[(c * h + y) * w..(c * h + y + 1) * w], dst, div, off);
        return;
    };
    let p = pad as isize;
    let sy = (y as isize + dy as isize - p).clamp(0, h as isize - 1) as usize;
    let srow = &src[(c * h + sy) * w..(c * h + sy + 1) * w];
    let sh = dx as isize - p;
    let lo = (-sh).clamp(0, w as isize) as usize;
    let hi = (w as isize - sh).clamp(lo as isize, w as isize) as usize;
    dst[..lo].fill(srow[0] as f32 / div + off);
    let s0 = (lo as isize + sh) as usize;
    convert_bytes(&srow[s0..s0 + (hi - lo)], &mut dst[lo..hi], div, off);
    dst[hi..].fill(srow[w - 1] as f32 / div + off);
}

impl Source {
    /// The f32 NCHW image `n`, borrowed or converted into `scratch`.
    pub(super) fn image<'a>(
        &'a self,
        n: usize,
        g: &ConvGeom,
        scratch: &'a mut Vec<f32>,
    ) -> &'a [f32] {
        let len = g.in_len();
        match self {
            Source::F32(t) => &t.data()[n * len..(n + 1) * len],
            Source::Pixels {
                images,
                divisor,
                offset,
                shift,
            } => {
                scratch.resize(len, 0.0);
                let src = &images.data()[n * len..(n + 1) * len];
                let sh = shift.as_ref().map(|s| (s.shifts[n], s.pad));
                for c in 0..g.c_in {
                    for y in 0..g.h {
                        let dst = &mut scratch[(c * g.h + y) * g.w..(c * g.h + y + 1) * g.w];
                        convert_row(src, g, c, y, sh, *divisor, *offset, dst);
                    }
                }
                scratch
            }
        }
    }

    /// Image `n` in the phase-split layout of the wide kernels (requires
    /// [`k::wide_applies`]).
    pub(super) fn image_split<'a>(
        &'a self,
        n: usize,
        g: &ConvGeom,
        scratch: &'a mut Scratch,
    ) -> &'a [f32] {
        let len = g.in_len();
        match self {
            Source::F32(t) => {
                k::split_image(g, &t.data()[n * len..(n + 1) * len], &mut scratch.split)
            }
            Source::Pixels {
                images,
                divisor,
                offset,
                shift,
            } => {
                let src = &images.data()[n * len..(n + 1) * len];
                let sh = shift.as_ref().map(|s| (s.shifts[n], s.pad));
                let pitch = g.stride * g.w.div_ceil(g.stride);
                scratch.split.resize(k::split_len(g), 0.0);
                scratch.row.resize(g.w, 0.0);
                for c in 0..g.c_in {
                    for y in 0..g.h {
                        convert_row(src, g, c, y, sh, *divisor, *offset, &mut scratch.row);
                        let r = c * g.h + y;
                        k::split_row(
                            g,
                            &scratch.row,
                            &mut scratch.split[r * pitch..(r + 1) * pitch],
                        );
                    }
                }
                let n = scratch.split.len();
                scratch.split[n - 64..].fill(0.0);
            }
        }
        &scratch.split
    }
}
