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
    /// A shifted u8 image.
    pub bytes: Vec<u8>,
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

/// Converts one image's bytes into `dst` (resized to fit).
fn convert_image(bytes: &[u8], map: &ByteMap, dst: &mut Vec<f32>) {
    dst.resize(bytes.len(), 0.0);
    convert_bytes(bytes, dst, map);
}

/// Writes image `src` (NCHW bytes) shifted by `[dx, dy]` with replicate padding `pad` into
/// `dst`: the source column of output column x is clamp(x + dx − pad), the source row of
/// output row y is clamp(y + dy − pad), i.e. replicated edges around a contiguous middle.
fn shift_bytes(src: &[u8], g: &ConvGeom, [dx, dy]: [usize; 2], pad: usize, dst: &mut Vec<u8>) {
    let (h, w) = (g.h, g.w);
    dst.resize(g.in_len(), 0);
    let p = pad as isize;
    let sh = dx as isize - p;
    let lo = (-sh).clamp(0, w as isize) as usize;
    let hi = (w as isize - sh).clamp(lo as isize, w as isize) as usize;
    let s0 = (lo as isize + sh) as usize;
    for c in 0..g.c_in {
        for y in 0..h {
            let sy = (y as isize + dy as isize - p).clamp(0, h as isize - 1) as usize;
            let srow = &src[(c * h + sy) * w..(c * h + sy + 1) * w];
            let row = &mut dst[(c * h + y) * w..(c * h + y + 1) * w];
            row[..lo].fill(srow[0]);
            row[lo..hi].copy_from_slice(&srow[s0..s0 + (hi - lo)]);
            row[hi..].fill(srow[w - 1]);
        }
    }
}

impl Source {
    /// The bytes of image `n` of a pixel source, shifted into `buf` when it has a shift.
    fn pixels<'a>(
        images: &'a ImageBatch,
        shift: &Option<ImageShift>,
        n: usize,
        g: &ConvGeom,
        buf: &'a mut Vec<u8>,
    ) -> &'a [u8] {
        let len = g.in_len();
        let src = &images.data()[n * len..(n + 1) * len];
        match shift {
            None => src,
            Some(s) => {
                shift_bytes(src, g, s.shifts[n], s.pad, buf);
                buf
            }
        }
    }

    /// The f32 NCHW image `n`, borrowed or converted into `scratch`.
    pub(super) fn image<'a>(
        &'a self,
        n: usize,
        g: &ConvGeom,
        scratch: &'a mut Scratch,
    ) -> &'a [f32] {
        let len = g.in_len();
        match self {
            Source::F32(t) => &t.data()[n * len..(n + 1) * len],
            Source::Pixels { images, map, shift } => {
                let bytes = Self::pixels(images, shift, n, g, &mut scratch.bytes);
                convert_image(bytes, map, &mut scratch.image);
                &scratch.image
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
            // Bytes to the split layout in one pass where the conversion is the reciprocal
            // product (the wide kernels run at the AVX-512 level, which has FMA).
            Source::Pixels {
                images,
                map:
                    ByteMap {
                        divisor,
                        offset,
                        recip: Some(r),
                        ..
                    },
                shift,
            } => {
                let bytes = Self::pixels(images, shift, n, g, &mut scratch.bytes);
                k::split_bytes_image(g, bytes, [*divisor, *r, *offset], &mut scratch.split);
            }
            Source::Pixels { images, map, shift } => {
                let bytes = Self::pixels(images, shift, n, g, &mut scratch.bytes);
                convert_image(bytes, map, &mut scratch.image);
                k::split_image(g, &scratch.image, &mut scratch.split);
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

    /// The fused byte-to-split conversion gives the bits of converting the image and then
    /// splitting it, with and without shifts, for widths that leave every tail.
    #[test]
    fn fused_split_conversion_gives_the_two_pass_bits() {
        use crate::tensor::ImageBatch;
        let mut rng = vtlift_rng::Rng::for_purpose(7, "fused split test");
        for (c_in, h, w, stride) in [
            (9, 64, 64, 2),
            (2, 33, 57, 2),
            (3, 30, 70, 1),
            (1, 40, 49, 2),
        ] {
            let g = ConvGeom {
                c_in,
                h,
                w,
                c_out: 16,
                kh: 3,
                kw: 3,
                stride,
            };
            if !simd::with_level(simd::detect(), || k::wide_applies(&g)) {
                println!("SKIPPED fused split conversion for {g:?}: the wide kernels need AVX-512, the best level here is {:?}", simd::detect());
                continue;
            }
            let n = 3;
            let bytes: Vec<u8> = (0..n * g.in_len()).map(|_| rng.index(256) as u8).collect();
            let images = ImageBatch::new([n, c_in, h, w], bytes).unwrap();
            for shift in [None, Some(ImageShift::random(n, 4, &mut rng))] {
                for divisor in [255.0, 7.3] {
                    let src = Source::Pixels {
                        images: images.clone(),
                        map: ByteMap::new(divisor, -0.5),
                        shift: shift.clone(),
                    };
                    simd::with_level(simd::detect(), || {
                        let mut sc = Scratch::default();
                        for i in 0..n {
                            let fused = src.image_split(i, &g, &mut sc).to_vec();
                            let mut img = Scratch::default();
                            let x = src.image(i, &g, &mut img).to_vec();
                            let mut two_pass = Vec::new();
                            k::split_image(&g, &x, &mut two_pass);
                            let bits =
                                |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                            assert_eq!(bits(&fused), bits(&two_pass), "{g:?} {divisor} image {i}");
                        }
                    });
                }
            }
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
