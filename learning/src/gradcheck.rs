//! Finite-difference gradient checks for graphs built on this crate.
//!
//! The check differentiates the scalar `L = Σ rᵢ·yᵢ` of a function's output `y` with a
//! fixed random projection `r`: the analytic gradient comes from
//! [`Graph::backward_with`] seeded with `r`; the numeric one from central differences of
//! `L`, summed in f64 outside the graph. Outputs that do not depend on the perturbed
//! element are computed identically in both evaluations and cancel exactly, so the
//! numeric error is the f32 rounding of the affected outputs divided by `2·eps` plus the
//! O(eps²) truncation error.

use vtlift_rng::Rng;

use crate::graph::{Graph, Var};
use crate::tensor::Tensor;
use crate::Par;

/// Tolerances of a gradient check: an element passes when
/// `|analytic − numeric| ≤ atol + rtol · max(|analytic|, |numeric|)`.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Central-difference step.
    pub eps: f32,
    /// Relative tolerance.
    pub rtol: f32,
    /// Absolute tolerance.
    pub atol: f32,
}

impl Default for Tolerance {
    /// `eps = 1e-2, rtol = 2e-3, atol = 2e-4`: for O(1) inputs and outputs, f32 rounding
    /// contributes ~1e-7/2e-2 ≈ 5e-6 relative and truncation eps²·f'''/6 ≈ 2e-5.
    fn default() -> Self {
        Self {
            eps: 1e-2,
            rtol: 2e-3,
            atol: 2e-4,
        }
    }
}

/// The worst element of a check.
#[derive(Clone, Debug)]
pub struct Worst {
    /// Input index.
    pub input: usize,
    /// Flat element index.
    pub element: usize,
    /// Analytic gradient.
    pub analytic: f32,
    /// Numeric gradient.
    pub numeric: f32,
    /// `|a − n| / (atol + rtol·max(|a|, |n|))`; ≤ 1 passes.
    pub ratio: f32,
}

/// Checks the gradients of `f` with respect to every element of every input.
/// Returns the worst element, or an error naming the first failing one.
pub fn check<F>(inputs: &[Tensor], tol: Tolerance, f: F) -> Result<Worst, String>
where
    F: for<'g> Fn(&'g Graph, &[Var<'g>]) -> Var<'g>,
{
    let g = Graph::new(Par::Seq);
    let vars: Vec<Var<'_>> = inputs.iter().map(|t| g.variable(t.clone())).collect();
    let y = f(&g, &vars);
    let shape = y.shape();
    let mut rng = Rng::for_purpose(0x6772_6164, "gradcheck");
    let r = Tensor::from_fn(&shape, |_| rng.uniform(-1.0, 1.0) as f32);
    let grads = g.backward_with(y, r.clone());
    let analytic: Vec<Vec<f32>> = vars
        .iter()
        .zip(inputs)
        .map(|(v, t)| {
            grads
                .of(*v)
                .map_or_else(|| vec![0.0; t.numel()], |g| g.data().to_vec())
        })
        .collect();
    let eval = |xs: &[Tensor]| -> f64 {
        let g = Graph::no_grad(Par::Seq);
        let vars: Vec<Var<'_>> = xs.iter().map(|t| g.constant(t.clone())).collect();
        let y = f(&g, &vars).value();
        y.data()
            .iter()
            .zip(r.data())
            .map(|(&a, &b)| a as f64 * b as f64)
            .sum()
    };
    let mut worst = Worst {
        input: 0,
        element: 0,
        analytic: 0.0,
        numeric: 0.0,
        ratio: 0.0,
    };
    let mut xs: Vec<Tensor> = inputs.to_vec();
    for i in 0..inputs.len() {
        for j in 0..inputs[i].numel() {
            let x0 = inputs[i].data()[j];
            xs[i].data_mut()[j] = x0 + tol.eps;
            let lp = eval(&xs);
            xs[i].data_mut()[j] = x0 - tol.eps;
            let lm = eval(&xs);
            xs[i].data_mut()[j] = x0;
            // The actual perturbation is the f32 difference of the two points.
            let h = ((x0 + tol.eps) as f64) - ((x0 - tol.eps) as f64);
            let numeric = ((lp - lm) / h) as f32;
            let a = analytic[i][j];
            let ratio = (a - numeric).abs() / (tol.atol + tol.rtol * a.abs().max(numeric.abs()));
            if ratio > worst.ratio {
                worst = Worst {
                    input: i,
                    element: j,
                    analytic: a,
                    numeric,
                    ratio,
                };
            }
            if ratio > 1.0 {
                return Err(format!("gradient mismatch: {worst:?}"));
            }
        }
    }
    Ok(worst)
}

/// Checks the gradients of `f` with respect to every element of every parameter of `ps`
/// (through [`ParamStore::accumulate`](crate::ParamStore::accumulate), so it also checks the
/// routing of gradients into the store). `ps` is restored afterwards.
pub fn check_params<F>(ps: &mut crate::ParamStore, tol: Tolerance, f: F) -> Result<Worst, String>
where
    F: for<'g> Fn(&'g Graph, &crate::ParamStore) -> Var<'g>,
{
    let ids: Vec<_> = ps.ids().collect();
    let (shape, analytic) = {
        let g = Graph::new(Par::Seq);
        let y = f(&g, ps);
        let shape = y.shape();
        let mut rng = Rng::for_purpose(0x6772_6164, "gradcheck");
        let r = Tensor::from_fn(&shape, |_| rng.uniform(-1.0, 1.0) as f32);
        let mut grads = g.backward_with(y, r);
        ps.zero_grad();
        ps.accumulate(&mut grads);
        let analytic: Vec<Vec<f32>> = ids
            .iter()
            .map(|&id| {
                ps.grad(id)
                    .map_or_else(|| vec![0.0; ps.value(id).numel()], |g| g.data().to_vec())
            })
            .collect();
        ps.zero_grad();
        (shape, analytic)
    };
    let mut rng = Rng::for_purpose(0x6772_6164, "gradcheck");
    let r = Tensor::from_fn(&shape, |_| rng.uniform(-1.0, 1.0) as f32);
    let eval = |ps: &crate::ParamStore| -> f64 {
        let g = Graph::no_grad(Par::Seq);
        let y = f(&g, ps).value();
        y.data()
            .iter()
            .zip(r.data())
            .map(|(&a, &b)| a as f64 * b as f64)
            .sum()
    };
    let mut worst = Worst {
        input: 0,
        element: 0,
        analytic: 0.0,
        numeric: 0.0,
        ratio: 0.0,
    };
    for (i, &id) in ids.iter().enumerate() {
        for j in 0..ps.value(id).numel() {
            let x0 = ps.value(id).data()[j];
            ps.value_mut(id).data_mut()[j] = x0 + tol.eps;
            let lp = eval(ps);
            ps.value_mut(id).data_mut()[j] = x0 - tol.eps;
            let lm = eval(ps);
            ps.value_mut(id).data_mut()[j] = x0;
            let h = ((x0 + tol.eps) as f64) - ((x0 - tol.eps) as f64);
            let numeric = ((lp - lm) / h) as f32;
            let a = analytic[i][j];
            let ratio = (a - numeric).abs() / (tol.atol + tol.rtol * a.abs().max(numeric.abs()));
            if ratio > worst.ratio {
                worst = Worst {
                    input: i,
                    element: j,
                    analytic: a,
                    numeric,
                    ratio,
                };
            }
            if ratio > 1.0 {
                return Err(format!("gradient mismatch in `{}`: {worst:?}", ps.name(id)));
            }
        }
    }
    Ok(worst)
}
