//! A search for the goal once a descent of F stalls (`baselines.parallel_search`): what a
//! map-free method can do where the field's small-scale anomalies make local minima of F, which
//! a descent cannot leave (docs/disturbed-world.md).
//!
//! It watches F as read. After `stall_steps` steps in which F has not fallen below 0.9 of its
//! best, and with the vehicle within five spacings of the best reading (a descent still under
//! way, whose progress noise may hide, has left it far behind), it flies an outward Archimedean spiral around the point of the best reading (by its
//! own dead reckoning), `spacing_km` between turns and between waypoints, until a reading falls
//! below half the best it entered with; then it hands back to the descent, which starts a fresh
//! fit there. The env ends the episode when the vehicle passes the goal, so the spiral only
//! has to pass within the goal region.
//!
//! `baselines.parallel_search_found` is the share of the entry best a reading must fall below
//! to end the spiral (0.5, the default, is "half"; docs/baselines.md says what 1.0 gives).
//!
//! `baselines.parallel_search_jump_km`, if positive, replaces the spiral by a jump: the vehicle
//! flies that far from the best reading, each stall in a new direction (the arrival heading
//! turned by the golden angle once more each time), and descends afresh from there whatever F
//! reads (a reading below `parallel_search_found` of the best on the way ends the jump early).
//! Around a trap most of the ground descends to the goal (`geonav field basins`), so a fresh
//! descent from a few kilometres away is a better bet than waiting for a reading below the
//! trap's.
//!
//! "F as read" is the mean of the last `window` readings, at the mean of their dead-reckoned
//! places (`baselines.parallel_search_window`; 1, the default, is each reading itself). A
//! window keeps a noisy sensor's lucky low reading from setting a best that the descent then
//! seems unable to beat.
//!
//! `baselines.parallel_search_jump_from = "best"` starts every jump from the lowest F read so
//! far in the episode instead of from the trap that stalled (monotonic basin hopping: a descent
//! that ends in a worse trap than one already seen is abandoned, and the vehicle flies back
//! past the best one), the directions turning by the golden angle about the first jump's, so
//! that the jumps from one place spread around it. `"episode"` does the same from the lowest F
//! read in the episode by this search or by the stages of a chain (`A>B`) before it, which each
//! stage hands on as it hands over ([`StallSearch::take_over`], [`StallSearch::handed_on`]):
//! without it a chain's last stage starts its basin hopping from its own first reading, however
//! much lower an earlier stage read. `baselines.parallel_search_jump_on_take_over` makes a
//! search that takes over in a chain jump at its first reading ([`StallSearch::jump_at_once`]):
//! the stage before it has just stalled there.
//!
//! Two keys gate the stall test by the sensor's noise that the launch calibration measured (its
//! B_H spread): above `baselines.parallel_search_stall_at_once_above_nt` it finds a stall at the
//! first reading it watches (a chain passes the stage by), above
//! `baselines.parallel_search_stall_never_above_nt` it never finds one (the stage flies on).

use std::collections::VecDeque;

use geonav_common::NavEnv;
use geonav_common::config::{BaselinesConfig, JumpFrom};
use geonav_common::geo::wrap_angle;
use geonav_common::policy::HandedOver;

/// A reading must fall below this share of the best to count as progress.
const PROGRESS: f64 = 0.9;
/// A reading below this share of the best the spiral entered with ends the search, unless
/// `baselines.parallel_search_found` says otherwise.
const FOUND: f64 = 0.5;
/// A stall is within this many spacings of the best reading.
const STALL_RADIUS: f64 = 5.0;
/// The turn between one jump's direction and the next, radians: the golden angle, so that the
/// directions spread around the circle without repeating.
const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// What the controller should do at this reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SearchAdvice {
    /// Go on descending.
    Descend,
    /// Descend again from here, on a fresh fit (the search found lower F).
    Restart,
    /// Fly this turn (radians, within the yaw limit) and step (km): the spiral.
    Fly { yaw: f64, step_km: f64 },
}

