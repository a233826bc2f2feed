//! A parsed TOML file that remembers where everything is written, so that
//! every error can name its file, line, column and key (SPEC §7).
//!
//! Generic over the schema: scenario files use it, and so can sweep files.

use super::error::ConfigError;
use super::spans::{line_col, path_at_offset, span_of_path};
use serde::de::DeserializeOwned;
use std::fmt::Display;
use toml_edit::{DocumentMut, ImDocument};

/// The number-like token starting at `offset` of `text` (digits, signs,
/// `.`, `e`, `_`), or "" if there is none.
fn number_token_at(text: &str, offset: usize) -> &str {
    let rest = text.get(offset..).unwrap_or("");
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-._eE".contains(c)))
        .unwrap_or(rest.len());
    &rest[..end]
}

/// A message for a decimal number that overflows a 64-bit float (`1e400`),
/// `None` for anything else.
pub(crate) fn too_large_number(token: &str) -> Option<String> {
    let plain = token.replace('_', "");
    if !plain.bytes().any(|b| b.is_ascii_digit()) {
        return None;
    }
    match plain.parse::<f64>() {
        Ok(v) if v.is_infinite() => Some(format!(
            "the number {token} is too large: a 64-bit float holds at most about 1.8e308 \
             (write `inf` if infinity is meant and the key allows it)"
        )),
        _ => None,
    }
}

/// A TOML document with its file name and spans.
#[derive(Debug, Clone)]
pub struct SourceDoc {
    file: String,
    doc: ImDocument<String>,
}

impl SourceDoc {
    /// Parses `text`; `file` is the name used in error messages.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigError> {
        match ImDocument::parse(text.to_string()) {
            Ok(doc) => Ok(Self {
                file: file.to_string(),
                doc,
            }),
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                let (line, column) = line_col(text, span.start);
                // A number past f64's range is a syntax error to the TOML
                // parser; say so in plain words (issue 11).
                let token = number_token_at(text, span.start);
                let message = too_large_number(token).unwrap_or_else(|| one_line(e.message()));
                Err(ConfigError::Syntax {
                    file: file.to_string(),
                    line,
                    column,
                    message,
                })
            }
        }
    }

    /// Reads and parses the file at `path` (its display form names it in errors).
    pub fn read(path: &std::path::Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ConfigError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            // Position of the first bad byte, so that it can be found.
            let at = e.utf8_error().valid_up_to();
            let valid = std::str::from_utf8(&e.as_bytes()[..at]).unwrap_or("");
            let (line, column) = line_col(valid, at);
            ConfigError::Syntax {
                file: file.clone(),
                line,
                column,
                message: format!(
                    "the file is not valid UTF-8 (byte offset {at}, byte 0x{:02x}); TOML files are UTF-8 text",
                    e.as_bytes()[at]
                ),
            }
        })?;
        Self::parse(&text, &file)
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The text as parsed.
    pub fn text(&self) -> &str {
        self.doc.raw()
    }

    /// The parsed document, with spans.
    pub fn document(&self) -> &ImDocument<String> {
        &self.doc
    }

    /// An editable copy (format-preserving: rendering it back with
    /// `to_string()` reproduces the text except where it was edited).
    pub fn to_mut(&self) -> DocumentMut {
        self.doc.clone().into_mut()
    }

    /// 1-based line and column where `key` is written, and whether it is
    /// written at all (else the nearest written ancestor).
    pub fn position(&self, key: &str) -> (usize, usize, bool) {
        let loc = span_of_path(&self.doc, key);
        let (line, column) = line_col(self.text(), loc.span.start);
        (line, column, loc.exact)
    }

    /// The value of `key` exactly as written, if it is written.
    pub fn literal(&self, key: &str) -> Option<String> {
        let loc = span_of_path(&self.doc, key);
        if !loc.exact {
            return None;
        }
        self.text()
            .get(loc.span.clone())
            .map(|s| one_line(s.trim()))
    }

    /// An [`ConfigError::InvalidValue`] for `key`, positioned at its value.
    /// The value shown is the literal as written, or `value` when the key is
    /// not written (its default is what is wrong).
    pub fn invalid_value(
        &self,
        key: &str,
        value: impl Display,
        allowed: impl Into<String>,
    ) -> ConfigError {
        let (line, column, exact) = self.position(key);
        ConfigError::InvalidValue {
            file: self.file.clone(),
            line,
            column,
            key: key.to_string(),
            value: self.literal(key).unwrap_or_else(|| value.to_string()),
            allowed: allowed.into(),
            defaulted: !exact,
        }
    }

    /// Deserialises the document into `T`, turning serde's errors (unknown
    /// key, missing key, wrong type, unknown variant) into positioned
    /// [`ConfigError`]s that name the dotted key.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, ConfigError> {
        toml_edit::de::from_document::<T>(self.doc.clone()).map_err(|e| self.map_serde(&e))
    }

    fn map_serde(&self, e: &toml_edit::de::Error) -> ConfigError {
        let msg = e.message().trim().to_string();
        let offset = e.span().map_or(0, |s| s.start);
        let (line, column) = line_col(self.text(), offset);
        let file = self.file.clone();
        let here = e.span().and_then(|_| path_at_offset(&self.doc, offset));
        if let Some(rest) = msg.strip_prefix("unknown field ") {
            let (name, expected) = split_name(rest);
            return ConfigError::UnknownKey {
                file,
                line,
                column,
                key: here.unwrap_or(name),
                allowed: backticked(&expected),
            };
        }
        if let Some(rest) = msg.strip_prefix("missing field ") {
            let (name, _) = split_name(rest);
            let key = match self.table_path_at(e) {
                Some(p) if !p.is_empty() => format!("{p}.{name}"),
                _ => name,
            };
            return ConfigError::MissingKey {
                file,
                line,
                column,
                key,
            };
        }
        let key = here.unwrap_or_else(|| "(document)".to_string());
        // `[[vehicle]]` where `[vehicle]` belongs: serde reads the array of
        // tables as a sequence of fields and trips over its first element.
        if msg.starts_with("invalid type: map") {
            if let Some(parent) = self.array_of_tables_parent(&key) {
                return ConfigError::WrongType {
                    file,
                    line,
                    column,
                    value: format!("<[[{parent}]] tables>"),
                    expected: format!("one table: write [{parent}], not [[{parent}]]"),
                    key: parent,
                };
            }
        }
        let written = e.span().and_then(|s| self.text().get(s)).unwrap_or("");
        let value = shown_value(written, &msg);
        if let Some(rest) = msg.strip_prefix("unknown variant ") {
            let (_, expected) = split_name(rest);
            return ConfigError::InvalidValue {
                file,
                line,
                column,
                key,
                value,
                allowed: format!("one of {}", backticked(&expected).join(", ")),
                defaulted: false,
            };
        }
        let expected = match msg.rfind("expected ") {
            Some(i) if msg.starts_with("invalid ") => pretty_expected(&msg[i + 9..]),
            // serde's words for an untagged enum name a Rust type; the
            // user needs the accepted shapes of the key (issue 11).
            _ if msg.contains("did not match any variant of untagged enum OneOrMany") => {
                "a string or an array of strings, e.g. \"ins-ekf\" or [\"ins-ekf\", \"naive-ca\"]"
                    .to_string()
            }
            _ => msg.clone(),
        };
        ConfigError::WrongType {
            file,
            line,
            column,
            key,
            value,
            expected,
        }
    }

    /// `p` for a path `p[i]` that names an entry of an array of tables.
    fn array_of_tables_parent(&self, path: &str) -> Option<String> {
        let (parent, last) = path.rsplit_once('[')?;
        last.strip_suffix(']')?.parse::<usize>().ok()?;
        let mut item = self.doc.as_item();
        for k in parent.split('.') {
            item = item.as_table_like()?.get(k)?;
        }
        item.is_array_of_tables().then(|| parent.to_string())
    }

    /// For a "missing field" error: the dotted path of the table that lacks
    /// the field (the error's span covers that table or its header).
    fn table_path_at(&self, e: &toml_edit::de::Error) -> Option<String> {
        let span = e.span()?;
        if span.start == 0 && span.end >= self.text().trim_end().len() {
            return Some(String::new()); // the whole document: the root table
        }
        path_at_offset(&self.doc, span.start)
    }
}

