//! `[system]` and `[transport]`: the distributed actor-learner system (issue 4). The serial
//! loop (`geonav train`) ignores both sections.

use serde::{Deserialize, Serialize};

use super::ConfigError;

/// `[system]`: who runs, and the rate limit between actors and learners.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SystemConfig {
    /// The regions that get a learner (a teacher each) and actors, by name in `map.regions`.
    pub regions: Vec<String>,
    /// Ablation teachers: besides the teacher of `reward.mode`, one more per region for each of
    /// these rewards (the `full` preset: `["sparse", "extrinsic"]`, for Table 3-1 and Fig. 5.1).
    /// They are evaluated and reported; the student learns from the `reward.mode` teachers.
    pub ablations: Vec<super::RewardMode>,
    /// Actor processes per region.
    pub actors_per_region: u32,
    /// Envs stepped in turn inside one actor process.
    pub envs_per_actor: u32,
    /// Transitions per experience batch (at most 256, the shared-memory block's capacity).
    pub batch_transitions: u32,
    /// The learner publishes its weights every this many updates (and to every actor that
    /// joins).
    pub publish_every: u64,
    /// Reverb-style rate limit: how many transitions the actors may run ahead of the
    /// samples-per-insert ratio `td3.batch_size * td3.updates_per_step` (the error band, in
    /// transitions). With one actor and a small band the run is the paper's serial loop.
    pub rate_error_band: u64,
    /// Credits an actor may hold at once (0: `batch_transitions`).
    pub credits_per_actor: u64,
    /// The learner trains (true) or only ingests (false: `geonav bench system` with updates
    /// off; experience then flows as fast as the actors make it).
    pub updates: bool,
    /// Learners write `status.json` (read by the supervisor's display) this often, ms.
    pub status_every_ms: u64,
    /// Actors report finished episodes at least this often, ms.
    pub stats_every_ms: u64,
    /// A peer unheard-of for this long (and not shown alive by the transport) is dropped from
    /// the rate limiter, ms.
    pub peer_timeout_ms: u64,
    /// First restart delay of a crashed process, ms; doubles per crash up to
    /// `restart_backoff_max_ms` while it keeps crashing, and resets once it has run for
    /// `healthy_after_ms`.
    pub restart_backoff_ms: u64,
    pub restart_backoff_max_ms: u64,
    /// A process that ran this long before it died was healthy: it is restarted after
    /// `restart_backoff_ms` again, and its crash streak starts over, ms.
    pub healthy_after_ms: u64,
    /// Crashes in a row (each within `healthy_after_ms` of its start) before the supervisor
    /// gives up on the run.
    pub max_restarts: u32,
    /// A learner grants no credits until the actors its topology names have joined, or this
    /// long after it started (ms): every actor takes part from the start, and a missing one
    /// does not hold the run.
    pub join_grace_ms: u64,
    /// Stop the whole run after this many seconds of wall time (0: no limit; learners
    /// checkpoint on the way out).
    pub wall_budget_s: u64,
}

impl Default for SystemConfig {
    fn default() -> Self {
        Self {
            regions: vec!["A".into(), "B".into(), "C".into(), "D".into()],
            ablations: Vec::new(),
            actors_per_region: 1,
            envs_per_actor: 1,
            batch_transitions: 32,
            publish_every: 32,
            rate_error_band: 64,
            credits_per_actor: 0,
            updates: true,
            status_every_ms: 1000,
            stats_every_ms: 500,
            peer_timeout_ms: 5000,
            restart_backoff_ms: 500,
            restart_backoff_max_ms: 10_000,
            healthy_after_ms: 2000,
            max_restarts: 10,
            join_grace_ms: 10_000,
            wall_budget_s: 0,
        }
    }
}

/// Which transport carries the messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// iceoryx2 zero-copy shared memory (one host).
    Ipc,
    /// zenoh pub/sub over TCP (any host).
    Zenoh,
}

