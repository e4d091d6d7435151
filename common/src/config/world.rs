//! `[world]`: the disturbed world. The crust (WMMHR-2025's degrees 16-133 and small-scale
//! anomalies), the daily variation (DIFI-8's Sq), storms (a Dst profile on the ring-current
//! approximation), the time a mission takes, and the sensor's errors. Every source is off by
//! default: the paper's ideal world, IGRF-14 alone, constant, read without error.
//!
//! `level` names a preset of every key below (`"L0"` ideal ... `"L4"` extreme, see
//! docs/disturbed-world.md for the numbers and their sources); keys set beside it or after it
//! replace the level's, and a layer that sets `level` drops the sources' keys of the layers
//! before it (so `--set world.level=L0` over a saved run's config is the ideal world).

use serde::{Deserialize, Serialize};

use super::ConfigError;
use crate::field::parse_date;

/// A named preset of the whole `[world]` section.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum WorldLevel {
    /// Ideal: IGRF-14's main field alone, constant, read without error (the paper's world).
    #[default]
    L0,
    /// Quiet: WMMHR's crust, Sq at F10.7 = 70, a compensated fluxgate.
    L1,
    /// Moderate: small-scale anomalies of 50 nT, Sq at F10.7 = 150, a moderate storm.
    L2,
    /// Intense: anomalies of 100 nT, an intense storm with substorm bays, an RM3100-class sensor.
    L3,
    /// Extreme: local anomalies up to 1000 nT, a great storm, an uncalibrated MEMS sensor.
    L4,
}

impl WorldLevel {
    pub const ALL: [WorldLevel; 5] = [WorldLevel::L0, WorldLevel::L1, WorldLevel::L2, WorldLevel::L3, WorldLevel::L4];

    pub fn name(self) -> &'static str {
        match self {
            WorldLevel::L0 => "L0",
            WorldLevel::L1 => "L1",
            WorldLevel::L2 => "L2",
            WorldLevel::L3 => "L3",
            WorldLevel::L4 => "L4",
        }
    }

    /// The whole section this level names.
    pub fn config(self) -> WorldConfig {
        let base = WorldConfig { level: self, ..WorldConfig::default() };
        let lithosphere = LithosphereConfig { enabled: true, ..LithosphereConfig::default() };
        let storm = |dst_min_nt: f64, main_phase_h: f64, tau_h: f64| StormConfig {
            enabled: true,
            dst_min_nt,
            main_phase_h,
            tau_h,
            ..StormConfig::default()
        };
        let sensor = |noise_nt: f64, bias_nt: f64, heading_deg: f64, drift_percent: f64| SensorConfig {
            noise_nt,
            bias_nt,
            heading_bias_deg: heading_deg,
            drift_percent,
        };
        let sq = |f107: f64| SqConfig { enabled: true, f107, ..SqConfig::default() };
        let anomalies = |amplitude_nt: f64| AnomalyConfig { amplitude_nt, ..AnomalyConfig::default() };
        match self {
            WorldLevel::L0 => base,
            WorldLevel::L1 => WorldConfig { lithosphere, sq: sq(70.0), sensor: sensor(1.0, 2.0, 0.1, 0.1), ..base },
            WorldLevel::L2 => WorldConfig {
                lithosphere,
                anomalies: anomalies(50.0),
                sq: sq(150.0),
                storm: StormConfig { sc_nt: 25.0, ..storm(-75.0, 6.0, 10.0) },
                sensor: sensor(5.0, 10.0, 0.5, 0.2),
                ..base
            },
            WorldLevel::L3 => WorldConfig {
                lithosphere,
                anomalies: anomalies(100.0),
                sq: sq(150.0),
                storm: StormConfig { sc_nt: 30.0, slow_tau_h: 30.0, bay_nt: 50.0, ..storm(-200.0, 4.0, 8.0) },
                sensor: sensor(15.0, 30.0, 1.0, 0.5),
                ..base
            },
            WorldLevel::L4 => WorldConfig {
                lithosphere,
                anomalies: AnomalyConfig { local_nt: 1000.0, ..anomalies(100.0) },
                sq: sq(150.0),
                storm: StormConfig {
                    sc_nt: 50.0,
                    slow_tau_h: 30.0,
                    bay_nt: 1000.0,
                    bay_min_magnetic_lat_deg: 55.0,
                    ..storm(-500.0, 4.0, 8.0)
                },
                sensor: sensor(300.0, 500.0, 2.0, 2.0),
                ..base
            },
        }
    }
}

