//! The disturbed world's sources, each in a file of its own, all configured by `[world]`
//! ([`crate::config::WorldConfig`]) and all off by default.
//!
//! # Layout
//! - [`legendre`]: Schmidt semi-normalised Legendre functions of any degree.
//! - [`lithosphere`]: WMMHR-2025's crust (degrees 16-133), synthesised onto coarse nodes.
//! - [`anomalies`]: a seeded random field of buried dipoles (the short wavelengths).
//! - [`sq`]: the daily variation, DIFI-8 ported.

pub mod anomalies;
pub mod legendre;
pub mod lithosphere;
pub mod sq;
