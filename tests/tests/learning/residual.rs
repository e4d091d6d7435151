//! The `residual` preset's TD3 learns where to probe: trained for half the preset's budget
//! (20k env steps, teacher of A, episodes from every region, validated on all four as the
//! preset does), the policy the evaluation callback keeps flies shorter paths than the
//! untrained actor, which is the map-free controller, on 300 tasks of the unknown region,
//! where it never trained (docs/learning.md, experiment V).

use geonav_common::World;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::network_file::load_policy;
use geonav_common::nn::policy::NetworkPolicy;
use geonav_common::train_env::TeacherEnv;
use geonav_learner::Td3;
use geonav_learner::evaluation::Evaluator;
use geonav_learner::train::{TrainOptions, train_with};

#[test]
fn a_residual_on_the_probes_beats_the_controller_it_starts_from_in_the_unknown_region() {
    // The preset's layers: the tuned setting, then the preset.
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let source = geonav_common::config::ConfigSource {
        files: vec![configs.join("tuned.toml"), configs.join("presets/residual.toml")],
        overrides: vec!["train.total_timesteps=20000".into(), "train.seed=1".into()],
    };
    let config = source.load().unwrap();
    let world = World::new(config.clone()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut env = TeacherEnv::new(&world, &config.train, "A", config.train.seed).unwrap();
    let mut evaluator = Evaluator::new(&world, "A", &config.teacher(None), dir.path(), false).unwrap().expect("the preset validates");
    let opts = TrainOptions { out_dir: dir.path().to_path_buf(), resume: false, progress: false };
    train_with(&mut env, &config.teacher(None), &opts, Some(&mut evaluator)).unwrap();

    let spec = world.env_spec("unknown").unwrap();
    let tasks = world.tasks(&spec, 5, 300).unwrap();
    let score = |snapshot| {
        SuiteSummary::new(
            "unknown",
            "td3",
            &evaluate(&spec, &tasks, || NetworkPolicy { name: "td3".into(), snapshot: Clone::clone(&snapshot) }),
        )
    };
    let controller = score(Td3::new(&config.td3, spec.obs_dim(), 2, 99).unwrap().actor.snapshot().unwrap());
    let (kept, _) = load_policy(&dir.path().join("best.safetensors")).unwrap();
    let learned = score(kept.snapshot().unwrap());
    eprintln!(
        "unknown region, 300 tasks: controller SR {} SPL {:.1}, learned residual SR {} SPL {:.1}",
        controller.sr_permille, controller.spl_permille, learned.sr_permille, learned.spl_permille
    );
    assert!(
        learned.sr_permille >= controller.sr_permille - 10.0,
        "SR {} against the controller's {}",
        learned.sr_permille,
        controller.sr_permille
    );
    assert!(
        learned.spl_permille >= controller.spl_permille + 5.0,
        "SPL {:.1} against the controller's {:.1}: the residual learned nothing",
        learned.spl_permille,
        controller.spl_permille
    );
}
