//! What a map-free method faces around a task's goal: the landscape of the referee's F (the
//! static field of the grid's cells against the surveyed goal, as the env judges success) on
//! the cells within a radius of the goal (`geonav field basins`).
//!
//! For one task it counts, on the grid's own cells:
//! - the **success cells** (F < zeta, where an episode ends in success), and how many separate
//!   islands (8-connected) they make;
//! - the **traps**: local minima of F outside every island (no neighbour lower), with F below
//!   `trap_factor` times zeta: where a descent of F stops short of success;
//! - the **descent area**: the cells from which a steepest descent over the cells (each cell to
//!   its lowest neighbour while that is lower) reaches a success cell. It is the ground a
//!   searching method must land a descent in.
//!
//! Areas are in km², a cell counting as `cell_deg` squared, shrunk east-west by the cosine of
//! the goal's latitude. It reads the map, on purpose: it measures the world, not a method.

use std::collections::VecDeque;

use crate::geo::{LonLat, distance_km};
use crate::grid::{CellIndex, Grid};
use crate::metrics::Distribution;
use crate::objective::Objective;
use crate::task::Task;

/// One task's landscape of F within the radius.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BasinCensus {
    /// Start-goal distance, km.
    pub straight_km: f64,
    /// Cells within the radius.
    pub cells: usize,
    /// Area of one cell, km².
    pub cell_km2: f64,
    /// Cells with F < zeta.
    pub success_cells: usize,
    /// Separate islands of success cells.
    pub success_islands: usize,
    /// Success cells of the island holding the goal's cell.
    pub goal_island_cells: usize,
    /// Local minima of F outside the islands with F < `trap_factor` zeta.
    pub traps: usize,
    /// Cells whose steepest descent reaches a success cell.
    pub descent_cells: usize,
}

/// A suite's censuses, each quantity's spread over the tasks.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BasinSummary {
    pub tasks: usize,
    pub radius_km: f64,
    /// Traps are minima with F below this many times zeta.
    pub trap_factor: f64,
    /// Area with F < zeta, km².
    pub success_km2: Distribution,
    /// Area of the goal's own island, km².
    pub goal_island_km2: Distribution,
    /// Separate islands of F < zeta.
    pub success_islands: Distribution,
    /// Traps within the radius.
    pub traps: Distribution,
    /// Area a steepest descent succeeds from, km².
    pub descent_km2: Distribution,
    /// That area's share of the disc within the radius.
    pub descent_share: Distribution,
}

impl BasinSummary {
    pub fn of(censuses: &[BasinCensus], radius_km: f64, trap_factor: f64) -> Self {
        let spread = |g: &dyn Fn(&BasinCensus) -> f64| Distribution::of(&censuses.iter().map(g).collect::<Vec<_>>());
        Self {
            tasks: censuses.len(),
            radius_km,
            trap_factor,
            success_km2: spread(&|c| c.success_cells as f64 * c.cell_km2),
            goal_island_km2: spread(&|c| c.goal_island_cells as f64 * c.cell_km2),
            success_islands: spread(&|c| c.success_islands as f64),
            traps: spread(&|c| c.traps as f64),
            descent_km2: spread(&|c| c.descent_cells as f64 * c.cell_km2),
            descent_share: spread(&|c| c.descent_cells as f64 / c.cells.max(1) as f64),
        }
    }
}

/// The 8 neighbours' offsets.
const NEIGHBOURS: [(i64, i64); 8] = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];

/// F on the cells around the goal, row by row, `None` outside the disc or the grid.
struct Window {
    f: Vec<Option<f64>>,
    w: usize,
    h: usize,
    /// The goal's cell.
    centre: usize,
}

