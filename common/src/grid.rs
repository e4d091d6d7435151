//! The field precomputed on a regular lon/lat grid over the map: D, I, B_H and F per cell, built
//! in parallel, shared read-only by every env of a process (`Arc<Grid>`, memory-mapped from the
//! on-disk cache), with per-cell gradients by central differences.
//!
//! The env observes the values of the cell nearest to the vehicle (the paper's "values of its
//! current grid cell"). Cells are nodes: node `(ix, iy)` sits at
//! `(lon_min + ix * cell_deg, lat_min + iy * cell_deg)`.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use chrono::NaiveDate;
use memmap2::Mmap;
use rayon::prelude::*;

use crate::field::{FieldModel, ModelKind};
use crate::geo::{EARTH_RADIUS_KM, LonLat};
use crate::region::Bounds;

/// The values stored per cell, in the units the env works in.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Cell {
    /// Declination, degrees.
    pub d_deg: f32,
    /// Inclination, degrees.
    pub i_deg: f32,
    /// Horizontal intensity B_H, nT.
    pub bh_nt: f32,
    /// Total intensity F, nT.
    pub f_nt: f32,
}

impl Cell {
    /// The three navigation parameters [D, I, B_H] as f64.
    #[inline]
    pub fn params(&self) -> [f64; 3] {
        [self.d_deg as f64, self.i_deg as f64, self.bh_nt as f64]
    }
}

/// Everything a grid is keyed by.
#[derive(Clone, Debug, PartialEq)]
pub struct GridSpec {
    pub model: ModelKind,
    pub date: NaiveDate,
    pub altitude_km: f64,
    pub bounds: Bounds,
    pub cell_deg: f64,
    /// The crust added to the main field ([`crate::disturbance::Crust::key`]), or `None`: the
    /// main field alone.
    pub crust: Option<String>,
}

impl GridSpec {
    /// The spec of the field model `model` over `bounds`.
    pub fn new(model: &FieldModel, bounds: Bounds, cell_deg: f64) -> Self {
        Self { model: model.kind(), date: model.date(), altitude_km: model.altitude_km(), bounds, cell_deg, crust: None }
    }

    /// The same spec with a crust (keyed as [`crate::disturbance::Crust::key`] says).
    pub fn with_crust(self, crust: Option<String>) -> Self {
        Self { crust, ..self }
    }

    /// Nodes along longitude.
    pub fn nx(&self) -> usize {
        ((self.bounds.lon[1] - self.bounds.lon[0]) / self.cell_deg).round() as usize + 1
    }

    /// Nodes along latitude.
    pub fn ny(&self) -> usize {
        ((self.bounds.lat[1] - self.bounds.lat[0]) / self.cell_deg).round() as usize + 1
    }

    /// Bytes of cell data.
    pub fn data_bytes(&self) -> usize {
        self.nx() * self.ny() * std::mem::size_of::<Cell>()
    }
}

/// Index of a grid node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellIndex {
    pub ix: u32,
    pub iy: u32,
}

/// Gradients of [D, I, B_H] per km, as `[east, north]` pairs.
pub type Gradient = [[f64; 2]; 3];

enum Storage {
    Owned(Vec<Cell>),
    Mapped(Mmap),
}

/// The grid. Cheap to share: wrap it in an `Arc` and hand clones to every env.
pub struct Grid {
    spec: GridSpec,
    nx: usize,
    ny: usize,
    storage: Storage,
    /// `1 / (2 * cell width in km)` per row, for east gradients (cells narrow with latitude).
    inv_two_dx_km: Vec<f64>,
    /// `1 / (2 * cell height in km)`.
    inv_two_dy_km: f64,
}

impl Grid {
    /// Evaluates the model at every node, rows in parallel.
    pub fn build(spec: GridSpec, model: &FieldModel) -> Grid {
        Self::build_with(spec, model, None)
    }

    /// Evaluates the model plus `crust` (north-east-down, nT, at lon and lat) at every node,
    /// rows in parallel.
    pub fn build_with(spec: GridSpec, model: &FieldModel, crust: Option<&(dyn Fn(f64, f64) -> [f64; 3] + Sync)>) -> Grid {
        let (nx, ny) = (spec.nx(), spec.ny());
        let mut cells = vec![Cell::default(); nx * ny];
        cells.par_chunks_mut(nx).enumerate().for_each(|(iy, row)| {
            let lat = spec.bounds.lat[0] + iy as f64 * spec.cell_deg;
            let synthesis_row = model.row(lat);
            for (ix, cell) in row.iter_mut().enumerate() {
                let lon = spec.bounds.lon[0] + ix as f64 * spec.cell_deg;
                let mut v = model.at_row(&synthesis_row, lon);
                if let Some(crust) = crust {
                    let c = crust(lon, lat);
                    v = crate::field::FieldVector::from_components(v.x_nt + c[0], v.y_nt + c[1], v.z_nt + c[2]);
                }
                *cell = Cell { d_deg: v.d_deg as f32, i_deg: v.i_deg as f32, bh_nt: v.h_nt as f32, f_nt: v.f_nt as f32 };
            }
        });
        Self::from_storage(spec, Storage::Owned(cells))
    }

    /// A grid over memory-mapped cell data; the caller has checked its length and alignment.
    pub(crate) fn from_mmap(spec: GridSpec, map: Mmap) -> Grid {
        Self::from_storage(spec, Storage::Mapped(map))
    }

    /// A grid of given cells (tests: synthetic fields).
    pub fn from_cells(spec: GridSpec, cells: Vec<Cell>) -> Result<Grid, CellCountError> {
        if cells.len() != spec.nx() * spec.ny() {
            return Err(CellCountError { expected: spec.nx() * spec.ny(), got: cells.len() });
        }
        Ok(Self::from_storage(spec, Storage::Owned(cells)))
    }

