//! TD-MPC2's four-layer convolutional encoder on 9×64×64 u8 images.

use vtlift_learning::nn::{join, Conv2d};
use vtlift_learning::{Graph, ImageBatch, ImageShift, ParamStore, PixelMap, Var};
use vtlift_rng::Rng;

use super::{CHANNELS, IMG_C, SIMNORM};

/// `[ShiftAug(3)] → x/255 − 0.5 → Conv(9,16,7,s2) → ReLU → Conv(16,16,5,s2) → ReLU →
/// Conv(16,16,3,s2) → ReLU → Conv(16,16,3,s1) → [ReLU] → Flatten → [SimNorm(8)]`:
/// 64 → 29 → 13 → 6 → 4, 256 features, 18,128 parameters (`<name>.conv0` … `conv3`).
#[derive(Clone, Debug)]
pub struct VisualConv {
    /// The four convolutions.
    pub convs: [Conv2d; 4],
    /// ReLU after the last convolution (reactive encoder) or not (world model).
    pub final_relu: bool,
    /// SimNorm(8) on the flattened features (world model).
    pub simnorm: bool,
}

impl VisualConv {
    /// The encoder's convolutions under `name`.
    pub fn new(
        ps: &mut ParamStore,
        name: &str,
        final_relu: bool,
        simnorm: bool,
        rng: &mut Rng,
    ) -> Self {
        let c = CHANNELS;
        let convs = [
            Conv2d::new(ps, &join(name, "conv0"), IMG_C, c, 7, 2, rng),
            Conv2d::new(ps, &join(name, "conv1"), c, c, 5, 2, rng),
            Conv2d::new(ps, &join(name, "conv2"), c, c, 3, 2, rng),
            Conv2d::new(ps, &join(name, "conv3"), c, c, 3, 1, rng),
        ];
        Self {
            convs,
            final_relu,
            simnorm,
        }
    }

    /// Features `[N, 256]` of images `[N, 9, 64, 64]`; `shift` is ShiftAug's per-image
    /// integer shift (training mode) or `None` (eval mode).
    pub fn forward<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        shift: Option<ImageShift>,
    ) -> Var<'g> {
        let pixels = PixelMap {
            shift,
            ..PixelMap::tdmpc2()
        };
        let h = self.convs[0].forward_pixels(g, ps, rgb, &pixels, true);
        let h = self.convs[1].forward(ps, h, true);
        let h = self.convs[2].forward(ps, h, true);
        let h = self.convs[3].forward(ps, h, self.final_relu).flatten(1);
        if self.simnorm {
            h.softmax_groups(SIMNORM)
        } else {
            h
        }
    }
}
