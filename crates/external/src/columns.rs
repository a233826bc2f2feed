//! The estimate columns: the header of `estimates/<name>.csv` (SPEC §6),
//! which is also the header an external estimator prints first
//! (docs/PROTOCOL.md) and the "minimal CSV" of `vdbench score`.
//!
//! A header names any subset of [`KNOWN_COLUMNS`] that contains
//! [`REQUIRED_COLUMNS`], in any order. A column left out is NaN in the
//! [`Estimate`] (its metric is then NaN), except `fresh_gnss`, whose absence
//! the caller learns from [`EstimateColumns::has_fresh_gnss`] (and derives
//! from the GNSS stream). A row with only its first field (`t_s`) says "no
//! estimate for this sample", like [`vdbench_estimator::Estimator::on_imu`]
//! returning `None`. The `z_v_*` columns are the cascade's diagnostics: a
//! row gives them beside its estimate, never in it.

use vdbench_types::{CascadeDiagnostics, Estimate};

/// One parsed row: the estimate and its diagnostics, if the header has any.
pub type Row = (Estimate, Option<CascadeDiagnostics>);

/// Columns every header must have.
pub const REQUIRED_COLUMNS: [&str; 3] = ["t_s", "x_m", "y_m"];

/// What each known column fills.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Field {
    T,
    X,
    Y,
    Psi,
    U,
    V,
    R,
    Ax,
    Ay,
    VarX,
    VarY,
    VarPsi,
    VarU,
    VarV,
    VarR,
    Fresh,
    CovXy,
    CovUv,
    ZvU,
    ZvV,
    /// A cascade diagnostic that no metric uses: accepted and ignored.
    Ignored,
}

/// Every column a header may name: the estimate CSV's (with its cascade
/// columns) and the two covariance cross terms.
pub const KNOWN_COLUMNS: [&str; 31] = [
    "t_s",
    "x_m",
    "y_m",
    "psi_rad",
    "u_mps",
    "v_mps",
    "r_radps",
    "ax_mps2",
    "ay_mps2",
    "var_x_m2",
    "var_y_m2",
    "var_psi_rad2",
    "var_u_m2ps2",
    "var_v_m2ps2",
    "var_r_rad2ps2",
    "fresh_gnss",
    "cov_xy_m2",
    "cov_uv_m2ps2",
    "z_v_u_mps",
    "z_v_v_mps",
    "v_fd_u_mps",
    "v_fd_v_mps",
    "v_tr_u_mps",
    "v_tr_v_mps",
    "var_zv_m2ps2",
    "gain_gnss",
    "gain_imu",
    "b_x_m",
    "b_y_m",
    "body_x_m",
    "body_y_m",
];

fn field_of(name: &str) -> Option<Field> {
    use Field::*;
    Some(match name {
        "t_s" => T,
        "x_m" => X,
        "y_m" => Y,
        "psi_rad" => Psi,
        "u_mps" => U,
        "v_mps" => V,
        "r_radps" => R,
        "ax_mps2" => Ax,
        "ay_mps2" => Ay,
        "var_x_m2" => VarX,
        "var_y_m2" => VarY,
        "var_psi_rad2" => VarPsi,
        "var_u_m2ps2" => VarU,
        "var_v_m2ps2" => VarV,
        "var_r_rad2ps2" => VarR,
        "fresh_gnss" => Fresh,
        "cov_xy_m2" => CovXy,
        "cov_uv_m2ps2" => CovUv,
        "z_v_u_mps" => ZvU,
        "z_v_v_mps" => ZvV,
        n if KNOWN_COLUMNS.contains(&n) => Ignored,
        _ => return None,
    })
}