/// Splits "`name`, expected …" into the name and the rest.
fn split_name(rest: &str) -> (String, String) {
    let mut parts = rest.splitn(3, '`');
    let _ = parts.next();
    let name = parts.next().unwrap_or("").to_string();
    let tail = parts.next().unwrap_or("").to_string();
    (name, tail)
}

/// Every `backticked` word of serde's "expected one of `a`, `b`" text.
fn backticked(s: &str) -> Vec<String> {
    s.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, w)| w.to_string())
        .collect()
}

/// serde's Rust type names in words a scenario author knows.
fn pretty_expected(s: &str) -> String {
    match s.trim() {
        "f64" | "f32" => "a number".to_string(),
        "u32" => "a non-negative integer (at most 4294967295)".to_string(),
        "u8" | "u16" | "u64" | "usize" => "a non-negative integer".to_string(),
        "i8" | "i16" | "i32" | "i64" | "isize" => "an integer".to_string(),
        "a boolean" => "true or false".to_string(),
        "a sequence" => "an array".to_string(),
        "struct" => "a table".to_string(),
        other => other
            .strip_prefix("struct ")
            .map_or_else(|| other.to_string(), |_| "a table".to_string()),
    }
}

/// The value to show in a message: the text as written when it is one
/// short line, else what serde says it found ("a table", "an array").
fn shown_value(written: &str, serde_message: &str) -> String {
    let w = written.trim();
    if !w.contains('\n') && w.chars().count() <= 60 {
        return w.to_string();
    }
    let found = serde_message
        .strip_prefix("invalid type: ")
        .and_then(|r| r.split(", expected").next())
        .unwrap_or("");
    match found {
        "map" => "<a table>".to_string(),
        "sequence" => "<an array>".to_string(),
        _ => {
            let short: String = one_line(w).chars().take(40).collect();
            format!("{short}…")
        }
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