impl Window {
    /// F of `truth` on `grid`'s cells within `radius_km` of `goal_cell`.
    fn around(grid: &Grid, goal_cell: CellIndex, truth: &Objective, radius_km: f64, earth_radius_km: f64) -> Self {
        let goal = grid.position(goal_cell);
        let cell_km = grid.spec().cell_deg * earth_radius_km.to_radians();
        let reach_x = (radius_km / (cell_km * goal.lat.to_radians().cos().max(0.05))).ceil() as i64;
        let reach_y = (radius_km / cell_km).ceil() as i64;
        let (w, h) = ((2 * reach_x + 1) as usize, (2 * reach_y + 1) as usize);
        let f = (0..w * h)
            .map(|k| {
                let ix = goal_cell.ix as i64 + (k % w) as i64 - reach_x;
                let iy = goal_cell.iy as i64 + (k / w) as i64 - reach_y;
                if ix < 0 || iy < 0 || ix >= grid.nx() as i64 || iy >= grid.ny() as i64 {
                    return None;
                }
                let c = CellIndex { ix: ix as u32, iy: iy as u32 };
                let at: LonLat = grid.position(c);
                (distance_km(goal, at, earth_radius_km) <= radius_km).then(|| truth.value(grid.cell(c).params()))
            })
            .collect();
        Self { f, w, h, centre: reach_y as usize * w + reach_x as usize }
    }

    /// The window's neighbours of cell `k`.
    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> + '_ {
        let (x, y) = ((k % self.w) as i64, (k / self.w) as i64);
        NEIGHBOURS.iter().filter_map(move |(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            (nx >= 0 && ny >= 0 && (nx as usize) < self.w && (ny as usize) < self.h).then(|| ny as usize * self.w + nx as usize)
        })
    }

    /// The islands of `success` cells, by flood fill: how many, and the size of the one holding
    /// the goal's cell (0 if none does).
    fn islands(&self, success: &[bool]) -> (usize, usize) {
        let mut island = vec![usize::MAX; self.f.len()];
        let (mut islands, mut goal_island_cells) = (0, 0);
        for seed in 0..self.f.len() {
            if !success[seed] || island[seed] != usize::MAX {
                continue;
            }
            let (mut size, mut holds_goal) = (0, false);
            let mut queue = VecDeque::from([seed]);
            island[seed] = islands;
            while let Some(k) = queue.pop_front() {
                size += 1;
                holds_goal |= k == self.centre;
                for n in self.neighbours(k) {
                    if success[n] && island[n] == usize::MAX {
                        island[n] = islands;
                        queue.push_back(n);
                    }
                }
            }
            if holds_goal {
                goal_island_cells = size;
            }
            islands += 1;
        }
        (islands, goal_island_cells)
    }

    /// The lowest neighbour of each cell, if lower than it; minima (and cells off the disc) have
    /// none.
    fn lowest_neighbours(&self) -> Vec<Option<usize>> {
        (0..self.f.len())
            .map(|k| {
                let here = self.f[k]?;
                self.neighbours(k)
                    .filter_map(|n| self.f[n].map(|v| (v, n)))
                    .filter(|(v, _)| *v < here)
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, n)| n)
            })
            .collect()
    }

    /// Whether cell `k` and its 8 neighbours all lie on the disc.
    fn inside(&self, k: usize) -> bool {
        self.f[k].is_some() && self.neighbours(k).count() == 8 && self.neighbours(k).all(|n| self.f[n].is_some())
    }

    /// Which cells' steepest descent (along `lowest`) reaches a `success` cell: lowest cell
    /// first, so that each cell's lowest neighbour is settled before it.
    fn descents(&self, success: &[bool], lowest: &[Option<usize>]) -> Vec<bool> {
        let mut order: Vec<(f64, usize)> = self.f.iter().enumerate().filter_map(|(k, v)| v.map(|v| (v, k))).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut reaches = vec![false; self.f.len()];
        for (_, k) in order {
            reaches[k] = success[k] || lowest[k].is_some_and(|n| reaches[n]);
        }
        reaches
    }
}

