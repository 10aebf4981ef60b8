//! 2-D convolution (valid padding, NCHW, PyTorch weight layout), optionally fused with a
//! ReLU, on f32 tensors or directly on u8 image batches.
//!
//! The image form maps bytes by `byte / divisor + offset` (e.g. TD-MPC2's `x/255 − 0.5`;
//! see `source::ByteMap` for how the bits of that division are kept) and can apply a
//! per-image integer shift with replicate padding (TD-MPC2's ShiftAug for integer shifts)
//! while it converts, one image at a time, so the f32 batch is never materialised. Where
//! the wide AVX-512 kernel runs, the bytes go straight to its phase-split layout.
//!
//! Work is split over images; the weight gradient is summed per fixed block of images and
//! the blocks are added in order, so results do not depend on the number of threads.

use faer::Par;
use rayon::prelude::*;
use vtlift_rng::Rng;

use crate::graph::{BackwardCtx, Graph, Op, Var};
use crate::kernels::conv::{self as k, ConvGeom, LANES};
use crate::memory;
use crate::profile::{self, Phase};
use crate::tensor::{ImageBatch, Tensor};

mod source;
use source::{ByteMap, Scratch, Source};

thread_local! {
    /// Each worker's conversion buffers, kept between ops.
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

/// `f` on this thread's conversion buffers.
fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut scratch = SCRATCH.take();
    let r = f(&mut scratch);
    SCRATCH.set(scratch);
    r
}

/// Images per block of the weight-gradient sum (fixed, for thread-count independence).
const GRAD_BLOCK: usize = 4;

/// Per-image integer shifts with replicate padding: image `n` is padded by `pad` pixels
/// (edge values repeated) and cropped back at offset `shifts[n] = [dx, dy]`, each in
/// `0..=2·pad`; `dx = dy = pad` is the identity.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageShift {
    /// Padding in pixels.
    pub pad: usize,
    /// `[dx, dy]` per image.
    pub shifts: Vec<[usize; 2]>,
}

impl ImageShift {
    /// Uniform random shifts for `n` images (TD-MPC2's ShiftAug distribution for integer
    /// shifts): `dx` then `dy`, each uniform in `0..=2·pad`.
    pub fn random(n: usize, pad: usize, rng: &mut Rng) -> Self {
        let shifts = (0..n)
            .map(|_| [rng.index(2 * pad + 1), rng.index(2 * pad + 1)])
            .collect();
        Self { pad, shifts }
    }

    /// The identity shift for `n` images.
    pub fn none(n: usize, pad: usize) -> Self {
        Self {
            pad,
            shifts: vec![[pad, pad]; n],
        }
    }
}

/// How u8 pixels become f32 inputs: `value = byte / divisor + offset`, optionally shifted.
#[derive(Clone, Debug)]
pub struct PixelMap {
    /// Divisor (255 for TD-MPC2's PixelPreprocess).
    pub divisor: f32,
    /// Offset added after the division (−0.5 for TD-MPC2).
    pub offset: f32,
    /// Optional per-image shift augmentation.
    pub shift: Option<ImageShift>,
}

impl PixelMap {
    /// TD-MPC2's PixelPreprocess, `x / 255 − 0.5`, without shift.
    pub fn tdmpc2() -> Self {
        Self {
            divisor: 255.0,
            offset: -0.5,
            shift: None,
        }
    }
}

struct Conv {
    geom: ConvGeom,
    n: usize,
    relu: bool,
    /// Index of the weight among the op's inputs (0 for pixel sources, 1 otherwise).
    w_at: usize,
    source: Source,
}

fn run_forward(
    par: Par,
    geom: &ConvGeom,
    n: usize,
    source: &Source,
    w: &Tensor,
    b: Option<&Tensor>,
    relu: bool,
) -> Vec<f32> {
    let _t = profile::timer(Phase::Forward, macs(geom, n) * 2);
    let wp = k::pack_weight(geom, w.data());
    let zero = vec![0.0; geom.c_out];
    let bias = b.map_or(zero.as_slice(), |t| t.data());
    let ol = geom.out_len();
    let wide = k::wide_applies(geom);
    let parallel = matches!(par, Par::Rayon(t) if t.get() > 1) && n > 1;
    // Each image's output zeroed just before its kernel overwrites it (see
    // `memory::zeroed_chunks`; cheaper than `calloc` zeroing the batch on this thread).
    let (out, _) = memory::zeroed_chunks(n * ol, ol, parallel, |i, o| {
        with_scratch(|scratch| {
            if wide {
                let xs = source.image_split(i, geom, scratch);
                k::forward_image_split(geom, xs, &wp, bias, relu, o);
            } else {
                let x = source.image(i, geom, scratch);
                k::forward_image(geom, x, &wp, bias, relu, o);
            }
        })
    });
    out
}

