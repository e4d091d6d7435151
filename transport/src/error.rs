//! Transport errors, each naming what failed and keeping the backend's error as its source.

use geonav_common::wire::codec::Reject;
use geonav_common::wire::message::Message;

/// The error a backend (iceoryx2, zenoh) or this crate reported.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What can go wrong when opening or using a transport.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("invalid name: {0}")]
    Name(String),
    /// A missing or unusable certificate, key or password file.
    #[error("{0}")]
    Credentials(String),
    #[error("cannot set up {what}: {source}")]
    Setup {
        what: String,
        #[source]
        source: Cause,
    },
    #[error("sending on {key}: {source}")]
    Send {
        key: String,
        #[source]
        source: Cause,
    },
    #[error("receiving on {key}: {source}")]
    Receive {
        key: String,
        #[source]
        source: Cause,
    },
    #[error("cannot encode a {kind} message (seq {seq}): {source}")]
    Encode {
        kind: &'static str,
        seq: u64,
        #[source]
        source: Reject,
    },
}

impl TransportError {
    pub fn setup(what: impl Into<String>, source: impl Into<Cause>) -> Self {
        TransportError::Setup { what: what.into(), source: source.into() }
    }

    pub fn send(key: impl Into<String>, source: impl Into<Cause>) -> Self {
        TransportError::Send { key: key.into(), source: source.into() }
    }

    pub fn receive(key: impl Into<String>, source: impl Into<Cause>) -> Self {
        TransportError::Receive { key: key.into(), source: source.into() }
    }

    /// `msg` could not be encoded.
    pub fn encode(msg: &Message, source: Reject) -> Self {
        TransportError::Encode { kind: msg.body.kind(), seq: msg.header.seq, source }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_backends_error_is_kept_as_the_source() {
        let io = std::io::Error::new(std::io::ErrorKind::BrokenPipe, "link down");
        let e = TransportError::send("geonav/run/exp/A/0", io);
        assert_eq!(e.to_string(), "sending on geonav/run/exp/A/0: link down");
        let source = std::error::Error::source(&e).expect("a source");
        assert_eq!(source.downcast_ref::<std::io::Error>().map(|e| e.kind()), Some(std::io::ErrorKind::BrokenPipe));
    }
}
