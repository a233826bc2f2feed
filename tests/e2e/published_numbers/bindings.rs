//! Bindings `FILE:ANCHOR#N[*FACTOR]`: parsing them, resolving them to one
//! source value, and proposing them for an unbound number.

use std::cell::RefCell;
use std::collections::HashMap;

use super::docs::{commands, repo_root, Entry};
use super::scan::{numbers_anywhere, Num};

/// One binding `FILE:ANCHOR#N[*FACTOR]`: the `N`th number (from 1) after
/// `ANCHOR` on the first line of FILE whose text (leading blanks aside)
/// starts with ANCHOR, times FACTOR (a unit change; 1 when absent).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Binding {
    pub(super) file: String,
    pub(super) anchor: String,
    pub(super) n: usize,
    pub(super) factor: f64,
}

impl std::fmt::Display for Binding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}#{}", self.file, self.anchor, self.n)?;
        if self.factor != 1.0 {
            write!(f, "*{}", self.factor)?;
        }
        Ok(())
    }
}

pub(super) fn parse_binding(s: &str) -> Result<Binding, String> {
    let s = s.trim();
    let bad = || format!("binding {s:?}: expected FILE:ANCHOR#N[*FACTOR]");
    let (file, rest) = s.split_once(':').ok_or_else(bad)?;
    let (anchor, tail) = rest.rsplit_once('#').ok_or_else(bad)?;
    let (n, factor) = match tail.split_once('*') {
        Some((n, f)) => (n, f.trim().parse::<f64>().map_err(|_| bad())?),
        None => (tail, 1.0),
    };
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    let anchor = anchor.trim();
    if file.trim().is_empty() || anchor.is_empty() || n == 0 {
        return Err(bad());
    }
    Ok(Binding {
        file: file.trim().to_string(),
        anchor: anchor.to_string(),
        n,
        factor,
    })
}

/// The comments of one doc line: its inputs and its bindings, in order.
/// Only comments that open and close on the line count.
pub(super) fn line_comments(line: &str) -> (Vec<String>, Vec<String>) {
    let mut inputs = Vec::new();
    let mut bindings = Vec::new();
    let mut rest = line;
    while let Some(i) = rest.find("<!--") {
        let after = &rest[i + 4..];
        let Some(end) = after.find("-->") else { break };
        let body = after[..end].trim();
        if let Some(b) = body.strip_prefix('=') {
            bindings.extend(
                b.split(';')
                    .map(str::trim)
                    .filter(|s| !s.is_empty())
                    .map(str::to_string),
            );
        } else if let Some(v) = body.strip_prefix("input:") {
            inputs.push(v.to_string());
        }
        rest = &after[end + 3..];
    }
    (inputs, bindings)
}

/// Reads source files once and resolves bindings once (the mutation test
/// checks every doc thousands of times).
pub(super) struct Ctx {
    pub(super) entries: Vec<Entry>,
    pub(super) files: RefCell<HashMap<String, Result<String, String>>>,
    pub(super) values: RefCell<HashMap<String, Result<f64, String>>>,
}

impl Ctx {
    pub(super) fn new() -> Self {
        Ctx {
            entries: commands(),
            files: RefCell::new(HashMap::new()),
            values: RefCell::new(HashMap::new()),
        }
    }

    pub(super) fn file(&self, rel: &str) -> Result<String, String> {
        self.files
            .borrow_mut()
            .entry(rel.to_string())
            .or_insert_with(|| {
                std::fs::read_to_string(repo_root().join(rel)).map_err(|e| format!("{rel}: {e}"))
            })
            .clone()
    }

    /// The value a binding names (its file already resolved to a path).
    pub(super) fn value(&self, path: &str, b: &Binding) -> Result<f64, String> {
        let key = format!("{path}\u{0}{}\u{0}{}", b.anchor, b.n);
        if let Some(v) = self.values.borrow().get(&key) {
            return v.clone().map(|v| v * b.factor);
        }
        let v = self.file(path).and_then(|text| {
            let start = anchor_end(&text, &b.anchor)
                .ok_or_else(|| format!("no line of {path} starts with {:?}", b.anchor))?;
            numbers_anywhere(&text[start..])
                .get(b.n - 1)
                .map(|n| n.value)
                .ok_or_else(|| format!("{path}: fewer than {} numbers after {:?}", b.n, b.anchor))
        });
        self.values.borrow_mut().insert(key, v.clone());
        v.map(|v| v * b.factor)
    }
}