/// Multiply-adds of one pass (forward or either gradient) over `n` images.
fn macs(g: &ConvGeom, n: usize) -> u64 {
    (g.c_out * g.k() * g.pixels() * n) as u64
}

/// What one block of images returns: packed dW, dB, and the seconds spent on the weight
/// and the input gradient (0 unless profiling).
type BlockGrads = (Vec<f32>, Vec<f32>, [f64; 2]);

/// Gradients of one block of images: (packed dW, dB), writing dX into `dx` when given.
fn grad_block(
    conv: &Conv,
    w: &Tensor,
    wi: &[f32],
    y: &Tensor,
    gy: &Tensor,
    block: usize,
    mut dx: Option<&mut [f32]>,
) -> BlockGrads {
    let g = &conv.geom;
    let (pix, cp, ol, il) = (g.pixels(), g.c_pad(), g.out_len(), g.in_len());
    let mut dwp = vec![0.0f32; g.blocks() * g.k() * LANES];
    let mut db = vec![0.0f32; g.c_out];
    let mut dyt = vec![0.0f32; pix * cp];
    let mut igrad_scratch = Vec::new();
    let start = block * GRAD_BLOCK;
    let mut secs = [0.0; 2];
    for n in start..(start + GRAD_BLOCK).min(conv.n) {
        let t = profile::now();
        let gyn = &gy.data()[n * ol..(n + 1) * ol];
        let yn = &y.data()[n * ol..(n + 1) * ol];
        k::output_grad_to_pixel_major(g, gyn, yn, conv.relu, &mut dyt, &mut db);
        with_scratch(|s| k::weight_grad_image(g, conv.source.image(n, g, s), &dyt, &mut dwp));
        secs[0] += profile::since(t);
        if let Some(dx) = dx.as_deref_mut() {
            let t = profile::now();
            let off = (n - start) * il;
            k::input_grad_image(
                g,
                &dyt,
                w.data(),
                wi,
                &mut igrad_scratch,
                &mut dx[off..off + il],
            );
            secs[1] += profile::since(t);
        }
    }
    (dwp, db, secs)
}

impl Op for Conv {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let started = profile::now();
        let g = &self.geom;
        let w = ctx.inputs[self.w_at];
        let need_x = self.w_at == 1 && ctx.needs[0];
        let nblocks = self.n.div_ceil(GRAD_BLOCK);
        let il = g.in_len();
        let parallel = matches!(ctx.par, Par::Rayon(t) if t.get() > 1) && nblocks > 1;
        let (y, gy) = (ctx.output, &ctx.grad);
        let wi = if need_x {
            k::pack_weight_for_input_grad(g, w.data())
        } else {
            Vec::new()
        };
        let wi = wi.as_slice();
        // dx's blocks are zeroed just before the kernels' `dx += …` read them (see
        // `memory::zeroed_chunks`: a page first read then written takes a copy-on-write
        // fault, each a TLB flush on every core, up to a fifth of an IQL update in a VM).
        let (dx, partials): (Vec<f32>, Vec<BlockGrads>) = match (need_x, parallel) {
            (true, _) => memory::zeroed_chunks(self.n * il, GRAD_BLOCK * il, parallel, |b, d| {
                grad_block(self, w, wi, y, gy, b, Some(d))
            }),
            (false, true) => (
                Vec::new(),
                (0..nblocks)
                    .into_par_iter()
                    .map(|b| grad_block(self, w, wi, y, gy, b, None))
                    .collect(),
            ),
            (false, false) => (
                Vec::new(),
                (0..nblocks)
                    .map(|b| grad_block(self, w, wi, y, gy, b, None))
                    .collect(),
            ),
        };
        let mut dw = vec![0.0f32; g.c_out * g.k()];
        let mut db = vec![0.0f32; g.c_out];
        let mut dwp = vec![0.0f32; g.blocks() * g.k() * LANES];
        let mut secs = [0.0f64; 2];
        for (pw, pb, ps) in &partials {
            secs[0] += ps[0];
            secs[1] += ps[1];
            for (a, b) in dwp.iter_mut().zip(pw) {
                *a += b;
            }
            for (a, b) in db.iter_mut().zip(pb) {
                *a += b;
            }
        }
        k::unpack_add_weight(g, &dwp, &mut dw);
        if started.is_some() {
            let wall = profile::since(started);
            let share = secs[0] / (secs[0] + secs[1]).max(f64::MIN_POSITIVE);
            let m2 = 2 * macs(g, self.n);
            profile::add(Phase::WeightGrad, wall * share, m2);
            profile::add(
                Phase::InputGrad,
                wall * (1.0 - share),
                if need_x { m2 } else { 0 },
            );
        }
        let mut out = Vec::with_capacity(ctx.inputs.len());
        if self.w_at == 1 {
            out.push(need_x.then(|| Tensor::from_parts(ctx.inputs[0].shape().to_vec(), dx)));
        }
        out.push(ctx.needs[self.w_at].then(|| Tensor::from_parts(w.shape().to_vec(), dw)));
        if ctx.inputs.len() > self.w_at + 1 {
            out.push(ctx.needs[self.w_at + 1].then(|| Tensor::from_parts(vec![g.c_out], db)));
        }
        out
    }
}

