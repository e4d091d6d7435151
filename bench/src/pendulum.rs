//! `geonav bench pendulum`: TD3 on Pendulum-v1, the mean return of 10 evaluation episodes.

pub fn pendulum(steps: u64, seed: u64, out: Option<std::path::PathBuf>, json: bool) -> anyhow::Result<()> {
    geonav_common::runtime::configure(1, geonav_common::config::TrainConfig::default().flush_denormals);
    let temporary = out.is_none();
    let dir = out.unwrap_or_else(|| std::env::temp_dir().join(format!("geonav-pendulum-{}", std::process::id())));
    let result = geonav_learner::bench::bench_pendulum(steps, seed, &dir, !json);
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let r = result?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "pendulum: mean_return {:.1} over 10 episodes after {} steps ({:.0} s); returns {:?}",
            r.mean_return,
            r.steps,
            r.train_s,
            r.eval_returns.iter().map(|x| x.round()).collect::<Vec<_>>()
        );
    }
    Ok(())
}
