//! Hostile and malformed traffic on real transports: raw iceoryx2 samples and raw zenoh puts
//! that are truncated, oversized, of another version, run or region, carry NaN, or lie about
//! their shape. Every one is dropped and counted by kind; good messages keep flowing.

use std::time::{Duration, Instant};

use geonav_common::config::{Backend, TransportConfig};
use geonav_common::wire::codec::encode;
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::*;
use geonav_transport::{ExperienceBlock, Identity, connect};
use iceoryx2::prelude::*;
use zenoh::Wait;

mod common;
use common::expect;

fn stats_message(run: &str, region: &str, version: u16, ret: f32) -> Vec<u8> {
    let header = Header {
        magic: MAGIC,
        version,
        run_id: run_id(run),
        sender: Sender { role: Role::Actor, region: region.into(), index: 0 },
        incarnation: 1,
        seq: 0,
        policy_version: 0,
        sent_ns: 0,
    };
    encode(&Message {
        header,
        body: Body::Stats(EpisodeStats { episodes: vec![EpisodeStat { episodic_return: ret, length: 3, success: true }] }),
    })
    .unwrap()
}

/// Bad byte strings (and one good one last) for the stats channel of run `run`.
fn hostile_payloads(run: &str) -> Vec<Vec<u8>> {
    let good = stats_message(run, "A", WIRE_VERSION, 1.0);
    let mut huge_len = good[..good.len() - 12].to_vec();
    huge_len.extend_from_slice(&[255; 12]);
    vec![
        good[..good.len() / 2].to_vec(),                 // truncated
        huge_len,                                        // a length prefix of 2^64
        stats_message(run, "A", WIRE_VERSION + 1, 1.0),  // wrong version
        stats_message("other", "A", WIRE_VERSION, 1.0),  // another run
        stats_message(run, "B", WIRE_VERSION, 1.0),      // another region
        stats_message(run, "A", WIRE_VERSION, f32::NAN), // NaN
        b"GNAV but not really".to_vec(),                 // garbage
        good,
    ]
}

