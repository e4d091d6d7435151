//! A bionic method without a map (`baselines.sensing = "map_free"`, the default): the vehicle
//! senses F only where it is, so every fitness evaluation of a candidate heading is a real
//! move. The candidate is flown (for `baselines.step_km`, or with `baselines.trial_step =
//! "by_f"` for `step_km * sqrt(F / F at the start)`, which falls like the remaining distance),
//! F is measured on arrival, and the method is told the candidate's fitness: by default the
//! relative change of F per km of its flight, `ln(F after / F before) / length`
//! (`baselines.trial_fitness = "change"`, so a heading is judged by its own descent wherever it
//! was tried), or F on arrival (`"value"`). The next candidate it asks for is the next step. A
//! population lives until F has fallen to `baselines.trial_renew` of F where its search began
//! (then a new search starts, its memories forgotten: they were earned elsewhere), so a
//! generation of PSO, DE or GA spans as many steps as it has members, and AFSA's prey, swarm
//! and follow behaviours act on the headings tried so far. The episode's step limit is the
//! budget, and every trial's path counts in SPL.
//!
//! The search variable is the absolute heading, `x` in [-1, 1] times half a circle (the goal's
//! direction does not turn with the vehicle). A candidate beyond the yaw limit is flown at the
//! limit, and the F measured there is its fitness.
//!
//! `metaheuristics-nature` has no ask/tell interface: its `Solver` owns the loop and calls the
//! fitness function. So each episode's search runs on a thread of its own, whose fitness
//! function sends the candidate to the policy and blocks until the policy sends back the F it
//! measured after flying it (two channels). The crate's PSO, DE and RGA run unchanged. Dropping
//! the policy's ends of the channels ends the search: every later evaluation returns infinity
//! and the solver's stop condition holds.

use std::cell::Cell;
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

use geonav_common::config::{BaselinesConfig, TrialFitness, TrialStep};
use geonav_common::env::NavEnv;
use geonav_common::geo::wrap_angle;
use geonav_common::observation::Observation;
use geonav_common::policy::Policy;
use geonav_common::task::{Task, derive_seed};

use crate::afsa::AfsaParams;
use crate::method::{Method, SearchProblem, search, task_seed};

/// A map-free bionic method as a policy.
pub struct TrialFlight {
    pub method: Method,
    pub cfg: BaselinesConfig,
    /// The running search of the current episode (a `Mutex` only so that the policy is `Sync`
    /// like every other; one thread uses it).
    search: Mutex<Option<SearchThread>>,
    /// The flight under way.
    leg: Option<Leg>,
    /// F where the episode started, and where the running search started.
    f_start: f64,
    f_search_start: f64,
    /// Searches started afresh in this episode.
    renewals: u64,
}

/// The policy's ends of a running search.
struct SearchThread {
    /// Candidates the search asks to be flown.
    asks: Receiver<f64>,
    /// F measured after each flight.
    tells: Sender<f64>,
    thread: JoinHandle<()>,
}

impl SearchThread {
    /// Search `renewal` of an episode of `task`, seeded by the method's seed mixed with the
    /// task and the renewal, so a trajectory depends on nothing else.
    fn start(method: Method, cfg: &BaselinesConfig, task: &Task, renewal: u64) -> Self {
        let first = derive_seed(task_seed(cfg.seed, task), method as u64);
        let seed = if renewal == 0 { first } else { derive_seed(first, renewal) };
        let (ask_tx, asks) = channel();
        let (tells, tell_rx) = channel();
        let (population, afsa) = (cfg.population, AfsaParams::from_config(cfg));
        let thread = std::thread::spawn(move || {
            let remote = RemoteFlights { asks: ask_tx, tells: tell_rx, closed: Cell::new(false) };
            search(method, &remote, population, afsa, seed);
        });
        Self { asks, tells, thread }
    }

    /// Ends the search and waits for its thread.
    fn stop(self) {
        drop(self.tells);
        drop(self.asks);
        // The thread only returns (or fails inside the crate, which is not ours to handle).
        let _ = self.thread.join();
    }
}

/// The search thread's view: evaluating a candidate is asking for its flight.
struct RemoteFlights {
    asks: Sender<f64>,
    tells: Receiver<f64>,
    closed: Cell<bool>,
}

impl SearchProblem for RemoteFlights {
    fn evaluate(&self, x: f64) -> f64 {
        if self.closed.get() {
            return f64::INFINITY;
        }
        let measured = self.asks.send(x).ok().and_then(|()| self.tells.recv().ok());
        measured.unwrap_or_else(|| {
            self.closed.set(true);
            f64::INFINITY
        })
    }
    fn done(&self) -> bool {
        self.closed.get()
    }
}