/// The byte offset just after `anchor` on the first line of `text` that
/// starts with it (leading blanks aside).
pub(super) fn anchor_end(text: &str, anchor: &str) -> Option<usize> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let indent = line.len() - line.trim_start().len();
        if line[indent..].starts_with(anchor) {
            return Some(offset + indent + anchor.len());
        }
        offset += line.len();
    }
    None
}

/// A binding's FILE resolved among the doc's sources: a source path, or the
/// end of exactly one (after a `/`).
pub(super) fn resolve_file<'a>(sources: &'a [String], file: &str) -> Result<&'a str, String> {
    let hits: Vec<&String> = sources
        .iter()
        .filter(|s| *s == file || s.ends_with(&format!("/{file}")))
        .collect();
    match hits.as_slice() {
        [one] => Ok(one.as_str()),
        [] => Err(format!(
            "{file} is not one of the doc's sources or block files"
        )),
        _ => Err(format!(
            "{file} names more than one source; give more of its path"
        )),
    }
}

/// The shortest binding of the source number at byte `at` of `text` (file
/// named `file`): an anchor at the start of its line or of one of the five
/// lines above, the shortest prefix that holds a letter, ends before the
/// number and is found first on that line.
pub(super) fn binding_for(file: &str, text: &str, at: usize) -> Option<Binding> {
    let starts: Vec<usize> = std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .filter(|&i| i < text.len())
        .collect();
    let line = starts.partition_point(|&s| s <= at).checked_sub(1)?;
    // Anchors without numbers first (they survive a regenerated value).
    for with_numbers in [false, true] {
        for l in (line.saturating_sub(5)..=line).rev() {
            if let Some(b) = anchor_on_line(file, text, &starts, l, at, with_numbers) {
                return Some(b);
            }
        }
    }
    None
}

pub(super) fn anchor_on_line(
    file: &str,
    text: &str,
    starts: &[usize],
    l: usize,
    at: usize,
    with_numbers: bool,
) -> Option<Binding> {
    {
        let end = starts.get(l + 1).copied().unwrap_or(text.len());
        let raw = text[starts[l]..end].trim_end_matches('\n');
        let indent = raw.len() - raw.trim_start().len();
        let body = &raw[indent..];
        let mut cut = 0;
        for (i, c) in body.char_indices() {
            let boundary = c == ' ' || c == '\t';
            if !boundary {
                continue;
            }
            cut = i;
            let anchor = &body[..cut];
            if !with_numbers && !numbers_anywhere(anchor).is_empty() {
                return None;
            }
            if let Some(b) = try_anchor(file, text, starts[l] + indent, anchor, at) {
                return Some(b);
            }
        }
        if cut < body.len() && (with_numbers || numbers_anywhere(body).is_empty()) {
            if let Some(b) = try_anchor(file, text, starts[l] + indent, body, at) {
                return Some(b);
            }
        }
    }
    None
}

pub(super) fn try_anchor(
    file: &str,
    text: &str,
    line_at: usize,
    anchor: &str,
    at: usize,
) -> Option<Binding> {
    let anchor = anchor.trim_end();
    let usable = !anchor.is_empty()
        && anchor.chars().any(char::is_alphabetic)
        && !anchor.contains(';')
        && !anchor.contains("-->")
        && line_at + anchor.len() <= at;
    if !usable || anchor_end(text, anchor) != Some(line_at + anchor.len()) {
        return None;
    }
    let start = line_at + anchor.len();
    let n = numbers_anywhere(&text[start..])
        .iter()
        .position(|n| n.start + start == at)?;
    Some(Binding {
        file: file.to_string(),
        anchor: anchor.to_string(),
        n: n + 1,
        factor: 1.0,
    })
}

/// The words of a line worth comparing (letters, three or more).
pub(super) fn words(s: &str) -> Vec<String> {
    s.split(|c: char| !c.is_alphabetic())
        .filter(|w| w.chars().count() >= 3)
        .map(str::to_lowercase)
        .collect()
}