impl std::str::FromStr for WorldLevel {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        WorldLevel::ALL
            .into_iter()
            .find(|l| l.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("unknown world level {s:?}: expected one of L0, L1, L2, L3, L4"))
    }
}

/// What the vehicle is told of its goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum GoalKnowledge {
    /// The static field at the goal (main field plus crust), as a survey on a quiet day measures it.
    #[default]
    Surveyed,
    /// IGRF-14 alone at the goal: a prediction, blind to the crust.
    Model,
}

/// `[world]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// A named preset of every key of this section (`"L0"` ... `"L4"`); keys set beside it or in
    /// a later layer replace the level's, and setting it drops the sources' keys of earlier
    /// layers (so `geonav` refuses a `--set` of a source's key before `--set world.level`, which
    /// would have no effect). `"L0"` is the paper's ideal world.
    pub level: WorldLevel,
    /// Draws the random anomaly field (the same seed, the same crust for every method and run).
    pub seed: u64,
    /// What the vehicle is told of its goal: `"surveyed"` or `"model"`.
    pub goal: GoalKnowledge,
    /// The vehicle's speed over ground, km/h: every step takes its length over this long. The
    /// default, 5.4 km/h, is an AUV at 1.5 m/s: a 40 km task lasts about 7.4 hours.
    pub speed_kmh: f64,
    /// The UT dates tasks start in, `["YYYY-MM-DD", "YYYY-MM-DD"]` (both included): each task
    /// starts at a date and time of day drawn uniformly from them.
    pub start_dates: [String; 2],
    /// The crust's long wavelengths: WMMHR-2025.
    pub lithosphere: LithosphereConfig,
    /// The crust's short wavelengths: a seeded random anomaly field.
    pub anomalies: AnomalyConfig,
    /// The daily variation: DIFI-8's Sq.
    pub sq: SqConfig,
    /// A magnetic storm in every task.
    pub storm: StormConfig,
    /// The magnetometer's and the navigation sensors' errors.
    pub sensor: SensorConfig,
    /// What the vehicle does about them at its launch point (off by default, and in every level).
    pub calibration: CalibrationConfig,
    /// How the external field and the noise are computed at each reading: `"fast"` (the
    /// default) or `"reference"`, the arithmetic of geonav before 2026-12-24 (docs/disturbed-world.md,
    /// Speed). A level leaves it as it is.
    pub evaluation: WorldEvaluation,
}

/// How a disturbed world computes each reading (`world.evaluation`). Both read the same
/// sources with the same draws per task; they differ in the last digits of Sq and the storm,
/// and in the noise's numbers (the same distribution).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WorldEvaluation {
    /// Sq from `world.sq.modes` time modes over each map, the storm's geomagnetic frame from a
    /// one-degree table, the noise by `rand_distr`'s ziggurat on a generator seeded per reading:
    /// an L2 step some 40% cheaper than `"reference"`.
    #[default]
    Fast,
    /// Sq from the full lattice of DIFI-8's spatial terms, the storm's frame by its own
    /// trigonometry, the noise by Box-Muller on counter-based uniforms: every figure geonav
    /// measured before 2026-12-24 reproduces with it, to the bit.
    Reference,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            level: WorldLevel::L0,
            seed: 0,
            goal: GoalKnowledge::Surveyed,
            speed_kmh: 5.4,
            start_dates: ["2025-01-01".into(), "2025-12-31".into()],
            lithosphere: LithosphereConfig::default(),
            anomalies: AnomalyConfig::default(),
            sq: SqConfig::default(),
            storm: StormConfig::default(),
            sensor: SensorConfig::default(),
            calibration: CalibrationConfig::default(),
            evaluation: WorldEvaluation::Fast,
        }
    }
}

