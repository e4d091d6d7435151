//! The IGRF-14 Gauss coefficients, from the official coefficient file in `.shc` form
//! (`common/data/IGRF14.shc`, as shipped by IAGA and by the PyPI package ppigrf 2.1.0; see
//! `common/data/README.md`), compiled into the binary and interpolated linearly in time.
//!
//! File format: `#` comments; a line `n_min n_max n_times spline_order n_steps [t_min t_max]`;
//! a line of `n_times` epochs (decimal years); then one row per coefficient, `n m v_1 .. v_T`,
//! with `m >= 0` for g_n^m and `m < 0` for h_n^|m|. The last epoch (2030) holds the 2025
//! coefficients extrapolated by the official secular variation.

use std::sync::OnceLock;

/// Highest degree of the model.
pub const MAX_DEGREE: usize = 13;

const IGRF14_SHC: &str = include_str!("../../data/IGRF14.shc");

/// Gauss coefficients at one instant: `g[n][m]`, `h[n][m]` in nT (Schmidt semi-normalised).
#[derive(Clone, Debug, PartialEq)]
pub struct Gauss {
    pub g: [[f64; MAX_DEGREE + 1]; MAX_DEGREE + 1],
    pub h: [[f64; MAX_DEGREE + 1]; MAX_DEGREE + 1],
}

/// The coefficients at every epoch of the file.
#[derive(Debug)]
pub struct CoefficientTable {
    pub epochs: Vec<f64>,
    /// Per epoch, the coefficients.
    pub at_epoch: Vec<Gauss>,
}

/// The IGRF-14 table, parsed once.
pub fn igrf14() -> &'static CoefficientTable {
    static TABLE: OnceLock<CoefficientTable> = OnceLock::new();
    TABLE.get_or_init(|| parse(IGRF14_SHC).expect("the IGRF-14 coefficient file compiled into geonav is well formed"))
}

/// What is wrong with an `.shc` file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ShcError {
    #[error("missing {0} line")]
    MissingLine(&'static str),
    #[error("header line needs n_min n_max n_times")]
    ShortHeader,
    #[error("degree {0} exceeds {MAX_DEGREE}")]
    DegreeTooHigh(usize),
    #[error("expected {expected} increasing epochs, got {got}")]
    Epochs { expected: usize, got: usize },
    #[error("row {row:?} has {got} values, expected {expected}")]
    RowLength { row: String, got: usize, expected: usize },
    #[error("row with n={n} m={m} is out of range")]
    RowOutOfRange { n: i64, m: i64 },
    #[error("expected {expected} coefficient rows, got {got}")]
    RowCount { expected: usize, got: usize },
    #[error("not a number: {0:?}")]
    NotANumber(String),
}

/// Parses an `.shc` file.
pub fn parse(text: &str) -> Result<CoefficientTable, ShcError> {
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#'));
    let header: Vec<f64> = numbers(lines.next().ok_or(ShcError::MissingLine("header"))?)?;
    if header.len() < 3 {
        return Err(ShcError::ShortHeader);
    }
    let (n_max, n_times) = (header[1] as usize, header[2] as usize);
    if n_max > MAX_DEGREE {
        return Err(ShcError::DegreeTooHigh(n_max));
    }
    let epochs = numbers(lines.next().ok_or(ShcError::MissingLine("epoch"))?)?;
    if epochs.len() != n_times || epochs.windows(2).any(|w| w[0] >= w[1]) {
        return Err(ShcError::Epochs { expected: n_times, got: epochs.len() });
    }
    let zero = Gauss { g: [[0.0; MAX_DEGREE + 1]; MAX_DEGREE + 1], h: [[0.0; MAX_DEGREE + 1]; MAX_DEGREE + 1] };
    let mut at_epoch = vec![zero; n_times];
    let mut rows = 0;
    for line in lines {
        let v = numbers(line)?;
        if v.len() != n_times + 2 {
            return Err(ShcError::RowLength { row: line.to_string(), got: v.len(), expected: n_times + 2 });
        }
        let (n, m) = (v[0] as i64, v[1] as i64);
        let am = m.unsigned_abs() as usize;
        if n < 1 || n as usize > n_max || am > n as usize {
            return Err(ShcError::RowOutOfRange { n, m });
        }
        for (t, value) in v[2..].iter().enumerate() {
            let slot = if m >= 0 { &mut at_epoch[t].g } else { &mut at_epoch[t].h };
            slot[n as usize][am] = *value;
        }
        rows += 1;
    }
    let expected = (1..=n_max).map(|n| 2 * n + 1).sum::<usize>();
    if rows != expected {
        return Err(ShcError::RowCount { expected, got: rows });
    }
    Ok(CoefficientTable { epochs, at_epoch })
}

fn numbers(line: &str) -> Result<Vec<f64>, ShcError> {
    line.split_whitespace().map(|t| t.parse::<f64>().map_err(|_| ShcError::NotANumber(t.to_string()))).collect()
}

impl CoefficientTable {
    /// The first and last epoch covered.
    pub fn span(&self) -> (f64, f64) {
        (self.epochs[0], self.epochs[self.epochs.len() - 1])
    }

    /// The coefficients at decimal year `year`, linearly interpolated between epochs (within
    /// the span; the caller checks it).
    pub fn at(&self, year: f64) -> Gauss {
        let last = self.epochs.len() - 1;
        let k = self.epochs.partition_point(|&e| e <= year).clamp(1, last);
        let (t0, t1) = (self.epochs[k - 1], self.epochs[k]);
        let w = ((year - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let (a, b) = (&self.at_epoch[k - 1], &self.at_epoch[k]);
        let mut out = a.clone();
        for n in 0..=MAX_DEGREE {
            for m in 0..=n {
                out.g[n][m] = a.g[n][m] + w * (b.g[n][m] - a.g[n][m]);
                out.h[n][m] = a.h[n][m] + w * (b.h[n][m] - a.h[n][m]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compiled_table_has_the_published_2025_dipole() {
        let t = igrf14();
        assert_eq!(t.span(), (1900.0, 2030.0));
        // IGRF-14 at 2025.0: g10 = -29350.0, g11 = -1410.3, h11 = 4545.5 nT.
        let c = t.at(2025.0);
        assert_eq!((c.g[1][0], c.g[1][1], c.h[1][1]), (-29350.0, -1410.3, 4545.5));
        let mid = t.at(2022.5);
        let (a, b) = (t.at(2020.0).g[1][0], c.g[1][0]);
        assert!((mid.g[1][0] - (a + b) / 2.0).abs() < 1e-9);
    }

    #[test]
    fn malformed_files_are_refused() {
        assert!(parse("").is_err());
        assert!(matches!(parse("1 1 2 2 1\n2020.0 2025.0\n1 0 1.0\n"), Err(ShcError::RowLength { got: 3, expected: 4, .. })));
    }
}
