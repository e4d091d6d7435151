//! What can go wrong in an actor, by name, each error keeping its cause.

use geonav_common::nn::NnError;
use geonav_common::task::TaskError;
use geonav_common::world::WorldError;
use geonav_transport::TransportError;

#[derive(Debug, thiserror::Error)]
pub enum ActorError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error(transparent)]
    Nn(#[from] NnError),
    /// The actor was started for a region the config does not train.
    #[error("region {0:?} is not in system.regions")]
    UnknownRegion(String),
    /// The transport it was handed belongs to another process (run, role, teacher or index).
    #[error("the actor was handed a transport of another process: {0}")]
    WrongTransport(String),
    /// A step asked for the policy before one arrived (the loop's own invariant broken).
    #[error("a policy step without a policy (starving() lets none through)")]
    NoPolicy,
}