impl std::str::FromStr for Backend {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        match s {
            "ipc" => Ok(Backend::Ipc),
            "zenoh" => Ok(Backend::Zenoh),
            other => Err(ConfigError::Invalid(format!("unknown transport {other:?}: expected ipc or zenoh"))),
        }
    }
}

/// `[transport]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TransportConfig {
    pub backend: Backend,
    /// A send waits at most this long for a full receiver before it fails (and is counted):
    /// never forever, so a killed receiver cannot hang its senders.
    pub send_timeout_ms: u64,
    /// Messages a subscriber buffers per connected sender before senders wait (iceoryx2
    /// subscriber buffer; zenoh FIFO handler).
    pub buffer: usize,
    pub zenoh: ZenohConfig,
}

impl Default for TransportConfig {
    fn default() -> Self {
        Self { backend: Backend::Ipc, send_timeout_ms: 5000, buffer: 16, zenoh: ZenohConfig::default() }
    }
}

/// What a zenoh session is (`transport.zenoh.mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ZenohMode {
    /// Talks directly to the peers it listens for or dials.
    Peer,
    /// Talks only through a router it dials.
    Client,
    /// Routes between clients (`geonav router`).
    Router,
}

impl ZenohMode {
    /// The name zenoh's own config uses.
    pub fn name(self) -> &'static str {
        match self {
            ZenohMode::Peer => "peer",
            ZenohMode::Client => "client",
            ZenohMode::Router => "router",
        }
    }
}

/// `[transport.zenoh]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ZenohConfig {
    /// `peer` or `client` (or `router`).
    pub mode: ZenohMode,
    /// Endpoints this process listens on (`tcp/127.0.0.1:7447`). `geonav run` fills these.
    pub listen: Vec<String>,
    /// Endpoints this process dials. Only one side of a pair dials (zenoh issue 2806).
    pub connect: Vec<String>,
    /// Multicast scouting (off: peers meet only through the explicit endpoints).
    pub multicast_scouting: bool,
    /// First TCP port of a one-host run: learner `i` (in `system.regions` order) listens on
    /// `base_port + i`. 0: derived from the run name, so two runs do not collide.
    pub base_port: u16,
    /// Largest message zenoh accepts, bytes (its default is 1 GiB).
    pub max_message_bytes: usize,
    pub security: ZenohSecurity,
}

/// `[transport.zenoh.security]`: TLS (optionally mutual), user/password authentication and
/// access control. Each process is a zenoh user named after its role and teacher
/// (`learner-A`, `actor-A`, `router`): that name is its certificate's common name, its line in
/// `users_file`, and the subject of the access rules (docs/security.md).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ZenohSecurity {
    /// Every link is encrypted and authenticated by TLS 1.3, its server certificate checked
    /// against `root_ca` and the address dialled. `link` says over which protocol.
    pub tls: bool,
    /// The protocol of the TLS links: `"quic"` (the default, `quic/` endpoints, UDP) or
    /// `"tls"` (TLS over TCP, `tls/` endpoints). zenoh 1.10's TLS-over-TCP link reads and
    /// writes one rustls connection from two tasks at once (zenoh issue 2557), which can
    /// corrupt memory and crash a process under load; its QUIC link keeps the two directions
    /// on separate streams. Choose `"tls"` only where UDP cannot pass (docs/security.md).
    pub link: SecureLink,
    /// Listeners also require a client certificate signed by `root_ca` (mutual TLS); its
    /// common name identifies the dialler to the access rules.
    pub mtls: bool,
    /// The CA certificate (PEM) that signed every process's certificate.
    pub root_ca: String,
    /// A directory with `<user>.crt` and `<user>.key` (PEM) for the users of this host's
    /// processes.
    pub certificates: String,
    /// `user:password` lines (empty: no authentication). A process sends its own user's line;
    /// a listening process accepts every user in the file.
    pub users_file: String,
    /// Listening processes (peer-mode learners, the router) enforce the run's access rules:
    /// an actor of a teacher may publish only that teacher's experience, statistics and joins,
    /// and only its learner may publish weights and credits. Everything else is denied.
    pub access_control: bool,
}

