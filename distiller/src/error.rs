//! What can go wrong in a distillation, by name, each error keeping its cause.

use std::path::PathBuf;

use geonav_common::error_context::{IoError, JsonError};
use geonav_common::nn::NnError;
use geonav_common::nn::network_file::CheckpointError;
use geonav_common::task::TaskError;
use geonav_common::world::WorldError;

#[derive(Debug, thiserror::Error)]
pub enum DistillError {
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Json(#[from] JsonError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("teacher of region {region}: {source}")]
    Teacher {
        region: String,
        #[source]
        source: CheckpointError,
    },
    #[error(transparent)]
    Nn(#[from] NnError),
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error(transparent)]
    World(#[from] WorldError),
    /// Teachers that cannot be distilled together, or into this config's student.
    #[error("{0}")]
    Mismatch(String),
    #[error("no teachers to distil")]
    NoTeachers,
    #[error("no usable distillation checkpoint in {} (all {count} refused)", dir.display())]
    NoUsableCheckpoint { dir: PathBuf, count: usize },
}

pub type Result<T, E = DistillError> = std::result::Result<T, E>;
