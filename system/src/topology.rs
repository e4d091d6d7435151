//! The topology: which processes a run has, and on which host. A TOML file:
//!
//! ```toml
//! transport = "ipc"        # optional; else transport.backend of the config
//! [[process]]
//! role = "learner"         # learner | actor
//! region = "A"
//! [[process]]
//! role = "actor"
//! region = "A"
//! count = 2                # actors A.0 and A.1
//! host = "localhost"       # the host whose supervisor starts them (default localhost)
//! [[process]]
//! role = "learner"
//! region = "A"
//! reward = "sparse"        # an ablation teacher (its own learner and actors): A-sparse
//! ```
//!
//! Without a file, `geonav run` uses one learner and `system.actors_per_region` actors for
//! each of `system.regions` (and for each of `system.ablations` per region), all on this host.
//! A teacher is a region and an optional ablation reward; its id (`A`, `A-sparse`) names its
//! key-space segment and its output directory.
//!
//! Several hosts (`geonav up --topology FILE --host NAME` on each): a `[hosts.<name>]` table
//! per host with the `address` the others reach it at (and optional `set`, config overrides
//! for that host's processes, such as its certificate), the processes' `host`s naming them,
//! and zenoh between them. Links are dialled one way only (zenoh issue 2806): in peer mode
//! each learner listens on `tcp/<its host's address>:<base_port + i>` and its actors dial it;
//! with a `[router]` (embedded, started by `geonav up` on its host, or `external = true` for a
//! `zenohd` run by the operator) every process is a client that dials the router.
//!
//! Security: a `[security]` table (the keys of `[transport.zenoh.security]`: `tls`, `mtls`,
//! `root_ca`, `certificates`, `users_file`, `access_control`) applies to every process of the
//! run; a host's `set` can point its processes at their own copies
//! (`transport.zenoh.security.certificates="/etc/geonav/certs"`). Relative paths are taken
//! from the directory `geonav up` (or `run`) is started in. With `tls`, endpoints are `tls/`.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use geonav_common::Config;
use geonav_common::config::{Backend, RewardMode, ZenohMode, ZenohSecurity, override_arg, teacher_id};
use geonav_common::wire::message::run_id;
use serde::{Deserialize, Serialize};

/// A process's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProcessRole {
    Learner,
    Actor,
    /// Started by `geonav run` once the teachers are trained (not part of a topology file).
    Distiller,
    /// An embedded zenoh router (`[router]` of a topology; not a `[[process]]`).
    Router,
}

/// One `[[process]]` group.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessGroup {
    pub role: ProcessRole,
    pub region: String,
    /// An ablation teacher's reward (default: `reward.mode`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<RewardMode>,
    #[serde(default = "one")]
    pub count: u32,
    #[serde(default = "localhost")]
    pub host: String,
}

fn one() -> u32 {
    1
}

fn localhost() -> String {
    "localhost".into()
}

/// One host of a multi-host topology.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Host {
    /// The address the other hosts reach this one at (an IP address or a DNS name).
    pub address: String,
    /// Config overrides for every process of this host (`KEY=VALUE`, as `--set`), applied
    /// after the run's config: its certificate and key, its zenoh user, ...
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
}

/// zenoh through a router: every learner and actor is a client that dials it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Router {
    /// The host it runs on (a name in `[hosts]`), or, when `external`, its address.
    pub host: String,
    /// The TCP port it listens on.
    pub port: u16,
    /// Run by the operator (`zenohd`); `geonav up` does not start it.
    #[serde(default)]
    pub external: bool,
}

/// A whole topology.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topology {
    #[serde(default)]
    pub transport: Option<Backend>,
    /// The hosts by name (empty: everything on `localhost`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub hosts: BTreeMap<String, Host>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub router: Option<Router>,
    /// The host that distils the student and writes the report once every teacher is trained
    /// (default: the host of the learners, when they are all on one host).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distiller: Option<String>,
    /// zenoh security for every process (`[transport.zenoh.security]` of the config otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub security: Option<ZenohSecurity>,
    #[serde(rename = "process")]
    pub processes: Vec<ProcessGroup>,
}

/// One process to start.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProcessSpec {
    pub role: ProcessRole,
    pub region: String,
    pub reward: Option<RewardMode>,
    pub index: u32,
    pub host: String,
}