impl TrialFlight {
    pub fn new(method: Method, cfg: &BaselinesConfig) -> Self {
        Self { method, cfg: cfg.clone(), search: Mutex::new(None), leg: None, f_start: f64::NAN, f_search_start: f64::NAN, renewals: 0 }
    }

    /// The length of the next flight at F = `f`.
    fn step_km(&self, f: f64) -> f64 {
        let max = self.cfg.step_km;
        match self.cfg.trial_step {
            TrialStep::Fixed => max,
            TrialStep::ByF => (max * (f / self.f_start).sqrt()).clamp(self.cfg.trial_min_step_km, max),
        }
    }

    fn stop_search(&mut self) {
        let slot = self.search.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(s) = slot.take() {
            s.stop();
        }
    }
}

impl Clone for TrialFlight {
    /// A fresh policy with the same settings (no search running).
    fn clone(&self) -> Self {
        Self::new(self.method, &self.cfg)
    }
}

impl Drop for TrialFlight {
    fn drop(&mut self) {
        self.stop_search();
    }
}

impl Policy for TrialFlight {
    fn name(&self) -> String {
        self.method.name().to_uppercase()
    }

    fn reset(&mut self) {
        self.stop_search();
    }

    fn act(&mut self, _obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let m = env.measurement();
        let f = m.objective.value(m.values);
        if m.steps == 0 {
            self.stop_search();
            (self.f_start, self.renewals, self.leg) = (f, 0, None);
        }
        self.finish_leg(f);
        if self.leg.is_none() {
            let heading = self.ask(env, f);
            self.leg = Some(Leg { kind: LegKind::Trial { f_origin: f }, heading, km: self.step_km(f), flown: false });
        }
        let Some(leg) = self.leg.as_mut() else { return env.action_for(0.0, 0.0) };
        // Turn in place until the leg's heading is within the yaw limit, then fly it.
        let max_yaw = env.spec().max_yaw;
        let turn = wrap_angle(leg.heading - m.heading);
        if turn.abs() > max_yaw + 1e-9 {
            return env.action_for(turn.signum() * max_yaw, 0.0);
        }
        leg.flown = true;
        env.action_for(turn.clamp(-max_yaw, max_yaw), leg.km)
    }
}

/// A flight between evaluations.
#[derive(Clone, Copy, Debug)]
struct Leg {
    kind: LegKind,
    /// Absolute heading, radians, and length, km.
    heading: f64,
    km: f64,
    /// Flown (the turns in place before it do not count).
    flown: bool,
}

#[derive(Clone, Copy, Debug)]
enum LegKind {
    /// A candidate's flight, from a place where F was `f_origin`.
    Trial { f_origin: f64 },
    /// Back to where the last candidate's flight began (`baselines.trial_return`).
    Return,
}

impl TrialFlight {
    /// After a flown leg, at F = `f`: a trial's fitness goes to the search, and a trial that
    /// raised F is flown back (with `trial_return`).
    fn finish_leg(&mut self, f: f64) {
        let Some(leg) = self.leg.filter(|l| l.flown) else { return };
        self.leg = None;
        if let LegKind::Trial { f_origin } = leg.kind {
            let fitness = match self.cfg.trial_fitness {
                TrialFitness::Change => (f / f_origin).ln() / leg.km,
                TrialFitness::Value => f,
            };
            if let Some(s) = self.search.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner()) {
                let _ = s.tells.send(fitness);
            }
            if self.cfg.trial_return && f > f_origin {
                let back = wrap_angle(leg.heading + std::f64::consts::PI);
                self.leg = Some(Leg { kind: LegKind::Return, heading: back, km: leg.km, flown: false });
            }
        }
    }

    /// The next candidate heading of the running search, or of a new one (the first of the
    /// episode, or once F has fallen to `trial_renew` of F where the running one began).
    fn ask(&mut self, env: &NavEnv, f: f64) -> f64 {
        if self.cfg.trial_renew > 0.0 && f < self.f_search_start * self.cfg.trial_renew {
            self.stop_search();
            self.renewals += 1;
        }
        let (method, renewal) = (self.method, self.renewals);
        let slot = self.search.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner());
        let search = match slot {
            Some(s) => s,
            None => {
                self.f_search_start = f;
                slot.insert(SearchThread::start(method, &self.cfg, &env.state().task, renewal))
            }
        };
        // A search only ends when told to; should its thread have gone, fly straight on.
        search.asks.recv().map_or(env.measurement().heading, |x| x.clamp(-1.0, 1.0) * std::f64::consts::PI)
    }
}
