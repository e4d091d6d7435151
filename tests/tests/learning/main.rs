//! Learning tests: shortened versions of the benchmarks, asserting outcomes (a return, a
//! success rate), not only that nothing crashed.

mod navigation;
mod pendulum;
mod residual;
mod watched;
