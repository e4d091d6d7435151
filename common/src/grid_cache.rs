//! The on-disk grid cache: one file per (model, epoch, altitude, bounds, cell size), a versioned
//! header with a CRC-32 of the cell data, written atomically (temp file, fsync, rename) and
//! memory-mapped on load. A missing, corrupt or mismatched file is rebuilt, with a log line that
//! says why. Concurrent builders (several processes starting at once) serialise on a lock file.
//!
//! Layout, little-endian: a 256-byte header, then `nx * ny` cells of four f32 (D deg, I deg,
//! B_H nT, F nT), row-major from the south-west corner.
//!
//! | offset | field |
//! |---|---|
//! | 0 | magic `GNAVGRID` |
//! | 8 | format version (u32) |
//! | 12 | header length (u32) |
//! | 16 | model name (16 bytes, NUL-padded) |
//! | 32 | date `YYYY-MM-DD` (16 bytes, NUL-padded) |
//! | 48 | altitude km, lon min, lon max, lat min, lat max, cell deg (6 x f64) |
//! | 96 | nx, ny, bytes per cell, CRC-32 of the cell data (4 x u32) |
//! | 112 | FNV-1a hash of the crust's key (u64; 0: the main field alone) |

use std::fs::{self, File, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use memmap2::Mmap;

use crate::field::FieldModel;
use crate::grid::{Cell, Grid, GridSpec};

pub(crate) const HEADER_LEN: usize = 256;
const MAGIC: &[u8; 8] = b"GNAVGRID";
const VERSION: u32 = 1;

/// Errors from the cache that cannot be recovered by rebuilding.
#[derive(Debug, thiserror::Error)]
pub enum GridCacheError {
    #[error("grid cache {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
}

/// Why a cached grid file cannot be used (it is then rebuilt).
#[derive(Debug, thiserror::Error)]
pub enum UnusableGrid {
    #[error("cannot open {path}: {source}")]
    Open { path: PathBuf, source: std::io::Error },
    #[error("cannot map {path}: {source}")]
    Map { path: PathBuf, source: std::io::Error },
    #[error("file is {0} bytes, shorter than its header")]
    ShorterThanHeader(usize),
    #[error("not a geonav grid (bad magic)")]
    BadMagic,
    #[error("format version {found}, this build reads {VERSION}")]
    Version { found: u32 },
    #[error("key mismatch (model, date, altitude, bounds or cell size differ)")]
    KeyMismatch,
    #[error("dimension mismatch")]
    DimensionMismatch,
    #[error("file is {found} bytes, expected {expected} (truncated?)")]
    Length { found: usize, expected: usize },
    #[error("checksum mismatch (stored {stored:08x}, data {actual:08x}): corrupt")]
    Checksum { stored: u32, actual: u32 },
    #[error("cell data is misaligned")]
    Misaligned,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> GridCacheError + '_ {
    move |source| GridCacheError::Io { path: path.to_path_buf(), source }
}

/// The file a spec is cached in, under `dir`.
pub fn cache_path(dir: &Path, spec: &GridSpec) -> PathBuf {
    let b = &spec.bounds;
    let crust = spec.crust.as_deref().map_or(String::new(), |k| format!("-crust{:016x}", crust_hash(k)));
    dir.join(format!(
        "grid-{}-{}-alt{}-lon{}_{}-lat{}_{}-cell{}{crust}.bin",
        spec.model.name(),
        spec.date,
        spec.altitude_km,
        b.lon[0],
        b.lon[1],
        b.lat[0],
        b.lat[1],
        spec.cell_deg
    ))
}

/// FNV-1a of a crust key.
fn crust_hash(key: &str) -> u64 {
    key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// How a grid was obtained, for logs and benchmarks.
#[derive(Clone, Debug)]
pub struct GridOrigin {
    pub path: PathBuf,
    /// `None` when the cache was valid; else why it was rebuilt.
    pub rebuilt_because: Option<String>,
    pub seconds: f64,
}

/// The grid of `spec`, from the cache in `dir` when valid, else built and cached.
pub fn load_or_build(dir: &Path, spec: &GridSpec, model: &FieldModel) -> Result<(Arc<Grid>, GridOrigin), GridCacheError> {
    load_or_build_with(dir, spec, &|| Grid::build(spec.clone(), model))
}

/// The grid of `spec`, from the cache in `dir` when valid, else made by `build` and cached.
pub fn load_or_build_with(dir: &Path, spec: &GridSpec, build: &dyn Fn() -> Grid) -> Result<(Arc<Grid>, GridOrigin), GridCacheError> {
    let start = Instant::now();
    let path = cache_path(dir, spec);
    if let Ok(grid) = load(&path, spec) {
        return Ok((grid.shared(), GridOrigin { path, rebuilt_because: None, seconds: start.elapsed().as_secs_f64() }));
    }
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let lock_path = path.with_extension("lock");
    let lock = OpenOptions::new().create(true).truncate(false).write(true).open(&lock_path).map_err(io_err(&lock_path))?;
    lock.lock().map_err(io_err(&lock_path))?;
    // Another process may have built it while we waited for the lock.
    let reason = match load(&path, spec) {
        Ok(grid) => {
            return Ok((grid.shared(), GridOrigin { path, rebuilt_because: None, seconds: start.elapsed().as_secs_f64() }));
        }
        Err(reason) => reason.to_string(),
    };
    tracing::info!(path = %path.display(), %reason, "building the field grid ({} x {} cells)", spec.nx(), spec.ny());
    let grid = build();
    write(&path, &grid)?;
    let grid = load(&path, spec).unwrap_or(grid);
    drop(lock);
    let seconds = start.elapsed().as_secs_f64();
    tracing::info!(path = %path.display(), seconds, "field grid cached");
    Ok((grid.shared(), GridOrigin { path, rebuilt_because: Some(reason), seconds }))
}

/// Loads and checks a cached grid; the error says why it cannot be used.
pub fn load(path: &Path, spec: &GridSpec) -> Result<Grid, UnusableGrid> {
    let file = File::open(path).map_err(|source| UnusableGrid::Open { path: path.to_path_buf(), source })?;
    // SAFETY: the cache file is only ever replaced by rename, never written in place, so the
    // mapped bytes do not change under us.
    let map = unsafe { Mmap::map(&file) }.map_err(|source| UnusableGrid::Map { path: path.to_path_buf(), source })?;
    let want = encode_header(spec, 0);
    if map.len() < HEADER_LEN {
        return Err(UnusableGrid::ShorterThanHeader(map.len()));
    }
    let h = &map[..HEADER_LEN];
    if &h[0..8] != MAGIC {
        return Err(UnusableGrid::BadMagic);
    }
    let found = u32::from_le_bytes(h[8..12].try_into().expect("4 bytes"));
    if found != VERSION {
        return Err(UnusableGrid::Version { found });
    }
    if h[12..96] != want[12..96] {
        return Err(UnusableGrid::KeyMismatch);
    }
    if h[96..108] != want[96..108] || h[112..120] != want[112..120] {
        return Err(UnusableGrid::DimensionMismatch);
    }
    if map.len() != HEADER_LEN + spec.data_bytes() {
        return Err(UnusableGrid::Length { found: map.len(), expected: HEADER_LEN + spec.data_bytes() });
    }
    let stored = u32::from_le_bytes(h[108..112].try_into().expect("4 bytes"));
    let actual = crc32fast::hash(&map[HEADER_LEN..]);
    if stored != actual {
        return Err(UnusableGrid::Checksum { stored, actual });
    }
    if bytemuck::try_cast_slice::<u8, Cell>(&map[HEADER_LEN..]).is_err() {
        return Err(UnusableGrid::Misaligned);
    }
    Ok(Grid::from_mmap(spec.clone(), map))
}

/// Writes `grid` to `path` atomically: a temp file beside it, fsync, rename, fsync the directory.
pub fn write(path: &Path, grid: &Grid) -> Result<(), GridCacheError> {
    let data: &[u8] = bytemuck::cast_slice(grid.cells());
    let header = encode_header(grid.spec(), crc32fast::hash(data));
    crate::atomic_file::write_atomic(path, &[&header, data]).map_err(io_err(path))
}

fn encode_header(spec: &GridSpec, crc: u32) -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    h[0..8].copy_from_slice(MAGIC);
    h[8..12].copy_from_slice(&VERSION.to_le_bytes());
    h[12..16].copy_from_slice(&(HEADER_LEN as u32).to_le_bytes());
    let name = spec.model.name().as_bytes();
    h[16..16 + name.len()].copy_from_slice(name);
    let date = spec.date.format("%Y-%m-%d").to_string();
    h[32..32 + date.len()].copy_from_slice(date.as_bytes());
    let b = &spec.bounds;
    for (k, v) in [spec.altitude_km, b.lon[0], b.lon[1], b.lat[0], b.lat[1], spec.cell_deg].iter().enumerate() {
        h[48 + 8 * k..56 + 8 * k].copy_from_slice(&v.to_le_bytes());
    }
    for (k, v) in [spec.nx() as u32, spec.ny() as u32, std::mem::size_of::<Cell>() as u32, crc].iter().enumerate() {
        h[96 + 4 * k..100 + 4 * k].copy_from_slice(&v.to_le_bytes());
    }
    if let Some(key) = &spec.crust {
        h[112..120].copy_from_slice(&crust_hash(key).to_le_bytes());
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{ModelKind, parse_date};
    use crate::region::Bounds;

    fn setup() -> (FieldModel, GridSpec) {
        let model = FieldModel::new(ModelKind::Igrf14, parse_date("2025-01-01").unwrap(), 0.0).unwrap();
        let spec = GridSpec::new(&model, Bounds::new([100.0, 101.0], [-20.0, -19.0]), 0.05);
        (model, spec)
    }

    #[test]
    fn a_built_grid_is_cached_and_then_loaded_by_mapping() {
        let dir = tempfile::tempdir().unwrap();
        let (model, spec) = setup();
        let (first, origin) = load_or_build(dir.path(), &spec, &model).unwrap();
        assert!(origin.rebuilt_because.unwrap().contains("cannot open"));
        let (second, origin) = load_or_build(dir.path(), &spec, &model).unwrap();
        assert!(origin.rebuilt_because.is_none());
        assert!(second.is_mapped());
        assert!(first.cells() == second.cells(), "cached grid differs from the built one");
    }

    #[test]
    fn corrupt_truncated_and_mismatched_caches_are_rebuilt_with_a_reason() {
        let dir = tempfile::tempdir().unwrap();
        let (model, spec) = setup();
        let (good, origin) = load_or_build(dir.path(), &spec, &model).unwrap();
        // Copy the cells out: the test rewrites the file in place, which the cache never does.
        let good: Vec<Cell> = good.cells().to_vec();
        let path = origin.path;
        let pristine = fs::read(&path).unwrap();

        let mut flipped = pristine.clone();
        flipped[HEADER_LEN + 1000] ^= 0x40;
        fs::write(&path, &flipped).unwrap();
        let reason = load(&path, &spec).err().unwrap().to_string();
        assert!(reason.contains("checksum"), "{reason}");
        let (rebuilt, origin) = load_or_build(dir.path(), &spec, &model).unwrap();
        assert!(origin.rebuilt_because.unwrap().contains("checksum"));
        assert!(rebuilt.cells() == good.as_slice(), "rebuilt grid differs");

        fs::write(&path, &pristine[..pristine.len() - 16]).unwrap();
        assert!(matches!(load(&path, &spec), Err(UnusableGrid::Length { .. })));

        let mut other = pristine.clone();
        other[0] = b'X';
        fs::write(&path, &other).unwrap();
        assert!(matches!(load(&path, &spec), Err(UnusableGrid::BadMagic)));

        fs::write(&path, &pristine).unwrap();
        let mut moved = spec.clone();
        moved.altitude_km = 1.0;
        assert!(matches!(load(&path, &moved), Err(UnusableGrid::KeyMismatch)));
        load(&path, &spec).unwrap();
    }
}
