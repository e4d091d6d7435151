//! `geonav credentials --out DIR [--topology FILE]`: a test CA, a certificate and key per zenoh
//! user, and a password file, for local use of `[transport.zenoh.security]`
//! (docs/security.md). The users are the router and each teacher's learner and actors; the
//! certificates are valid for the topology's host and router addresses, `localhost`,
//! `127.0.0.1`, and every `--address`.

use clap::Args;
use std::path::PathBuf;

use geonav_transport::credentials::make_test_credentials;
use geonav_transport::security::users_of_run;

use crate::cli::GlobalArgs;
use geonav_system::presets::Preset;
use geonav_system::topology::Topology;

#[derive(Args, Debug)]
pub struct CredentialsArgs {
    /// The directory to write into (created; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Users and addresses from this topology: its teachers and its hosts' (and router's)
    /// addresses. Without it: the teachers of the config's regions, on this machine.
    #[arg(long, value_name = "FILE")]
    pub topology: Option<PathBuf>,
    /// The preset under --config and --set (for the teachers without a topology).
    #[arg(long, default_value = "quick")]
    pub preset: Preset,
    /// More addresses (IP or DNS name) every certificate is valid for (repeatable).
    #[arg(long)]
    pub address: Vec<String>,
}

pub fn run(global: &GlobalArgs, args: CredentialsArgs) -> anyhow::Result<()> {
    let config = global.source().load_over(&args.preset.layers())?;
    let topology = match &args.topology {
        Some(p) => {
            let t = Topology::load(p)?;
            t.validate(&config)?;
            t
        }
        None => Topology::from_config(&config),
    };
    let mut addresses: Vec<String> = topology.hosts.values().map(|h| h.address.clone()).collect();
    if let Some(r) = topology.router.as_ref().filter(|r| r.external) {
        addresses.push(r.host.clone());
    }
    addresses.extend(args.address.iter().cloned());
    let set = make_test_credentials(&args.out, &users_of_run(&topology.teachers()), &addresses)?;
    eprintln!(
        "wrote a test CA and credentials for {} users to {} (keys and users.txt are 0600); for local use only",
        set.users.len(),
        set.dir.display()
    );
    print!("{}", set.security_toml());
    Ok(())
}
