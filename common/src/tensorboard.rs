//! TensorBoard event files of scalars, written beside the CSV logs so that `tensorboard
//! --logdir results/` shows every run (`train.tensorboard`).
//!
//! Written by hand because no maintained Rust crate writes event files (`tensorboard-rs` was
//! last released in 2022 on an old protobuf; `tboard` is a 0.1 of 2023), and scalars need
//! only a few protobuf fields. The format is TFRecord framing:
//! `u64 length, u32 masked_crc32c(length), data, u32 masked_crc32c(data)`, all little-endian,
//! where `masked(c) = ((c >> 15) | (c << 17)) + 0xa282ead8`; each `data` is a serialised
//! `tensorflow.Event`: `wall_time` (field 1, double), `step` (2, int64), then either
//! `file_version` (3, string, the first record: `"brain.Event:2"`) or `summary` (5), whose
//! `value` (1, repeated) holds `tag` (1, string) and `simple_value` (2, float).

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// Appends scalar events to one event file.
pub struct EventWriter {
    file: File,
    path: PathBuf,
}

fn masked_crc(bytes: &[u8]) -> u32 {
    let c = crc32c::crc32c(bytes);
    (c.rotate_right(15)).wrapping_add(0xa282_ead8)
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited field (`wire type 2`).
fn bytes_field(out: &mut Vec<u8>, field: u64, bytes: &[u8]) {
    varint(out, field << 3 | 2);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

fn wall_time() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// An `Event` with `wall_time`, `step` and the given trailing field bytes.
fn event(step: i64, rest: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut e = Vec::with_capacity(64);
    e.push(1 << 3 | 1);
    e.extend_from_slice(&wall_time().to_le_bytes());
    e.push(2 << 3);
    varint(&mut e, step as u64);
    rest(&mut e);
    e
}

impl EventWriter {
    /// A new event file in `dir` (created if needed), named as TensorBoard expects
    /// (`events.out.tfevents.<seconds>.<host>.<pid>`), starting with its version record. Each
    /// process writes its own file; TensorBoard reads every file of a directory.
    pub fn create(dir: &Path) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let host = std::fs::read_to_string("/etc/hostname").map(|h| h.trim().to_string()).unwrap_or_else(|_| "localhost".into());
        let secs = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
        let path = dir.join(format!("events.out.tfevents.{secs}.{host}.{}", std::process::id()));
        let file = OpenOptions::new().create(true).append(true).open(&path)?;
        let mut w = Self { file, path };
        w.record(&event(0, |e| bytes_field(e, 3, b"brain.Event:2")))?;
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn record(&mut self, data: &[u8]) -> io::Result<()> {
        let len = (data.len() as u64).to_le_bytes();
        let mut buf = Vec::with_capacity(data.len() + 16);
        buf.extend_from_slice(&len);
        buf.extend_from_slice(&masked_crc(&len).to_le_bytes());
        buf.extend_from_slice(data);
        buf.extend_from_slice(&masked_crc(data).to_le_bytes());
        self.file.write_all(&buf)
    }

    /// One event holding every `(tag, value)` at `step`.
    pub fn scalars(&mut self, step: i64, values: &[(&str, f32)]) -> io::Result<()> {
        if values.is_empty() {
            return Ok(());
        }
        let mut summary = Vec::new();
        for (tag, v) in values {
            let mut value = Vec::with_capacity(tag.len() + 8);
            bytes_field(&mut value, 1, tag.as_bytes());
            value.push(2 << 3 | 5);
            value.extend_from_slice(&v.to_le_bytes());
            bytes_field(&mut summary, 1, &value);
        }
        self.record(&event(step, |e| bytes_field(e, 5, &summary)))
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

/// The scalars of one CSV row under `header`: the first column is the step, every other
/// non-empty, numeric, finite cell a `(column name, value)`. `None` when the step is not an
/// integer.
pub fn row_scalars<'h>(header: &'h [String], row: &str) -> Option<(i64, Vec<(&'h str, f32)>)> {
    let mut cells = row.split(',');
    let step = cells.next()?.trim().parse::<i64>().ok()?;
    let values = header[1..]
        .iter()
        .zip(cells)
        .filter_map(|(name, cell)| cell.trim().parse::<f32>().ok().filter(|v| v.is_finite()).map(|v| (name.as_str(), v)))
        .collect();
    Some((step, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checksum_is_crc32c() {
        // RFC 3720's check value of CRC-32C (TFRecord's checksum; not zlib's CRC-32).
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
    }

    #[test]
    fn records_are_framed_and_checksummed() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = EventWriter::create(dir.path()).unwrap();
        w.scalars(7, &[("charts/SPS", 12.5), ("eval/sr", 990.0)]).unwrap();
        w.flush().unwrap();
        let bytes = std::fs::read(w.path()).unwrap();
        let mut at = 0;
        let mut records = Vec::new();
        while at < bytes.len() {
            let len_bytes = &bytes[at..at + 8];
            let len = u64::from_le_bytes(len_bytes.try_into().unwrap()) as usize;
            assert_eq!(u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap()), masked_crc(len_bytes));
            let data = &bytes[at + 12..at + 12 + len];
            assert_eq!(u32::from_le_bytes(bytes[at + 12 + len..at + 16 + len].try_into().unwrap()), masked_crc(data));
            records.push(data.to_vec());
            at += 16 + len;
        }
        assert_eq!(records.len(), 2);
        assert!(records[0].windows(13).any(|w| w == b"brain.Event:2"));
        assert!(records[1].windows(10).any(|w| w == b"charts/SPS"));
        assert!(records[1].windows(4).any(|w| w == 12.5f32.to_le_bytes()));
    }

    #[test]
    fn a_csv_row_gives_its_numeric_cells_at_its_step() {
        let header: Vec<String> = ["global_step", "a", "b", "c"].map(String::from).to_vec();
        let (step, values) = row_scalars(&header, "2000,1.5,,nan").unwrap();
        assert_eq!(step, 2000);
        assert_eq!(values, vec![("a", 1.5)]);
        assert!(row_scalars(&header, "x,1").is_none());
    }
}
