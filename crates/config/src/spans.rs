//! Source positions for dotted config paths (SPEC §7: every error names the
//! file, line, column and key).
//!
//! serde reports errors with a byte span but no key; validation reports a key
//! but no span. This module converts between the two by walking the parsed
//! [`toml_edit::ImDocument`], which keeps the span of every key and value:
//!
//! * [`span_of_path`] — dotted path (`forcing[1].t_end_s`) → where it is written;
//! * [`path_at_offset`] — byte offset of a serde error → the dotted path there;
//! * [`line_col`] — byte offset → 1-based line and column.

use std::ops::Range;
use toml_edit::{ImDocument, Item, Table, TableLike, Value};

/// One step of a dotted path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table (`vehicle`, `mass_kg`).
    Key(String),
    /// An index into an array or array of tables (`[1]`).
    Index(usize),
}

/// Splits a dotted path such as `forcing[1].t_end_s` or
/// `metrics.steady_state_window_s[0]` into segments; `None` if malformed
/// (empty key, unclosed bracket, non-numeric index).
pub fn parse_path(path: &str) -> Option<Vec<Segment>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return None;
        }
        out.push(Segment::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            if !rest.starts_with('[') {
                return None;
            }
            out.push(Segment::Index(rest[1..close].parse().ok()?));
            rest = &rest[close + 1..];
        }
    }
    Some(out)
}

