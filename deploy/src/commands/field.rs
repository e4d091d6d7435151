//! `geonav field` and `geonav field map`.

use clap::{Args, Subcommand};
use std::path::PathBuf;

use anyhow::{Context, bail};
use geonav_common::disturbance::parts::{Moment, field_parts};
use geonav_common::field::{FieldModel, parse_date};
use geonav_report::field_map::{LabelledRegion, draw_anomaly_map, draw_field_map};

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct FieldArgs {
    #[command(subcommand)]
    pub map: Option<FieldCommand>,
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
}

pub fn run(global: &GlobalArgs, args: FieldArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    if let Some(FieldCommand::Map { out, atlantic, anomaly }) = args.map {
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
