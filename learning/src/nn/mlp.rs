//! TD-MPC2's `NormedLinear` and `mlp` builder, and PyTorch-`Sequential`-style dense stacks.

use vtlift_rng::Rng;

use crate::graph::Var;
use crate::nn::{join, Activation, LayerNorm, Linear, ParamStore};

/// TD-MPC2's NormedLinear: Linear → LayerNorm → activation (Mish by default; dropout 0).
/// Parameters `<name>.weight`, `<name>.bias`, `<name>.ln.weight`, `<name>.ln.bias`
/// (`in·out + out + 2·out` values).
#[derive(Clone, Debug)]
pub struct NormedLinear {
    /// The affine part.
    pub linear: Linear,
    /// The LayerNorm.
    pub ln: LayerNorm,
    /// The activation.
    pub act: Activation,
}

impl NormedLinear {
    /// A NormedLinear with the given activation.
    pub fn new(
        ps: &mut ParamStore,
        name: &str,
        in_features: usize,
        out_features: usize,
        act: Activation,
        rng: &mut Rng,
    ) -> Self {
        let linear = Linear::new(ps, name, in_features, out_features, rng);
        let ln = LayerNorm::new(ps, &join(name, "ln"), out_features);
        Self { linear, ln, act }
    }

    /// `act(ln(linear(x)))`.
    pub fn forward<'g>(&self, ps: &ParamStore, x: Var<'g>) -> Var<'g> {
        self.act
            .apply(self.ln.forward(ps, self.linear.forward(ps, x)))
    }
}

/// One layer of an [`Mlp`].
#[derive(Clone, Debug)]
pub enum MlpLayer {
    /// A NormedLinear.
    Normed(NormedLinear),
    /// A plain Linear.
    Plain(Linear),
}

/// TD-MPC2's `mlp(in, hidden, out, act)`: a NormedLinear (Mish) per hidden width, then a
/// plain Linear to `out`, or a NormedLinear with `act` when one is given. Layers are
/// named `<name>.0`, `<name>.1`, ….
#[derive(Clone, Debug)]
pub struct Mlp {
    /// The layers in order.
    pub layers: Vec<MlpLayer>,
}

/// Builds TD-MPC2's `mlp(in_dim, hidden, out_dim, act)` (see [`Mlp`]).
pub fn mlp(
    ps: &mut ParamStore,
    name: &str,
    in_dim: usize,
    hidden: &[usize],
    out_dim: usize,
    act: Option<Activation>,
    rng: &mut Rng,
) -> Mlp {
    let mut layers = Vec::with_capacity(hidden.len() + 1);
    let mut d = in_dim;
    for (i, &h) in hidden.iter().enumerate() {
        layers.push(MlpLayer::Normed(NormedLinear::new(
            ps,
            &join(name, &i.to_string()),
            d,
            h,
            Activation::Mish,
            rng,
        )));
        d = h;
    }
    let last = join(name, &hidden.len().to_string());
    layers.push(match act {
        Some(a) => MlpLayer::Normed(NormedLinear::new(ps, &last, d, out_dim, a, rng)),
        None => MlpLayer::Plain(Linear::new(ps, &last, d, out_dim, rng)),
    });
    Mlp { layers }
}

impl Mlp {
    /// Applies the layers in order.
    pub fn forward<'g>(&self, ps: &ParamStore, x: Var<'g>) -> Var<'g> {
        self.layers.iter().fold(x, |h, l| match l {
            MlpLayer::Normed(n) => n.forward(ps, h),
            MlpLayer::Plain(p) => p.forward(ps, h),
        })
    }
}

/// `Linear → act → Linear → act → … → Linear`, named like a PyTorch `nn.Sequential` in
/// which the activations occupy the odd indices: `<name>.0`, `<name>.2`, `<name>.4`, ….
#[derive(Clone, Debug)]
pub struct Dense {
    /// The Linear layers.
    pub layers: Vec<Linear>,
    /// Activation between layers (not after the last).
    pub act: Activation,
}

/// Builds a [`Dense`] stack `in → widths… → out`.
pub fn dense(
    ps: &mut ParamStore,
    name: &str,
    in_dim: usize,
    widths: &[usize],
    out_dim: usize,
    act: Activation,
    rng: &mut Rng,
) -> Dense {
    let mut layers = Vec::with_capacity(widths.len() + 1);
    let mut d = in_dim;
    for (i, &w) in widths.iter().chain(std::iter::once(&out_dim)).enumerate() {
        layers.push(Linear::new(
            ps,
            &join(name, &(2 * i).to_string()),
            d,
            w,
            rng,
        ));
        d = w;
    }
    Dense { layers, act }
}

impl Dense {
    /// Applies the stack.
    pub fn forward<'g>(&self, ps: &ParamStore, x: Var<'g>) -> Var<'g> {
        let last = self.layers.len() - 1;
        self.layers.iter().enumerate().fold(x, |h, (i, l)| {
            let y = l.forward(ps, h);
            if i < last {
                self.act.apply(y)
            } else {
                y
            }
        })
    }
}
