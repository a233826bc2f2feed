//! Positions and values in the sweep document (`toml_edit`), for errors
//! that name the file, line, column and key.

use super::*;

/// A place in the sweep document: `toml_edit` has different types for
/// items, array-of-tables entries and values inside arrays or inline tables.
pub(super) enum Node<'a> {
    Item(&'a Item),
    Table(&'a toml_edit::Table),
    Value(&'a Value),
}

impl<'a> Node<'a> {
    fn value(&self) -> Option<&'a Value> {
        match *self {
            Node::Item(Item::Value(v)) => Some(v),
            Node::Value(v) => Some(v),
            _ => None,
        }
    }

    fn table_like(&self) -> Option<&'a dyn TableLike> {
        match self {
            Node::Item(i) => i.as_table_like(),
            Node::Table(t) => Some(*t as &dyn TableLike),
            Node::Value(v) => v.as_inline_table().map(|t| t as &dyn TableLike),
        }
    }
}

/// The node at a dotted sweep-file path (`axis[1].cells[0].set`).
pub(super) fn node_at<'a>(src: &'a SourceDoc, path: &str) -> Option<Node<'a>> {
    use crate::spans::Segment;
    let mut node = Node::Item(src.document().as_item());
    for seg in crate::spans::parse_path(path)? {
        node = match seg {
            Segment::Key(k) => match node {
                Node::Value(v) => Node::Value(v.as_inline_table()?.get(&k)?),
                other => Node::Item(other.table_like()?.get(&k)?),
            },
            Segment::Index(i) => match node {
                Node::Item(Item::ArrayOfTables(a)) => Node::Table(a.get(i)?),
                Node::Item(Item::Value(Value::Array(a))) | Node::Value(Value::Array(a)) => {
                    Node::Value(a.get(i)?)
                }
                _ => return None,
            },
        };
    }
    Some(node)
}

/// The table (or inline table) at a dotted sweep-file path.
pub(super) fn table_like_at<'a>(src: &'a SourceDoc, path: &str) -> Option<&'a dyn TableLike> {
    node_at(src, path)?.table_like()
}

/// The value at a dotted sweep-file path.
pub(super) fn value_at<'a>(src: &'a SourceDoc, path: &str) -> Option<&'a Value> {
    node_at(src, path)?.value()
}

/// Where a sweep-file key is written: its value's span and whether the key
/// exists (else the nearest written ancestor's span). The last step may be
/// a quoted config path inside a `set` table:
/// `axis[1].cells[0].set."estimators.cascade.n"`.
pub(super) fn span_of_key(src: &SourceDoc, key: &str) -> (Range<usize>, bool) {
    if let Some((table, quoted)) = key.split_once(".\"") {
        let inner = quoted.trim_end_matches('"');
        let found = table_like_at(src, table).and_then(|t| {
            t.get(inner)
                .and_then(|v| v.span())
                .or_else(|| t.key(inner).and_then(|k| k.span()))
        });
        return match found {
            Some(s) => (s, true),
            None => (
                crate::spans::span_of_path(src.document(), table).span,
                false,
            ),
        };
    }
    let loc = crate::spans::span_of_path(src.document(), key);
    (loc.span, loc.exact)
}

pub(super) fn position(src: &SourceDoc, key: &str) -> (usize, usize, bool) {
    let (span, exact) = span_of_key(src, key);
    let (line, column) = line_col(src.text(), span.start);
    (line, column, exact)
}

/// The text of a key's value as written, on one line.
pub(super) fn literal(src: &SourceDoc, key: &str) -> Option<String> {
    let (span, exact) = span_of_key(src, key);
    if !exact {
        return None;
    }
    src.text()
        .get(span)
        .map(|s| s.split_whitespace().collect::<Vec<_>>().join(" "))
}

/// An [`ConfigError::InvalidValue`] positioned at a sweep-file key; `value`
/// is shown when the key is not written.
pub(super) fn invalid_at(
    src: &SourceDoc,
    key: &str,
    value: &str,
    allowed: impl Into<String>,
) -> SweepError {
    let (line, column, _) = position(src, key);
    ConfigError::InvalidValue {
        file: src.file().to_string(),
        line,
        column,
        key: key.to_string(),
        value: literal(src, key).unwrap_or_else(|| value.to_string()),
        allowed: allowed.into(),
        defaulted: false,
    }
    .into()
}

/// The `(config path, value, sweep-file key)` entries of the `set` table at
/// `table` (a list of path segments joined with `.`).
pub(super) fn inline_set(
    src: &SourceDoc,
    table: &[&str],
) -> Result<Vec<(String, Value, String)>, SweepError> {
    let key = table.join(".");
    let Some(t) = table_like_at(src, &key) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for (path, item) in t.iter() {
        let sweep_key = format!("{key}.\"{path}\"");
        let Some(v) = item.as_value() else {
            return Err(invalid_at(
                src,
                &sweep_key,
                "<a table>",
                "a value (write each config path as one quoted key, e.g. \"gnss.rate_hz\" = 2)",
            ));
        };
        out.push((path.to_string(), clean(v), sweep_key));
    }
    Ok(out)
}

/// A value without the surrounding whitespace and comments of its source.
pub(super) fn clean(v: &Value) -> Value {
    let mut v = v.clone();
    v.decor_mut().clear();
    v
}

/// The table text of a value: strings bare, floats in the tables' shortest
/// round-trip form, anything else as TOML.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.value().clone(),
        Value::Integer(i) => i.value().to_string(),
        Value::Float(f) => format_f64(*f.value()),
        Value::Boolean(b) => b.value().to_string(),
        other => clean(other).to_string().trim().to_string(),
    }
}

pub(super) fn numeric(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i.value() as f64),
        Value::Float(f) => Some(*f.value()).filter(|x| x.is_finite()),
        _ => None,
    }
}