/// `[world.lithosphere]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LithosphereConfig {
    /// Adds WMMHR-2025's crustal field (static in time) to the main field.
    pub enabled: bool,
    /// Lowest degree added (WMMHR's degrees up to 15 are its main field).
    pub min_degree: usize,
    /// Highest degree added (at most 133).
    pub max_degree: usize,
    /// The crust is synthesised on nodes this far apart, degrees, and interpolated bilinearly
    /// onto the grid (degree 133 has wavelengths of 300 km and more; the error is in docs/world.md).
    pub synthesis_cell_deg: f64,
}

impl Default for LithosphereConfig {
    fn default() -> Self {
        Self { enabled: false, min_degree: 16, max_degree: 133, synthesis_cell_deg: 0.05 }
    }
}

/// `[world.anomalies]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AnomalyConfig {
    /// RMS of the total-field anomaly over the map, nT (0: none). The field is that of buried
    /// dipoles, so it is the gradient of a potential.
    pub amplitude_nt: f64,
    /// The dipoles' depths below the surface, km (uniform in the range): an anomaly's width is
    /// about its source's depth, so this is the correlation length.
    pub correlation_km: [f64; 2],
    /// Dipoles per 10,000 km² of map.
    pub density: f64,
    /// Local anomalies (an ore body, a volcanic pipe) of up to this many nT, one per 100,000 km²
    /// at 1-3 km depth (0: none).
    pub local_nt: f64,
}

impl Default for AnomalyConfig {
    fn default() -> Self {
        Self { amplitude_nt: 0.0, correlation_km: [10.0, 30.0], density: 20.0, local_nt: 0.0 }
    }
}

/// `[world.sq]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SqConfig {
    /// Adds the solar-quiet daily variation of DIFI-8 (primary and induced parts).
    pub enabled: bool,
    /// The solar flux F10.7 (81-day mean, sfu) that drives it: about 70 at solar minimum, 150-200
    /// at maximum.
    pub f107: f64,
    /// With `world.evaluation = "fast"`, how many time modes an env reads it as over a map
    /// (1 to 63): DIFI-8's mean over the map's lattice nodes plus that many principal
    /// directions in the space of its 50 time terms, each direction's series tabulated hourly.
    /// The default, 15, is within some 0.3 nT RMS and 3 nT at most of the full lattice at
    /// F10.7 = 150 (docs/disturbed-world.md, Daily variation). 0, or `world.evaluation = "reference"`:
    /// the full lattice itself (within 0.15 nT of DIFI-8). `geonav field` prints DIFI-8 itself
    /// either way.
    pub modes: usize,
}

/// `world.sq.modes` unless set: see [`SqConfig::modes`].
pub const DEFAULT_SQ_MODES: usize = 15;

impl Default for SqConfig {
    fn default() -> Self {
        Self { enabled: false, f107: 70.0, modes: DEFAULT_SQ_MODES }
    }
}