/// Joins segments back into the dotted form that [`parse_path`] reads.
pub fn join_path(segments: &[Segment]) -> String {
    let mut s = String::new();
    for seg in segments {
        match seg {
            Segment::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Segment::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The schema form of a path: indices replaced by `[]`
/// (`forcing[1].t_end_s` → `forcing[].t_end_s`).
pub fn template_of(path: &str) -> String {
    match parse_path(path) {
        Some(segs) => {
            let mut s = String::new();
            for seg in &segs {
                match seg {
                    Segment::Key(k) => {
                        if !s.is_empty() {
                            s.push('.');
                        }
                        s.push_str(k);
                    }
                    Segment::Index(_) => s.push_str("[]"),
                }
            }
            s
        }
        None => path.to_string(),
    }
}

/// 1-based line and column (counted in characters) of byte `offset` in `text`.
/// Offsets past the end map to the end; offsets inside a multi-byte character
/// map to that character.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

/// Where a dotted path is written in a document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    /// Byte span: the value if the whole path exists, else the deepest
    /// existing ancestor (its key or table header), else the document start.
    pub span: Range<usize>,
    /// Whether the whole path exists (false: the key was left at its default).
    pub exact: bool,
}

/// A node while walking a document: tables, values and arrays of tables have
/// different types in `toml_edit`.
enum Node<'a> {
    Item(&'a Item),
    Table(&'a Table),
    Value(&'a Value),
}

impl<'a> Node<'a> {
    fn span(&self) -> Option<Range<usize>> {
        match self {
            Node::Item(i) => i.span(),
            Node::Table(t) => t.span(),
            Node::Value(v) => v.span(),
        }
    }

    fn table_like(&self) -> Option<&'a dyn TableLike> {
        match self {
            Node::Item(i) => i.as_table_like(),
            Node::Table(t) => Some(*t as &dyn TableLike),
            Node::Value(v) => v.as_inline_table().map(|t| t as &dyn TableLike),
        }
    }

    fn index(&self, i: usize) -> Option<Node<'a>> {
        match self {
            Node::Item(Item::ArrayOfTables(a)) => a.get(i).map(Node::Table),
            Node::Item(Item::Value(Value::Array(a))) | Node::Value(Value::Array(a)) => {
                a.get(i).map(Node::Value)
            }
            _ => None,
        }
    }
}

/// Where `path` is written in `doc` (see [`Located`]). A malformed path is
/// located at the document start.
pub fn span_of_path<S: AsRef<str>>(doc: &ImDocument<S>, path: &str) -> Located {
    let fallback = Located {
        span: 0..0,
        exact: false,
    };
    let Some(segs) = parse_path(path) else {
        return fallback;
    };
    let mut node = Node::Item(doc.as_item());
    let mut best: Option<Range<usize>> = None;
    for seg in &segs {
        let next = match seg {
            Segment::Key(k) => node.table_like().and_then(|t| {
                let key_span = t.key(k).and_then(|key| key.span());
                t.get(k).map(|item| (Node::Item(item), key_span))
            }),
            Segment::Index(i) => node.index(*i).map(|n| (n, None)),
        };
        match next {
            Some((n, key_span)) => {
                if let Some(s) = n.span().or(key_span) {
                    best = Some(s);
                }
                node = n;
            }
            None => {
                return Located {
                    span: best.unwrap_or(0..0),
                    exact: false,
                }
            }
        }
    }
    Located {
        span: best.unwrap_or(0..0),
        exact: true,
    }
}

/// The dotted path of the innermost key or value whose span contains byte
/// `offset` (ties go to the deeper node); `None` if the offset is outside
/// every key and value (e.g. in a comment).
pub fn path_at_offset<S: AsRef<str>>(doc: &ImDocument<S>, offset: usize) -> Option<String> {
    let mut best: Option<(usize, Vec<Segment>)> = None;
    let mut path = Vec::new();
    visit(Node::Item(doc.as_item()), &mut path, offset, &mut best);
    best.map(|(_, p)| join_path(&p))
}

fn consider(
    span: Option<Range<usize>>,
    path: &[Segment],
    offset: usize,
    best: &mut Option<(usize, Vec<Segment>)>,
) {
    if let Some(s) = span {
        // An empty span (zero-length) still marks a position.
        if s.start <= offset && (offset < s.end || s.is_empty() && offset == s.start) {
            let len = s.end - s.start;
            let better = match best {
                None => true,
                Some((best_len, best_path)) => {
                    len < *best_len || (len == *best_len && path.len() > best_path.len())
                }
            };
            if better {
                *best = Some((len, path.to_vec()));
            }
        }
    }
}

fn visit(
    node: Node<'_>,
    path: &mut Vec<Segment>,
    offset: usize,
    best: &mut Option<(usize, Vec<Segment>)>,
) {
    if !path.is_empty() {
        consider(node.span(), path, offset, best);
    }
    if let Some(t) = node.table_like() {
        for (k, item) in t.iter() {
            path.push(Segment::Key(k.to_string()));
            consider(t.key(k).and_then(|key| key.span()), path, offset, best);
            visit(Node::Item(item), path, offset, best);
            path.pop();
        }
        return;
    }
    let mut i = 0;
    while let Some(child) = node.index(i) {
        path.push(Segment::Index(i));
        visit(child, path, offset, best);
        path.pop();
        i += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name = \"x\"\n\n[vehicle]\nmass_kg = -3\n\n[[forcing]]\nt_start_s = 0\nt_end_s = 10\n\n[[forcing]]\nt_start_s = 10\nt_end_s = 5 # bad\n\n[metrics]\nsteady_state_window_s = [20.0, 60.0]\n[gnss]\noutliers = { probability = 0.1, magnitude_m = 3 }\n";

    fn doc() -> ImDocument<String> {
        ImDocument::parse(DOC.to_string()).unwrap()
    }

    fn at(path: &str) -> (usize, usize, bool) {
        let d = doc();
        let loc = span_of_path(&d, path);
        let (l, c) = line_col(DOC, loc.span.start);
        (l, c, loc.exact)
    }

    #[test]
    fn paths_parse_and_join() {
        let p = parse_path("forcing[1].t_end_s").unwrap();
        assert_eq!(
            p,
            vec![
                Segment::Key("forcing".into()),
                Segment::Index(1),
                Segment::Key("t_end_s".into())
            ]
        );
        assert_eq!(join_path(&p), "forcing[1].t_end_s");
        assert_eq!(template_of("forcing[1].t_end_s"), "forcing[].t_end_s");
        assert_eq!(template_of("a.b[0][2].c"), "a.b[][].c");
        assert!(parse_path("a..b").is_none());
        assert!(parse_path("a[x]").is_none());
        assert!(parse_path("a[1").is_none());
        assert!(parse_path("").is_none());
    }

    #[test]
    fn line_col_counts_from_one_in_characters() {
        assert_eq!(line_col("abc\ndef", 0), (1, 1));
        assert_eq!(line_col("abc\ndef", 5), (2, 2));
        // "é" is two bytes but one column.
        assert_eq!(line_col("é = 1", 3), (1, 3));
        assert_eq!(line_col("ab", 99), (1, 3));
    }

    #[test]
    fn value_spans_point_at_the_value() {
        // "mass_kg = -3" on line 4: the value starts at column 11.
        assert_eq!(at("vehicle.mass_kg"), (4, 11, true));
        // Second [[forcing]] table, t_end_s on line 12.
        assert_eq!(at("forcing[1].t_end_s"), (12, 11, true));
        assert_eq!(at("forcing[0].t_end_s"), (8, 11, true));
        // Array element: "steady_state_window_s = [20.0, 60.0]", 60.0 at column 32.
        assert_eq!(at("metrics.steady_state_window_s[1]"), (15, 32, true));
        // Inline-table member.
        assert_eq!(at("gnss.outliers.magnitude_m"), (17, 47, true));
    }

    #[test]
    fn missing_keys_fall_back_to_the_nearest_ancestor() {
        // vehicle.inertia_kgm2 is not written: point at the [vehicle] header.
        assert_eq!(at("vehicle.inertia_kgm2"), (3, 1, false));
        // Nothing of [sim] exists: document start.
        assert_eq!(at("sim.dt_s"), (1, 1, false));
        // Out-of-range array-of-tables index: the [[forcing]] key.
        assert!(!at("forcing[5].t_end_s").2);
    }

    #[test]
    fn offsets_map_back_to_dotted_paths() {
        let d = doc();
        let off = DOC.find("-3").unwrap();
        assert_eq!(path_at_offset(&d, off).as_deref(), Some("vehicle.mass_kg"));
        let off = DOC.find("t_end_s = 5").unwrap();
        assert_eq!(
            path_at_offset(&d, off).as_deref(),
            Some("forcing[1].t_end_s")
        );
        let off = DOC.find("60.0").unwrap();
        assert_eq!(
            path_at_offset(&d, off).as_deref(),
            Some("metrics.steady_state_window_s[1]")
        );
        let off = DOC.find("# bad").unwrap();
        assert_eq!(path_at_offset(&d, off), None);
    }
}