/// The stall detector, the dead reckoning and the spiral.
#[derive(Clone, Debug)]
pub struct StallSearch {
    settings: Settings,
    /// Jumps flown this episode.
    jumps: u32,
    /// The first jump's direction, radians (`JumpFrom::Best`: the later ones turn about it).
    jump_base: Option<f64>,
    /// The lowest F this search has read this episode and where.
    episode_best: (f64, [f64; 2]),
    /// The lowest F the stages of a chain before this search read, and where (this search's
    /// frame).
    handed: (f64, [f64; 2]),
    /// The next reading jumps, whatever the stall test says.
    jump_next: bool,
    /// Where the jump under way ends, and the best F it began with.
    jump: Option<([f64; 2], f64)>,
    /// The last `window` readings' F and dead-reckoned places, oldest first.
    recent: VecDeque<(f64, [f64; 2])>,
    /// Dead-reckoned position since the start, km east and north.
    position: [f64; 2],
    best_f: f64,
    best_at: [f64; 2],
    /// Readings since F last fell below `PROGRESS` of its best.
    since_progress: u32,
    /// The stall test now: `Settings::stall_steps`, or shorter by the episode's launch spread
    /// ([`Self::watch`]).
    stall_steps: u32,
    /// Whether the last reading was farther from the goal's field than `stall_within_nt`.
    far: bool,
    /// Whether the launch spread is above `stall_never_above_nt`: no stall this episode.
    never: bool,
    /// Whether no reading has been watched yet since the last reset.
    first_reading: bool,
    /// The next reading is a stall, whatever F does (`stall_at_once_above_nt`).
    stall_next: bool,
    spiral: Option<Spiral>,
}

/// What a [`StallSearch`] keeps from one episode to the next.
#[derive(Clone, Copy, Debug)]
struct Settings {
    stall_steps: u32,
    /// nT-steps of the stall test by the launch spread (0: off).
    stall_nt_steps: f64,
    /// The shortest stall test the launch spread makes (at least 1).
    stall_min_steps: u32,
    /// The stall test counts only within this many nT of the goal's field (0: everywhere).
    stall_within_nt: f64,
    /// Above this launch B_H spread (nT) the first reading watched is a stall (0: off).
    stall_at_once_above_nt: f64,
    /// Above this launch B_H spread (nT) nothing is a stall (0: off).
    stall_never_above_nt: f64,
    spacing_km: f64,
    /// Readings F as read is the mean of (at least 1).
    window: usize,
    /// A reading below this share of the spiral's entry best ends it.
    found: f64,
    /// The jump's length, km (0: the spiral instead).
    jump_km: f64,
    /// Where the jumps start.
    jump_from: JumpFrom,
    /// Whether [`StallSearch::jump_at_once`] makes the next reading jump.
    jump_on_take_over: bool,
}

/// An outward spiral `r = spacing * theta / 2 pi` around `centre`.
#[derive(Clone, Copy, Debug)]
struct Spiral {
    centre: [f64; 2],
    theta: f64,
    /// The best F when the search began.
    entry_best: f64,
}

impl Spiral {
    fn waypoint(&self, spacing_km: f64) -> [f64; 2] {
        let r = spacing_km * self.theta / std::f64::consts::TAU;
        [self.centre[0] + r * self.theta.cos(), self.centre[1] + r * self.theta.sin()]
    }

    /// The next waypoint, about `spacing_km` further along the spiral.
    fn advance(&mut self, spacing_km: f64) {
        let r = spacing_km * self.theta / std::f64::consts::TAU;
        self.theta += spacing_km / r.max(spacing_km);
    }
}

impl StallSearch {
    /// The search of `baselines.parallel_search_*`.
    pub fn from_config(cfg: &BaselinesConfig) -> Self {
        Self::new(cfg.parallel_search_stall_steps, cfg.parallel_search_spacing_km, cfg.parallel_search_window as usize)
            .ending(cfg.parallel_search_found)
            .jumping(cfg.parallel_search_jump_km)
            .jumping_from(cfg.parallel_search_jump_from)
            .jumping_on_take_over(cfg.parallel_search_jump_on_take_over)
            .stalling_by_noise(cfg.parallel_search_stall_nt_steps, cfg.parallel_search_stall_min_steps)
            .stalling_within(cfg.parallel_search_stall_within_nt)
            .gated_by_noise(cfg.parallel_search_stall_at_once_above_nt, cfg.parallel_search_stall_never_above_nt)
    }

    /// This search, its stall test finding a stall at its first reading when the launch
    /// calibration's B_H spread is above `at_once_nt`, and none when it is above `never_nt`
    /// (0: off).
    pub fn gated_by_noise(mut self, at_once_nt: f64, never_nt: f64) -> Self {
        self.settings.stall_at_once_above_nt = at_once_nt;
        self.settings.stall_never_above_nt = never_nt;
        self
    }

