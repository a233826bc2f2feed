//! A header-addressed CSV table: columns found by name, cells parsed with the
//! file, line and column attached to every error.

use std::path::{Path, PathBuf};

use crate::ReplayError;

/// A CSV file read whole: the header and the data rows with their line numbers.
pub(crate) struct Table {
    pub(crate) file: PathBuf,
    header_line: u64,
    columns: Vec<String>,
    rows: Vec<(u64, Vec<String>)>,
}

impl Table {
    /// Reads `path` (see [`Table::parse`]).
    pub(crate) fn read(path: &Path) -> Result<Self, ReplayError> {
        let bytes = std::fs::read(path).map_err(|source| ReplayError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &bytes)
    }

    /// Parses CSV bytes: one record per line, fields split at commas and
    /// trimmed (no quoting: the format is numeric). Blank lines and lines
    /// starting with `#` are skipped but counted, so line numbers match an
    /// editor's.
    pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<Self, ReplayError> {
        let file = path.to_path_buf();
        let text = String::from_utf8_lossy(bytes);
        let mut header: Option<(u64, Vec<String>)> = None;
        let mut rows = Vec::new();
        for (i, raw) in text.split('\n').enumerate() {
            let line = i as u64 + 1;
            let l = raw.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let fields: Vec<String> = l.split(',').map(|f| f.trim().to_owned()).collect();
            match &header {
                None => header = Some((line, fields)),
                Some((_, cols)) => {
                    if fields.len() != cols.len() {
                        return Err(ReplayError::MalformedRow {
                            file,
                            line,
                            detail: format!(
                                "{} fields, the header has {}",
                                fields.len(),
                                cols.len()
                            ),
                        });
                    }
                    rows.push((line, fields));
                }
            }
        }
        let Some((header_line, columns)) = header else {
            return Err(ReplayError::EmptyFile {
                file,
                detail: "no header line",
            });
        };
        if rows.is_empty() {
            return Err(ReplayError::EmptyFile {
                file,
                detail: "no data rows",
            });
        }
        Ok(Self {
            file,
            header_line,
            columns,
            rows,
        })
    }

    /// The index of column `name`, if present.
    pub(crate) fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Whether every one of `names` is present.
    pub(crate) fn has_all(&self, names: &[&str]) -> bool {
        names.iter().all(|n| self.col(n).is_some())
    }

    /// The index of a required column, or a [`ReplayError::MissingColumn`].
    pub(crate) fn require(&self, name: &str) -> Result<usize, ReplayError> {
        self.col(name).ok_or_else(|| self.missing(name))
    }

    /// A [`ReplayError::MissingColumn`] for `what`.
    pub(crate) fn missing(&self, what: &str) -> ReplayError {
        ReplayError::MissingColumn {
            file: self.file.clone(),
            line: self.header_line,
            column: what.to_owned(),
            header: self.columns.join(","),
        }
    }

    /// Number of data rows.
    pub(crate) fn len(&self) -> usize {
        self.rows.len()
    }

    /// Line number of data row `row`.
    pub(crate) fn line(&self, row: usize) -> u64 {
        self.rows[row].0
    }

    /// A required, finite number.
    pub(crate) fn num(&self, row: usize, col: usize) -> Result<f64, ReplayError> {
        let v = self.parse_cell(row, col)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(ReplayError::NonFinite {
                file: self.file.clone(),
                line: self.line(row),
                column: self.columns[col].clone(),
                value: v,
            })
        }
    }

    /// An optional number: an absent column or an empty cell reads as NaN.
    pub(crate) fn opt_num(&self, row: usize, col: Option<usize>) -> Result<f64, ReplayError> {
        match col {
            None => Ok(f64::NAN),
            Some(c) if self.rows[row].1[c].is_empty() => Ok(f64::NAN),
            Some(c) => self.parse_cell(row, c),
        }
    }

    fn parse_cell(&self, row: usize, col: usize) -> Result<f64, ReplayError> {
        let cell = &self.rows[row].1[col];
        cell.parse::<f64>().map_err(|_| ReplayError::NonNumeric {
            file: self.file.clone(),
            line: self.line(row),
            column: self.columns[col].clone(),
            cell: cell.to_owned(),
        })
    }
}

/// Checks that `t_s` does not go backwards from `previous_t_s` (NaN = first row).
pub(crate) fn check_time_order(
    file: &Path,
    line: u64,
    t_s: f64,
    previous_t_s: f64,
) -> Result<(), ReplayError> {
    if t_s < previous_t_s {
        Err(ReplayError::TimeBackwards {
            file: file.to_path_buf(),
            line,
            t_s,
            previous_t_s,
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_numbers_count_comments_and_header() {
        let t = Table::parse(Path::new("x.csv"), b"# c\nt_s,a\n1,2\n\n3,4\n").unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.line(0), 3);
        assert_eq!(t.line(1), 5);
        assert_eq!(t.num(1, t.require("a").unwrap()).unwrap(), 4.0);
    }

    #[test]
    fn empty_optional_cell_is_nan_but_required_is_an_error() {
        let t = Table::parse(Path::new("x.csv"), b"t_s,a\n1,\n").unwrap();
        assert!(t.opt_num(0, t.col("a")).unwrap().is_nan());
        assert!(matches!(
            t.num(0, 1),
            Err(ReplayError::NonNumeric { line: 2, .. })
        ));
    }
}
