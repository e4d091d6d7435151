//! What the stall tests share: the tuned setting at L2 with every reading exact, so that the
//! small-scale anomalies' local minima of F are all that stops the controller's descent.

use std::path::Path;

use geonav_common::Config;

/// `configs/tuned.toml` at L2 with Sq, the storm and every sensor error off.
pub fn l2_read_exactly() -> Config {
    let tuned = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/tuned.toml"));
    let sets: Vec<String> = [
        "world.level=\"L2\"",
        "world.sq.enabled=false",
        "world.storm.enabled=false",
        "world.sensor.noise_nt=0",
        "world.sensor.bias_nt=0",
        "world.sensor.heading_bias_deg=0",
        "world.sensor.drift_percent=0",
    ]
    .map(String::from)
    .to_vec();
    Config::load(Some(tuned), &sets).unwrap()
}
