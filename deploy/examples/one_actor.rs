//! One actor against one learner, from Rust, over iceoryx2 shared memory: the learner trains
//! TD3 on region A from the actor's experience and stops it after 3000 env steps. Each role is
//! started the way the supervisor starts it: its `run` with its own sections of the config
//! (`Config::teacher`), its options, a transport connected as the role's identity, and one
//! shutdown signal for both.
//!
//!     cargo run --release -p geonav --example one_actor
use geonav_actor::ActorOptions;
use geonav_common::Config;
use geonav_common::shutdown::Shutdown;
use geonav_learner::distributed::LearnerOptions;
use geonav_transport::connect;

fn main() -> anyhow::Result<()> {
    let sets = ["train.total_timesteps=3000", "td3.learning_starts=1000", "train.eval_every=0"].map(String::from);
    let config = Config::load(None, &sets)?;
    // The teacher's sections (the world's, td3, train, system): what its learner and actors run with.
    let teacher = config.teacher(None);
    let (run, out) = (format!("example-{}", std::process::id()), tempfile::tempdir()?);
    let shutdown = Shutdown::new();
    let learner = LearnerOptions {
        run: run.clone(),
        region: "A".into(),
        out_dir: out.path().into(),
        resume: false,
        expected_actors: 1,
        reward: None,
    };
    let actor = ActorOptions { run, region: "A".into(), index: 0, reward: None, restarted: false };
    // A transport is connected on the thread that uses it.
    let (learned, acted) = std::thread::scope(|s| {
        let learning = s.spawn(|| -> anyhow::Result<_> {
            let transport = connect(&config.transport, geonav_learner::distributed::identity(&learner)?)?;
            Ok(geonav_learner::distributed::run(&teacher, &learner, transport, &shutdown)?)
        });
        let acted = (|| -> anyhow::Result<_> {
            let transport = connect(&config.transport, geonav_actor::identity(&actor)?)?;
            Ok(geonav_actor::run(&teacher, &actor, transport, &shutdown)?)
        })();
        (learning.join().expect("the learner thread does not panic"), acted)
    });
    let (learned, acted) = (learned?, acted?);
    println!("learner: {} env steps, {} updates; actor: {} batches sent", learned.env_steps, learned.updates, acted.batches);
    anyhow::ensure!(learned.env_steps >= 3000 && acted.stopped_by_learner, "the run did not finish");
    Ok(())
}