/// The protocol of TLS links (`transport.zenoh.security.link`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SecureLink {
    /// TLS 1.3 inside QUIC (UDP): each direction of a link is a stream of its own.
    #[default]
    Quic,
    /// TLS over TCP, for networks that do not pass UDP.
    Tls,
}

impl SecureLink {
    /// The key's value, which is also the endpoint scheme of such links.
    pub fn name(self) -> &'static str {
        match self {
            SecureLink::Quic => "quic",
            SecureLink::Tls => "tls",
        }
    }
}

impl std::str::FromStr for SecureLink {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        match s {
            "quic" => Ok(SecureLink::Quic),
            "tls" => Ok(SecureLink::Tls),
            other => Err(ConfigError::Invalid(format!("unknown secure link {other:?}: expected quic or tls"))),
        }
    }
}

impl ZenohSecurity {
    /// The endpoint scheme of this run's links: `quic` or `tls` (by `link`) with `tls`, else
    /// `tcp`.
    pub fn scheme(&self) -> &'static str {
        if self.tls { self.link.name() } else { "tcp" }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.tls && (self.root_ca.is_empty() || self.certificates.is_empty()) {
            return Err(ConfigError::Invalid(
                "transport.zenoh.security.tls needs root_ca and certificates (make a test set with `geonav credentials`)".into(),
            ));
        }
        if self.mtls && !self.tls {
            return Err(ConfigError::Invalid("transport.zenoh.security.mtls needs tls = true".into()));
        }
        if self.access_control && self.users_file.is_empty() && !self.mtls {
            return Err(ConfigError::Invalid(
                "transport.zenoh.security.access_control needs users_file or mtls: the rules name processes by their user or certificate"
                    .into(),
            ));
        }
        Ok(())
    }
}

impl Default for ZenohConfig {
    fn default() -> Self {
        Self {
            mode: ZenohMode::Peer,
            listen: Vec::new(),
            connect: Vec::new(),
            multicast_scouting: false,
            base_port: 0,
            max_message_bytes: 8 << 20,
            security: ZenohSecurity::default(),
        }
    }
}

impl SystemConfig {
    /// Credits one actor may hold.
    pub fn credits_per_actor(&self) -> u64 {
        if self.credits_per_actor == 0 { self.batch_transitions as u64 } else { self.credits_per_actor }
    }

    pub fn validate(&self, regions: &[&str]) -> Result<(), ConfigError> {
        if self.regions.is_empty() {
            return Err(ConfigError::Invalid("system.regions must name at least one region".into()));
        }
        for r in &self.regions {
            if !regions.contains(&r.as_str()) {
                return Err(ConfigError::Invalid(format!("system.regions: {r:?} is not in map.regions ({})", regions.join(", "))));
            }
        }
        if self.actors_per_region == 0 || self.actors_per_region > 64 {
            return Err(ConfigError::Invalid(format!("system.actors_per_region must be 1..=64, got {}", self.actors_per_region)));
        }
        if self.envs_per_actor == 0 || self.envs_per_actor > 1024 {
            return Err(ConfigError::Invalid(format!("system.envs_per_actor must be 1..=1024, got {}", self.envs_per_actor)));
        }
        if self.batch_transitions == 0 || self.batch_transitions > 256 {
            return Err(ConfigError::Invalid(format!("system.batch_transitions must be 1..=256, got {}", self.batch_transitions)));
        }
        if self.publish_every == 0 || self.status_every_ms == 0 || self.stats_every_ms == 0 || self.peer_timeout_ms == 0 {
            return Err(ConfigError::Invalid(
                "system.publish_every, status_every_ms, stats_every_ms and peer_timeout_ms must be positive".into(),
            ));
        }
        if self.restart_backoff_ms == 0 || self.restart_backoff_max_ms < self.restart_backoff_ms {
            return Err(ConfigError::Invalid(
                "system.restart_backoff_ms must be positive and at most system.restart_backoff_max_ms".into(),
            ));
        }
        Ok(())
    }
}

