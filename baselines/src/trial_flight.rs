//! A bionic method without a map (`baselines.sensing = "map_free"`, the default): the vehicle
//! senses F only where it is, so every fitness evaluation of a candidate heading is a real
//! move. The candidate is flown for `baselines.step_km`, F is measured on arrival, and the
//! method is told the candidate's fitness: by default the relative change of F over its
//! flight, `ln(F after / F before)` (`baselines.trial_fitness = "change"`, so a heading is
//! judged by its own descent wherever it was tried), or F on arrival (`"value"`). The next
//! candidate it asks for is the next step. The population lives for the whole episode, so a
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

use geonav_common::config::{BaselinesConfig, TrialFitness};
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
    /// F where the last candidate's flight started.
    f_before: f64,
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
    /// The search of one episode of `task`, seeded by the method's seed mixed with the task, so
    /// a trajectory depends on nothing else.
    fn start(method: Method, cfg: &BaselinesConfig, task: &Task) -> Self {
        let seed = derive_seed(task_seed(cfg.seed, task), method as u64);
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
        Self { method, cfg: cfg.clone(), search: Mutex::new(None), f_before: f64::NAN }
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
        if m.steps == 0 {
            self.stop_search();
        }
        let f = m.objective.value(m.values);
        let fitness = match self.cfg.trial_fitness {
            TrialFitness::Change => (f / self.f_before).ln(),
            TrialFitness::Value => f,
        };
        self.f_before = f;
        let slot = self.search.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner());
        let search = match slot {
            Some(s) => {
                // The previous step flew the last candidate: this is its fitness.
                let _ = s.tells.send(fitness);
                s
            }
            None => slot.insert(SearchThread::start(self.method, &self.cfg, &env.state().task)),
        };
        // A search only ends when told to; should its thread have gone, fly straight on.
        let heading = search.asks.recv().map_or(m.heading, |x| x.clamp(-1.0, 1.0) * std::f64::consts::PI);
        env.action_for(wrap_angle(heading - m.heading), self.cfg.step_km)
    }
}
