//! Transport errors, each naming what failed.

/// What can go wrong when opening or using a transport.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("invalid name: {0}")]
    Name(String),
    /// A missing or unusable certificate, key or password file.
    #[error("{0}")]
    Credentials(String),
    #[error("cannot set up {what}: {message}")]
    Setup { what: String, message: String },
    #[error("sending on {key}: {message}")]
    Send { key: String, message: String },
    #[error("receiving on {key}: {message}")]
    Receive { key: String, message: String },
    #[error("message of {len} bytes does not fit: {message}")]
    Encode { len: usize, message: String },
}

impl TransportError {
    pub fn setup(what: impl Into<String>, e: impl std::fmt::Display) -> Self {
        TransportError::Setup { what: what.into(), message: e.to_string() }
    }

    pub fn send(key: impl Into<String>, e: impl std::fmt::Display) -> Self {
        TransportError::Send { key: key.into(), message: e.to_string() }
    }

    pub fn receive(key: impl Into<String>, e: impl std::fmt::Display) -> Self {
        TransportError::Receive { key: key.into(), message: e.to_string() }
    }
}
