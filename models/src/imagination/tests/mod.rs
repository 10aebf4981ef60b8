//! Tests of imagined training: Eq. (5) against hand-computed values, BC and RL on a toy
//! world model whose dynamics are written by hand (return rises, RL starts from BC's exact
//! weights, determinism), and the pipeline with the real world model on synthetic
//! recordings (encoded starts, directories, fingerprints, the policy adapter).

mod pipeline;
mod reward;
mod toy;

use vtlift_learning::{Tensor, Var};
use vtlift_rng::Rng;

use super::{ImaginationConfig, LatentDynamics, Predicted, Result, Starts};
use crate::nets::LATENT;

/// Hand-written latent dynamics on 128-dim latents: `z[0]` is the box height (m), `z[1]`,
/// `z[2]` the two fingers' peak normal forces (N); the vertical command a₂ raises the box
/// by 2 cm per unit and the gripper rate a₆ changes both forces by 4 N per unit; every other
/// latent entry stays as it is.
pub(super) struct Toy {
    m: Tensor,
}

impl Toy {
    pub(super) fn new() -> Self {
        let mut m = vec![0.0f32; 7 * LATENT];
        m[2 * LATENT] = 0.02;
        m[6 * LATENT + 1] = 4.0;
        m[6 * LATENT + 2] = 4.0;
        Self {
            m: Tensor::new(&[7, LATENT], m).unwrap(),
        }
    }
}

impl LatentDynamics for Toy {
    fn next<'g>(&self, z: Var<'g>, action: Var<'g>) -> Result<Var<'g>> {
        let g = z.graph();
        Ok(z + action.matmul(g.constant(self.m.clone())))
    }

    fn predict<'g>(&self, z: Var<'g>) -> Result<Predicted<'g>> {
        let n = z.dim(0);
        Ok(Predicted {
            height: z.narrow(1, 0, 1).reshape(&[n]),
            peak: z.narrow(1, 1, 2),
        })
    }
}

/// `n` toy starts: height in [0, 0.04] m, forces in [5, 9] N, other entries in [0, 1];
/// recorded actions uniform in [−0.5, 0.5] (independent of the state, so BC learns ≈ 0);
/// every fifth start at the boundary (no bootstrap).
pub(super) fn toy_starts(n: usize) -> Starts {
    let mut rng = Rng::for_purpose(7, "imagination-test/toy-starts");
    let mut z = Vec::with_capacity(n * LATENT);
    for _ in 0..n {
        z.push(rng.uniform(0.0, 0.04) as f32);
        z.push(rng.uniform(5.0, 9.0) as f32);
        z.push(rng.uniform(5.0, 9.0) as f32);
        z.extend((3..LATENT).map(|_| rng.next_f32()));
    }
    let a: Vec<f32> = (0..2 * n).map(|_| rng.uniform(-0.5, 0.5) as f32).collect();
    Starts {
        refs: (0..n).map(|i| (0, i)).collect(),
        latents: Tensor::new(&[n, LATENT], z).unwrap(),
        actions: Tensor::new(&[n, 2], a).unwrap(),
        bootstrap: Tensor::from_fn(&[n], |i| if i % 5 == 4 { 0.0 } else { 1.0 }),
    }
}

/// A configuration of a few dozen cheap updates.
pub(super) fn tiny(bc: usize, rl: usize, batch: usize) -> ImaginationConfig {
    ImaginationConfig {
        preset: "custom".into(),
        bc_updates: bc,
        rl_updates: rl,
        batch,
        log_every: 10,
        ..ImaginationConfig::study()
    }
}
