//! Tests of the reactive learners: the reward, the IQL update on a tabular MDP with known
//! answers, the data windows, a deterministic smoke run, and the policy adapter.

mod pipeline;
mod reward;
mod tabular;