/// `[world.storm]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct StormConfig {
    /// Puts a storm in every task, its onset drawn per task in `onset_window_h`.
    pub enabled: bool,
    /// The sudden commencement, nT of Dst (positive), held for `sc_hours`.
    pub sc_nt: f64,
    /// How long the initial phase holds the commencement's offset, hours.
    pub sc_hours: f64,
    /// The storm's minimum Dst, nT (negative).
    pub dst_min_nt: f64,
    /// The main phase: from the commencement down to `dst_min_nt` over this many hours.
    pub main_phase_h: f64,
    /// The recovery's e-folding time, hours.
    pub tau_h: f64,
    /// With a value above 0, a two-step recovery: half of the offset recovers with `tau_h`,
    /// the other half with this slower time, hours.
    pub slow_tau_h: f64,
    /// The ground field's share induced in the Earth (Q), for the vertical component.
    pub induced_share: f64,
    /// When the storm starts, hours after the task's start (uniform in the range; negative:
    /// before the task).
    pub onset_window_h: [f64; 2],
    /// Substorm bays during the main phase and the first recovery: negative bays in the north
    /// component of up to this many nT (0: none), each lasting about an hour.
    pub bay_nt: f64,
    /// Bays reach full size poleward of this magnetic latitude, degrees, and fall off by e every
    /// 10 degrees equatorward of it (0: full size everywhere).
    pub bay_min_magnetic_lat_deg: f64,
    /// Pc5 pulsations during the storm: amplitude, nT (0: none), at periods of 150-600 s.
    pub pc5_nt: f64,
}

impl Default for StormConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            sc_nt: 25.0,
            sc_hours: 1.0,
            dst_min_nt: -75.0,
            main_phase_h: 6.0,
            tau_h: 10.0,
            slow_tau_h: 0.0,
            induced_share: 0.3,
            onset_window_h: [-24.0, 12.0],
            bay_nt: 0.0,
            bay_min_magnetic_lat_deg: 0.0,
            pc5_nt: 0.0,
        }
    }
}

/// `[world.sensor]`
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// White noise per component (X, Y, Z) of every reading, nT (1 sigma).
    pub noise_nt: f64,
    /// A bias per component, drawn per episode, nT (1 sigma).
    pub bias_nt: f64,
    /// A heading-reference error drawn per episode, degrees (1 sigma): the vehicle moves this
    /// far off the heading it believes, and its declination reads this far off.
    pub heading_bias_deg: f64,
    /// Dead-reckoning drift, per cent of the distance (1 sigma): the distance moved differs
    /// from the distance commanded by a factor drawn per episode. What dead-reckons (the
    /// gradient estimate, the controller's fit, the map-matching filter) sees the commanded one.
    pub drift_percent: f64,
}

/// `[world.calibration]`: a one-point calibration at a surveyed launch point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationConfig {
    /// The vehicle is launched at a surveyed point: it is told the survey's [D, I, B_H] there
    /// (the static field, as it is told the goal's), and takes the mean offset of its first
    /// `readings` readings from them off every later reading. That removes the sensor's bias,
    /// the heading reference's share of D and the external field at the start; what is left
    /// is the external field's change under way and the noise. Off: the paper's setting.
    pub at_start: bool,
    /// Readings averaged at the launch point (taken at once: a magnetometer samples in seconds
    /// what the vehicle covers in hours).
    pub readings: u32,
    /// A reference magnetometer is left at the launch point and the vehicle takes its record of
    /// the external field's change since the start (daily variation, storm) off every reading:
    /// the diurnal correction of magnetic surveys, in real time over a data link. What is left
    /// is the external field's difference between the station and the vehicle. Off: the
    /// paper's setting.
    pub reference_station: bool,
    /// What the vehicle adds, in quadrature, to each start-goal gap of [D deg, I deg, B_H nT]
    /// before it divides by it in its objective F: about what the crust's anomalies move each
    /// parameter by, so that a parameter whose gap is small against them does not make F's
    /// shape. Zero: the paper's F, every gap as it is.
    pub gap_floor: [f64; 3],
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self { at_start: false, readings: 16, reference_station: false, gap_floor: [0.0; 3] }
    }
}

impl WorldConfig {
    /// The section `level` names, keeping this one's keys that are not a level's business: the
    /// world seed, what the goal is told, the speed, the start dates and the calibration.
    pub fn at_level(&self, level: WorldLevel) -> WorldConfig {
        WorldConfig {
            seed: self.seed,
            goal: self.goal,
            speed_kmh: self.speed_kmh,
            start_dates: self.start_dates.clone(),
            calibration: self.calibration.clone(),
            ..level.config()
        }
    }