    /// Whether a launch calibration's `spread` has a B_H spread above `nt` (0: off).
    fn spread_above(spread: Option<[f64; 3]>, nt: f64) -> bool {
        matches!(spread, Some([_, _, bh_nt]) if nt > 0.0 && bh_nt > nt)
    }

    /// This search, its stall test counting only while the field read is within `nt` of the
    /// goal's (0: everywhere).
    pub fn stalling_within(mut self, nt: f64) -> Self {
        self.settings.stall_within_nt = nt;
        self
    }

    /// This search, its stall test `nt_steps` over the launch calibration's B_H spread (nT)
    /// steps, at least `min_steps` (and 1) and at most the configured one (`nt_steps` 0: the
    /// configured one always).
    pub fn stalling_by_noise(mut self, nt_steps: f64, min_steps: u32) -> Self {
        self.settings.stall_nt_steps = nt_steps;
        self.settings.stall_min_steps = min_steps.clamp(1, self.settings.stall_steps.max(1));
        self
    }

    /// The stall test for an episode whose launch calibration read a B_H spread of `bh_nt`.
    fn stall_steps_for(settings: &Settings, spread: Option<[f64; 3]>) -> u32 {
        match spread {
            Some([_, _, bh_nt]) if settings.stall_nt_steps > 0.0 && bh_nt > 0.0 => {
                ((settings.stall_nt_steps / bh_nt).round().min(f64::from(settings.stall_steps)) as u32).max(settings.stall_min_steps)
            }
            _ => settings.stall_steps,
        }
    }

    /// This search, jumping at once as it takes over in a chain if `on` (with a jump length).
    pub fn jumping_on_take_over(mut self, on: bool) -> Self {
        self.settings.jump_on_take_over = on;
        self
    }

    /// This search, its jumps starting from `from`.
    pub fn jumping_from(mut self, from: JumpFrom) -> Self {
        self.settings.jump_from = from;
        self
    }

    /// This search, its spirals ended by a reading below `found` of the entry best.
    pub fn ending(mut self, found: f64) -> Self {
        self.settings.found = found;
        self
    }

    /// This search, jumping `jump_km` from a stall instead of a spiral (0: the spiral).
    pub fn jumping(mut self, jump_km: f64) -> Self {
        self.settings.jump_km = jump_km;
        self
    }

    /// A search that reads F as the mean of the last `window` readings (at least 1).
    pub fn new(stall_steps: u32, spacing_km: f64, window: usize) -> Self {
        let window = window.max(1);
        Self::afresh(Settings {
            stall_steps,
            stall_nt_steps: 0.0,
            stall_min_steps: 1,
            stall_within_nt: 0.0,
            stall_at_once_above_nt: 0.0,
            stall_never_above_nt: 0.0,
            spacing_km,
            window,
            found: FOUND,
            jump_km: 0.0,
            jump_from: JumpFrom::Trap,
            jump_on_take_over: false,
        })
    }

    /// A search of `settings` at an episode's start.
    fn afresh(settings: Settings) -> Self {
        Self {
            settings,
            jumps: 0,
            jump_base: None,
            episode_best: (f64::INFINITY, [0.0; 2]),
            handed: (f64::INFINITY, [0.0; 2]),
            jump_next: false,
            jump: None,
            recent: VecDeque::with_capacity(settings.window),
            position: [0.0; 2],
            best_f: f64::INFINITY,
            best_at: [0.0; 2],
            since_progress: 0,
            stall_steps: settings.stall_steps,
            far: false,
            never: false,
            first_reading: true,
            stall_next: false,
            spiral: None,
        }
    }

    /// Forgets the episode.
    pub fn reset(&mut self) {
        *self = Self::afresh(self.settings);
    }

    /// The mean of the window's readings and of their places (each reading itself, to the bit,
    /// for a window of one).
    fn smoothed(&mut self, f: f64) -> (f64, [f64; 2]) {
        if self.recent.len() == self.settings.window {
            self.recent.pop_front();
        }
        self.recent.push_back((f, self.position));
        let n = self.recent.len() as f64;
        let (sum_f, sum_at) = self.recent.iter().fold((0.0, [0.0; 2]), |(s, a), (f, at)| (s + f, [a[0] + at[0], a[1] + at[1]]));
        (sum_f / n, [sum_at[0] / n, sum_at[1] / n])
    }

