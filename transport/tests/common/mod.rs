//! Helpers shared by the transport's integration tests.
#![allow(dead_code)] // each test file uses its own subset

use geonav_common::config::{Backend, TransportConfig};
use geonav_common::nn::policy::PolicyShape;
use geonav_common::wire::codec::Expectation;
use geonav_common::wire::message::run_id;

/// What a learner of region A in `run` accepts: observations of 3, actions of 2.
pub fn expect(run: &str) -> Expectation {
    Expectation {
        run_id: run_id(run),
        region: Some("A".into()),
        obs_dim: 3,
        act_dim: 2,
        policy: PolicyShape { obs_dim: 3, act_dim: 2, hidden: [4, 4] },
    }
}

/// zenoh configs for two peers on 127.0.0.1: one that listens on a free port, one that dials it.
pub fn zenoh_listen_and_dial() -> (TransportConfig, TransportConfig) {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut listen = TransportConfig { backend: Backend::Zenoh, ..TransportConfig::default() };
    listen.zenoh.listen = vec![endpoint.clone()];
    let mut dial = TransportConfig { backend: Backend::Zenoh, ..TransportConfig::default() };
    dial.zenoh.connect = vec![endpoint];
    (listen, dial)
}
