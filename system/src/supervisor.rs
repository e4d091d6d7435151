//! The supervisor: starts the processes of this host as separate OS processes, reaps them
//! (`waitpid`, through `Child::try_wait`: iceoryx2 finds dead nodes through their locks, so a
//! dead child must not linger as a zombie), restarts a crashed one with exponential backoff,
//! and stops everything cleanly: SIGTERM first (learners checkpoint), SIGKILL after a grace
//! period.

use std::fs::OpenOptions;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::topology::{ProcessRole, ProcessSpec};

/// How long children get to stop after SIGTERM before SIGKILL.
const GRACE: Duration = Duration::from_secs(20);

/// How to start one process.
pub struct Launch {
    pub spec: ProcessSpec,
    /// Arguments after the executable.
    pub args: Vec<String>,
    /// Extra arguments on a restart (a learner resumes from its checkpoints, an actor draws
    /// tasks and noise of its own).
    pub restart_args: Vec<String>,
}

impl Launch {
    /// The arguments of a first start, or of a start that continues an earlier process (a
    /// restart, or any start of a resumed run): then with the restart arguments.
    pub fn command_line(&self, restart: bool) -> Vec<&str> {
        let extra = self.restart_args.iter().filter(|_| restart);
        self.args.iter().chain(extra).map(String::as_str).collect()
    }
}

/// Restart policy.
#[derive(Clone, Copy, Debug)]
pub struct Backoff {
    pub first: Duration,
    pub max: Duration,
    /// Crashes in a row, each soon after its start, before giving up.
    pub max_restarts: u32,
    /// A process that ran this long was healthy: its backoff and crash streak reset.
    pub healthy_after: Duration,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Running,
    /// Crashed; restart at this time.
    Waiting(Instant),
    /// Asked by the supervisor to stop (SIGTERM): however it exits, it is done.
    Stopping,
    /// Exited cleanly.
    Done,
}

struct Managed {
    launch: Launch,
    child: Option<Child>,
    state: State,
    restarts: u32,
    /// Crashes in a row, each within `healthy_after` of its start.
    streak: u32,
    delay: Duration,
    started: Instant,
}

/// How a supervised run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Every learner finished.
    Finished,
    /// SIGINT or SIGTERM.
    Interrupted,
    /// The wall-time budget ran out.
    WallBudget,
}

/// The children of this host.
pub struct Supervisor {
    exe: PathBuf,
    log_dir: PathBuf,
    envs: Vec<(String, String)>,
    backoff: Backoff,
    procs: Vec<Managed>,
}

/// Restarts of each process, by name.
pub type Restarts = Vec<(String, u32)>;

impl Supervisor {
    pub fn new(exe: PathBuf, log_dir: PathBuf, envs: Vec<(String, String)>, backoff: Backoff) -> anyhow::Result<Self> {
        std::fs::create_dir_all(&log_dir).with_context(|| format!("creating {}", log_dir.display()))?;
        Ok(Self { exe, log_dir, envs, backoff, procs: Vec::new() })
    }

    fn spawn(&self, launch: &Launch, restart: bool) -> anyhow::Result<Child> {
        spawn(&self.exe, &self.log_dir, &self.envs, launch, restart)
    }

    /// Starts a process: as a first start, or (`as_restart`) as one that continues an earlier
    /// process, as a restart does (a process of a resumed run).
    pub fn start(&mut self, launch: Launch, as_restart: bool) -> anyhow::Result<()> {
        let child = self.spawn(&launch, as_restart)?;
        self.procs.push(Managed {
            launch,
            child: Some(child),
            state: State::Running,
            restarts: 0,
            streak: 0,
            delay: self.backoff.first,
            started: Instant::now(),
        });
        Ok(())
    }

    /// The pids of running processes, by name (for tests that kill them).
    pub fn pids(&self) -> Vec<(String, u32)> {
        self.procs.iter().filter_map(|m| m.child.as_ref().map(|c| (m.launch.spec.name(), c.id()))).collect()
    }

    /// Reaps, restarts, and ends the run when every learner is done, on a signal or when the
    /// budget runs out. `tick` runs every poll (the progress display).
    pub fn supervise(
        &mut self,
        stop: &AtomicBool,
        wall_budget: Option<Duration>,
        mut tick: impl FnMut(&Self),
    ) -> anyhow::Result<(Ending, Restarts)> {
        let start = Instant::now();
        let ending = loop {
            if stop.load(Ordering::Relaxed) {
                break Ending::Interrupted;
            }
            if wall_budget.is_some_and(|b| start.elapsed() >= b) {
                break Ending::WallBudget;
            }
            self.poll()?;
            // A teacher whose learner finished needs its actors no more.
            let done: Vec<String> = self
                .procs
                .iter()
                .filter(|m| m.launch.spec.role == ProcessRole::Learner && m.state == State::Done)
                .map(|m| m.launch.spec.teacher())
                .collect();
            for m in self.procs.iter_mut() {
                if m.launch.spec.role == ProcessRole::Actor && done.contains(&m.launch.spec.teacher()) && m.state != State::Done {
                    terminate(m);
                }
            }
            // A router serves the others; it is stopped with them.
            if self.procs.iter().filter(|m| m.launch.spec.role != ProcessRole::Router).all(|m| m.state == State::Done) {
                break Ending::Finished;
            }
            tick(self);
            std::thread::sleep(Duration::from_millis(100));
        };
        self.shutdown();
        let restarts = self.procs.iter().map(|m| (m.launch.spec.name(), m.restarts)).collect();
        Ok((ending, restarts))
    }

