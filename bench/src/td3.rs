//! `geonav bench td3`: TD3 updates per second with the paper's sizes, fresh and (with a
//! checkpoint) in the state of real training.

use geonav_common::config::ConfigSource;
use geonav_learner::bench::{BenchState, Td3Bench};
use serde::Serialize;

#[derive(Serialize)]
struct Td3BenchReport {
    #[serde(flatten)]
    fresh: Td3Bench,
    /// The same from `--from`'s checkpoint.
    trained: Option<Td3Bench>,
}

pub fn td3(source: &ConfigSource, threads: usize, updates: u64, from: Option<&std::path::Path>, json: bool) -> anyhow::Result<()> {
    let config = source.load()?;
    geonav_common::runtime::configure(threads.max(1), config.train.flush_denormals);
    let fresh = geonav_learner::bench::bench_td3(BenchState::Fresh(&config.td3), updates.max(1))?;
    let trained = from.map(|path| geonav_learner::bench::bench_td3(BenchState::Checkpoint(path), updates.max(1))).transpose()?;
    if json {
        println!("{}", serde_json::to_string(&Td3BenchReport { fresh, trained })?);
        return Ok(());
    }
    for r in std::iter::once(&fresh).chain(&trained) {
        let p = &r.profile;
        println!(
            "td3 ({}, {} updates in): {:.1} updates/s on {} thread(s), {:.3} GFLOP/update, {:.1} GFLOP/s",
            r.state, r.start_updates, r.updates_per_s, r.threads, r.gflop_per_update, r.gflop_per_s
        );
        println!(
            "  time: target {:.0}%, critic fwd+bwd {:.0}%, critic adam {:.0}%, actor fwd+bwd {:.0}%, actor adam {:.0}%, polyak {:.0}%, rest (sampling, batches) {:.0}%",
            100.0 * p.target_s,
            100.0 * p.critic_forward_backward_s,
            100.0 * p.critic_adam_s,
            100.0 * p.actor_forward_backward_s,
            100.0 * p.actor_adam_s,
            100.0 * p.polyak_s,
            100.0
                * (1.0
                    - p.target_s
                    - p.critic_forward_backward_s
                    - p.critic_adam_s
                    - p.actor_forward_backward_s
                    - p.actor_adam_s
                    - p.polyak_s)
        );
        let (b, a) = (&r.denormals_before, &r.denormals_after);
        println!(
            "  denormals in Adam's moments (flush {}): critic {:.1}% -> {:.1}%, actor {:.1}% -> {:.1}%",
            if r.flush_denormals { "on" } else { "off" },
            100.0 * b.critic_adam,
            100.0 * a.critic_adam,
            100.0 * b.actor_adam,
            100.0 * a.actor_adam
        );
    }
    Ok(())
}