/// A header that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ColumnsError {
    /// A column name is not one of [`KNOWN_COLUMNS`].
    #[error("unknown column `{name}` (column {column}); allowed: {}", KNOWN_COLUMNS.join(", "))]
    Unknown {
        /// The name.
        name: String,
        /// 1-based column.
        column: usize,
    },
    /// A column is named twice.
    #[error("column `{name}` appears twice")]
    Duplicate {
        /// The name.
        name: String,
    },
    /// A required column is missing.
    #[error("the header lacks the column `{name}` (required: t_s, x_m, y_m, and t_s first)")]
    Missing {
        /// The name.
        name: &'static str,
    },
}

/// A row that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RowError {
    /// The row has neither one field nor as many as the header.
    #[error("{found} fields, expected {expected} (as the header) or 1 (t_s alone: no estimate)")]
    FieldCount {
        /// Fields in the row.
        found: usize,
        /// Columns in the header.
        expected: usize,
    },
    /// A field is not a number.
    #[error("column {column} `{name}`: `{text}` is not a number")]
    NotANumber {
        /// 1-based column.
        column: usize,
        /// Column name.
        name: String,
        /// The field.
        text: String,
    },
    /// A state field is NaN or infinite where only finite values are allowed.
    #[error("column {column} `{name}`: {value} is not finite")]
    NonFinite {
        /// 1-based column.
        column: usize,
        /// Column name.
        name: String,
        /// The value (as text).
        value: String,
    },
    /// `fresh_gnss` is neither 0 nor 1.
    #[error("column {column} `fresh_gnss`: `{text}` is not 0 or 1")]
    NotABool {
        /// 1-based column.
        column: usize,
        /// The field.
        text: String,
    },
}

/// The parsed header: which [`Estimate`] field each column fills.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateColumns {
    names: Vec<String>,
    fields: Vec<Field>,
}

