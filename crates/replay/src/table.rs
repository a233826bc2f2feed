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

    /// Parses CSV bytes with the `csv` crate: a UTF-8 byte-order mark is
    /// skipped, fields may be quoted (`"1.5"`, `"t_s"`), and are trimmed.
    /// Blank lines and lines starting with `#` are skipped but counted, so
    /// line numbers match an editor's.
    pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<Self, ReplayError> {
        let file = path.to_path_buf();
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(bytes);
        // Line numbers from byte offsets (the csv crate does not count
        // blank lines).
        let line_starts: Vec<u64> = std::iter::once(0)
            .chain(
                bytes
                    .iter()
                    .enumerate()
                    .filter(|(_, &b)| b == b'\n')
                    .map(|(i, _)| i as u64 + 1),
            )
            .collect();
        // A record's position may be where the reader began, before the
        // blank lines it skipped: step over blank space to the first byte.
        let line_of = |p: Option<&csv::Position>| {
            p.map_or(0, |p| {
                let start = usize::try_from(p.byte())
                    .unwrap_or(usize::MAX)
                    .min(bytes.len());
                let skip = bytes[start..]
                    .iter()
                    .take_while(|b| b.is_ascii_whitespace())
                    .count();
                line_starts.partition_point(|&s| s <= (start + skip) as u64) as u64
            })
        };
        let unquote = |f: &[u8]| {
            let t = String::from_utf8_lossy(f);
            let t = t.trim();
            // A quoted field after a space (`a, "b"`) is not unquoted by csv.
            match t.strip_prefix('"').and_then(|r| r.strip_suffix('"')) {
                Some(inner) if t.len() >= 2 => inner.trim().to_owned(),
                _ => t.to_owned(),
            }
        };
        let mut header: Option<(u64, Vec<String>)> = None;
        let mut rows = Vec::new();
        for record in reader.byte_records() {
            let record = record.map_err(|e| ReplayError::MalformedRow {
                file: file.clone(),
                line: line_of(e.position()),
                detail: e.to_string(),
            })?;
            let line = line_of(record.position());
            let fields: Vec<String> = record.iter().map(unquote).collect();
            let blank = fields.iter().all(String::is_empty);
            if blank || fields.first().is_some_and(|f| f.starts_with('#')) {
                continue;
            }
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

    /// The time in `col` of `row` ([`Table::num`]), checked not to go back
    /// from `*prev` (the previous row's; NaN before the first row), which it
    /// then becomes.
    pub(crate) fn ordered_time(
        &self,
        row: usize,
        col: usize,
        prev: &mut f64,
    ) -> Result<f64, ReplayError> {
        let t_s = self.num(row, col)?;
        check_time_order(&self.file, self.line(row), t_s, *prev)?;
        *prev = t_s;
        Ok(t_s)
    }

    /// An optional number: an absent column or an empty cell reads as NaN
    /// (absent); a cell that is present must be finite (`nan`, `inf` are
    /// errors, not "absent").
    pub(crate) fn opt_num(&self, row: usize, col: Option<usize>) -> Result<f64, ReplayError> {
        match col {
            None => Ok(f64::NAN),
            Some(c) if self.rows[row].1[c].is_empty() => Ok(f64::NAN),
            Some(c) => self.num(row, c),
        }
    }

    /// Checks that a value read from `col` (NaN = absent, passes) lies in
    /// `[min, max]`; the error names file, line, column and the range.
    pub(crate) fn check_range(
        &self,
        row: usize,
        col: Option<usize>,
        value: f64,
        (min, max): (f64, f64),
        allowed: &'static str,
    ) -> Result<f64, ReplayError> {
        match col {
            Some(c) if !value.is_nan() && !(min..=max).contains(&value) => {
                Err(ReplayError::InvalidValue {
                    file: self.file.clone(),
                    line: self.line(row),
                    column: self.columns[c].clone(),
                    value,
                    allowed,
                })
            }
            _ => Ok(value),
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
    fn bom_quotes_and_comments() {
        let text =
            "\u{feff}# a comment\n\"t_s\", \"a\"\n\"1.5\",2\n  # indented comment\n3,\"4\"\n";
        let t = Table::parse(Path::new("x.csv"), text.as_bytes()).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!((t.line(0), t.line(1)), (3, 5));
        assert_eq!(t.num(0, t.require("t_s").unwrap()).unwrap(), 1.5);
        assert_eq!(t.num(1, t.require("a").unwrap()).unwrap(), 4.0);
    }

    #[test]
    fn present_optional_cells_must_be_finite_and_in_range() {
        let t = Table::parse(Path::new("x.csv"), b"t_s,a\n1,nan\n2,inf\n3,7\n").unwrap();
        for row in 0..2 {
            assert!(matches!(
                t.opt_num(row, t.col("a")),
                Err(ReplayError::NonFinite { .. })
            ));
        }
        let v = t.opt_num(2, t.col("a")).unwrap();
        assert!(matches!(
            t.check_range(2, t.col("a"), v, (0.0, 5.0), "0..5"),
            Err(ReplayError::InvalidValue { line: 4, .. })
        ));
        assert_eq!(
            t.check_range(2, t.col("a"), v, (0.0, 7.0), "0..7").unwrap(),
            7.0
        );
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
