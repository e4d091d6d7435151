//! Who a process is, and the header it stamps on everything it sends.

use geonav_common::wire::keys::{Channel, Key, KeySpace};
use geonav_common::wire::message::{Header, MAGIC, Role, Sender, WIRE_VERSION, monotonic_ns, run_id};
use rand::RngExt;

use crate::TransportError;

/// This process: run, role, region, index, and an incarnation drawn at random per start.
#[derive(Clone, Debug)]
pub struct Identity {
    pub keys: KeySpace,
    pub run_id: u64,
    pub sender: Sender,
    pub incarnation: u64,
}

impl Identity {
    pub fn new(run: &str, role: Role, region: &str, index: u32) -> Result<Self, TransportError> {
        let keys = KeySpace::new(run).map_err(|e| TransportError::Name(e.to_string()))?;
        keys.key(Channel::Alive, region, &KeySpace::peer_id(role, index)).map_err(|e| TransportError::Name(e.to_string()))?;
        Ok(Self {
            keys,
            run_id: run_id(run),
            sender: Sender { role, region: region.to_string(), index },
            incarnation: rand::rng().random::<u64>(),
        })
    }

    /// This process's id segment (`3`, `learner`).
    pub fn id(&self) -> String {
        KeySpace::peer_id(self.sender.role, self.sender.index)
    }

    /// This process's key on `channel` in `region`.
    pub fn key(&self, channel: Channel, region: &str) -> Result<Key, TransportError> {
        self.keys.key(channel, region, &self.id()).map_err(|e| TransportError::Name(e.to_string()))
    }

    /// Where every sender of `channel` in `region` meets (a zenoh subscription; an iceoryx2
    /// service name).
    pub fn meeting_point(&self, channel: Channel, region: &str) -> Result<String, TransportError> {
        self.keys.all_senders(channel, region).map_err(|e| TransportError::Name(e.to_string()))
    }

    /// The header of message `seq`.
    pub fn header(&self, seq: u64, policy_version: u64) -> Header {
        Header {
            magic: MAGIC,
            version: WIRE_VERSION,
            run_id: self.run_id,
            sender: self.sender.clone(),
            incarnation: self.incarnation,
            seq,
            policy_version,
            sent_ns: monotonic_ns(),
        }
    }
}
