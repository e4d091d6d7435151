//! Scoring a policy on a task suite: every task run once, in parallel, deterministically.

use rayon::prelude::*;

use crate::env::{EnvSpec, NavEnv};
use crate::geo::LonLat;
use crate::metrics::{EpisodeMetrics, EpisodeRecorder};
use crate::observation::Observation;
use crate::policy::Policy;
use crate::task::Task;

use std::convert::Infallible;
use std::sync::Arc;

/// Runs one episode of `task`; with `trace`, also returns the visited positions.
pub fn run_episode<P: Policy + ?Sized>(env: &mut NavEnv, policy: &mut P, task: Task, trace: bool) -> (EpisodeMetrics, Vec<LonLat>) {
    policy.reset();
    let Ok(episode) = run_episode_with(env, task, trace, |obs, env| Ok::<_, Infallible>(policy.act(obs, env)));
    episode
}

/// [`run_episode`] for a policy that can fail (one in another language, say): `act` gives
/// each step's action, and its first error ends the episode and is returned.
pub fn run_episode_with<E>(
    env: &mut NavEnv,
    task: Task,
    trace: bool,
    mut act: impl FnMut(&Observation, &NavEnv) -> Result<[f32; 2], E>,
) -> Result<(EpisodeMetrics, Vec<LonLat>), E> {
    let mut obs = env.reset_to(task);
    let mut recorder = EpisodeRecorder::new(env.state().distance_km);
    let mut path = if trace { vec![task.start] } else { Vec::new() };
    loop {
        let action = act(&obs, env)?;
        let step = env.step(action);
        recorder.record(&step.info, step.reward);
        if trace {
            path.push(step.info.position);
        }
        obs = step.obs;
        if step.terminated || step.truncated {
            return Ok((recorder.finish(), path));
        }
    }
}

/// As [`evaluate`], also returning each episode's visited positions (start first).
pub fn evaluate_traced<P, F>(spec: &Arc<EnvSpec>, tasks: &[Task], make_policy: F) -> Vec<(EpisodeMetrics, Vec<LonLat>)>
where
    P: Policy,
    F: Fn() -> P + Sync,
{
    run_all(spec, tasks, make_policy, true)
}

/// Runs every task of `tasks` with a policy made by `make_policy` per worker thread; results in
/// task order. Policies must be deterministic given the task for results to be reproducible.
pub fn evaluate<P, F>(spec: &Arc<EnvSpec>, tasks: &[Task], make_policy: F) -> Vec<EpisodeMetrics>
where
    P: Policy,
    F: Fn() -> P + Sync,
{
    run_all(spec, tasks, make_policy, false).into_iter().map(|(m, _)| m).collect()
}

fn run_all<P, F>(spec: &Arc<EnvSpec>, tasks: &[Task], make_policy: F, trace: bool) -> Vec<(EpisodeMetrics, Vec<LonLat>)>
where
    P: Policy,
    F: Fn() -> P + Sync,
{
    tasks
        .par_iter()
        .map_init(
            || (NavEnv::new(spec.clone(), 0).ok(), make_policy()),
            |(env, policy), task| match env {
                Some(env) => run_episode(env, policy, *task, trace),
                None => (EpisodeRecorder::new(0.0).finish(), Vec::new()),
            },
        )
        .collect()
}