    fn poll(&mut self) -> anyhow::Result<()> {
        let Self { exe, log_dir, envs, backoff, procs } = self;
        for m in procs.iter_mut() {
            let now = Instant::now();
            match m.state {
                State::Running | State::Stopping => {
                    let Some(child) = m.child.as_mut() else {
                        continue;
                    };
                    if let Some(status) = child.try_wait()? {
                        m.child = None;
                        let name = m.launch.spec.name();
                        if status.success() || m.state == State::Stopping {
                            tracing::info!(process = %name, %status, "exited");
                            m.state = State::Done;
                        } else {
                            m.restarts += 1;
                            if m.started.elapsed() >= backoff.healthy_after {
                                m.delay = backoff.first;
                                m.streak = 0;
                            }
                            m.streak += 1;
                            if m.streak > backoff.max_restarts {
                                anyhow::bail!(
                                    "{name} crashed {} times in a row ({status}); giving up (see {}/{name}.log)",
                                    m.streak,
                                    log_dir.display()
                                );
                            }
                            let why = if status.code() == Some(i32::from(crate::signals::EXIT_INTERRUPTED)) {
                                "stopped by a signal of its own before its work was done; restarting"
                            } else {
                                "crashed; restarting"
                            };
                            tracing::warn!(process = %name, %status, restart_in_ms = m.delay.as_millis() as u64, restarts = m.restarts, "{why}");
                            m.state = State::Waiting(now + m.delay);
                            m.delay = (m.delay * 2).min(backoff.max);
                        }
                    }
                }
                State::Waiting(at) if now >= at => {
                    m.child = Some(spawn(exe, log_dir, envs, &m.launch, true)?);
                    m.state = State::Running;
                    m.started = Instant::now();
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// SIGTERM to every running child, SIGKILL after the grace period; every child reaped.
    pub fn shutdown(&mut self) {
        for m in self.procs.iter_mut() {
            terminate(m);
        }
        let deadline = Instant::now() + GRACE;
        for m in self.procs.iter_mut() {
            let Some(child) = m.child.as_mut() else {
                continue;
            };
            loop {
                match child.try_wait() {
                    Ok(Some(_)) | Err(_) => break,
                    Ok(None) if Instant::now() >= deadline => {
                        tracing::warn!(process = %m.launch.spec.name(), "did not stop in time: killing");
                        let _ = child.kill();
                        let _ = child.wait();
                        break;
                    }
                    Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                }
            }
            m.child = None;
            if m.state != State::Done {
                m.state = State::Done;
            }
        }
    }
}

/// Starts `launch` with its output appended to `<log_dir>/<name>.log`.
fn spawn(
    exe: &std::path::Path,
    log_dir: &std::path::Path,
    envs: &[(String, String)],
    launch: &Launch,
    restart: bool,
) -> anyhow::Result<Child> {
    let name = launch.spec.name();
    let log_path = log_dir.join(format!("{name}.log"));
    let log = OpenOptions::new().create(true).append(true).open(&log_path).with_context(|| format!("opening {}", log_path.display()))?;
    let mut cmd = Command::new(exe);
    cmd.args(launch.command_line(restart));
    cmd.stdin(Stdio::null()).stdout(log.try_clone()?).stderr(log);
    for (k, v) in envs {
        cmd.env(k, v);
    }
    let child = cmd.spawn().with_context(|| format!("starting {name}"))?;
    tracing::info!(process = %name, pid = child.id(), restart, "started");
    Ok(child)
}

/// Asks a running child to stop (SIGTERM); a waiting one is not restarted.
fn terminate(m: &mut Managed) {
    match m.child.as_ref() {
        Some(_) if m.state == State::Stopping => {}
        Some(child) => {
            // SAFETY: kill(2) with a pid this process spawned and has not reaped yet.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            m.state = State::Stopping;
        }
        None => m.state = State::Done,
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        // Never leave children behind, whatever path got us here.
        if self.procs.iter().any(|m| m.child.is_some()) {
            self.shutdown();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restart_adds_the_restart_arguments_and_a_first_start_does_not() {
        let spec = ProcessSpec { role: ProcessRole::Learner, region: "A".into(), reward: None, index: 0, host: "localhost".into() };
        let l = Launch { spec, args: vec!["learner".into()], restart_args: vec!["--resume".into()] };
        assert_eq!(l.command_line(false), ["learner"]);
        assert_eq!(l.command_line(true), ["learner", "--resume"]);
    }
}