    /// Whether any source is on: with none, the world is the paper's and nothing is drawn.
    pub fn disturbed(&self) -> bool {
        let s = &self.sensor;
        self.lithosphere.enabled
            || self.anomalies.amplitude_nt > 0.0
            || self.anomalies.local_nt > 0.0
            || self.sq.enabled
            || self.storm.enabled
            || s.noise_nt > 0.0
            || s.bias_nt > 0.0
            || s.heading_bias_deg > 0.0
            || s.drift_percent > 0.0
            || self.goal != GoalKnowledge::Surveyed
    }

    /// Whether the static field differs from the main field (so the grid holds the crust).
    pub fn has_crust(&self) -> bool {
        self.lithosphere.enabled || self.anomalies.amplitude_nt > 0.0 || self.anomalies.local_nt > 0.0
    }

    /// Checks the ranges serde's types cannot.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        if !(self.speed_kmh.is_finite() && self.speed_kmh > 0.0) {
            return bad(format!("world.speed_kmh must be > 0, got {}", self.speed_kmh));
        }
        let from = parse_date(&self.start_dates[0]).map_err(|e| ConfigError::Invalid(format!("world.start_dates: {e}")))?;
        let to = parse_date(&self.start_dates[1]).map_err(|e| ConfigError::Invalid(format!("world.start_dates: {e}")))?;
        if to < from {
            return bad(format!("world.start_dates {:?}: the second date is before the first", self.start_dates));
        }
        let l = &self.lithosphere;
        if l.min_degree < 1 || l.min_degree > l.max_degree || l.max_degree > 133 {
            return bad(format!(
                "world.lithosphere degrees must satisfy 1 <= min_degree <= max_degree <= 133, got {}..{}",
                l.min_degree, l.max_degree
            ));
        }
        if !(l.synthesis_cell_deg.is_finite() && (0.005..=1.0).contains(&l.synthesis_cell_deg)) {
            return bad(format!("world.lithosphere.synthesis_cell_deg must be within 0.005..=1, got {}", l.synthesis_cell_deg));
        }
        let a = &self.anomalies;
        let [d0, d1] = a.correlation_km;
        if !(d0.is_finite() && d1.is_finite() && d0 >= 0.5 && d0 <= d1 && d1 <= 200.0) {
            return bad(format!(
                "world.anomalies.correlation_km must be an increasing range within 0.5..=200 km, got {:?}",
                a.correlation_km
            ));
        }
        for (name, v) in [("amplitude_nt", a.amplitude_nt), ("local_nt", a.local_nt)] {
            if !(v.is_finite() && (0.0..=100_000.0).contains(&v)) {
                return bad(format!("world.anomalies.{name} must be within 0..=100000 nT, got {v}"));
            }
        }
        if !(a.density.is_finite() && a.density > 0.0 && a.density <= 1000.0) {
            return bad(format!("world.anomalies.density must be within (0, 1000] per 10,000 km², got {}", a.density));
        }
        if !(self.sq.f107.is_finite() && (50.0..=400.0).contains(&self.sq.f107)) {
            return bad(format!("world.sq.f107 must be within 50..=400 sfu, got {}", self.sq.f107));
        }
        if self.sq.modes > crate::disturbance::sq_modes::MAX_MODES {
            return bad(format!(
                "world.sq.modes must be within 0..={} (0: the full lattice), got {}",
                crate::disturbance::sq_modes::MAX_MODES,
                self.sq.modes
            ));
        }
        self.storm.validate()?;
        let g = self.calibration.gap_floor;
        if !g.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return bad(format!("world.calibration.gap_floor must be three finite values >= 0 [D deg, I deg, B_H nT], got {g:?}"));
        }
        let s = &self.sensor;
        for (name, v) in
            [("noise_nt", s.noise_nt), ("bias_nt", s.bias_nt), ("heading_bias_deg", s.heading_bias_deg), ("drift_percent", s.drift_percent)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("world.sensor.{name} must be >= 0, got {v}"));
            }
        }
        if !(1..=10_000).contains(&self.calibration.readings) {
            return bad(format!("world.calibration.readings must be within 1..=10000, got {}", self.calibration.readings));
        }
        if s.heading_bias_deg > 45.0 || s.drift_percent > 50.0 {
            return bad(format!(
                "world.sensor: heading_bias_deg must be at most 45 and drift_percent at most 50, got {} and {}",
                s.heading_bias_deg, s.drift_percent
            ));
        }
        Ok(())
    }
}