fn geometry(input: [usize; 4], w: &Tensor, b: Option<&Tensor>, stride: usize) -> ConvGeom {
    let ws = w.shape();
    assert!(
        ws.len() == 4,
        "conv2d: weight must be [out, in, kh, kw], got {ws:?}"
    );
    let g = ConvGeom {
        c_in: input[1],
        h: input[2],
        w: input[3],
        c_out: ws[0],
        kh: ws[2],
        kw: ws[3],
        stride,
    };
    assert!(
        ws[1] == input[1],
        "conv2d: input channels {} vs weight {ws:?}",
        input[1]
    );
    assert!(
        g.is_valid(),
        "conv2d: kernel {ws:?} stride {stride} does not fit input {input:?}"
    );
    if let Some(b) = b {
        assert_eq!(b.shape(), &[ws[0]], "conv2d: bias shape");
    }
    g
}

fn conv<'g>(
    graph: &'g Graph,
    source: Source,
    input: Option<Var<'g>>,
    shape: [usize; 4],
    w: Var<'g>,
    b: Option<Var<'g>>,
    stride: usize,
    relu: bool,
) -> Var<'g> {
    let (wv, bv) = (w.value(), b.map(|b| b.value()));
    let geom = geometry(shape, &wv, bv.as_ref(), stride);
    let n = shape[0];
    let out = run_forward(graph.par(), &geom, n, &source, &wv, bv.as_ref(), relu);
    let y = Tensor::from_parts(vec![n, geom.c_out, geom.oh(), geom.ow()], out);
    let mut inputs = Vec::with_capacity(3);
    inputs.extend(input);
    inputs.push(w);
    inputs.extend(b);
    let w_at = usize::from(input.is_some());
    graph.push_op(y, &inputs, || Conv {
        geom,
        n,
        relu,
        w_at,
        source,
    })
}

impl<'g> Var<'g> {
    /// 2-D convolution, valid padding: `self [N, C, H, W]`, `weight [O, C, kh, kw]`,
    /// `bias [O]` → `[N, O, (H−kh)/s+1, (W−kw)/s+1]`.
    ///
    /// # Panics
    /// If the shapes do not fit.
    pub fn conv2d(self, weight: Var<'g>, bias: Option<Var<'g>>, stride: usize) -> Var<'g> {
        self.conv2d_impl(weight, bias, stride, false)
    }

    /// [`Var::conv2d`] followed by ReLU, fused (same values and gradients).
    pub fn conv2d_relu(self, weight: Var<'g>, bias: Option<Var<'g>>, stride: usize) -> Var<'g> {
        self.conv2d_impl(weight, bias, stride, true)
    }

    fn conv2d_impl(
        self,
        weight: Var<'g>,
        bias: Option<Var<'g>>,
        stride: usize,
        relu: bool,
    ) -> Var<'g> {
        let x = self.value();
        assert!(
            x.rank() == 4,
            "conv2d: input must be [N, C, H, W], got {:?}",
            x.shape()
        );
        let s = x.shape();
        let shape = [s[0], s[1], s[2], s[3]];
        conv(
            self.g,
            Source::F32(x),
            Some(self),
            shape,
            weight,
            bias,
            stride,
            relu,
        )
    }
}

impl Graph {
    /// 2-D convolution applied to u8 images converted by `pixels` (see [`PixelMap`]);
    /// optionally fused with ReLU. The images carry no gradient.
    ///
    /// # Panics
    /// If the shapes do not fit or a shift list has the wrong length or range.
    pub fn conv2d_pixels<'g>(
        &'g self,
        images: &ImageBatch,
        pixels: &PixelMap,
        weight: Var<'g>,
        bias: Option<Var<'g>>,
        stride: usize,
        relu: bool,
    ) -> Var<'g> {
        let shape = images.shape();
        if let Some(s) = &pixels.shift {
            assert_eq!(s.shifts.len(), shape[0], "one shift per image");
            assert!(
                s.shifts
                    .iter()
                    .all(|d| d[0] <= 2 * s.pad && d[1] <= 2 * s.pad),
                "shift out of range"
            );
        }
        let source = Source::Pixels {
            images: images.clone(),
            map: ByteMap::new(pixels.divisor, pixels.offset),
            shift: pixels.shift.clone(),
        };
        conv(self, source, None, shape, weight, bias, stride, relu)
    }
}