impl TransportConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.send_timeout_ms == 0 {
            return Err(ConfigError::Invalid("transport.send_timeout_ms must be positive".into()));
        }
        if self.buffer == 0 || self.buffer > 4096 {
            return Err(ConfigError::Invalid(format!("transport.buffer must be 1..=4096, got {}", self.buffer)));
        }
        let z = &self.zenoh;
        z.security.validate()?;
        let scheme = z.security.scheme();
        for e in z.listen.iter().chain(&z.connect) {
            if !e.starts_with(&format!("{scheme}/")) {
                return Err(ConfigError::Invalid(format!(
                    "transport.zenoh endpoint {e:?} must look like {scheme}/HOST:PORT (transport.zenoh.security.tls = {}, link = {:?})",
                    z.security.tls,
                    z.security.link.name()
                )));
            }
        }
        if z.max_message_bytes < (1 << 20) {
            return Err(ConfigError::Invalid("transport.zenoh.max_message_bytes must be at least 1 MiB (a policy is about 0.5 MB)".into()));
        }
        Ok(())
    }
}

/// `[report]`: the evaluation and report at the end of `geonav run` (and `geonav report`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ReportConfig {
    /// Tasks per suite, the same tasks for every method.
    pub tasks: usize,
    /// Seed of the report's suites. Its own (314159): no development command draws these tasks
    /// by default (`geonav eval`, `geonav observe` and `geonav train`'s closing evaluation use
    /// seed 0, validation during training a stream of `train.eval_seed`). Until 2026-12-18 it
    /// was 0, the tasks the tuned setting and the presets were compared on
    /// (docs/experiments/2026-12-19-report-seed.md).
    pub seed: u64,
    /// Tasks of the unknown region drawn with every method's trajectory (Fig. 5.3, at most 9).
    pub trajectories: usize,
    /// Tasks per suite of the report's impact assessment (the run's policies, PSO without a map
    /// and with one, the parallel controller, the map-matching navigator and the oracle at world
    /// levels L0-L4 and at L2 with each source alone; `geonav assess` for every bionic method);
    /// 0 leaves it out.
    pub assess_tasks: usize,
    /// Also score the student within this policy expression (`geonav eval --policy`'s syntax,
    /// the word `student` standing for the run's student), in the row `TD3-STEPD chain` of every
    /// table (the expression itself is written under the table); absent: not scored. Not the
    /// paper's. The `robust` preset flies the controller's descent first and the student from
    /// its first stall on (docs/experiments/2026-12-21-handover.md). Where every other segment
    /// is map-free, the same expression less its student segments is scored too, in the row
    /// `Chain less student`: what the chain scores without its learned part, a map-free rival
    /// for the disturbed-world targets' leads.
    pub composite_policy: Option<String>,
    /// Also score this map-free policy expression (`geonav eval --policy`'s syntax, every
    /// segment `parallel` or a bionic method, flown without a map), in the row `Map-free bar` of
    /// every table (the expression itself is written under the table): a strong map-free
    /// method, one of the rivals the disturbed-world targets' leads are measured against (with
    /// the controller and the chain less its student); absent: not scored. Not the paper's. The
    /// `robust` preset's is the jumping controller with its memory a share of the predicted
    /// distance, turning while it flies (docs/experiments/2026-12-22-memory-share.md,
    /// docs/experiments/2026-12-22-wide-turn.md).
    pub map_free_policy: Option<String>,
}

/// The policies a `report.map_free_policy` segment may name: they read no map.
pub const MAP_FREE_POLICIES: [&str; 5] = ["parallel", "afsa", "de", "ga", "pso"];

/// The policy a segment of a `--policy` expression (between `>`s) names, before its
/// `+search` and its `{key=value,...}`.
pub fn policy_base(segment: &str) -> &str {
    let end = segment.find('{').unwrap_or(segment.len());
    let base = &segment[..end];
    base.strip_suffix("+search").unwrap_or(base).trim()
}