impl ProcessSpec {
    /// `learner-A`, `actor-A-0`: log file and display name.
    pub fn name(&self) -> String {
        match self.role {
            ProcessRole::Learner => format!("learner-{}", self.teacher()),
            ProcessRole::Actor => format!("actor-{}-{}", self.teacher(), self.index),
            ProcessRole::Distiller => "distiller".into(),
            ProcessRole::Router => "router".into(),
        }
    }
}

impl ProcessSpec {
    /// The teacher this process belongs to: `A`, or `A-sparse` for an ablation teacher.
    pub fn teacher(&self) -> String {
        teacher_id(&self.region, self.reward)
    }
}

impl ProcessGroup {
    fn teacher(&self) -> String {
        teacher_id(&self.region, self.reward)
    }
}

impl Topology {
    /// The default: per region of `system.regions`, a learner and its actors.
    pub fn from_config(config: &Config) -> Self {
        let mut processes = Vec::new();
        for r in &config.system.regions {
            for reward in std::iter::once(None).chain(config.system.ablations.iter().copied().map(Some)) {
                processes.push(ProcessGroup { role: ProcessRole::Learner, region: r.clone(), reward, count: 1, host: localhost() });
                processes.push(ProcessGroup {
                    role: ProcessRole::Actor,
                    region: r.clone(),
                    reward,
                    count: config.system.actors_per_region,
                    host: localhost(),
                });
            }
        }
        Self { transport: None, hosts: BTreeMap::new(), router: None, distiller: None, security: None, processes }
    }

    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading topology {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("topology {}", path.display()))
    }

    /// Checks the topology against the config: known regions, exactly one learner for every
    /// region that has actors, actor counts in range.
    pub fn validate(&self, config: &Config) -> anyhow::Result<()> {
        let mut learners: BTreeMap<String, u32> = BTreeMap::new();
        let mut actors: BTreeMap<String, u32> = BTreeMap::new();
        let known_host = |h: &str| {
            if self.hosts.is_empty() { h == "localhost" } else { self.hosts.contains_key(h) }
        };
        for g in &self.processes {
            anyhow::ensure!(config.map.regions.contains_key(&g.region), "topology: region {:?} is not in map.regions", g.region);
            anyhow::ensure!(
                !matches!(g.role, ProcessRole::Distiller | ProcessRole::Router),
                "topology: role {:?} is not a [[process]] (the distiller runs after the teachers; a router is [router])",
                g.role
            );
            anyhow::ensure!(
                known_host(&g.host),
                "topology: {:?} {} names host {:?}, which is not in [hosts] ({})",
                g.role,
                g.region,
                g.host,
                self.host_names()
            );
            anyhow::ensure!(g.count >= 1 && g.count <= 64, "topology: {:?} {} count must be 1..=64, got {}", g.role, g.region, g.count);
            let m = if g.role == ProcessRole::Learner { &mut learners } else { &mut actors };
            *m.entry(g.teacher()).or_default() += g.count;
        }
        for (teacher, n) in &learners {
            anyhow::ensure!(*n == 1, "topology: teacher {teacher} has {n} learners, expected 1");
        }
        for teacher in actors.keys() {
            anyhow::ensure!(learners.contains_key(teacher), "topology: teacher {teacher} has actors but no learner");
        }
        anyhow::ensure!(!learners.is_empty(), "topology: no learner");
        for (name, h) in &self.hosts {
            anyhow::ensure!(
                !h.address.is_empty() && !h.address.contains(['/', ' ', '"']),
                "topology: host {name}: address {:?} is not a host name or IP address",
                h.address
            );
        }
        if let Some(r) = &self.router {
            anyhow::ensure!(
                r.external || known_host(&r.host),
                "topology: [router] host {:?} is not in [hosts] ({}); set external = true for a zenohd at that address",
                r.host,
                self.host_names()
            );
            anyhow::ensure!(r.port != 0, "topology: [router] port must be set");
        }
        if let Some(d) = &self.distiller {
            anyhow::ensure!(known_host(d), "topology: distiller host {d:?} is not in [hosts] ({})", self.host_names());
        }
        let backend = self.transport.unwrap_or(config.transport.backend);
        let hosts: std::collections::BTreeSet<&str> = self.processes.iter().map(|g| g.host.as_str()).collect();
        anyhow::ensure!(
            backend == Backend::Zenoh || (hosts.len() <= 1 && self.router.is_none()),
            "topology: processes on {} hosts (or a router) need transport = \"zenoh\"; ipc is shared memory on one host",
            hosts.len()
        );
        Ok(())
    }

    /// Resolves the transport (the topology's `transport`, else the config's, recorded in
    /// both) and the security settings (the topology's `[security]`, else the config's, with
    /// relative paths made absolute), and validates the topology against the config.
    pub fn settle(&mut self, config: &mut Config) -> anyhow::Result<()> {
        if let Some(b) = self.transport {
            config.transport.backend = b;
        }
        self.transport = Some(config.transport.backend);
        let mut security = self.security.clone().unwrap_or_else(|| config.transport.zenoh.security.clone());
        let here = std::env::current_dir().context("the current directory")?;
        for path in [&mut security.root_ca, &mut security.certificates, &mut security.users_file] {
            if !path.is_empty() && Path::new(path.as_str()).is_relative() {
                *path = here.join(path.as_str()).display().to_string();
            }
        }
        security.validate().map_err(|e| anyhow::anyhow!("topology [security] / {e}"))?;
        config.transport.zenoh.security = security.clone();
        if self.security.is_some() {
            self.security = Some(security);
        }
        config.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
        self.validate(config)
    }

    /// The host names, for messages.
    pub fn host_names(&self) -> String {
        if self.hosts.is_empty() {
            "only localhost without a [hosts] table".into()
        } else {
            self.hosts.keys().cloned().collect::<Vec<_>>().join(", ")
        }
    }

    /// Whether `host` is a host of this topology.
    pub fn has_host(&self, host: &str) -> bool {
        if self.hosts.is_empty() { host == "localhost" } else { self.hosts.contains_key(host) }
    }

    /// The address the other hosts reach `host` at.
    pub fn address(&self, host: &str) -> String {
        self.hosts.get(host).map(|h| h.address.clone()).unwrap_or_else(|| "127.0.0.1".into())
    }

    /// The host that runs the distiller and the report: `distiller`, or the learners' host
    /// when they share one.
    pub fn distiller_host(&self) -> Option<String> {
        if let Some(d) = &self.distiller {
            return Some(d.clone());
        }
        let hosts: std::collections::BTreeSet<&str> =
            self.processes.iter().filter(|g| g.role == ProcessRole::Learner).map(|g| g.host.as_str()).collect();
        (hosts.len() == 1).then(|| hosts.into_iter().next().unwrap_or_default().to_string())
    }

    /// The processes of `host`: its groups expanded, and the embedded router if it runs there.
    pub fn processes_of(&self, host: &str) -> Vec<ProcessSpec> {
        let mut specs: Vec<ProcessSpec> = self.expand().into_iter().filter(|s| s.host == host).collect();
        if let Some(r) = self.router.as_ref().filter(|r| !r.external && r.host == host) {
            specs.insert(0, ProcessSpec { role: ProcessRole::Router, region: "all".into(), reward: None, index: 0, host: r.host.clone() });
        }
        specs
    }

    /// The `--set` arguments that wire one process into the zenoh mesh (none for ipc, or when
    /// the config names endpoints itself), then its host's own `set` overrides.
    pub fn process_overrides(&self, config: &Config, run: &str, spec: &ProcessSpec) -> Vec<String> {
        let z = &config.transport.zenoh;
        let scheme = z.security.scheme();
        let mut sets = Vec::new();
        if config.transport.backend == Backend::Zenoh && z.listen.is_empty() && z.connect.is_empty() {
            match (&self.router, spec.role) {
                (_, ProcessRole::Distiller) => {}
                (Some(r), ProcessRole::Router) => {
                    sets.push(override_arg("transport.zenoh.mode", &ZenohMode::Router));
                    sets.push(override_arg("transport.zenoh.listen", &[format!("{scheme}/{}:{}", self.address(&r.host), r.port)]));
                }
                (Some(r), _) => {
                    let address = if r.external { r.host.clone() } else { self.address(&r.host) };
                    sets.push(override_arg("transport.zenoh.mode", &ZenohMode::Client));
                    sets.push(override_arg("transport.zenoh.connect", &[format!("{scheme}/{address}:{}", r.port)]));
                }
                (None, ProcessRole::Router) => {}
                (None, role) => {
                    let teachers = self.teachers();
                    let i = teachers.iter().position(|t| *t == spec.teacher()).unwrap_or(0);
                    let learner_host = self
                        .processes
                        .iter()
                        .find(|g| g.role == ProcessRole::Learner && g.teacher() == spec.teacher())
                        .map_or("localhost", |g| g.host.as_str());
                    let endpoint = format!("{scheme}/{}:{}", self.address(learner_host), zenoh_port(config, run, i));
                    let key = if role == ProcessRole::Learner { "transport.zenoh.listen" } else { "transport.zenoh.connect" };
                    sets.push(override_arg(key, &[endpoint]));
                }
            }
        }
        sets.extend(self.hosts.get(&spec.host).map(|h| h.set.clone()).unwrap_or_default());
        sets.into_iter().flat_map(|s| ["--set".to_string(), s]).collect()
    }

    /// Every process, actors numbered per region in the order of the groups.
    pub fn expand(&self) -> Vec<ProcessSpec> {
        let mut next: BTreeMap<String, u32> = BTreeMap::new();
        let mut out = Vec::new();
        for g in &self.processes {
            for _ in 0..g.count {
                let index = match g.role {
                    ProcessRole::Learner | ProcessRole::Distiller | ProcessRole::Router => 0,
                    ProcessRole::Actor => {
                        let i = next.entry(g.teacher()).or_default();
                        *i += 1;
                        *i - 1
                    }
                };
                out.push(ProcessSpec { role: g.role, region: g.region.clone(), reward: g.reward, index, host: g.host.clone() });
            }
        }
        out
    }

    /// Actors of `teacher`, on every host.
    pub fn actors_of(&self, teacher: &str) -> u32 {
        self.processes.iter().filter(|g| g.role == ProcessRole::Actor && g.teacher() == teacher).map(|g| g.count).sum()
    }

    /// The teachers (one per learner), in order: `A`, `A-sparse`, ...
    pub fn teachers(&self) -> Vec<String> {
        self.processes.iter().filter(|g| g.role == ProcessRole::Learner).map(ProcessGroup::teacher).collect()
    }
}