impl EstimateColumns {
    /// Parses a comma-separated header; `t_s` must come first (so that a
    /// one-field row is a time).
    pub fn parse(header: &str) -> Result<Self, ColumnsError> {
        let names: Vec<String> = header
            .trim()
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut fields = Vec::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            let f = field_of(name).ok_or_else(|| ColumnsError::Unknown {
                name: name.clone(),
                column: i + 1,
            })?;
            if names[..i].contains(name) {
                return Err(ColumnsError::Duplicate { name: name.clone() });
            }
            fields.push(f);
        }
        if fields.first() != Some(&Field::T) {
            return Err(ColumnsError::Missing { name: "t_s" });
        }
        for name in REQUIRED_COLUMNS {
            if !names.iter().any(|n| n == name) {
                return Err(ColumnsError::Missing { name });
            }
        }
        Ok(Self { names, fields })
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.fields.len()
    }

    /// Always false: a header has at least [`REQUIRED_COLUMNS`].
    pub fn is_empty(&self) -> bool {
        self.fields.is_empty()
    }

    /// Whether the rows say which iterations had a fresh GNSS fix.
    pub fn has_fresh_gnss(&self) -> bool {
        self.fields.contains(&Field::Fresh)
    }

    /// Whether the rows carry a velocity (`u_mps` and `v_mps`).
    pub fn has_velocity(&self) -> bool {
        self.fields.contains(&Field::U) && self.fields.contains(&Field::V)
    }

    /// Parses one row: the estimate, with its diagnostics when the header
    /// has a `z_v_*` column (the others NaN); `Ok(None)` for a row with
    /// `t_s` alone (no estimate at that time; the time is still checked). With `finite_state`, the
    /// state columns (t, position, heading, velocity, yaw rate, acceleration)
    /// must be finite; variances, cross terms and diagnostics may always be
    /// `nan` ("not known"). Without it NaN passes through into the metrics
    /// (a diverged estimator must not look good).
    pub fn parse_row(&self, line: &str, finite_state: bool) -> Result<Option<Row>, RowError> {
        let line = line.trim_end_matches(['\r', '\n']);
        let texts: Vec<&str> = line.split(',').map(str::trim).collect();
        if texts.len() != self.fields.len() && texts.len() != 1 {
            return Err(RowError::FieldCount {
                found: texts.len(),
                expected: self.fields.len(),
            });
        }
        let mut values = Vec::with_capacity(texts.len());
        for (i, (&text, &field)) in texts.iter().zip(&self.fields).enumerate() {
            values.push(match field {
                // A cascade diagnostic no metric uses: not even parsed.
                Field::Ignored => f64::NAN,
                Field::Fresh => match text {
                    "1" | "1.0" | "true" => 1.0,
                    "0" | "0.0" | "false" => 0.0,
                    _ => {
                        return Err(RowError::NotABool {
                            column: i + 1,
                            text: text.to_string(),
                        })
                    }
                },
                _ => text.parse().map_err(|_| RowError::NotANumber {
                    column: i + 1,
                    name: self.names[i].clone(),
                    text: text.to_string(),
                })?,
            });
        }
        // Errors quote the value as written.
        self.from_values(&values, finite_state)
            .map_err(|e| match e {
                RowError::NonFinite { column, name, .. } => RowError::NonFinite {
                    column,
                    name,
                    value: texts[column - 1].to_string(),
                },
                e => e,
            })
    }

    /// [`EstimateColumns::parse_row`] for a row given as numbers, in header
    /// order (the Python package's in-process estimators answer this way):
    /// all the header's columns, or `t_s` alone (no estimate); `fresh_gnss`
    /// is 1 or 0.
    pub fn from_values(&self, values: &[f64], finite_state: bool) -> Result<Option<Row>, RowError> {
        if values.len() != self.fields.len() && values.len() != 1 {
            return Err(RowError::FieldCount {
                found: values.len(),
                expected: self.fields.len(),
            });
        }
        let mut e = Estimate::nan(f64::NAN);
        let (mut zu, mut zv) = (f64::NAN, f64::NAN);
        let (mut cov_xy, mut cov_uv) = (0.0, 0.0);
        let mut has_z = false;
        for (i, (&v, &field)) in values.iter().zip(&self.fields).enumerate() {
            if field == Field::Ignored {
                continue;
            }
            if field == Field::Fresh {
                e.fresh_gnss = match v {
                    1.0 => true,
                    0.0 => false,
                    _ => {
                        return Err(RowError::NotABool {
                            column: i + 1,
                            text: v.to_string(),
                        })
                    }
                };
                continue;
            }
            let state = matches!(
                field,
                Field::T
                    | Field::X
                    | Field::Y
                    | Field::Psi
                    | Field::U
                    | Field::V
                    | Field::R
                    | Field::Ax
                    | Field::Ay
            );
            if !v.is_finite() && (field == Field::T || (finite_state && state)) {
                return Err(RowError::NonFinite {
                    column: i + 1,
                    name: self.names[i].clone(),
                    value: v.to_string(),
                });
            }
            match field {
                Field::T => e.t_s = v,
                Field::X => e.x_m = v,
                Field::Y => e.y_m = v,
                Field::Psi => e.psi_rad = v,
                Field::U => e.u_mps = v,
                Field::V => e.v_mps = v,
                Field::R => e.r_radps = v,
                Field::Ax => e.ax_mps2 = v,
                Field::Ay => e.ay_mps2 = v,
                Field::VarX => e.pos_cov[0][0] = v,
                Field::VarY => e.pos_cov[1][1] = v,
                Field::VarPsi => e.psi_var = v,
                Field::VarU => e.vel_cov[0][0] = v,
                Field::VarV => e.vel_cov[1][1] = v,
                Field::VarR => e.r_var = v,
                Field::CovXy => cov_xy = v,
                Field::CovUv => cov_uv = v,
                Field::ZvU => {
                    zu = v;
                    has_z = true;
                }
                Field::ZvV => {
                    zv = v;
                    has_z = true;
                }
                Field::Fresh | Field::Ignored => {}
            }
        }
        if values.len() == 1 {
            return Ok(None);
        }
        // A left-out cross term is 0 (a diagonal covariance), so that NEES is
        // computed from the variances alone; a NaN variance still drops the sample.
        e.pos_cov[0][1] = cov_xy;
        e.pos_cov[1][0] = cov_xy;
        e.vel_cov[0][1] = cov_uv;
        e.vel_cov[1][0] = cov_uv;
        let diag = has_z.then(|| CascadeDiagnostics {
            z_v_mps: [zu, zv],
            ..CascadeDiagnostics::nan()
        });
        Ok(Some((e, diag)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_header_and_row() {
        let c = EstimateColumns::parse("t_s,x_m,y_m").unwrap();
        assert_eq!(c.len(), 3);
        assert!(!c.has_fresh_gnss() && !c.has_velocity());
        let (e, diag) = c.parse_row("0.5,1.25,-2\n", true).unwrap().unwrap();
        assert_eq!((e.t_s, e.x_m, e.y_m), (0.5, 1.25, -2.0));
        assert!(e.psi_rad.is_nan() && e.u_mps.is_nan() && !e.fresh_gnss);
        assert!(diag.is_none());
        // t_s alone: no estimate.
        assert_eq!(c.parse_row("0.55", true).unwrap(), None);
    }

    #[test]
    fn columns_in_any_order_with_cross_terms_and_diagnostics() {
        let c = EstimateColumns::parse(
            "t_s,y_m,x_m,var_x_m2,var_y_m2,cov_xy_m2,fresh_gnss,z_v_u_mps,z_v_v_mps,gain_imu",
        )
        .unwrap();
        let (e, diag) = c
            .parse_row("1,2,3,4,5,0.5,1,0.25,NaN,7", true)
            .unwrap()
            .unwrap();
        assert_eq!((e.x_m, e.y_m), (3.0, 2.0));
        assert_eq!(e.pos_cov, [[4.0, 0.5], [0.5, 5.0]]);
        assert_eq!(e.vel_cov[0][1], 0.0, "left-out cross term is 0");
        assert!(e.fresh_gnss);
        let z = diag.unwrap().z_v_mps;
        assert_eq!(z[0], 0.25);
        assert!(z[1].is_nan());
    }

    #[test]
    fn bad_headers_name_the_column() {
        assert_eq!(
            EstimateColumns::parse("t_s,x_m,y_m,speed"),
            Err(ColumnsError::Unknown {
                name: "speed".into(),
                column: 4
            })
        );
        assert_eq!(
            EstimateColumns::parse("t_s,x_m,x_m,y_m"),
            Err(ColumnsError::Duplicate { name: "x_m".into() })
        );
        assert_eq!(
            EstimateColumns::parse("x_m,t_s,y_m"),
            Err(ColumnsError::Missing { name: "t_s" })
        );
        assert_eq!(
            EstimateColumns::parse("t_s,x_m"),
            Err(ColumnsError::Missing { name: "y_m" })
        );
    }

    #[test]
    fn bad_rows_name_the_column_and_finiteness_is_optional() {
        let c = EstimateColumns::parse("t_s,x_m,y_m,fresh_gnss").unwrap();
        assert_eq!(
            c.parse_row("1,2", true),
            Err(RowError::FieldCount {
                found: 2,
                expected: 4
            })
        );
        assert!(matches!(
            c.parse_row("1,abc,2,0", true),
            Err(RowError::NotANumber { column: 2, .. })
        ));
        assert!(matches!(
            c.parse_row("1,inf,2,0", true),
            Err(RowError::NonFinite { column: 2, .. })
        ));
        assert!(matches!(
            c.parse_row("1,2,3,2", true),
            Err(RowError::NotABool { column: 4, .. })
        ));
        // Without the finiteness rule NaN passes through, but never in t_s.
        let (e, _) = c.parse_row("1,NaN,2,0", false).unwrap().unwrap();
        assert!(e.x_m.is_nan());
        assert!(matches!(
            c.parse_row("nan,1,2,0", false),
            Err(RowError::NonFinite { column: 1, .. })
        ));
    }
}
