//! `geonav field`, `geonav field map` and `geonav field basins`.

use clap::{Args, Subcommand};
use std::path::PathBuf;

use anyhow::{Context, bail};
use geonav_common::basin_census::{BasinCensus, BasinSummary, census};
use geonav_common::disturbance::parts::{Moment, field_parts};
use geonav_common::field::{FieldModel, parse_date};
use geonav_report::field_map::{LabelledRegion, draw_anomaly_map, draw_field_map};

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct FieldArgs {
    #[command(subcommand)]
    pub command: Option<FieldCommand>,
    /// Longitude, degrees east (-180..360).
    #[arg(long, allow_negative_numbers = true)]
    pub lon: Option<f64>,
    /// Latitude, degrees north (-90..90).
    #[arg(long, allow_negative_numbers = true)]
    pub lat: Option<f64>,
    /// Date, YYYY-MM-DD (default: field.date of the config, 2025-01-01).
    #[arg(long)]
    pub date: Option<String>,
    /// Altitude above the WGS-84 ellipsoid, km (default: field.altitude_km, 0).
    #[arg(long, allow_negative_numbers = true)]
    pub alt_km: Option<f64>,
    /// UT hour of the date for the daily variation (`world.sq`), 0..24.
    #[arg(long, default_value_t = 12.0)]
    pub ut_hours: f64,
    /// Hours after a storm's onset (`world.storm`; default: the storm's minimum, at
    /// `sc_hours + main_phase_h`).
    #[arg(long, allow_negative_numbers = true)]
    pub storm_hours: Option<f64>,
    /// Print one JSON object: the total field's keys x_nt, y_nt, z_nt, h_nt, f_nt, d_deg, i_deg,
    /// and with a `[world]` source on, each source's part (`main`, `lithosphere`, `anomalies`,
    /// `sq`, `storm`) as an object of x_nt, y_nt, z_nt.
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand, Debug)]
pub enum FieldCommand {
    /// The paper's Fig. 3-2: total intensity over the map with the training regions.
    Map {
        /// Output PNG.
        #[arg(long, default_value = "field_map.png")]
        out: PathBuf,
        /// Draw the Atlantic study region's map instead.
        #[arg(long)]
        atlantic: bool,
        /// Draw the anomaly, F minus the main field's F (needs a crust: `world.lithosphere` or
        /// `world.anomalies`).
        #[arg(long)]
        anomaly: bool,
    },
    /// The landscape of the referee's F around each task's goal, on the grid's cells (it reads
    /// the map): the area where F < zeta (success) and its islands, the traps (local minima of F
    /// short of success), and the area from which a steepest descent succeeds. Spread over
    /// the suite's tasks; `--set world.level=L2` for a disturbed world's static field.
    Basins {
        /// The suite (`unknown`, `long`, a training region, ...).
        #[arg(long, default_value = "unknown")]
        suite: String,
        /// Number of tasks.
        #[arg(long, default_value_t = 1000)]
        tasks: usize,
        /// Suite seed (the tasks of `geonav eval --seed`).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// The disc around the goal that is counted, km.
        #[arg(long, default_value_t = 30.0)]
        radius_km: f64,
        /// A trap is a local minimum with F below this many times zeta.
        #[arg(long, default_value_t = 10.0)]
        trap_factor: f64,
        /// Print one JSON object (each quantity's mean, min, q1, median, q3, max).
        #[arg(long)]
        json: bool,
    },
}