/// The census of `task` on `grid`'s cells within `radius_km` of its goal.
pub fn census(grid: &Grid, task: &Task, zeta: f64, radius_km: f64, trap_factor: f64, earth_radius_km: f64) -> BasinCensus {
    let start = grid.cell(grid.locate_clamped(task.start)).params();
    let goal_cell = grid.locate_clamped(task.goal);
    let truth = Objective::or_unit_gaps(start, grid.cell(goal_cell).params());
    let window = Window::around(grid, goal_cell, &truth, radius_km, earth_radius_km);
    let success: Vec<bool> = window.f.iter().map(|v| v.is_some_and(|v| v < zeta)).collect();
    let (success_islands, goal_island_cells) = window.islands(&success);
    let lowest = window.lowest_neighbours();
    // A trap is a minimum inside the disc (every neighbour on it), short of success.
    let traps = (0..window.f.len())
        .filter(|&k| lowest[k].is_none() && !success[k] && window.inside(k) && window.f[k].is_some_and(|v| v < trap_factor * zeta))
        .count();
    let goal_lat = grid.position(goal_cell).lat.to_radians();
    BasinCensus {
        straight_km: distance_km(task.start, task.goal, earth_radius_km),
        cells: window.f.iter().filter(|v| v.is_some()).count(),
        cell_km2: (grid.spec().cell_deg * earth_radius_km.to_radians()).powi(2) * goal_lat.cos(),
        success_cells: success.iter().filter(|s| **s).count(),
        success_islands,
        goal_island_cells,
        traps,
        descent_cells: window.descents(&success, &lowest).iter().filter(|r| **r).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{FieldModel, ModelKind};
    use crate::region::Bounds;

    fn main_field_grid() -> Grid {
        let model = FieldModel::new(ModelKind::Igrf14, chrono::NaiveDate::from_ymd_opt(2025, 1, 1).unwrap(), 0.0).unwrap();
        let bounds = Bounds { lon: [110.0, 113.0], lat: [-26.0, -23.0] };
        Grid::build(crate::grid::GridSpec::new(&model, bounds, 0.02), &model)
    }

    #[test]
    fn a_smooth_field_has_one_island_no_trap_and_descends_everywhere() {
        let grid = main_field_grid();
        let task = Task { start: LonLat::new(111.0, -24.0), goal: LonLat::new(111.4, -24.3), heading: 0.0 };
        let c = census(&grid, &task, 0.005, 20.0, 10.0, 6371.0);
        assert_eq!((c.success_islands, c.traps), (1, 0), "{c:?}");
        assert!(c.goal_island_cells >= 1 && c.goal_island_cells == c.success_cells, "{c:?}");
        // Within 20 km of the goal the main field is near linear: every descent reaches it.
        assert!(c.descent_cells as f64 > 0.95 * c.cells as f64, "{c:?}");
        assert!((c.cells as f64 * c.cell_km2 - std::f64::consts::PI * 400.0).abs() < 0.1 * std::f64::consts::PI * 400.0, "{c:?}");
    }

    #[test]
    fn a_bump_beside_the_goal_makes_a_trap_that_descents_stop_in() {
        let grid = main_field_grid();
        let task = Task { start: LonLat::new(111.0, -24.0), goal: LonLat::new(111.4, -24.3), heading: 0.0 };
        let smooth = census(&grid, &task, 0.005, 20.0, 1e9, 6371.0);
        // The same field with a pit of F 10 km from the goal: the goal's values copied there.
        let target = grid.cell(grid.locate_clamped(task.goal)).params();
        let pit = grid.locate_clamped(LonLat::new(111.5, -24.3));
        let mut cells = grid.cells().to_vec();
        let mut near = cells[pit.iy as usize * grid.nx() + pit.ix as usize];
        let was = near.params();
        near.d_deg += (0.8 * (target[0] - was[0])) as f32;
        near.i_deg += (0.8 * (target[1] - was[1])) as f32;
        near.bh_nt += (0.8 * (target[2] - was[2])) as f32;
        cells[pit.iy as usize * grid.nx() + pit.ix as usize] = near;
        let pitted = Grid::from_cells(grid.spec().clone(), cells).unwrap();
        let c = census(&pitted, &task, 0.005, 20.0, 1e9, 6371.0);
        assert_eq!(c.traps, smooth.traps + 1, "{c:?} against {smooth:?}");
        assert!(c.descent_cells < smooth.descent_cells, "{c:?} against {smooth:?}");
    }
}
