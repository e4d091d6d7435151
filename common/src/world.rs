//! The world of a run: its sections of the config ([`EnvConfig`]), the field grids (built or loaded once, shared), and the
//! suites tasks are drawn from.
//!
//! Suites: each training region by name (`A`..`D` by default), `unknown` (the map minus every
//! training region), `long` (`unknown` with `task.long_min_km..task.long_max_km` tasks), and
//! `atlantic` (the paper's preliminary study region, which is its own map).

use std::sync::{Arc, Mutex};

use crate::config::{ConfigError, EnvConfig, WorldLevel};
use crate::disturbance::{Crust, Disturbances};
use crate::env::{EnvSpec, NavEnv};
use crate::field::FieldModel;
use crate::grid::{Grid, GridSpec};
use crate::grid_cache::{self, GridCacheError, GridOrigin};
use crate::region::{Area, Bounds};
use crate::task::{Task, TaskError, TaskSampler};

/// Errors from setting up the world.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Cache(#[from] GridCacheError),
    #[error("unknown suite {name:?}; known suites: {known}")]
    UnknownSuite { name: String, known: String },
    #[error("suite {suite}: {source}")]
    Task { suite: String, source: TaskError },
}

/// The world's sections of the config plus lazily built, shared grids.
pub struct World {
    config: EnvConfig,
    model: FieldModel,
    /// The disturbed world's shared part (`None`: the ideal world).
    disturbances: Option<Arc<Disturbances>>,
    grids: Mutex<Vec<(Bounds, Arc<Grid>, GridOrigin)>>,
}

impl World {
    /// A world from the world's sections of a config (a whole [`crate::Config`] converts),
    /// checked. No grid is built until a suite needs one.
    pub fn new(config: impl Into<EnvConfig>) -> Result<Self, WorldError> {
        let config = config.into();
        config.validate()?;
        let model = config.field.model()?;
        let disturbances = Disturbances::new(&config.world, &config.field)?.map(Arc::new);
        Ok(Self { config, model, disturbances, grids: Mutex::new(Vec::new()) })
    }

    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    pub fn model(&self) -> &FieldModel {
        &self.model
    }

    /// The worlds of `levels` (`train.world_levels`: each this world with `[world]` at that
    /// level), or none when the list is empty (train in this world alone). Their grids come
    /// from the same cache.
    pub fn training_worlds(&self, levels: &[WorldLevel]) -> Result<Vec<World>, WorldError> {
        levels.iter().map(|&l| World::new(self.config.at_world_level(l))).collect()
    }

    /// The disturbed world's shared part, or `None` for the ideal world.
    pub fn disturbances(&self) -> Option<&Arc<Disturbances>> {
        self.disturbances.as_ref()
    }

    /// Every suite name, training regions first.
    pub fn suite_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.config.map.regions.keys().cloned().collect();
        names.extend(["unknown", "long", "atlantic", "atlantic_unknown"].map(String::from));
        names
    }

    /// The grid over `bounds`, from the cache or built once per process.
    pub fn grid(&self, bounds: Bounds) -> Result<(Arc<Grid>, GridOrigin), WorldError> {
        let mut grids = self.grids.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, g, o)) = grids.iter().find(|(b, _, _)| *b == bounds) {
            return Ok((g.clone(), o.clone()));
        }
        let spec = self.grid_spec(bounds);
        let build = || self.build(spec.clone(), bounds);
        let (grid, origin) = grid_cache::load_or_build_with(&self.config.grid.cache_dir(), &spec, &build)?;
        grids.push((bounds, grid.clone(), origin.clone()));
        Ok((grid, origin))
    }

    /// The spec of the grid over `bounds`: the main field, and the crust's key when the world
    /// adds one.
    fn grid_spec(&self, bounds: Bounds) -> GridSpec {
        GridSpec::new(&self.model, bounds, self.config.grid.cell_deg).with_crust(Crust::key(&self.config.world))
    }

    /// Builds the grid over `bounds` afresh, without the cache: the main field, plus the crust
    /// (synthesised for it) when the world adds one. What a first use costs, as
    /// `geonav bench env` times it.
    pub fn build_grid(&self, bounds: Bounds) -> Grid {
        self.build(self.grid_spec(bounds), bounds)
    }

    /// Builds the grid of `spec` (over `bounds`), the crust synthesised when it names one.
    fn build(&self, spec: GridSpec, bounds: Bounds) -> Grid {
        match &spec.crust {
            None => Grid::build(spec, &self.model),
            Some(_) => {
                let crust = Crust::new(&self.config.world, bounds, self.model.altitude_km());
                Grid::build_with(spec, &self.model, Some(&|lon, lat| crust.at(lon, lat)))
            }
        }
    }

    /// The map bounds and task area of a suite.
    pub fn suite_area(&self, suite: &str) -> Result<(Bounds, Area), WorldError> {
        let m = &self.config.map;
        if let Some(b) = m.regions.get(suite) {
            return Ok((m.bounds, Area::Inside(*b)));
        }
        match suite {
            "unknown" | "long" => Ok((m.bounds, Area::MapExcept { map: m.bounds, excluded: m.regions.values().copied().collect() })),
            "atlantic" => Ok((m.atlantic, Area::Inside(m.atlantic))),
            "atlantic_unknown" => Ok((m.atlantic_unknown, Area::Inside(m.atlantic_unknown))),
            _ => Err(WorldError::UnknownSuite { name: suite.to_string(), known: self.suite_names().join(", ") }),
        }
    }

    /// The env spec of a suite, ready to create envs from.
    pub fn env_spec(&self, suite: &str) -> Result<Arc<EnvSpec>, WorldError> {
        self.env_spec_for(suite, false)
    }

    /// The env spec of a suite, on the same grid and tasks, with `physical` actions that name
    /// the motion itself ([`EnvConfig::with_physical_motion`]): what a method that decides a
    /// heading and a step length (the oracle, the baselines) is evaluated in.
    pub fn env_spec_for(&self, suite: &str, physical: bool) -> Result<Arc<EnvSpec>, WorldError> {
        let (map, area) = self.suite_area(suite)?;
        let (grid, _) = self.grid(map)?;
        let t = &self.config.task;
        let (min_km, max_km) = if suite == "long" { (t.long_min_km, t.long_max_km) } else { (t.min_km, t.max_km) };
        let sampler =
            TaskSampler { area, min_km, max_km, min_gap_ratio: t.min_gap_ratio, earth_radius_km: self.config.motion.earth_radius_km };
        let config =
            if physical { std::borrow::Cow::Owned(self.config.with_physical_motion()) } else { std::borrow::Cow::Borrowed(&self.config) };
        let mut spec = EnvSpec::new(&config, suite, grid, map, sampler);
        if let Some(d) = &self.disturbances {
            d.prepare(map.lon, map.lat);
        }
        spec.disturbances = self.disturbances.clone();
        Ok(Arc::new(spec))
    }

    /// A training env of a suite.
    pub fn env(&self, suite: &str, seed: u64) -> Result<NavEnv, WorldError> {
        let spec = self.env_spec(suite)?;
        NavEnv::new(spec, seed).map_err(|source| WorldError::Task { suite: suite.to_string(), source })
    }

    /// The first `n` tasks of a suite's evaluation set with `seed`.
    pub fn tasks(&self, spec: &EnvSpec, seed: u64, n: usize) -> Result<Vec<Task>, WorldError> {
        spec.sampler.suite(&spec.grid, seed, n).map_err(|source| WorldError::Task { suite: spec.suite.clone(), source })
    }
}
