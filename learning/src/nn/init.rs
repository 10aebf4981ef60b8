//! PyTorch's default initialisation, drawn from a seeded [`Rng`].

use vtlift_rng::Rng;

use crate::tensor::{numel, Tensor};

/// Each element uniform in `[−bound, bound)`, drawn in row-major order.
pub fn uniform(shape: &[usize], bound: f64, rng: &mut Rng) -> Tensor {
    Tensor::from_fn(shape, |_| rng.uniform(-bound, bound) as f32)
}

/// PyTorch's default for Linear/Conv2d weights, `kaiming_uniform_(a = √5)`: the bound
/// `gain·√(3/fan_in)` with `gain = √(2/(1+a²))` simplifies to `1/√fan_in`.
pub fn kaiming_uniform(shape: &[usize], fan_in: usize, rng: &mut Rng) -> Tensor {
    uniform(shape, 1.0 / (fan_in.max(1) as f64).sqrt(), rng)
}

/// PyTorch's default bias initialisation, uniform in `±1/√fan_in`.
pub fn bias_uniform(len: usize, fan_in: usize, rng: &mut Rng) -> Tensor {
    uniform(&[len], 1.0 / (fan_in.max(1) as f64).sqrt(), rng)
}

/// Fan-in of a weight shape: `shape[1] · Π shape[2..]` (PyTorch's rule).
pub fn fan_in(shape: &[usize]) -> usize {
    if shape.len() < 2 {
        return shape.first().copied().unwrap_or(1);
    }
    shape[1] * numel(&shape[2..])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kaiming_bound_and_spread() {
        let mut rng = Rng::for_purpose(3, "init");
        let t = kaiming_uniform(&[64, 100], fan_in(&[64, 100]), &mut rng);
        let b = 0.1f32;
        assert!(t.data().iter().all(|v| v.abs() <= b));
        let max = t.data().iter().fold(0.0f32, |a, v| a.max(v.abs()));
        assert!(max > 0.099, "samples should reach the bound, max {max}");
        let mean: f32 = t.data().iter().sum::<f32>() / t.numel() as f32;
        // sd of the mean of 6400 U(-0.1, 0.1) values is 0.1/√3/80 = 7.2e-4.
        assert!(mean.abs() < 3e-3, "mean {mean}");
        assert_eq!(fan_in(&[16, 9, 7, 7]), 441);
    }
}