/// The whitespace-separated tokens just before and just after the number at
/// `start..end` of `text` (punctuation trimmed, lower case).
pub(super) fn neighbours(text: &str, start: usize, end: usize) -> (String, String) {
    let trim = |s: &str| {
        s.trim_matches(|c: char| ",.;:()[]|*\"'".contains(c))
            .to_lowercase()
    };
    let before = text[..start].trim_end_matches(['-', '−']);
    let prev = if before.ends_with(char::is_whitespace) {
        before.split_whitespace().next_back().unwrap_or_default()
    } else {
        ""
    };
    let after = &text[end..];
    let next = after.split_whitespace().next().unwrap_or_default();
    let next = if after.starts_with(char::is_whitespace) || next.starts_with(['%', '×', 'x']) {
        next
    } else {
        ""
    };
    (trim(prev), trim(next))
}

/// A proposed binding for an unbound prose number: the source places that
/// hold its digits, best first (most words shared with the prose line).
pub(super) fn suggestions(
    ctx: &Ctx,
    sources: &[String],
    prose: &str,
    line: (usize, usize),
    n: &Num,
) -> Vec<(usize, Binding)> {
    let prose_line = &prose[line.0..line.1];
    let mine = words(prose_line);
    let (my_prev, my_next) = neighbours(prose, n.start, n.end);
    let mut out = Vec::new();
    for src in sources {
        let Ok(text) = ctx.file(src) else { continue };
        let short = shortest_name(sources, src);
        for cand in numbers_anywhere(&text) {
            // The same digits, or an integer that rounds a source's fraction:
            // prose quotes a timing or a size to the unit (403 ns for 403.36),
            // which the check accepts, so the proposals must offer it too.
            let rounded = n.decimals == 0 && !n.exponent && !cand.exponent && n.is(cand.value);
            if !n.same_as(&cand) && !rounded {
                continue;
            }
            let Some(b) = binding_for(&short, &text, cand.start) else {
                continue;
            };
            let line_start = text[..cand.start].rfind('\n').map_or(0, |i| i + 1);
            let line_end = text[cand.start..]
                .find('\n')
                .map_or(text.len(), |i| cand.start + i);
            let theirs = words(&format!("{} {}", b.anchor, &text[line_start..line_end]));
            let (prev, next) = neighbours(&text, cand.start, cand.end);
            let adjacent = 10 * usize::from(!next.is_empty() && next == my_next)
                + 5 * usize::from(!prev.is_empty() && prev == my_prev);
            let score = adjacent + mine.iter().filter(|w| theirs.contains(w)).count();
            out.push((score, b));
        }
    }
    out.sort_by_key(|s| std::cmp::Reverse(s.0));
    out
}

/// The shortest end of `src`'s path (after a `/`) that names it alone.
pub(super) fn shortest_name(sources: &[String], src: &str) -> String {
    let parts: Vec<&str> = src.split('/').collect();
    for k in (0..parts.len()).rev() {
        let name = parts[k..].join("/");
        if resolve_file(sources, &name).is_ok_and(|p| p == src) {
            return name;
        }
    }
    src.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::published_numbers::scan::numbers;

    #[test]
    fn a_binding_names_one_value_and_rounding_keeps_every_digit() {
        let n = |s: &str| numbers(s).remove(0);
        assert!(n("403").is(403.36) && !n("404").is(403.36));
        assert!(n("0.620").is(0.62) && !n("0.621").is(0.62));
        assert!(n("1.45e-14").is(1.4512e-14) && !n("1.46e-14").is(1.4512e-14));
        assert!(n("3,150").is(3150.0) && n("−0.7").is(-0.7));
        let b = parse_binding("estimators.txt: iteration/cascade/straight_60s #2").unwrap();
        assert_eq!(
            (b.anchor.as_str(), b.n, b.factor),
            ("iteration/cascade/straight_60s", 2, 1.0)
        );
        let src =
            "a\n  time: [1 µs 2 µs 3 µs]\niteration/a\n  time: [399.22 µs 403.36 µs 407.35 µs]\n";
        let at = src.find("403.36").unwrap();
        let found = binding_for("f", src, at).unwrap();
        assert_eq!(found.to_string(), "f:iteration/a#2");
        let ctx = Ctx::new();
        ctx.files
            .borrow_mut()
            .insert("s/f".into(), Ok(src.to_string()));
        assert_eq!(ctx.value("s/f", &found), Ok(403.36));
        let sources = vec!["s/f".to_string()];
        assert_eq!(resolve_file(&sources, "f"), Ok("s/f"));
        assert_eq!(
            line_comments("a 2 <!-- input: 2 --> <!-- = f:x#1; f:y#2 -->").1,
            ["f:x#1", "f:y#2"]
        );
    }
}
