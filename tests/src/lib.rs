//! Shared helpers for geonav's integration tests.
//!
//! # Layout
//! - [`world`]: one default-config [`geonav_common::World`] per test process (the grid is built
//!   or loaded once and shared).
//! - [`netns`]: test hosts as network namespaces on a bridge, with links to cut, delay and
//!   make lossy (the multi-host and partition tests of `deploy/tests/hosts.rs`).
//! - [`small_disk`]: a small tmpfs that a test fills up (the disk-full tests).
//! - [`root`]: tests that need root skip with one line when not root, and fail under `CI=true`.

pub mod netns;
pub mod root;
pub mod small_disk;

pub mod world {
    use std::sync::OnceLock;

    use geonav_common::{Config, World};

    /// The default-config world, shared by every test of the process.
    pub fn default_world() -> &'static World {
        static WORLD: OnceLock<World> = OnceLock::new();
        WORLD.get_or_init(|| World::new(Config::default()).expect("the default config is valid"))
    }
}
