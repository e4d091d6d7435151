//! Shared helpers for geonav's integration tests.
//!
//! # Layout
//! - [`world`]: one default-config [`geonav_common::World`] per test process (the grid is built
//!   or loaded once and shared).

pub mod world {
    use std::sync::OnceLock;

    use geonav_common::{Config, World};

    /// The default-config world, shared by every test of the process.
    pub fn default_world() -> &'static World {
        static WORLD: OnceLock<World> = OnceLock::new();
        WORLD.get_or_init(|| World::new(Config::default()).expect("the default config is valid"))
    }
}
