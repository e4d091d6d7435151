//! A linear field for unit tests: D, I and B_H each a plane over km east and north of the
//! origin, with gradients of the size the map has (thousandths of a degree and a few nT per km).

use crate::grid::Gradient;

/// The field's gradients, per km [east, north], for [D deg, I deg, B_H nT].
pub const GRADIENT: Gradient = [[0.004, -0.002], [0.001, 0.012], [-1.5, 6.0]];

/// [D, I, B_H] at `p`, km [east, north] of the origin.
pub fn at(p: [f64; 2]) -> [f64; 3] {
    let origin = [0.5, -45.0, 30_000.0];
    std::array::from_fn(|i| origin[i] + GRADIENT[i][0] * p[0] + GRADIENT[i][1] * p[1])
}