    /// What the stages before this one in a chain read: kept if lower than what earlier
    /// hand-overs told.
    pub fn take_over(&mut self, handed: HandedOver) {
        if handed.lowest_f < self.handed.0 {
            let [east, north] = handed.lowest_at_km;
            self.handed = (handed.lowest_f, [self.position[0] + east, self.position[1] + north]);
        }
    }

    /// Called as this search's policy takes over in a chain: with
    /// `parallel_search_jump_on_take_over` and a jump length, the next reading jumps.
    pub fn jump_at_once(&mut self) {
        self.jump_next = self.settings.jump_on_take_over && self.settings.jump_km > 0.0;
    }

    /// The lowest F read so far in the episode, by this search or before it as handed over, and
    /// where from the vehicle now: what a chain tells the stage that takes over from here.
    pub fn handed_on(&self) -> HandedOver {
        let (lowest_f, at) = self.lowest();
        HandedOver { lowest_f, lowest_at_km: [at[0] - self.position[0], at[1] - self.position[1]] }
    }

    /// The lower of this search's lowest F and the handed one, and where.
    fn lowest(&self) -> (f64, [f64; 2]) {
        if self.handed.0 < self.episode_best.0 { self.handed } else { self.episode_best }
    }

    /// Whether the spiral or a jump is being flown.
    pub fn searching(&self) -> bool {
        self.spiral.is_some() || self.jump.is_some()
    }

    /// The vehicle flew `km` along `heading` (radians from east, counter-clockwise).
    pub fn moved(&mut self, heading: f64, km: f64) {
        self.position[0] += km * heading.cos();
        self.position[1] += km * heading.sin();
    }

    /// The env's reading as the search sees it: at an episode's first reading it starts afresh,
    /// at every later one the vehicle has flown `commanded_km` along the heading it has now;
    /// then [`Self::observe`] of F as read.
    pub fn watch(&mut self, env: &NavEnv, commanded_km: f64) -> SearchAdvice {
        let m = env.measurement();
        if m.steps == 0 {
            self.reset();
        } else {
            self.moved(m.heading, commanded_km);
        }
        // Set at every reading: a stage that takes over mid-episode watches from there on.
        self.stall_steps = Self::stall_steps_for(&self.settings, m.launch_spread);
        self.far = self.settings.stall_within_nt > 0.0 && m.objective.field_distance_nt(m.values) > self.settings.stall_within_nt;
        self.never = Self::spread_above(m.launch_spread, self.settings.stall_never_above_nt);
        if std::mem::take(&mut self.first_reading) && Self::spread_above(m.launch_spread, self.settings.stall_at_once_above_nt) {
            self.stall_next = true;
        }
        self.observe(m.objective.value(m.values), m.heading, env.spec().max_yaw)
    }

    /// F as read now, with the vehicle's `heading` and its largest turn `max_yaw`.
    pub fn observe(&mut self, reading: f64, heading: f64, max_yaw: f64) -> SearchAdvice {
        let (f, at) = self.smoothed(reading);
        if f < self.episode_best.0 {
            self.episode_best = (f, at);
        }
        if let Some((target, entry_best)) = self.jump {
            let arrived = (target[0] - self.position[0]).hypot(target[1] - self.position[1]) < 0.5;
            if arrived || f < self.settings.found * entry_best {
                self.jump = None;
                (self.best_f, self.best_at, self.since_progress) = (f, at, 0);
                return SearchAdvice::Restart;
            }
            return Self::toward(target, self.position, heading, max_yaw);
        }
        if let Some(spiral) = &self.spiral {
            if f < self.settings.found * spiral.entry_best {
                self.spiral = None;
                (self.best_f, self.best_at, self.since_progress) = (f, at, 0);
                return SearchAdvice::Restart;
            }
            return self.fly(heading, max_yaw);
        }
        if f < PROGRESS * self.best_f {
            self.since_progress = 0;
        } else {
            self.since_progress += 1;
        }
        if f < self.best_f {
            (self.best_f, self.best_at) = (f, at);
        }
        if self.far {
            self.since_progress = 0;
        }
        // A stall is also a place: a descent still under way (whose progress the noise may
        // hide) has left its best reading far behind.
        let near_best =
            (self.position[0] - self.best_at[0]).hypot(self.position[1] - self.best_at[1]) < STALL_RADIUS * self.settings.spacing_km;
        // `jump_at_once` sets it only for a search that jumps.
        let jump_now = std::mem::take(&mut self.jump_next);
        let stall_now = std::mem::take(&mut self.stall_next);
        if self.never || (!jump_now && !stall_now && (self.since_progress < self.stall_steps || !near_best)) {
            return SearchAdvice::Descend;
        }
        self.since_progress = 0;
        if self.settings.jump_km > 0.0 {
            self.jumps += 1;
            let turn = self.jumps as f64 * GOLDEN_ANGLE;
            let ((origin_f, origin), direction) = match self.settings.jump_from {
                JumpFrom::Trap => ((self.best_f, self.best_at), heading + turn),
                JumpFrom::Best => (self.episode_best, *self.jump_base.get_or_insert(heading) + turn),
                JumpFrom::Episode => (self.lowest(), *self.jump_base.get_or_insert(heading) + turn),
            };
            let target = [origin[0] + self.settings.jump_km * direction.cos(), origin[1] + self.settings.jump_km * direction.sin()];
            self.jump = Some((target, origin_f));
            return Self::toward(target, self.position, heading, max_yaw);
        }
        self.spiral = Some(Spiral { centre: self.best_at, theta: 0.0, entry_best: self.best_f });
        self.fly(heading, max_yaw)
    }

