//! `geonav credentials --out DIR [--topology FILE]`: a test CA, a certificate and key per zenoh
//! user, and a password file, for local use of `[transport.zenoh.security]`
//! (docs/security.md). The users are the router and each teacher's learner and actors; the
//! certificates are valid for the topology's host and router addresses, `localhost`,
//! `127.0.0.1`, and every `--address`.

use geonav_transport::credentials::make_test_credentials;
use geonav_transport::security::users_of_run;

use crate::cli::{CredentialsArgs, GlobalArgs};
use crate::presets::preset;
use crate::topology::Topology;

pub fn run(global: &GlobalArgs, args: CredentialsArgs) -> anyhow::Result<()> {
    let (preset_name, preset_text) = preset(args.preset);
    let config = geonav_common::Config::load_layered(Some((preset_name, preset_text)), global.config.as_deref(), &global.overrides)?;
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
