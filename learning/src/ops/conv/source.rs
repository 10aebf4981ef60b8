//! Where a convolution's input images come from: an f32 tensor, or u8 images converted
//! (and optionally shifted) one at a time.

use crate::kernels::conv::{self as k, ConvGeom};
use crate::kernels::simd;
use crate::tensor::{ImageBatch, Tensor};

use super::ImageShift;

/// The input of a convolution op.
pub(super) enum Source {
    /// An f32 NCHW tensor.
    F32(Tensor),
    /// u8 NCHW images mapped by `byte / divisor + offset`, optionally shifted.
    Pixels {
        images: ImageBatch,
        map: ByteMap,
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

/// How bytes become floats: `byte / divisor + offset`. The quotient is computed as a
/// reciprocal product with one fused correction step, `q = b·r; q += (b − q·d)·r`, when
/// that gives the bits of the f32 division for all 256 bytes (checked when the map is
/// made; true for 255), and by the division otherwise. The product path avoids vector
/// division, the slowest instruction of the conversion. Where the fused steps would be a
/// software `fmaf` (the portable level on an x86-64 build without FMA), a 256-entry table
/// of the division's results is read instead: the same bits, at a load per byte.
#[derive(Clone, Debug)]
pub(super) struct ByteMap {
    divisor: f32,
    offset: f32,
    recip: Option<f32>,
    table: Box<[f32; 256]>,
}

/// The corrected reciprocal quotient `b / d`.
#[inline(always)]
fn corrected_quotient(b: f32, d: f32, r: f32) -> f32 {
    let q = b * r;
    let e = (-q).mul_add(d, b);
    e.mul_add(r, q)
}

impl ByteMap {
    pub(super) fn new(divisor: f32, offset: f32) -> Self {
        let r = 1.0 / divisor;
        let exact = (0..256u32).all(|b| {
            let b = b as f32;
            corrected_quotient(b, divisor, r).to_bits() == (b / divisor).to_bits()
        });
        let mut table = Box::new([0.0f32; 256]);
        for (b, t) in table.iter_mut().enumerate() {
            *t = b as f32 / divisor + offset;
        }
        Self {
            divisor,
            offset,
            recip: exact.then_some(r),
            table,
        }
    }

    /// True where [`corrected_quotient`]'s `mul_add` has no instruction: the portable
    /// level of a build whose baseline lacks FMA (x86-64 without `-C target-cpu`).
    fn by_table() -> bool {
        !cfg!(any(target_feature = "fma", target_arch = "aarch64"))
            && simd::level() == simd::Level::Portable
    }
}

crate::multiversion! {
    /// `dst[i] = src[i] / divisor + offset` (f32 division).
    fn convert_div(src: &[u8], dst: &mut [f32], divisor: f32, offset: f32) {
        for (d, &b) in dst.iter_mut().zip(src) {
            *d = b as f32 / divisor + offset;
        }
    }
}

crate::multiversion! {
    /// `dst[i] = src[i] / divisor + offset` through [`corrected_quotient`].
    fn convert_recip(src: &[u8], dst: &mut [f32], divisor: f32, recip: f32, offset: f32) {
        for (d, &b) in dst.iter_mut().zip(src) {
            *d = corrected_quotient(b as f32, divisor, recip) + offset;
        }
    }
}

fn convert_bytes(src: &[u8], dst: &mut [f32], map: &ByteMap) {
    if ByteMap::by_table() {
        for (d, &b) in dst.iter_mut().zip(src) {
            *d = map.table[b as usize];
        }
        return;
    }
    match map.recip {
        Some(r) => convert_recip(src, dst, map.divisor, r, map.offset),
        None => convert_div(src, dst, map.divisor, map.offset),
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
    map: &ByteMap,
    dst: &mut [f32],
) {
    let (h, w) = (g.h, g.w);
    let Some(([dx, dy], pad)) = shift else {
        convert_bytes(&src[(c * h + y) * w..(c * h + y + 1) * w], dst, map);
        return;
    };
    let p = pad as isize;
    let sy = (y as isize + dy as isize - p).clamp(0, h as isize - 1) as usize;
    let srow = &src[(c * h + sy) * w..(c * h + sy + 1) * w];
    let sh = dx as isize - p;
    let lo = (-sh).clamp(0, w as isize) as usize;
    let hi = (w as isize - sh).clamp(lo as isize, w as isize) as usize;
    let mut edge = [0.0f32; 2];
    convert_bytes(&[srow[0], srow[w - 1]], &mut edge, map);
    dst[..lo].fill(edge[0]);
    let s0 = (lo as isize + sh) as usize;
    convert_bytes(&srow[s0..s0 + (hi - lo)], &mut dst[lo..hi], map);
    dst[hi..].fill(edge[1]);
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
            Source::Pixels { images, map, shift } => {
                scratch.resize(len, 0.0);
                let src = &images.data()[n * len..(n + 1) * len];
                let sh = shift.as_ref().map(|s| (s.shifts[n], s.pad));
                for c in 0..g.c_in {
                    for y in 0..g.h {
                        let dst = &mut scratch[(c * g.h + y) * g.w..(c * g.h + y + 1) * g.w];
                        convert_row(src, g, c, y, sh, map, dst);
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
            Source::Pixels { images, map, shift } => {
                let src = &images.data()[n * len..(n + 1) * len];
                let sh = shift.as_ref().map(|s| (s.shifts[n], s.pad));
                let pitch = g.stride * g.w.div_ceil(g.stride);
                scratch.split.resize(k::split_len(g), 0.0);
                scratch.row.resize(g.w, 0.0);
                for c in 0..g.c_in {
                    for y in 0..g.h {
                        convert_row(src, g, c, y, sh, map, &mut scratch.row);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reciprocal_path_is_exact_and_used_for_255() {
        let m = ByteMap::new(255.0, -0.5);
        assert!(m.recip.is_some());
        let bytes: Vec<u8> = (0..=255).collect();
        // Every level, the table's included where the build has it, gives the division's bits.
        for level in simd::supported_levels() {
            simd::with_level(level, || {
                let mut a = vec![0.0f32; 256];
                convert_bytes(&bytes, &mut a, &m);
                for (b, v) in bytes.iter().zip(&a) {
                    assert_eq!(
                        v.to_bits(),
                        (*b as f32 / 255.0 - 0.5).to_bits(),
                        "{level:?}"
                    );
                }
                // Another divisor, whichever path its check chose.
                let odd = ByteMap::new(7.3, 0.0);
                let mut c = vec![0.0f32; 256];
                convert_bytes(&bytes, &mut c, &odd);
                for (b, v) in bytes.iter().zip(&c) {
                    assert_eq!(v.to_bits(), (*b as f32 / 7.3).to_bits(), "{level:?}");
                }
            });
        }
    }

    #[test]
    fn the_table_is_read_only_where_fma_would_be_software() {
        let portable = simd::with_level(simd::Level::Portable, ByteMap::by_table);
        assert_eq!(
            portable,
            cfg!(all(target_arch = "x86_64", not(target_feature = "fma")))
        );
        for level in simd::supported_levels() {
            if level != simd::Level::Portable {
                assert!(!simd::with_level(level, ByteMap::by_table), "{level:?}");
            }
        }
    }
}
