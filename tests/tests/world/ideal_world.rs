//! With every `[world]` source off, the env is the one it was before the disturbed world was
//! added: the digest of every step (observation, reward, position, outcome) of the oracle, of
//! seeded random actions and of the map-free controller on the unknown and long suites equals
//! the digest the env gave before `[world]` existed. `EXPECTED` was printed by this same test
//! run on commit 0cff865 (the last commit without `[world]`); `world.level = "L0"` with other
//! world keys changed but no source on must give it too.

use geonav_common::config::{ObservationConfig, ObservationMode, StepReference, YawReference};
use geonav_common::policy::{Oracle, Policy};
use geonav_common::{Config, NavEnv, World};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// FNV-1a over 64-bit words.
fn mix(h: &mut u64, word: u64) {
    for b in word.to_le_bytes() {
        *h = (*h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
}

fn digest(config: Config) -> u64 {
    let world = World::new(config).unwrap();
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    for suite in ["unknown", "long"] {
        let spec = world.env_spec(suite).unwrap();
        for (k, task) in world.tasks(&spec, 99, 60).unwrap().into_iter().enumerate() {
            let mut env = NavEnv::new(spec.clone(), 0).unwrap();
            let mut obs = env.reset_to(task);
            let mut oracle = Oracle;
            for _ in 0..spec.max_steps {
                let action = match k % 3 {
                    0 => oracle.act(&obs, &env),
                    1 => [rng.random_range(-1.0f32..=1.0), rng.random_range(-1.0f32..=1.0)],
                    _ => [0.0, 0.0],
                };
                let step = env.step(action);
                for x in step.obs.as_slice() {
                    mix(&mut h, x.to_bits() as u64);
                }
                mix(&mut h, step.reward.to_bits());
                mix(&mut h, step.info.position.lon.to_bits());
                mix(&mut h, step.info.position.lat.to_bits());
                mix(&mut h, step.info.outcome as u64);
                obs = step.obs;
                if step.terminated || step.truncated {
                    break;
                }
            }
        }
    }
    h
}

/// The paper's setting, and the map-free controller's (actions relative to it).
fn configs() -> [Config; 2] {
    let mut controller = Config {
        observation: ObservationConfig { mode: ObservationMode::DirectionHeading, gradient_estimate: true, ..ObservationConfig::default() },
        ..Config::default()
    };
    controller.motion.yaw_reference = YawReference::Controller;
    controller.motion.step_reference = StepReference::Controller;
    [Config::default(), controller]
}

const EXPECTED: [u64; 2] = [0x2a15_72b6_aebf_8c36, 0x404d_9b15_a677_d992];

#[test]
fn the_ideal_world_is_bit_identical_to_the_env_before_world_existed() {
    for (config, want) in configs().into_iter().zip(EXPECTED) {
        let got = digest(config.clone());
        eprintln!("digest {got:#018x}");
        assert_eq!(got, want, "the ideal world's steps changed");
    }
}

#[test]
fn level_l0_with_every_source_off_is_the_ideal_world_whatever_the_other_world_keys_say() {
    let mut config = Config::load(
        None,
        &["world.level=\"L0\"".into(), "world.speed_kmh=1.0".into(), "world.storm.dst_min_nt=-300".into(), "world.seed=5".into()],
    )
    .unwrap();
    assert!(!config.world.disturbed());
    config.world.start_dates = ["2020-03-01".into(), "2020-03-02".into()];
    assert_eq!(digest(config), EXPECTED[0]);
}