pub fn run(global: &GlobalArgs, args: FieldArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    if let Some(FieldCommand::Basins { suite, tasks, seed, radius_km, trap_factor, json }) = args.command {
        return basins(config, &suite, tasks, seed, radius_km, trap_factor, json);
    }
    if let Some(FieldCommand::Map { out, atlantic, anomaly }) = args.command {
        let world = geonav_common::World::new(config)?;
        let c = world.config();
        let (map, regions): (_, Vec<LabelledRegion>) = if atlantic {
            (c.map.atlantic, vec![])
        } else {
            (c.map.bounds, c.map.regions.iter().map(|(name, b)| LabelledRegion { name, bounds: *b }).collect())
        };
        let (grid, _) = world.grid(map)?;
        if anomaly {
            if !c.world.has_crust() {
                bail!(
                    "geonav field map --anomaly needs a crust: set world.lithosphere.enabled=true, world.anomalies.amplitude_nt, or world.level"
                );
            }
            let title = format!("Anomaly F - F(main field), world {} (seed {}), nT", c.world.level.name(), c.world.seed);
            draw_anomaly_map(&out, &grid, world.model(), map, &regions, &title)?;
        } else {
            let title = format!("Total intensity F, {} at {}, {} km", c.field.model.display_name(), c.field.date, c.field.altitude_km);
            draw_field_map(&out, &grid, map, &regions, &title)?;
        }
        println!("{}", out.display());
        return Ok(());
    }
    let (Some(lon), Some(lat)) = (args.lon, args.lat) else {
        bail!("geonav field needs --lon and --lat (or the `map` subcommand)");
    };
    let date = match &args.date {
        Some(d) => parse_date(d)?,
        None => parse_date(&config.field.date)?,
    };
    let alt = args.alt_km.unwrap_or(config.field.altitude_km);
    let model = FieldModel::new(config.field.model, date, alt)?;
    model.at(lon, lat).with_context(|| format!("field at lon {lon}, lat {lat}"))?;
    if !(0.0..=24.0).contains(&args.ut_hours) {
        bail!("--ut-hours must be within 0..=24, got {}", args.ut_hours);
    }
    let storm = &config.world.storm;
    let when = Moment {
        date: date.format("%Y-%m-%d").to_string(),
        ut_hours: args.ut_hours,
        storm_hours: args.storm_hours.unwrap_or(storm.sc_hours + storm.main_phase_h),
    };
    let parts = field_parts(&model, &config.world, lon, lat, &when)?;
    let v = parts.total;
    if args.json {
        println!("{}", serde_json::to_string(&parts)?);
    } else {
        println!("{} at lon {lon} lat {lat}, {date}, {alt} km", model.kind().name());
        println!("  X {:>12.1} nT   Y {:>10.1} nT   Z {:>10.1} nT", v.x_nt, v.y_nt, v.z_nt);
        println!("  H {:>12.1} nT   F {:>10.1} nT", v.h_nt, v.f_nt);
        println!("  D {:>12.4} deg  I {:>10.4} deg", v.d_deg, v.i_deg);
        for (name, part) in [("lithosphere", parts.lithosphere), ("anomalies", parts.anomalies), ("sq", parts.sq), ("storm", parts.storm)] {
            if let Some(p) = part {
                println!("  {name:<12} X {:>8.2} nT  Y {:>8.2} nT  Z {:>8.2} nT", p.x_nt, p.y_nt, p.z_nt);
            }
        }
    }
    Ok(())
}

/// `geonav field basins`.
fn basins(
    config: geonav_common::config::Config,
    suite: &str,
    tasks: usize,
    seed: u64,
    radius_km: f64,
    trap_factor: f64,
    json: bool,
) -> anyhow::Result<()> {
    if tasks == 0 {
        bail!("--tasks must be at least 1");
    }
    if !(radius_km > 0.0 && radius_km <= 500.0) {
        bail!("--radius-km must be within 0..=500, got {radius_km}");
    }
    if !(trap_factor >= 1.0 && trap_factor.is_finite()) {
        bail!("--trap-factor must be at least 1 and finite, got {trap_factor}");
    }
    let world = geonav_common::World::new(config)?;
    let spec = world.env_spec(suite)?;
    let suite_tasks = world.tasks(&spec, seed, tasks)?;
    let censuses: Vec<BasinCensus> =
        suite_tasks.iter().map(|t| census(&spec.grid, t, spec.reward.zeta, radius_km, trap_factor, spec.earth_radius_km)).collect();
    let summary = BasinSummary::of(&censuses, radius_km, trap_factor);
    if json {
        println!("{}", serde_json::to_string(&summary)?);
        return Ok(());
    }
    println!("F around the goal, suite {suite} ({tasks} tasks, seed {seed}), within {radius_km} km; zeta {}", spec.reward.zeta);
    println!("  {:<34} {:>9} {:>9} {:>9} {:>9}", "quantity", "mean", "q1", "median", "q3");
    for (name, d) in [
        ("success area (F < zeta), km2", &summary.success_km2),
        ("the goal's island, km2", &summary.goal_island_km2),
        ("islands of success", &summary.success_islands),
        (&*format!("traps (minima, F < {trap_factor} zeta)"), &summary.traps),
        ("area a descent succeeds from, km2", &summary.descent_km2),
        ("its share of the disc", &summary.descent_share),
    ] {
        println!("  {name:<34} {:>9.3} {:>9.3} {:>9.3} {:>9.3}", d.mean, d.q1, d.median, d.q3);
    }
    Ok(())
}
