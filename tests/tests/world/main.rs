//! The geomagnetic world end to end: grid against the model, the env's contract, the oracle on
//! every suite. One test binary, a module per topic.

mod disturbed;
mod env;
mod grid;
mod ideal_world;
mod oracle;
mod zeta;