/// The first of `segments` that is not map-free (not one of [`MAP_FREE_POLICIES`]), if any.
fn first_not_map_free<'a>(mut segments: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    segments.find(|segment| !MAP_FREE_POLICIES.contains(&policy_base(segment)))
}

/// `expression` without its segments that name `student`: the chain's map-free stages alone,
/// the ablation that shows what the student adds. `None` if nothing is left, nothing was taken
/// out, or a segment left is not map-free (one of [`MAP_FREE_POLICIES`]).
pub fn without_student(expression: &str) -> Option<String> {
    let segments: Vec<&str> = expression.split('>').collect();
    let kept: Vec<&str> = segments.iter().copied().filter(|segment| policy_base(segment) != "student").collect();
    let map_free = first_not_map_free(kept.iter().copied()).is_none();
    (!kept.is_empty() && kept.len() < segments.len() && map_free).then(|| kept.join(">"))
}

/// `expression` with every segment that names `student` naming `replacement` instead.
pub fn with_student(expression: &str, replacement: &str) -> String {
    let segments: Vec<String> = expression
        .split('>')
        .map(|segment| if policy_base(segment) == "student" { segment.replacen("student", replacement, 1) } else { segment.to_string() })
        .collect();
    segments.join(">")
}

/// The report's suite seed (`report.seed`).
pub const REPORT_SEED: u64 = 314_159;

impl Default for ReportConfig {
    fn default() -> Self {
        Self { tasks: 1000, seed: REPORT_SEED, trajectories: 9, assess_tasks: 100, composite_policy: None, map_free_policy: None }
    }
}

impl ReportConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.tasks == 0 || self.trajectories > 9 {
            return Err(ConfigError::Invalid(format!(
                "report.tasks must be positive and report.trajectories at most 9, got {} and {}",
                self.tasks, self.trajectories
            )));
        }
        if let Some(p) = &self.composite_policy
            && !p.split('>').any(|segment| policy_base(segment) == "student")
        {
            return Err(ConfigError::Invalid(format!("report.composite_policy {p:?} names no `student` (e.g. \"parallel>student\")")));
        }
        if let Some(p) = &self.map_free_policy
            && let Some(segment) = first_not_map_free(p.split('>'))
        {
            return Err(ConfigError::Invalid(format!(
                "report.map_free_policy {p:?}: {:?} is not map-free (each segment one of {MAP_FREE_POLICIES:?})",
                policy_base(segment)
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod composite_tests {
    use super::*;

    #[test]
    fn a_chain_less_its_student_keeps_its_map_free_stages_only() {
        assert_eq!(
            without_student(
                "parallel{parallel_trust=0.03}>student{parallel_search_stall_steps=25}>parallel+search{parallel_search_jump_km=25}"
            )
            .as_deref(),
            Some("parallel{parallel_trust=0.03}>parallel+search{parallel_search_jump_km=25}")
        );
        assert_eq!(without_student("student>pso+search").as_deref(), Some("pso+search"));
        // Nothing left, nothing taken out, or a learned stage left: no ablation.
        assert_eq!(without_student("student"), None);
        assert_eq!(without_student("parallel>pso"), None);
        assert_eq!(without_student("parallel>student>results/other/student"), None);
        assert_eq!(without_student("oracle>student"), None);
    }

    #[test]
    fn the_word_student_names_the_run_s_student_in_every_segment_and_only_there() {
        assert_eq!(with_student("parallel>student", "r/student"), "parallel>r/student");
        assert_eq!(
            with_student("parallel{parallel_trust=0.03}>student>parallel+search", "TD3-STEPD"),
            "parallel{parallel_trust=0.03}>TD3-STEPD>parallel+search"
        );
        assert_eq!(with_student("student+search{parallel_search_stall_steps=25}", "S"), "S+search{parallel_search_stall_steps=25}");
        assert_eq!(with_student("results/student/x>oracle", "S"), "results/student/x>oracle");
        assert_eq!(policy_base("parallel{parallel_trust=0.03}+search"), "parallel");
        assert_eq!(policy_base("parallel+search{parallel_trust=0.03}"), "parallel");
    }
}
