//! The study's reactive networks as [`ActorModel`], [`CriticModel`] and [`ValueModel`], and
//! their construction with the training statistics.

use vtlift_learning::{Graph, ParamStore, Tensor, Var};

use super::{ActorModel, CriticModel, Modality, ObsBatch, Result, Stats, ValueModel};
use crate::nets::{ReactiveActor, ReactiveEncoder, TwinQ, ValueNet};

impl ActorModel for ReactiveActor {
    type Obs = ObsBatch;
    fn mean_unit<'g>(&self, g: &'g Graph, ps: &ParamStore, o: &ObsBatch) -> Result<Var<'g>> {
        Ok(self.mean(g, ps, &o.rgb, &o.tactile, &o.proprio)?)
    }
    fn log_prob<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        o: &ObsBatch,
        action: &Tensor,
    ) -> Result<Var<'g>> {
        Ok(ReactiveActor::log_prob(
            self, g, ps, &o.rgb, &o.tactile, &o.proprio, action,
        )?)
    }
    fn normalize_action(&self, ps: &ParamStore, action: &Tensor) -> Result<Tensor> {
        Ok(ReactiveActor::normalize_action(self, ps, action)?)
    }
}

impl CriticModel for TwinQ {
    type Obs = ObsBatch;
    fn q<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        o: &ObsBatch,
        unit: &Tensor,
    ) -> Result<(Var<'g>, Var<'g>)> {
        Ok(self.forward(g, ps, &o.rgb, &o.tactile, &o.proprio, unit)?)
    }
}

impl ValueModel for ValueNet {
    type Obs = ObsBatch;
    fn v<'g>(&self, g: &'g Graph, ps: &ParamStore, o: &ObsBatch) -> Result<Var<'g>> {
        Ok(self.forward(g, ps, &o.rgb, &o.tactile, &o.proprio)?)
    }
}

fn set_encoder_stats(e: &ReactiveEncoder, ps: &mut ParamStore, s: &Stats) -> Result<()> {
    e.set_stats(ps, "tactile", &s.tactile_mean, &s.tactile_std)?;
    e.set_stats(ps, "proprio", &s.proprio_mean, &s.proprio_std)?;
    Ok(())
}

/// A fresh actor for `seed` and `modality` with the statistics and action range set.
pub fn new_actor(seed: u64, modality: Modality, s: &Stats) -> Result<(ReactiveActor, ParamStore)> {
    let (a, mut ps) = ReactiveActor::new(seed, modality.vision_only());
    set_encoder_stats(&a.encoder, &mut ps, s)?;
    a.set_action_range(&mut ps, &s.action_low, &s.action_high)?;
    Ok((a, ps))
}

/// A fresh twin-Q with the statistics set.
pub fn new_critic(seed: u64, modality: Modality, s: &Stats) -> Result<(TwinQ, ParamStore)> {
    let (q, mut ps) = TwinQ::new(seed, modality.vision_only());
    set_encoder_stats(&q.encoder, &mut ps, s)?;
    Ok((q, ps))
}

/// A fresh value network with the statistics set.
pub fn new_value(seed: u64, modality: Modality, s: &Stats) -> Result<(ValueNet, ParamStore)> {
    let (v, mut ps) = ValueNet::new(seed, modality.vision_only());
    set_encoder_stats(&v.encoder, &mut ps, s)?;
    Ok((v, ps))
}