    /// Toward `target` from `position`: turning in place while it lies beyond the yaw limit.
    fn toward(target: [f64; 2], position: [f64; 2], heading: f64, max_yaw: f64) -> SearchAdvice {
        let (dx, dy) = (target[0] - position[0], target[1] - position[1]);
        let yaw = wrap_angle(dy.atan2(dx) - heading);
        if yaw.abs() > max_yaw {
            SearchAdvice::Fly { yaw: yaw.signum() * max_yaw, step_km: 0.0 }
        } else {
            SearchAdvice::Fly { yaw, step_km: dx.hypot(dy) }
        }
    }

    /// Toward the spiral's next waypoint not yet reached: turning in place while it lies beyond
    /// the yaw limit.
    fn fly(&mut self, heading: f64, max_yaw: f64) -> SearchAdvice {
        let spacing = self.settings.spacing_km;
        let spiral = self.spiral.as_mut().expect("flying a spiral");
        let (dx, dy) = loop {
            let w = spiral.waypoint(spacing);
            let (dx, dy) = (w[0] - self.position[0], w[1] - self.position[1]);
            if dx.hypot(dy) > 0.5 * spacing {
                break (dx, dy);
            }
            spiral.advance(spacing);
        };
        Self::toward([self.position[0] + dx, self.position[1] + dy], self.position, heading, max_yaw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_noisy_launch_shortens_the_stall_test_only_when_asked() {
        let spread = |bh_nt: f64| Some([0.01, 0.01, bh_nt]);
        let off = StallSearch::new(25, 2.0, 1).settings;
        assert_eq!(StallSearch::stall_steps_for(&off, spread(5.0)), 25, "off by default");
        let on = StallSearch::new(25, 2.0, 1).stalling_by_noise(25.0, 1).settings;
        assert_eq!(StallSearch::stall_steps_for(&on, spread(5.0)), 5);
        assert_eq!(StallSearch::stall_steps_for(&on, spread(15.0)), 2);
        assert_eq!(StallSearch::stall_steps_for(&on, spread(500.0)), 1, "one step at least");
        assert_eq!(StallSearch::stall_steps_for(&on, spread(0.5)), 25, "never longer than configured");
        assert_eq!(StallSearch::stall_steps_for(&on, None), 25, "no calibration, no change");
        // With a shortest test, a quiet sensor waits the longest and a noisy one the shortest.
        let floored = StallSearch::new(35, 2.0, 1).stalling_by_noise(100.0, 25).settings;
        assert_eq!(StallSearch::stall_steps_for(&floored, spread(1.0)), 35);
        assert_eq!(StallSearch::stall_steps_for(&floored, spread(3.5)), 29);
        assert_eq!(StallSearch::stall_steps_for(&floored, spread(5.0)), 25);
        assert_eq!(StallSearch::stall_steps_for(&floored, spread(15.0)), 25);
        assert_eq!(StallSearch::stall_steps_for(&floored, None), 35, "no calibration, no change");
        // The shorter test stalls a flat F as soon as it says.
        let mut s = StallSearch::new(25, 2.0, 1).stalling_by_noise(25.0, 1);
        s.stall_steps = StallSearch::stall_steps_for(&s.settings, spread(5.0));
        let advice: Vec<_> = (0..7).map(|_| s.observe(100.0, 0.0, 0.5)).collect();
        assert!(advice[..5].iter().all(|a| *a == SearchAdvice::Descend), "{advice:?}");
        assert!(advice[5..].iter().any(|a| *a != SearchAdvice::Descend), "{advice:?}");
    }

    #[test]
    fn far_from_the_goal_a_flat_f_does_not_stall_and_the_count_starts_again_within_reach() {
        let mut s = StallSearch::new(3, 2.0, 1).stalling_within(500.0);
        s.far = true;
        for _ in 0..20 {
            assert_eq!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Descend, "held while far");
        }
        s.far = false;
        // Within reach the count starts from zero: the third reading without progress stalls.
        let advice: Vec<_> = (0..3).map(|_| s.observe(1.0, 0.0, 1.0)).collect();
        assert!(advice[..2].iter().all(|a| *a == SearchAdvice::Descend), "a full test within reach: {advice:?}");
        assert_ne!(advice[2], SearchAdvice::Descend, "then the stall: {advice:?}");
    }

    #[test]
    fn a_falling_f_is_left_to_the_descent() {
        let mut s = StallSearch::new(3, 2.0, 1);
        for k in 0..20 {
            assert_eq!(s.observe(100.0 * 0.8f64.powi(k), 0.0, 1.0), SearchAdvice::Descend);
            s.moved(0.0, 1.0);
        }
        assert!(!s.searching());
    }

    #[test]
    fn a_stall_starts_a_spiral_around_the_best_point_that_grows_by_its_spacing_a_turn() {
        let (spacing, max_yaw) = (2.0, std::f64::consts::PI);
        let mut s = StallSearch::new(3, spacing, 1);
        // Best F at (5, 0), then F stays high: the third reading without progress starts it.
        s.moved(0.0, 5.0);
        assert_eq!(s.observe(1.0, 0.0, max_yaw), SearchAdvice::Descend);
        s.moved(0.0, 1.0);
        assert_eq!(s.observe(1.0, 0.0, max_yaw), SearchAdvice::Descend);
        assert_eq!(s.observe(1.0, 0.0, max_yaw), SearchAdvice::Descend);
        // Fly it, always as advised, for a while: every point stays within the spiral's reach
        // and the path circles the best point at a growing distance.
        let mut heading = 0.0;
        let mut radii = Vec::new();
        for _ in 0..200 {
            let SearchAdvice::Fly { yaw, step_km } = s.observe(1.0, heading, max_yaw) else { panic!("searching") };
            heading = wrap_angle(heading + yaw);
            s.moved(heading, step_km);
            radii.push((s.position[0] - 5.0).hypot(s.position[1]));
        }
        let (early, late) = (radii[..20].iter().cloned().fold(0.0, f64::max), radii[180..].iter().cloned().fold(0.0, f64::max));
        assert!(early < 8.0 && late > 3.0 * early, "radii {early:.1} then {late:.1} km");
        // The last turn of the spiral lies within one spacing of the next.
        let total_turns = radii.last().unwrap() / spacing;
        assert!(total_turns > 4.0, "{total_turns} turns");
    }

    #[test]
    fn a_window_keeps_one_lucky_low_reading_from_stalling_a_descent() {
        // F falls 15% a reading, each reading progress, but the third reads 0.3 of its true
        // value (noise). Read one by one, that reading is a best the descent needs eight more
        // readings to beat by 10%: a stall of five. Averaged over four, it never waits over two.
        let f = |k: i32| 100.0 * 0.85f64.powi(k) * if k == 2 { 0.3 } else { 1.0 };
        let stalls = |window: usize| {
            let mut s = StallSearch::new(5, 2.0, window);
            (0..40).any(|k| {
                let advice = s.observe(f(k), 0.0, 1.0);
                s.moved(0.0, 0.1);
                advice != SearchAdvice::Descend
            })
        };
        assert!(stalls(1), "read one by one, the lucky reading stalls the descent");
        assert!(!stalls(4), "over four readings, it does not");
    }

    #[test]
    fn a_window_of_one_is_each_reading_itself() {
        let mut s = StallSearch::new(3, 2.0, 1);
        for k in 0..10 {
            s.moved(0.3, 0.7);
            let reading = 1.0 / (k as f64 + 0.37);
            assert_eq!(s.smoothed(reading), (reading, s.position), "reading {k}");
        }
    }

    #[test]
    fn a_reading_below_half_the_best_ends_the_search() {
        let mut s = StallSearch::new(1, 2.0, 1);
        assert_eq!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Descend);
        assert!(matches!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Fly { .. }));
        assert!(matches!(s.observe(0.6, 0.0, 1.0), SearchAdvice::Fly { .. }), "0.6 of the best is not yet found");
        assert_eq!(s.observe(0.4, 0.0, 1.0), SearchAdvice::Restart);
        assert!(!s.searching());
        assert_eq!(s.observe(0.3, 0.0, 1.0), SearchAdvice::Descend);
    }

    #[test]
    fn found_sets_the_share_of_the_entry_best_that_ends_the_search() {
        let mut s = StallSearch::new(1, 2.0, 1).ending(1.0);
        assert_eq!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Descend);
        assert!(matches!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Fly { .. }));
        assert!(matches!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Fly { .. }), "the entry best itself is not below it");
        assert_eq!(s.observe(0.95, 0.0, 1.0), SearchAdvice::Restart, "below the entry best ends it");
        s.reset();
        assert_eq!(s.settings.found, 1.0, "a reset keeps the setting");
    }

    #[test]
    fn a_jump_flies_its_length_from_the_best_reading_then_descends_afresh_in_a_new_direction_each_time() {
        let jump = 20.0;
        let mut s = StallSearch::new(2, 6.0, 1).jumping(jump);
        let mut heading = 0.0;
        let mut landings = Vec::new();
        for _ in 0..3 {
            // A stall where the descent is: F stays put.
            let (from, to) = stall_and_jump(&mut s, 1.0, &mut heading);
            let landed = [to[0] - from[0], to[1] - from[1]];
            assert!((landed[0].hypot(landed[1]) - jump).abs() < 0.5, "landed {landed:?} from the best reading");
            landings.push(landed[1].atan2(landed[0]));
        }
        let apart = |a: f64, b: f64| wrap_angle(a - b).abs();
        assert!(apart(landings[0], landings[1]) > 0.5 && apart(landings[1], landings[2]) > 0.5, "new directions: {landings:?}");
    }

    #[test]
    fn a_low_reading_on_the_way_ends_a_jump_early() {
        let mut s = StallSearch::new(1, 6.0, 1).jumping(20.0);
        assert_eq!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Descend);
        assert!(matches!(s.observe(1.0, 0.0, 1.0), SearchAdvice::Fly { .. }));
        s.moved(0.0, 5.0);
        assert_eq!(s.observe(0.4, 0.0, 1.0), SearchAdvice::Restart, "below half the best it left");
        assert!(!s.searching());
    }

    /// Stalls at a reading of `f` where the vehicle is, then flies the jump as advised (F high
    /// all the way, so only arriving ends it): the stalled descent's best point and where the
    /// jump landed.
    fn stall_and_jump(s: &mut StallSearch, f: f64, heading: &mut f64) -> ([f64; 2], [f64; 2]) {
        let mut advice = SearchAdvice::Descend;
        while advice == SearchAdvice::Descend {
            advice = s.observe(f, *heading, std::f64::consts::PI);
        }
        let from = s.best_at;
        let mut steps = 0;
        while let SearchAdvice::Fly { yaw, step_km } = advice {
            *heading = wrap_angle(*heading + yaw);
            s.moved(*heading, step_km.min(8.0));
            advice = s.observe(f.max(1.0), *heading, std::f64::consts::PI);
            steps += 1;
            assert!(steps < 20, "the jump ends");
        }
        assert_eq!(advice, SearchAdvice::Restart);
        (from, s.position)
    }

    #[test]
    fn jumps_from_the_episode_start_where_a_stage_before_read_lowest() {
        let jump = 20.0;
        // An earlier stage read F = 0.5 ten km west and five north of where this search takes
        // over; this search reads 1 and stalls where it is.
        let handed = HandedOver { lowest_f: 0.5, lowest_at_km: [-10.0, 5.0] };
        for (from, origin) in [(JumpFrom::Best, [0.0, 0.0]), (JumpFrom::Episode, [-10.0, 5.0])] {
            let mut s = StallSearch::new(2, 6.0, 1).jumping(jump).jumping_from(from);
            s.take_over(handed);
            let (_, landed) = stall_and_jump(&mut s, 1.0, &mut 0.0);
            let from_origin = (landed[0] - origin[0]).hypot(landed[1] - origin[1]);
            assert!((from_origin - jump).abs() < 0.5, "{from:?}: landed {from_origin:.1} km from {origin:?}");
        }
    }

    #[test]
    fn taking_over_jumps_at_the_first_reading_only_when_asked_and_with_a_jump() {
        let handed = HandedOver { lowest_f: 0.5, lowest_at_km: [-10.0, 5.0] };
        for (on, jump_km, jumps) in [(false, 20.0, false), (true, 20.0, true), (true, 0.0, false)] {
            let mut s = StallSearch::new(15, 6.0, 1).jumping(jump_km).jumping_from(JumpFrom::Episode).jumping_on_take_over(on);
            s.take_over(handed);
            s.jump_at_once();
            let advice = s.observe(1.0, 0.0, std::f64::consts::PI);
            assert_eq!(matches!(advice, SearchAdvice::Fly { .. }), jumps, "asked {on}, jump {jump_km} km: {advice:?}");
            if jumps {
                // Toward a point 20 km from the handed lowest reading, which is 11.2 km away.
                let SearchAdvice::Fly { step_km, .. } = advice else { unreachable!() };
                assert!((20.0 - 11.2..=20.0 + 11.2).contains(&step_km), "{step_km} km");
                // And only once: flown to its end, the jump hands back to a descent, which waits
                // out its stall test again.
                let (mut advice, mut heading) = (advice, 0.0);
                while let SearchAdvice::Fly { yaw, step_km } = advice {
                    heading = wrap_angle(heading + yaw);
                    s.moved(heading, step_km);
                    advice = s.observe(1.0, heading, std::f64::consts::PI);
                }
                assert_eq!(advice, SearchAdvice::Restart);
                assert_eq!(s.observe(1.0, heading, std::f64::consts::PI), SearchAdvice::Descend);
            }
        }
    }

    #[test]
    fn hands_on_the_lowest_reading_so_far_from_where_the_vehicle_is_now() {
        let close = |h: HandedOver, f: f64, at: [f64; 2]| {
            h.lowest_f == f && (h.lowest_at_km[0] - at[0]).abs() < 1e-9 && (h.lowest_at_km[1] - at[1]).abs() < 1e-9
        };
        let mut s = StallSearch::new(5, 6.0, 1);
        s.take_over(HandedOver { lowest_f: 0.5, lowest_at_km: [-10.0, 0.0] });
        s.take_over(HandedOver { lowest_f: 0.9, lowest_at_km: [3.0, 3.0] });
        s.observe(0.7, 0.0, 1.0);
        s.moved(std::f64::consts::FRAC_PI_2, 4.0);
        let h = s.handed_on();
        assert!(close(h, 0.5, [-10.0, -4.0]), "the lowest handed, not the higher one nor its own: {h:?}");
        s.observe(0.2, 0.0, 1.0);
        s.moved(0.0, 1.0);
        let h = s.handed_on();
        assert!(close(h, 0.2, [-1.0, 0.0]), "its own reading, once lower: {h:?}");
        s.reset();
        assert_eq!(s.handed_on().lowest_f, f64::INFINITY, "a new episode forgets");
    }

    #[test]
    fn jumps_from_the_best_start_where_f_was_lowest_not_at_a_worse_trap() {
        let jump = 20.0;
        let mut heading = 0.0;
        for (from, want_origin) in [(JumpFrom::Trap, None), (JumpFrom::Best, Some([0.0, 0.0]))] {
            let mut s = StallSearch::new(2, 6.0, 1).jumping(jump).jumping_from(from);
            // The first trap, at the start, F = 1; the jump lands 20 km away, where the next
            // descent stalls in a worse trap (F = 3).
            let (_, first) = stall_and_jump(&mut s, 1.0, &mut heading);
            assert!((first[0].hypot(first[1]) - jump).abs() < 0.5, "{from:?}: landed at {first:?}");
            let (_, second) = stall_and_jump(&mut s, 3.0, &mut heading);
            let origin = want_origin.unwrap_or(first);
            let from_origin = (second[0] - origin[0]).hypot(second[1] - origin[1]);
            assert!((from_origin - jump).abs() < 0.5, "{from:?}: the second jump landed {from_origin:.1} km from {origin:?}");
            if from == JumpFrom::Best {
                // Both jumps from the same place, in directions the golden angle apart.
                let turn = wrap_angle(second[1].atan2(second[0]) - first[1].atan2(first[0])).abs();
                assert!((turn - GOLDEN_ANGLE).abs() < 0.05, "turned {turn}");
            }
        }
    }
}
