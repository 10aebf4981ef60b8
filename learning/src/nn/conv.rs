//! The 2-D convolution layer.

use vtlift_rng::Rng;

use crate::graph::{Graph, Var};
use crate::nn::init::{bias_uniform, kaiming_uniform};
use crate::nn::{join, ParamId, ParamStore};
use crate::ops::conv::PixelMap;
use crate::tensor::ImageBatch;

/// `nn.Conv2d(in, out, k, stride)` with valid padding; weight `[out, in, k, k]`, bias `[out]`.
#[derive(Clone, Debug)]
pub struct Conv2d {
    /// `<name>.weight`.
    pub weight: ParamId,
    /// `<name>.bias`.
    pub bias: ParamId,
    /// Input channels.
    pub in_channels: usize,
    /// Output channels.
    pub out_channels: usize,
    /// Square kernel size.
    pub kernel: usize,
    /// Stride.
    pub stride: usize,
}

impl Conv2d {
    /// A convolution with PyTorch default initialisation (fan-in `in·k²`).
    pub fn new(
        ps: &mut ParamStore,
        name: &str,
        in_channels: usize,
        out_channels: usize,
        kernel: usize,
        stride: usize,
        rng: &mut Rng,
    ) -> Self {
        let fan_in = in_channels * kernel * kernel;
        let weight = ps.add(
            &join(name, "weight"),
            kaiming_uniform(&[out_channels, in_channels, kernel, kernel], fan_in, rng),
        );
        let bias = ps.add(&join(name, "bias"), bias_uniform(out_channels, fan_in, rng));
        Self {
            weight,
            bias,
            in_channels,
            out_channels,
            kernel,
            stride,
        }
    }

    /// `x [N, in, H, W]` → `[N, out, H', W']`, followed by ReLU when `relu`.
    pub fn forward<'g>(&self, ps: &ParamStore, x: Var<'g>, relu: bool) -> Var<'g> {
        let g = x.graph();
        let (w, b) = (g.param(ps, self.weight), Some(g.param(ps, self.bias)));
        if relu {
            x.conv2d_relu(w, b, self.stride)
        } else {
            x.conv2d(w, b, self.stride)
        }
    }

    /// The convolution of u8 images converted by `pixels`, followed by ReLU when `relu`.
    pub fn forward_pixels<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        images: &ImageBatch,
        pixels: &PixelMap,
        relu: bool,
    ) -> Var<'g> {
        g.conv2d_pixels(
            images,
            pixels,
            g.param(ps, self.weight),
            Some(g.param(ps, self.bias)),
            self.stride,
            relu,
        )
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.out_channels * (self.in_channels * self.kernel * self.kernel + 1)
    }
}