impl StormConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        if !(self.dst_min_nt.is_finite() && (-3000.0..=0.0).contains(&self.dst_min_nt)) {
            return bad(format!("world.storm.dst_min_nt must be within -3000..=0 nT, got {}", self.dst_min_nt));
        }
        for (name, v) in [
            ("sc_nt", self.sc_nt),
            ("sc_hours", self.sc_hours),
            ("bay_nt", self.bay_nt),
            ("pc5_nt", self.pc5_nt),
            ("slow_tau_h", self.slow_tau_h),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("world.storm.{name} must be >= 0, got {v}"));
            }
        }
        for (name, v) in [("main_phase_h", self.main_phase_h), ("tau_h", self.tau_h)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("world.storm.{name} must be > 0 hours, got {v}"));
            }
        }
        if !(self.induced_share.is_finite() && (0.0..0.5).contains(&self.induced_share)) {
            return bad(format!("world.storm.induced_share must be within 0..0.5, got {}", self.induced_share));
        }
        let [a, b] = self.onset_window_h;
        if !(a.is_finite() && b.is_finite() && a <= b) {
            return bad(format!("world.storm.onset_window_h must be an increasing range of hours, got {:?}", self.onset_window_h));
        }
        if !(self.bay_min_magnetic_lat_deg.is_finite() && (0.0..=90.0).contains(&self.bay_min_magnetic_lat_deg)) {
            return bad(format!("world.storm.bay_min_magnetic_lat_deg must be within 0..=90, got {}", self.bay_min_magnetic_lat_deg));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_level_is_valid_and_only_l0_is_ideal() {
        for level in WorldLevel::ALL {
            let c = level.config();
            c.validate().unwrap_or_else(|e| panic!("{}: {e}", level.name()));
            assert_eq!(c.disturbed(), level != WorldLevel::L0, "{}", level.name());
            assert_eq!(level.name().parse::<WorldLevel>().unwrap(), level);
        }
        assert!("L5".parse::<WorldLevel>().unwrap_err().contains("L5"));
    }

    #[test]
    fn out_of_range_keys_are_named() {
        let mut c = WorldConfig::default();
        c.storm.dst_min_nt = 50.0;
        assert!(c.validate().unwrap_err().to_string().contains("world.storm.dst_min_nt"));
        let c = WorldConfig { start_dates: ["2025-02-01".into(), "2025-01-01".into()], ..WorldConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("world.start_dates"));
        let c = WorldConfig {
            calibration: CalibrationConfig { at_start: true, readings: 0, reference_station: false, ..Default::default() },
            ..WorldConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("world.calibration.readings"));
        let c = WorldConfig {
            calibration: CalibrationConfig { gap_floor: [0.8, f64::NAN, 400.0], ..Default::default() },
            ..WorldConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("world.calibration.gap_floor"));
    }

    #[test]
    fn a_level_keeps_the_calibration_and_calibration_alone_disturbs_nothing() {
        let calibration = CalibrationConfig { at_start: true, readings: 4, reference_station: true, ..Default::default() };
        let c = WorldConfig { calibration: calibration.clone(), ..WorldConfig::default() };
        assert!(!c.disturbed(), "with no source on there is nothing to calibrate away");
        assert_eq!(c.at_level(WorldLevel::L2).calibration, calibration);
    }
}