fn drain_until(sub: &mut dyn geonav_transport::MessageSubscriber, want_good: usize, want_rejects: u64) -> usize {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut good = 0;
    while (good < want_good || sub.rejects().total() < want_rejects) && Instant::now() < deadline {
        good += sub.drain(usize::MAX, &mut |_| {}).unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    good
}

#[test]
fn hostile_samples_over_iceoryx2_are_counted_and_dropped() {
    let run = format!("hostile-ipc-{}", std::process::id());
    let cfg = TransportConfig { backend: Backend::Ipc, ..TransportConfig::default() };
    let learner = connect(&cfg, Identity::new(&run, Role::Learner, "A", 0).unwrap()).unwrap();
    let mut stats = learner.subscriber(Channel::Stats, expect(&run)).unwrap();
    let mut exp = learner.experience_subscriber(expect(&run)).unwrap();

    let node = NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<ipc::Service>().unwrap();
    let slices = node
        .service_builder(&ServiceName::new(&format!("geonav/{run}/stats/A/*")).unwrap())
        .publish_subscribe::<[u8]>()
        .enable_safe_overflow(false)
        .open()
        .unwrap();
    let raw = slices.publisher_builder().initial_max_slice_len(64).allocation_strategy(AllocationStrategy::PowerOfTwo).create().unwrap();
    for p in hostile_payloads(&run) {
        raw.loan_slice_uninit(p.len()).unwrap().write_from_slice(&p).send().unwrap();
    }
    assert_eq!(drain_until(&mut *stats, 1, 7), 1, "the good message still arrives");
    let c = &stats.rejects().counts;
    assert_eq!(stats.rejects().total(), 7, "{c:?}");
    for kind in ["malformed", "wrong_version", "foreign_run", "wrong_region", "non_finite"] {
        assert!(c.contains_key(kind), "{kind} not counted: {c:?}");
    }

    // Experience blocks written by hand, lying about their shape or carrying NaN.
    let blocks = node
        .service_builder(&ServiceName::new(&format!("geonav/{run}/exp/A/*")).unwrap())
        .publish_subscribe::<ExperienceBlock>()
        .enable_safe_overflow(false)
        .open()
        .unwrap();
    let raw = blocks.publisher_builder().create().unwrap();
    let header = Header {
        magic: MAGIC,
        version: WIRE_VERSION,
        run_id: run_id(&run),
        sender: Sender { role: Role::Actor, region: "A".into(), index: 0 },
        incarnation: 1,
        seq: 0,
        policy_version: 0,
        sent_ns: 0,
    };
    let send = |f: &dyn Fn(&mut ExperienceBlock)| {
        let s = raw.loan_uninit().unwrap();
        // SAFETY: plain-old-data block in zero-initialised shared memory (see the ipc backend).
        let mut s = unsafe { s.assume_init() };
        let b = s.payload_mut();
        b.reset(3, 2);
        b.push(&[0.1, 0.2, 0.3], &[0.5, -0.5], 1.0, &[0.2, 0.3, 0.4], false);
        b.stamp(&header);
        f(b);
        s.send().unwrap();
    };
    send(&|b| b.len = 1_000_000);
    send(&|b| b.obs_dim = 4);
    send(&|b| b.rewards[0] = f32::INFINITY);
    send(&|b| b.actions[0] = 3.0);
    send(&|b| b.region_len = 200);
    send(&|b| b.role = 1);
    send(&|_| {});
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut good = 0;
    while (good < 1 || exp.rejects().total() < 6) && Instant::now() < deadline {
        good += exp.drain(usize::MAX, &mut |h, v| assert_eq!((h.sender.index, v.len()), (0, 1))).unwrap();
    }
    assert_eq!((good, exp.rejects().total()), (1, 6), "{:?}", exp.rejects().counts);
    println!(
        "faults injected 13, batches produced 2, ingested 2, lost 0, duplicates 0, max restart ms 0 (hostile messages rejected by kind: {:?} {:?})",
        stats.rejects().counts,
        exp.rejects().counts
    );
}

#[test]
fn hostile_puts_over_zenoh_are_counted_and_dropped() {
    let run = format!("hostile-zenoh-{}", std::process::id());
    let (cfg, peer) = common::zenoh_listen_and_dial();
    let learner = connect(&cfg, Identity::new(&run, Role::Learner, "A", 0).unwrap()).unwrap();
    let mut stats = learner.subscriber(Channel::Stats, expect(&run)).unwrap();
    let mut ctl = learner.subscriber(Channel::Ctl, expect(&run)).unwrap();

    let owner = geonav_transport::security::SessionOwner { user: "actor-A", run: &run, guards: &[], listens: false };
    let session = zenoh::open(geonav_transport::zenoh_net::zenoh_config(&peer, &owner).unwrap()).wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    for p in hostile_payloads(&run) {
        session.put(format!("geonav/{run}/stats/A/0"), p).congestion_control(zenoh::qos::CongestionControl::Block).wait().unwrap();
    }
    // A stats message on the control channel, and credits forged by an actor.
    session.put(format!("geonav/{run}/ctl/A/0"), stats_message(&run, "A", WIRE_VERSION, 1.0)).wait().unwrap();
    let forged = Message {
        header: Header {
            magic: MAGIC,
            version: WIRE_VERSION,
            run_id: run_id(&run),
            sender: Sender { role: Role::Actor, region: "A".into(), index: 0 },
            incarnation: 1,
            seq: 0,
            policy_version: 0,
            sent_ns: 0,
        },
        body: Body::Control(Control::Credits { actor: 0, incarnation: 1, granted: u64::MAX, random_until: 0, acked: 0 }),
    };
    session.put(format!("geonav/{run}/ctl/A/0"), encode(&forged).unwrap()).wait().unwrap();

    assert_eq!(drain_until(&mut *stats, 1, 7), 1);
    assert_eq!(stats.rejects().total(), 7, "{:?}", stats.rejects().counts);
    assert_eq!(drain_until(&mut *ctl, 0, 2), 0);
    let c = &ctl.rejects().counts;
    assert_eq!((c.get("unexpected_kind"), c.get("wrong_role")), (Some(&1), Some(&1)), "{c:?}");
    println!(
        "faults injected 9, batches produced 1, ingested 1, lost 0, duplicates 0, max restart ms 0 (hostile messages rejected by kind: {:?} {c:?})",
        stats.rejects().counts
    );
}
