//! What can go wrong in the learner's loops, by name, each error keeping its cause.

use geonav_common::config::ConfigError;
use geonav_common::error_context::{IoError, JsonError};
use geonav_common::nn::NnError;
use geonav_common::nn::network_file::CheckpointError;
use geonav_common::task::TaskError;
use geonav_common::world::WorldError;

use crate::dqn_policy::DqnFileError;

#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    /// A file or directory could not be created, read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A JSON record could not be read or written.
    #[error(transparent)]
    Json(#[from] JsonError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("resuming: {0}")]
    Resume(#[source] CheckpointError),
    #[error(transparent)]
    Nn(#[from] NnError),
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    DqnFile(#[from] DqnFileError),
    #[cfg(feature = "distributed")]
    #[error(transparent)]
    Transport(#[from] geonav_transport::TransportError),
    /// The transport it was handed belongs to another process (run, role or teacher).
    #[cfg(feature = "distributed")]
    #[error("the learner was handed a transport of another process: {0}")]
    WrongTransport(String),
    /// Inputs that do not fit together (a checkpoint of another shape, an unknown region).
    #[error("{0}")]
    Mismatch(String),
}

pub type Result<T, E = LearnerError> = std::result::Result<T, E>;