/// The port learner `i` (in topology order) listens on in peer mode.
pub fn zenoh_port(config: &Config, run: &str, i: usize) -> u16 {
    let base =
        if config.transport.zenoh.base_port != 0 { config.transport.zenoh.base_port } else { 20_000 + (run_id(run) % 20_000) as u16 };
    base + i as u16
}

#[cfg(test)]
mod tests {
    use super::*;
    use geonav_common::config::SecureLink;

    #[test]
    fn a_topology_file_expands_and_is_checked() {
        let t: Topology = toml::from_str("transport = \"zenoh\"\n[hosts.localhost]\naddress = \"127.0.0.1\"\n[hosts.b]\naddress = \"10.0.0.2\"\n[[process]]\nrole = \"learner\"\nregion = \"A\"\n[[process]]\nrole = \"actor\"\nregion = \"A\"\ncount = 2\n[[process]]\nrole = \"actor\"\nregion = \"A\"\nhost = \"b\"\n").unwrap();
        let c = Config::default();
        t.validate(&c).unwrap();
        let names: Vec<String> = t.expand().iter().map(ProcessSpec::name).collect();
        assert_eq!(names, ["learner-A", "actor-A-0", "actor-A-1", "actor-A-2"]);
        assert_eq!(t.expand()[3].host, "b");
        assert_eq!(t.transport, Some(Backend::Zenoh));

        let orphan: Topology =
            toml::from_str("[[process]]\nrole = \"learner\"\nregion = \"A\"\n[[process]]\nrole = \"actor\"\nregion = \"B\"\n").unwrap();
        assert!(orphan.validate(&c).unwrap_err().to_string().contains("no learner"));
        let err = toml::from_str::<Topology>("[[process]]\nrole = \"learner\"\nregion = \"A\"\ncuont = 2\n").unwrap_err().to_string();
        assert!(err.contains("cuont"), "{err}");
        let err = toml::from_str::<Topology>("[[process]]\nrole = \"critic\"\nregion = \"A\"\n").unwrap_err().to_string();
        assert!(err.contains("critic"), "{err}");
    }

