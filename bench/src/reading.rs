//! `geonav bench reading`: what one disturbed reading costs, part by part, on one thread.
//!
//! Each part runs over the same precomputed places and times: episodes of 100 readings, each a
//! random walk over the map from a random start date, in steps up to `motion.max_step_km` that
//! run the clock at `world.speed_kmh`. So the figures add up to about what `Disturbances::read`
//! costs, which is timed too. `geonav bench env` times whole
//! steps; this says where a disturbed step's extra time goes.

use std::hint::black_box;
use std::time::Instant;

use geonav_common::config::{ConfigSource, WorldEvaluation};
use geonav_common::disturbance::episode::mjd2000_of;
use geonav_common::disturbance::geomagnetic::GeomagneticTable;
use geonav_common::disturbance::sensor::{components, parameters, reading_noise};
use geonav_common::disturbance::sq_lattice::{SqCalendar, SqLattice};
use geonav_common::disturbance::sq_modes::SqModes;
use geonav_common::disturbance::storm::{StormDraw, StormNow, StormSite};
use geonav_common::geo::{Fix, LonLat};
use geonav_common::grid::Cell;
use geonav_common::task::Task;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

/// Places and times a part cycles through.
const SAMPLES: usize = 4096;

#[derive(Serialize)]
struct Part {
    part: &'static str,
    ns_per_call: f64,
}

#[derive(Serialize)]
struct ReadingBench {
    level: String,
    calls: u64,
    parts: Vec<Part>,
}

/// Times `calls` calls of `f(k)`, `k` cycling over the samples, in ns per call.
fn time<T>(calls: u64, mut f: impl FnMut(usize) -> T) -> f64 {
    let start = Instant::now();
    for k in 0..calls {
        black_box(f(k as usize % SAMPLES));
    }
    start.elapsed().as_secs_f64() * 1e9 / calls as f64
}

