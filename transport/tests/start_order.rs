//! Processes of a run start in any order: a zenoh client whose router is not up yet waits for
//! it (dialling again on its retry schedule) instead of failing at once, zenoh's default for
//! a client.

use std::time::Duration;

use geonav_common::config::ZenohMode;
use geonav_common::wire::message::Role;
use geonav_transport::{Identity, connect};

mod common;

#[test]
fn a_client_started_before_its_router_waits_for_it_and_connects() {
    let run = format!("start-order-{}", std::process::id());
    let (mut router, mut client) = common::zenoh_listen_and_dial();
    router.zenoh.mode = ZenohMode::Router;
    client.zenoh.mode = ZenohMode::Client;

    let r = run.clone();
    let (stop, stopped) = std::sync::mpsc::channel::<()>();
    let late_router = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(1500));
        let router = connect(&router, Identity::new(&r, Role::Learner, "A", 0).unwrap()).expect("the router opens");
        let _ = stopped.recv();
        drop(router);
    });
    // Opened before the router listens: it must wait, not fail.
    let actor = connect(&client, Identity::new(&run, Role::Actor, "A", 0).unwrap());
    drop(stop);
    late_router.join().unwrap();
    assert!(actor.is_ok(), "a client started before its router failed: {:?}", actor.err());
}