    #[test]
    fn the_example_topologies_are_valid_and_dial_one_way() {
        let mut c = Config::default();
        c.transport.backend = Backend::Zenoh;
        c.transport.zenoh.base_port = 7450;
        let one: Topology = toml::from_str(include_str!("../../deploy/topologies/one-machine.toml")).unwrap();
        let mut ipc = Config::default();
        ipc.transport.backend = Backend::Ipc;
        one.validate(&ipc).unwrap();
        assert_eq!(one.processes_of("localhost").len(), 8);

        let peer: Topology = toml::from_str(include_str!("../../deploy/topologies/three-hosts.toml")).unwrap();
        peer.validate(&c).unwrap();
        assert_eq!(peer.distiller_host().as_deref(), Some("trainer"));
        assert_eq!(peer.processes_of("trainer").len(), 4);
        assert_eq!(peer.processes_of("rollout-2").len(), 8);
        let b = peer.processes_of("trainer").into_iter().find(|s| s.region == "B").unwrap();
        assert_eq!(peer.process_overrides(&c, "r", &b), ["--set", "transport.zenoh.listen=[\"tcp/10.0.0.1:7451\"]"]);
        let actor = peer.processes_of("rollout-1").into_iter().find(|s| s.region == "B").unwrap();
        assert_eq!(peer.process_overrides(&c, "r", &actor), ["--set", "transport.zenoh.connect=[\"tcp/10.0.0.1:7451\"]"]);
        // ipc across hosts is refused by name.
        let mut ipc_peer = peer.clone();
        ipc_peer.transport = Some(Backend::Ipc);
        assert!(ipc_peer.validate(&c).unwrap_err().to_string().contains("zenoh"));

        let routed: Topology = toml::from_str(include_str!("../../deploy/topologies/three-hosts-router.toml")).unwrap();
        routed.validate(&c).unwrap();
        let trainer = routed.processes_of("trainer");
        assert_eq!(trainer[0].role, ProcessRole::Router);
        assert_eq!(
            routed.process_overrides(&c, "r", &trainer[0]),
            ["--set", "transport.zenoh.mode=\"router\"", "--set", "transport.zenoh.listen=[\"tcp/10.0.0.1:7446\"]"]
        );
        assert_eq!(
            routed.process_overrides(&c, "r", &trainer[1]),
            ["--set", "transport.zenoh.mode=\"client\"", "--set", "transport.zenoh.connect=[\"tcp/10.0.0.1:7446\"]"]
        );
        assert!(routed.processes_of("rollout-1").iter().all(|s| s.role == ProcessRole::Actor));

        let typo: Topology =
            toml::from_str("[hosts.a]\naddress = \"10.0.0.1\"\n[[process]]\nrole = \"learner\"\nregion = \"A\"\nhost = \"b\"\n").unwrap();
        let err = typo.validate(&c).unwrap_err().to_string();
        assert!(err.contains("\"b\"") && err.contains("not in [hosts]"), "{err}");
    }

