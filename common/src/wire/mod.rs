//! What travels between processes: the messages and their codec.
//!
//! - [`message`]: experience batches, policy weights, episode statistics and control
//!   (flow-control credits, stop), each behind a [`message::Header`] (magic, format version,
//!   run id, sender, incarnation, sequence number, policy version).
//! - [`codec`]: bincode 2 with a size limit, and the validation every decoded message passes
//!   (sizes, shapes, region, finite values, version); rejects are counted and logged once per
//!   kind, never a panic.

pub mod codec;
pub mod message;
