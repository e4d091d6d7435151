//! The disturbed world's sources, each in a file of its own, all configured by `[world]`
//! ([`crate::config::WorldConfig`]) and all off by default.
//!
//! # Layout
//! - [`legendre`]: Schmidt semi-normalised Legendre functions of any degree.
//! - [`lithosphere`]: WMMHR-2025's crust (degrees 16-133), synthesised onto coarse nodes.
//! - [`anomalies`]: a seeded random field of buried dipoles (the short wavelengths).
//! - [`sq`]: the daily variation, DIFI-8 ported.
//! - [`sq_lattice`]: DIFI-8 fast, its spatial part on lattice nodes, as the env reads it.
//! - [`sq_modes`]: DIFI-8 faster still, over one map as a few spatial modes, their series tabulated.
//! - [`storm`]: a Dst profile and its ground field (ring-current approximation), bays, Pc5.
//! - [`geomagnetic`]: the centred-dipole frame storms are mapped in.
//! - [`sensor`]: the magnetometer's noise and bias, the heading reference, dead-reckoning drift.
//! - [`crust`]: the static field beyond the main field, as the grid adds it.
//! - [`episode`]: what an env draws per task and reads per step.
//! - [`parts`]: the field at a point and time, source by source (`geonav field`).

pub mod anomalies;
pub mod crust;
pub mod episode;
pub mod geomagnetic;
pub mod legendre;
pub mod lithosphere;
pub mod parts;
pub mod sensor;
pub mod sq;
pub mod sq_lattice;
pub mod sq_modes;
pub mod storm;

pub use crust::Crust;
pub use episode::{Disturbances, EpisodeDisturbance};
