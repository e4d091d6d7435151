//! A watcher of the serial training loop: told of every validation evaluation and every
//! progress row, it may stop the run. Sweeps use it to prune a trial (Optuna's pruner, fed
//! by `geonav.train`'s callback), and the Python front end to stop on Ctrl-C. A run that is
//! told to stop writes a checkpoint first, so it can be resumed like any other.

use crate::evaluation::Evaluation;

/// What the loop does after a watcher has seen something.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    Continue,
    /// Stop after a checkpoint of this step.
    Stop,
}

/// What the serial loop reports while it runs.
pub trait TrainWatch {
    /// A validation evaluation at `e.env_steps` (on `train.eval_every`'s schedule), the same
    /// numbers as the `eval/sr` and `eval/spl` columns of `progress.csv`.
    fn evaluated(&mut self, e: &Evaluation) -> Next;

    /// A row of `progress.csv` was written at `env_steps` (every `train.log_every` steps).
    fn logged(&mut self, _env_steps: u64) -> Next {
        Next::Continue
    }
}

/// The watcher that never stops a run.
pub struct Unwatched;

impl TrainWatch for Unwatched {
    fn evaluated(&mut self, _e: &Evaluation) -> Next {
        Next::Continue
    }
}

impl<F: FnMut(&Evaluation) -> Next> TrainWatch for F {
    fn evaluated(&mut self, e: &Evaluation) -> Next {
        self(e)
    }
}
