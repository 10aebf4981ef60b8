//! `vtlift train …`: the study's learners. Each learner's arguments live in its own file.
use clap::{Args, Subcommand};

#[derive(Args)]
pub struct TrainArgs {
    #[command(subcommand)]
    what: TrainWhat,
}

#[derive(Subcommand)]
enum TrainWhat {
    /// The visuotactile (or vision) world model.
    Wm(crate::train_wm::WmArgs),
    /// Reactive behaviour cloning followed by IQL, with their own encoders.
    Reactive(crate::train_reactive::ReactiveArgs),
    /// WM-BC or WM-RL actors on a frozen world model.
    Actor(crate::train_actor::ActorArgs),
}

pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    match args.what {
        TrainWhat::Wm(a) => crate::train_wm::run(a),
        TrainWhat::Reactive(a) => crate::train_reactive::run(a),
        TrainWhat::Actor(a) => crate::train_actor::run(a),
    }
}
