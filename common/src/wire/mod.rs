//! What travels between processes: the messages and their codec.
//!
//! - [`message`]: experience batches, policy weights, episode statistics and control
//!   (flow-control credits, stop), each behind a [`message::Header`] (magic, format version,
//!   run id, sender, incarnation, sequence number, policy version).
//! - [`keys`]: the key space `geonav/<run>/{exp,policy,teacher,stats,ctl}/<region>/<id>`,
//!   shared by zenoh key expressions and iceoryx2 service names.
//! - [`f32_bytes`]: float vectors as one run of little-endian bytes (one copy, not one
//!   serde call per value).
//! - [`codec`]: bincode 2 with a size limit, and the validation every decoded message passes
//!   (sizes, shapes, region, finite values, version); rejects are counted and logged once per
//!   kind, never a panic.

pub mod codec;
pub mod f32_bytes;
pub mod keys;
pub mod message;