    fn from_storage(spec: GridSpec, storage: Storage) -> Grid {
        let (nx, ny) = (spec.nx(), spec.ny());
        let km_per_deg = EARTH_RADIUS_KM.to_radians();
        let dy_km = spec.cell_deg * km_per_deg;
        let inv_two_dx_km = (0..ny)
            .map(|iy| {
                let lat = spec.bounds.lat[0] + iy as f64 * spec.cell_deg;
                1.0 / (2.0 * dy_km * lat.to_radians().cos())
            })
            .collect();
        Grid { spec, nx, ny, storage, inv_two_dx_km, inv_two_dy_km: 1.0 / (2.0 * dy_km) }
    }

    /// Wraps the grid for sharing.
    pub fn shared(self) -> Arc<Grid> {
        Arc::new(self)
    }

    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    pub fn nx(&self) -> usize {
        self.nx
    }

    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Whether the data is memory-mapped from the cache file.
    pub fn is_mapped(&self) -> bool {
        matches!(self.storage, Storage::Mapped(_))
    }

    /// All cells, row-major from the south-west corner.
    #[inline]
    pub fn cells(&self) -> &[Cell] {
        match &self.storage {
            Storage::Owned(v) => v,
            Storage::Mapped(m) => bytemuck::cast_slice(&m[crate::grid_cache::HEADER_LEN..]),
        }
    }

    /// The node nearest to `p`, or `None` outside the grid.
    #[inline]
    pub fn locate(&self, p: LonLat) -> Option<CellIndex> {
        let b = &self.spec.bounds;
        let fx = (p.lon - b.lon[0]) / self.spec.cell_deg + 0.5;
        let fy = (p.lat - b.lat[0]) / self.spec.cell_deg + 0.5;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        (ix < self.nx && iy < self.ny).then_some(CellIndex { ix: ix as u32, iy: iy as u32 })
    }

    /// The node nearest to `p`, clamped onto the grid.
    #[inline]
    pub fn locate_clamped(&self, p: LonLat) -> CellIndex {
        let b = &self.spec.bounds;
        let fx = ((p.lon - b.lon[0]) / self.spec.cell_deg + 0.5).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((p.lat - b.lat[0]) / self.spec.cell_deg + 0.5).clamp(0.0, (self.ny - 1) as f64);
        CellIndex { ix: fx as u32, iy: fy as u32 }
    }

    /// The position of a node.
    pub fn position(&self, c: CellIndex) -> LonLat {
        let b = &self.spec.bounds;
        LonLat::new(b.lon[0] + c.ix as f64 * self.spec.cell_deg, b.lat[0] + c.iy as f64 * self.spec.cell_deg)
    }

    /// The values at a node.
    #[inline]
    pub fn cell(&self, c: CellIndex) -> Cell {
        self.cells()[c.iy as usize * self.nx + c.ix as usize]
    }

    /// Gradients of [D, I, B_H] per km at a node: central differences of the neighbouring
    /// nodes, one-sided on the border.
    #[inline]
    pub fn gradient(&self, c: CellIndex) -> Gradient {
        let cells = self.cells();
        let (ix, iy) = (c.ix as usize, c.iy as usize);
        let (w, e) = (ix.saturating_sub(1), (ix + 1).min(self.nx - 1));
        let (s, n) = (iy.saturating_sub(1), (iy + 1).min(self.ny - 1));
        let row = iy * self.nx;
        let (cw, ce) = (cells[row + w].params(), cells[row + e].params());
        let (cs, cn) = (cells[s * self.nx + ix].params(), cells[n * self.nx + ix].params());
        // One-sided differences span one cell, not two.
        let kx = self.inv_two_dx_km[iy] * if e - w == 2 { 1.0 } else { 2.0 };
        let ky = self.inv_two_dy_km * if n - s == 2 { 1.0 } else { 2.0 };
        let mut g = [[0.0; 2]; 3];
        for p in 0..3 {
            g[p] = [(ce[p] - cw[p]) * kx, (cn[p] - cs[p]) * ky];
        }
        g
    }

    /// Bytes held by the cell data.
    pub fn data_bytes(&self) -> usize {
        std::mem::size_of_val(self.cells())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::parse_date;

    fn small_spec(model: &FieldModel) -> GridSpec {
        GridSpec::new(model, Bounds::new([100.0, 101.0], [-20.0, -19.0]), 0.05)
    }

    #[test]
    fn locate_picks_the_nearest_node_and_refuses_outside() {
        let model = FieldModel::new(ModelKind::Igrf14, parse_date("2025-01-01").unwrap(), 0.0).unwrap();
        let grid = Grid::build(small_spec(&model), &model);
        assert_eq!((grid.nx(), grid.ny()), (21, 21));
        assert_eq!(grid.locate(LonLat::new(100.024, -19.976)), Some(CellIndex { ix: 0, iy: 0 }));
        assert_eq!(grid.locate(LonLat::new(100.026, -19.974)), Some(CellIndex { ix: 1, iy: 1 }));
        assert_eq!(grid.locate(LonLat::new(99.9, -19.5)), None);
        assert_eq!(grid.locate(LonLat::new(100.5, -18.9)), None);
        assert_eq!(grid.locate_clamped(LonLat::new(99.0, -18.0)), CellIndex { ix: 0, iy: 20 });
    }
}

/// [`Grid::from_cells`] got the wrong number of cells for its spec.
#[derive(Debug, thiserror::Error)]
#[error("expected {expected} cells, got {got}")]
pub struct CellCountError {
    pub expected: usize,
    pub got: usize,
}
