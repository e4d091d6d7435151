//! The reliability protocol on the real backends: what `send` returns means the same over
//! iceoryx2 and zenoh (a subscriber was there, or nobody); over zenoh every batch is kept until
//! acknowledged and sent again under its own sequence number, over iceoryx2 none is (a batch
//! handed over is in the learner's queue; one that reached nobody belongs to a learner that is
//! gone, whose successor wants none of it).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use geonav_common::config::{Backend, TransportConfig};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, Control, Role};
use geonav_transport::{Delivery, ExperiencePublisher, ExperienceSubscriber, Identity, Transport, connect};

mod common;
use common::expect;

/// One transition per batch, its reward the batch's number.
fn send_batch(exp: &mut dyn ExperiencePublisher, n: u64) -> Delivery {
    exp.block().unwrap().push(&[0.1, 0.2, 0.3], &[0.5, -0.5], n as f32, &[0.1, 0.2, 0.4], false);
    exp.send(0).unwrap().expect("a batch of one transition is sent")
}

/// The batches received until `want` distinct ones have come (or `wait`): sequence number ->
/// copies.
fn received(sub: &mut dyn ExperienceSubscriber, want: usize, wait: Duration) -> BTreeMap<u64, usize> {
    let deadline = Instant::now() + wait;
    let mut got = BTreeMap::new();
    while got.len() < want && Instant::now() < deadline {
        sub.drain(usize::MAX, &mut |h, v| {
            assert_eq!(v.rewards, [h.seq as f32], "batch {} carries its own rows", h.seq);
            *got.entry(h.seq).or_insert(0) += 1;
        })
        .unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    got
}

/// Sends until a subscriber is seen (zenoh declares it to the other session asynchronously);
/// returns the next batch number.
fn send_until_reached(exp: &mut dyn ExperiencePublisher, first: u64) -> u64 {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut n = first;
    loop {
        let d = send_batch(exp, n);
        n += 1;
        if d == Delivery::Reached {
            return n;
        }
        assert!(Instant::now() < deadline, "no subscriber seen in 20 s");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The protocol on one backend: `learner` and `actor` transports of the same run.
fn kept_until_a_learner_listens(learner: Box<dyn Transport>, actor: Box<dyn Transport>, run: &str, every_batch_kept: bool) {
    let mut exp = actor.experience_publisher(3, 2).unwrap();
    let mut ctl = actor.publisher(Channel::Ctl, "A").unwrap();
    assert_eq!(send_batch(&mut *exp, 0), Delivery::NoReceiver, "nobody listens yet");
    assert_eq!(ctl.send(Body::Control(Control::Join), 0).unwrap(), Delivery::NoReceiver);
    assert_eq!(exp.unacknowledged(), usize::from(every_batch_kept), "zenoh keeps it, iceoryx2 does not");

    let mut sub = learner.experience_subscriber(expect(run)).unwrap();
    let _ctl_sub = learner.subscriber(Channel::Ctl, expect(run)).unwrap();
    let sent = send_until_reached(&mut *exp, 1);
    let first = received(&mut *sub, 1, Duration::from_secs(10));
    assert!(first.contains_key(&(sent - 1)), "the batch that reached the learner arrived: {first:?}");
    let kept: Vec<u64> = if every_batch_kept { (0..sent).collect() } else { Vec::new() };
    assert_eq!(exp.unacknowledged(), kept.len(), "kept: zenoh every batch, iceoryx2 none");
    assert_eq!(ctl.send(Body::Control(Control::Join), 0).unwrap(), Delivery::Reached);

    // The learner, silent so far, is heard from: what it has not acknowledged goes again.
    assert_eq!(exp.resend_unacknowledged().unwrap(), kept.len());
    // (Where nothing was kept, half a second shows that nothing comes.)
    let again = received(&mut *sub, kept.len().max(1), Duration::from_millis(if kept.is_empty() { 500 } else { 10_000 }));
    assert!(kept.iter().all(|s| again.contains_key(s)), "every kept batch arrived again under its own sequence number: {again:?}");
    if !every_batch_kept {
        assert!(again.is_empty(), "nothing was sent again: {again:?}");
    }
    exp.acknowledge(sent);
    assert_eq!((exp.unacknowledged(), exp.resend_unacknowledged().unwrap()), (0, 0), "acknowledged: nothing left to send");
    println!("{:?}: sent {sent}, kept {}, all arrived", actor.backend(), kept.len());
}

#[test]
fn over_iceoryx2_sends_say_what_they_reached_and_nothing_is_kept() {
    let run = format!("delivery-ipc-{}", std::process::id());
    let cfg = TransportConfig { backend: Backend::Ipc, ..TransportConfig::default() };
    let learner = connect(&cfg, Identity::new(&run, Role::Learner, "A", 0).unwrap()).unwrap();
    let actor = connect(&cfg, Identity::new(&run, Role::Actor, "A", 0).unwrap()).unwrap();
    kept_until_a_learner_listens(learner, actor, &run, false);
}

#[test]
fn over_zenoh_every_batch_is_kept_until_acknowledged_and_sends_say_what_they_reached() {
    let run = format!("delivery-zenoh-{}", std::process::id());
    let (listen, dial) = common::zenoh_listen_and_dial();
    let learner = connect(&listen, Identity::new(&run, Role::Learner, "A", 0).unwrap()).unwrap();
    let actor = connect(&dial, Identity::new(&run, Role::Actor, "A", 0).unwrap()).unwrap();
    kept_until_a_learner_listens(learner, actor, &run, true);
}
