//! Distillation with a known answer: every region's teacher is the same network, so the
//! student must become that network (low MSE on states it never trained on, the same SR), and
//! a distillation resumed from its checkpoint continues without repeating a round.

use geonav_common::shutdown::Shutdown;

use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::network_file::{load_policy, save_policy_file};
use geonav_common::nn::policy::{NetworkPolicy, PolicyNet, PolicyShape};
use geonav_common::{Config, World};
use geonav_distiller::{DistillOptions, distill};
use rand::SeedableRng;

fn small(rounds: u32) -> Config {
    Config::load(
        None,
        &[
            "td3.hidden=[32, 32]".into(),
            format!("distill.max_rounds={rounds}"),
            "distill.patience=5".into(),
            "distill.states_per_round=3000".into(),
            "distill.updates_per_round=4000".into(),
            "distill.batch_size=128".into(),
            "distill.validation_tasks=100".into(),
        ],
    )
    .unwrap()
}

#[test]
fn a_student_of_identical_teachers_becomes_the_teacher_and_resumes_cleanly() {
    let config = small(2);
    let world = World::new(config.clone()).unwrap();
    let obs_dim = world.env_spec("A").unwrap().obs_dim();
    let shape = PolicyShape { obs_dim, act_dim: 2, hidden: [32, 32] };
    let teacher = PolicyNet::init(shape, &mut rand_pcg::Pcg64Mcg::seed_from_u64(11)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let teacher_file = dir.path().join("teacher/policy.safetensors");
    save_policy_file(&teacher_file, &teacher).unwrap();
    let out = dir.path().join("student");
    let opts = |resume| DistillOptions {
        teachers: vec![("A".into(), teacher_file.clone()), ("B".into(), teacher_file.clone())],
        out_dir: out.clone(),
        resume,
    };
    let stop = Shutdown::new();

    let first = distill(&small(1).distiller(), &opts(false), &stop).unwrap();
    assert_eq!(first.rounds, 1);
    let s = distill(&config.distiller(), &opts(true), &stop).unwrap();
    assert_eq!(s.rounds, 2, "resumed after round 0 and ran round 1 only");
    let log = std::fs::read_to_string(out.join("distill.csv")).unwrap();
    let rows: Vec<&str> = log.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "one row per round and region, none repeated:\n{log}");
    assert!(
        rows[0].starts_with("0,A,") && rows[1].starts_with("0,B,") && rows[2].starts_with("1,A,") && rows[3].starts_with("1,B,"),
        "{log}"
    );

    // The student reproduces the teacher on tasks of region A it never collected.
    let (student, _) = load_policy(&out).unwrap();
    let spec = world.env_spec("A").unwrap();
    let tasks = world.tasks(&spec, 12_345, 300).unwrap();
    let mut env = geonav_common::NavEnv::new(spec.clone(), 5).unwrap();
    let (mut t, mut st) = (teacher.snapshot().unwrap(), student.snapshot().unwrap());
    let mut se = 0.0f64;
    for task in &tasks {
        let o = env.reset_to(*task);
        let (a, b) = (t.act2(o.as_slice()), st.act2(o.as_slice()));
        se += ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)) as f64 / 2.0;
    }
    let mse = se / tasks.len() as f64;
    let score = |snapshot: geonav_common::nn::policy::PolicySnapshot| {
        SuiteSummary::new("A", "p", &evaluate(&spec, &tasks, || NetworkPolicy { name: "p".into(), snapshot: snapshot.clone() }))
    };
    let (sr_t, sr_s) = (score(teacher.snapshot().unwrap()).sr_permille, score(student.snapshot().unwrap()).sr_permille);
    eprintln!("student vs teacher: action MSE {mse:.2e}, SR {sr_s} vs {sr_t} per mille");
    assert!(mse < 5e-3, "action MSE {mse}");
    assert!((sr_t - sr_s).abs() <= 30.0, "SR {sr_s} vs the teacher's {sr_t}");
}

#[test]
fn teachers_of_different_shapes_are_refused_by_name() {
    let config = small(1);
    let world = World::new(config.clone()).unwrap();
    let obs_dim = world.env_spec("A").unwrap().obs_dim();
    let dir = tempfile::tempdir().unwrap();
    let mut paths = Vec::new();
    for (i, h) in [[32, 32], [16, 16]].iter().enumerate() {
        let net = PolicyNet::init(PolicyShape { obs_dim, act_dim: 2, hidden: *h }, &mut rand_pcg::Pcg64Mcg::seed_from_u64(1)).unwrap();
        let p = dir.path().join(format!("t{i}/policy.safetensors"));
        save_policy_file(&p, &net).unwrap();
        paths.push(p);
    }
    let opts = DistillOptions {
        teachers: vec![("A".into(), paths[0].clone()), ("B".into(), paths[1].clone())],
        out_dir: dir.path().join("s"),
        resume: false,
    };
    let err = distill(&config.distiller(), &opts, &Shutdown::new()).unwrap_err().to_string();
    assert!(err.contains("t1") && err.contains("shape"), "{err}");
    let missing = DistillOptions { teachers: vec![("A".into(), dir.path().join("nope"))], out_dir: dir.path().join("s2"), resume: false };
    let err = format!("{:#}", distill(&config.distiller(), &missing, &Shutdown::new()).unwrap_err());
    assert!(err.contains("nope") && err.contains("region A"), "{err}");
}