pub fn reading(source: &ConfigSource, calls: u64, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!(calls > 0, "--calls must be at least 1, got 0");
    let world = geonav_common::World::new(source.load()?)?;
    let cfg = world.config();
    let w = &cfg.world;
    let Some(disturbances) = world.disturbances() else {
        anyhow::bail!("the world is ideal (world.level = \"L0\"): a reading has no parts to time; set a level, e.g. --set world.level=L2");
    };
    let map = cfg.map.bounds;
    disturbances.prepare(map.lon, map.lat);
    let (first, last) = (mjd2000_of(&w.start_dates[0])?, mjd2000_of(&w.start_dates[1])? + 1.0);
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    // Episodes of 100 readings as the env makes them: a random walk of steps up to the longest
    // (the place's memory stays near, as an env's does), the clock run by each step's length.
    let (mut places, mut times) = (Vec::with_capacity(SAMPLES), Vec::with_capacity(SAMPLES));
    let random_place = |rng: &mut Pcg64Mcg| LonLat::new(rng.random_range(map.lon[0]..map.lon[1]), rng.random_range(map.lat[0]..map.lat[1]));
    let (mut at, mut t) = (random_place(&mut rng), first);
    for k in 0..SAMPLES {
        if k % 100 == 0 {
            (at, t) = (random_place(&mut rng), rng.random_range(first..last));
        }
        let km = rng.random_range(0.0..cfg.motion.max_step_km);
        let next = geonav_common::geo::destination(at, rng.random_range(0.0..std::f64::consts::TAU), km, cfg.motion.earth_radius_km);
        if map.contains(next) {
            at = next;
        }
        t += km / w.speed_kmh / 24.0;
        places.push(at);
        times.push(t);
    }
    let cells: Vec<Cell> = (0..SAMPLES)
        .map(|_| Cell {
            d_deg: rng.random_range(-3.0..3.0),
            i_deg: rng.random_range(-65.0..-40.0),
            bh_nt: rng.random_range(20_000.0..35_000.0),
            f_nt: 0.0,
        })
        .collect();
    let mut parts = Vec::new();
    let mut part = |name: &'static str, ns: f64| parts.push(Part { part: name, ns_per_call: ns });

    if w.sq.enabled {
        let lattice = SqLattice::shared_difi8(cfg.field.altitude_km);
        let calendar = SqCalendar::covering(first, last + 366.0);
        part("sq_time_terms", time(calls, |k| lattice.now(&calendar, times[k], w.sq.f107)));
        let nows: Vec<_> = times.iter().take(64).map(|&t| lattice.now(&calendar, t, w.sq.f107)).collect();
        part("sq_field", time(calls, |k| lattice.field_at(&nows[k % nows.len()], places[k].lon, places[k].lat)));
        // The same at one place, whose four nodes stay in the nearest cache: what the field's
        // arithmetic costs without its memory.
        part("sq_field_one_place", time(calls, |k| lattice.field_at(&nows[k % nows.len()], places[0].lon, places[0].lat)));
        if w.sq.modes > 0 && w.evaluation == WorldEvaluation::Fast {
            // The same field as the env reads it with `world.sq.modes`: the modes' series from
            // their table, then the field from the nodes' coefficients.
            let modes = SqModes::over(lattice.clone(), map.lon, map.lat, w.sq.modes, w.sq.f107, [first, last + 366.0]);
            part("sq_modes_time", time(calls, |k| modes.now(times[k])));
            let nows: Vec<_> = times.iter().take(64).map(|&t| modes.now(t)).collect();
            part("sq_modes_field", time(calls, |k| modes.field_at(&nows[k % nows.len()], places[k].lon, places[k].lat)));
            part("sq_modes_field_one_place", time(calls, |k| modes.field_at(&nows[k % nows.len()], places[0].lon, places[0].lat)));
        }
    }
    if w.storm.enabled {
        let draw = StormDraw::draw(&w.storm, &mut rng);
        let hours: Vec<f64> = (0..SAMPLES).map(|_| rng.random_range(0.0..(w.storm.main_phase_h + 2.0 * w.storm.tau_h))).collect();
        let frame = disturbances.frame();
        let site = StormSite::of(&w.storm, frame, places[0].lon, places[0].lat);
        part("storm_time", time(calls, |k| StormNow::of(&w.storm, &draw, hours[k]).map(|s| s.at(&site))));
        part("storm_place", time(calls, |k| StormSite::of(&w.storm, frame, places[k].lon, places[k].lat)));
        let table = GeomagneticTable::of(frame);
        let fixes: Vec<Fix> = places.iter().map(|&p| Fix::new(p)).collect();
        part("storm_place_table", time(calls, |k| StormSite::from_table(&w.storm, &table, &fixes[k])));
    }
    if w.sensor.noise_nt > 0.0 {
        part("noise", time(calls, |k| reading_noise(w.evaluation, 7, k as u64)));
    }
    part(
        "components_and_back",
        time(calls, |k| parameters(components(cells[k].d_deg as f64, cells[k].i_deg as f64, cells[k].bh_nt as f64))),
    );
    let mut episodes: Vec<_> = (0..40)
        .map(|k| {
            let task = Task { start: places[100 * k], goal: places[100 * k + 1], heading: k as f64 };
            let mut ep = disturbances.episode_over(&task, Some((map.lon, map.lat)));
            ep.elapsed_h = (k % 12) as f64;
            ep
        })
        .collect();
    part(
        "read",
        time(calls, |k| {
            let ep = &mut episodes[k / 100 % 40];
            disturbances.read(ep, places[k], cells[k])
        }),
    );

    let r = ReadingBench { level: format!("{:?}", w.level), calls, parts };
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("one disturbed reading, {} calls a part, on one thread (ns per call):", calls);
        for p in &r.parts {
            println!("  {:<22} {:>8.1}", p.part, p.ns_per_call);
        }
    }
    Ok(())
}