    #[test]
    fn a_security_table_reaches_every_process_with_tls_endpoints_and_absolute_paths() {
        let mut t: Topology = toml::from_str(include_str!("../../deploy/topologies/three-hosts.toml")).unwrap();
        t.security = Some(ZenohSecurity {
            tls: true,
            link: SecureLink::Quic,
            mtls: true,
            root_ca: "secrets/ca.crt".into(),
            certificates: "/etc/geonav".into(),
            users_file: "secrets/users.txt".into(),
            access_control: true,
        });
        let mut c = Config::default();
        c.transport.zenoh.base_port = 7450;
        t.settle(&mut c).unwrap();
        let s = &c.transport.zenoh.security;
        let here = std::env::current_dir().unwrap();
        assert_eq!((s.root_ca.clone(), s.certificates.as_str()), (here.join("secrets/ca.crt").display().to_string(), "/etc/geonav"));
        assert_eq!(t.security.as_ref(), Some(s));
        let actor = t.processes_of("rollout-1").into_iter().find(|p| p.region == "B").unwrap();
        assert_eq!(t.process_overrides(&c, "r", &actor), ["--set", "transport.zenoh.connect=[\"quic/10.0.0.1:7451\"]"]);
        // TLS over TCP where asked.
        c.transport.zenoh.security.link = SecureLink::Tls;
        assert_eq!(t.process_overrides(&c, "r", &actor), ["--set", "transport.zenoh.connect=[\"tls/10.0.0.1:7451\"]"]);
    }
}
