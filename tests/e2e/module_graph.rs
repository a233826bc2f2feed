//! The module graph of one crate, read from its sources (std only), for the
//! "no import loop inside a crate" test of [`super::architecture`].
//!
//! A node is a source file (an inline `mod name { … }` belongs to its
//! file); an edge A → B says that A's code names an item of B: a path
//! starting `crate::`, `super::`, `self::` or with a child module's name
//! (in `use` trees and in expressions), resolved through the `use`
//! declarations (re-exports, globs) to the file that defines the item.
//! `#[cfg(test)]` items are left out (a test module may use anything of its
//! parent), and so are comments and string literals. Declaring `mod child;`
//! is not an edge.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module: its path from the crate root and the file that holds it.
#[derive(Debug, Clone)]
pub struct Module {
    /// `["estimators", "tables"]`; empty for the crate root.
    pub path: Vec<String>,
    /// Index of its file in [`ModuleGraph::files`].
    pub file: usize,
    /// Index of its parent module (`None` for the root).
    pub parent: Option<usize>,
    /// Child modules by name.
    pub children: BTreeMap<String, usize>,
}

/// One file's code without comments, strings and `#[cfg(test)]` items.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The file.
    pub path: PathBuf,
    /// The module the file holds (not its inline modules).
    pub module: usize,
    code: String,
}

/// The modules and files of one crate, and the edges between files.
#[derive(Debug)]
pub struct ModuleGraph {
    /// Every module, root first.
    pub modules: Vec<Module>,
    /// Every file.
    pub files: Vec<SourceFile>,
    /// `(from file, to file)`, `from != to`.
    pub edges: BTreeSet<(usize, usize)>,
    /// For each edge, the first path that made it (`crate::a::B`).
    pub why: BTreeMap<(usize, usize), String>,
    /// Inline modules' byte spans in their file: (file, start, end, module).
    inline: Vec<(usize, usize, usize, usize)>,
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// `text` with comments removed (strings kept), line breaks kept.
fn strip_comments(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == '/' && b.get(i + 1) == Some(&'/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && b.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == '"' || (c == 'r' && matches!(b.get(i + 1), Some('"') | Some('#'))) {
            // Copy a string literal whole (a `//` inside is not a comment).
            let start = i;
            i = string_end(&b, i);
            out.extend(&b[start..i]);
        } else if c == '\'' {
            // A char literal ('"', '\'') or a lifetime.
            let end = char_literal_end(&b, i);
            out.extend(&b[i..end]);
            i = end;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// The end (exclusive) of the char literal or lifetime at `i`.
fn char_literal_end(b: &[char], i: usize) -> usize {
    if b.get(i + 1) == Some(&'\\') {
        let mut j = i + 3;
        while j < b.len() && b[j] != '\'' {
            j += 1;
        }
        return (j + 1).min(b.len());
    }
    if b.get(i + 2) == Some(&'\'') {
        return i + 3;
    }
    i + 1
}

/// The end (exclusive) of the string literal at `i` (`"…"`, `r"…"`, `r#"…"#`).
fn string_end(b: &[char], i: usize) -> usize {
    if b[i] == 'r' {
        let mut j = i + 1;
        let mut hashes = 0;
        while b.get(j) == Some(&'#') {
            hashes += 1;
            j += 1;
        }
        if b.get(j) != Some(&'"') {
            return i + 1;
        }
        j += 1;
        while j < b.len() {
            if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                return j + 1 + hashes;
            }
            j += 1;
        }
        return b.len();
    }
    // An identifier ending in r (`for"`) is not a raw string: only `r` at
    // an identifier start is; a plain string starts at `"`.
    let mut j = i + 1;
    while j < b.len() {
        match b[j] {
            '\\' => j += 2,
            '"' => return j + 1,
            _ => j += 1,
        }
    }
    b.len()
}

/// `code` with string literals emptied (`""`), line breaks kept.
fn strip_strings(code: &str) -> String {
    let b: Vec<char> = code.chars().collect();
    let mut out = String::with_capacity(code.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let raw_start = c == 'r'
            && matches!(b.get(i + 1), Some('"') | Some('#'))
            && (i == 0
                || !is_ident(b[i - 1])
                || (b[i - 1] == 'b' && (i < 2 || !is_ident(b[i - 2]))));
        if c == '"' || raw_start {
            let end = string_end(&b, i);
            if end == i + 1 && raw_start {
                out.push(c);
                i += 1;
                continue;
            }
            out.push_str("\"\"");
            out.extend(b[i..end].iter().filter(|&&c| c == '\n'));
            i = end;
        } else if c == '\'' {
            let end = char_literal_end(&b, i);
            if end == i + 1 {
                out.push(c);
            } else {
                out.push_str("' '");
            }
            i = end;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// The index just past the item that starts at `i` (through its `;` or its
/// matching `}`, whichever ends it).
fn item_end(code: &[u8], mut i: usize) -> usize {
    let mut depth = 0usize;
    while i < code.len() {
        match code[i] {
            b'{' => depth += 1,
            b'}' => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return i + 1;
                }
            }
            b';' if depth == 0 => return i + 1,
            _ => {}
        }
        i += 1;
    }
    code.len()
}

/// Skips whitespace and further attributes after `i`.
fn skip_attributes(code: &[u8], mut i: usize) -> usize {
    loop {
        while i < code.len() && code[i].is_ascii_whitespace() {
            i += 1;
        }
        if code[i..].starts_with(b"#[") {
            let mut depth = 0;
            while i < code.len() {
                match code[i] {
                    b'[' => depth += 1,
                    b']' => {
                        depth -= 1;
                        if depth == 0 {
                            i += 1;
                            break;
                        }
                    }
                    _ => {}
                }
                i += 1;
            }
        } else {
            return i;
        }
    }
}

/// `code` with every `#[cfg(test)]` item blanked (line breaks kept).
fn drop_test_items(code: &str) -> String {
    let mut bytes = code.as_bytes().to_vec();
    let mut from = 0;
    while let Some(k) = code[from..].find("#[cfg(test)]") {
        let start = from + k;
        let item = skip_attributes(&bytes, start + "#[cfg(test)]".len());
        let end = item_end(&bytes, item);
        for b in &mut bytes[start..end] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
        from = end;
    }
    String::from_utf8(bytes).expect("ASCII blanks keep UTF-8")
}

/// A `mod name;` declaration or an inline `mod name { … }` block.
struct ModDecl {
    name: String,
    /// Its `#[path = "…"]`, if any.
    path: Option<String>,
    /// The byte span of an inline module's block.
    inline: Option<(usize, usize)>,
}

/// The module declarations of comment-free `code`.
fn mod_decls(code: &str) -> Vec<ModDecl> {
    let bytes = code.as_bytes();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = code[from..].find("mod ") {
        let at = from + k;
        from = at + 4;
        if at > 0 && is_ident(bytes[at - 1] as char) {
            continue;
        }
        let rest = &code[at + 4..];
        let name: String = rest
            .trim_start()
            .chars()
            .take_while(|&c| is_ident(c))
            .collect();
        if name.is_empty() {
            continue;
        }
        let after = rest.trim_start()[name.len()..].trim_start();
        // The attributes just before: a #[path = "…"] among them.
        let before = &code[..at];
        let line_start = before.rfind([';', '}', '{']).map_or(0, |p| p + 1);
        let attrs = &code[line_start..at];
        let path = attrs.find("#[path").and_then(|p| {
            let s = &attrs[p..];
            let q1 = s.find('"')?;
            let q2 = s[q1 + 1..].find('"')?;
            Some(s[q1 + 1..q1 + 1 + q2].to_string())
        });
        if after.starts_with(';') {
            out.push(ModDecl {
                name,
                path,
                inline: None,
            });
        } else if after.starts_with('{') {
            let open = at + 4 + (rest.len() - after.len());
            let end = item_end(bytes, open);
            out.push(ModDecl {
                name,
                path: None,
                inline: Some((open, end)),
            });
        }
    }
    out
}

/// The names `code` defines as items at any depth (struct, enum, fn, …).
fn defined_names(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let words: Vec<&str> = code
        .split(|c: char| !is_ident(c) && c != '!')
        .filter(|w| !w.is_empty())
        .collect();
    for w in words.windows(2) {
        if matches!(
            w[0],
            "struct" | "enum" | "fn" | "const" | "static" | "trait" | "type" | "union" | "mod"
        ) {
            out.insert(w[1].to_string());
        }
        if w[0] == "macro_rules!" {
            out.insert(w[1].to_string());
        }
    }
    out
}

/// Every path a `use` tree or an expression spells from byte `i` of `code`:
/// segments, the last one `*` for a glob. `i` is at the first segment.
fn paths_at(code: &[u8], i: usize) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    tree(code, i, Vec::new(), &mut out);
    out
}

fn skip_ws(code: &[u8], mut i: usize) -> usize {
    while i < code.len() && code[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// Parses a use tree at `i` after `prefix`; returns the index after it.
fn tree(code: &[u8], i: usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    let mut path = prefix;
    let mut i = skip_ws(code, i);
    loop {
        if i < code.len() && code[i] == b'{' {
            i += 1;
            loop {
                i = skip_ws(code, i);
                if i >= code.len() {
                    return i;
                }
                if code[i] == b'}' {
                    return i + 1;
                }
                i = tree(code, i, path.clone(), out);
                i = skip_ws(code, i);
                if i < code.len() && code[i] == b',' {
                    i += 1;
                }
            }
        }
        if i < code.len() && code[i] == b'*' {
            path.push("*".into());
            out.push(path);
            return i + 1;
        }
        let start = i;
        while i < code.len() && is_ident(code[i] as char) {
            i += 1;
        }
        if start == i {
            // Not a path segment (a generic `<`, an operator): skip one byte
            // so a malformed tree cannot stall the parser.
            if !path.is_empty() {
                out.push(path);
            }
            return (i + 1).min(code.len());
        }
        path.push(String::from_utf8_lossy(&code[start..i]).into_owned());
        let j = skip_ws(code, i);
        if code[j..].starts_with(b"::") {
            i = skip_ws(code, j + 2);
            continue;
        }
        out.push(path);
        return i;
    }
}

impl ModuleGraph {
    /// Reads the crate whose root file is `root` (`src/lib.rs`, `src/main.rs`).
    pub fn read(root: &Path) -> Self {
        let mut g = ModuleGraph {
            modules: Vec::new(),
            files: Vec::new(),
            edges: BTreeSet::new(),
            why: BTreeMap::new(),
            inline: Vec::new(),
        };
        g.add_file(root.to_path_buf(), Vec::new(), None, true);
        g.link();
        g
    }

    /// Adds the module in `file` and, recursively, its children.
    fn add_file(
        &mut self,
        file: PathBuf,
        path: Vec<String>,
        parent: Option<usize>,
        owns_dir: bool,
    ) -> usize {
        let text =
            std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let no_comments = drop_test_items(&strip_comments(&text));
        let code = strip_strings(&no_comments);
        let fi = self.files.len();
        let mi = self.modules.len();
        self.modules.push(Module {
            path: path.clone(),
            file: fi,
            parent,
            children: BTreeMap::new(),
        });
        if let Some(p) = parent {
            let name = path.last().cloned().unwrap_or_default();
            self.modules[p].children.insert(name, mi);
        }
        self.files.push(SourceFile {
            path: file.clone(),
            module: mi,
            code: code.clone(),
        });
        // Children live in the file's directory (lib.rs, main.rs, mod.rs)
        // or in a directory named after the module.
        let dir = if owns_dir {
            file.parent().unwrap().to_path_buf()
        } else {
            file.with_extension("")
        };
        // Inline modules, outermost first (a `mod x;` inside one would need
        // a directory of its own; there is none in this tree).
        for ModDecl {
            name,
            path: attr,
            inline,
        } in mod_decls(&no_comments)
        {
            // The module an inline block sits in: the innermost inline span
            // around it, else the file's.
            let here = self.inline_at(fi, inline.map_or(0, |s| s.0).saturating_sub(1), mi);
            if let Some((open, end)) = inline {
                let parent_path = self.modules[here].path.clone();
                let im = self.modules.len();
                let mut p = parent_path;
                p.push(name.clone());
                self.modules.push(Module {
                    path: p,
                    file: fi,
                    parent: Some(here),
                    children: BTreeMap::new(),
                });
                self.modules[here].children.insert(name, im);
                self.inline.push((fi, open, end, im));
            } else {
                let child_file = match attr {
                    Some(a) => file.parent().unwrap().join(a),
                    None => {
                        let a = dir.join(format!("{name}.rs"));
                        if a.exists() {
                            a
                        } else {
                            dir.join(&name).join("mod.rs")
                        }
                    }
                };
                let owns = child_file.file_name().is_some_and(|n| n == "mod.rs");
                let mut p = path.clone();
                p.push(name);
                self.add_file(child_file, p, Some(mi), owns);
            }
        }
        mi
    }

    /// The innermost module at byte `pos` of file `fi` (`file_module` if
    /// no inline module encloses it).
    fn inline_at(&self, fi: usize, pos: usize, file_module: usize) -> usize {
        self.inline
            .iter()
            .filter(|(f, s, e, _)| *f == fi && *s < pos && pos < *e)
            .max_by_key(|(_, s, _, _)| *s)
            .map_or(file_module, |x| x.3)
    }

    /// The module a `use`-visible `name` in module `m` comes from, if it is
    /// imported or re-exported there: follows `use` declarations.
    fn imports_of(&self, m: usize) -> Vec<(String, Vec<String>)> {
        // Every use tree in the module's own code (inline modules included,
        // a close enough approximation for re-exports).
        let code = &self.files[self.modules[m].file].code;
        let bytes = code.as_bytes();
        let mut out = Vec::new();
        let mut from = 0;
        while let Some(k) = code[from..].find("use ") {
            let at = from + k;
            from = at + 4;
            if at > 0 && is_ident(bytes[at - 1] as char) {
                continue;
            }
            for p in paths_at(bytes, at + 4) {
                let name = p.last().cloned().unwrap_or_default();
                out.push((name, p));
            }
        }
        // `x as y`: the tree parser stops at `as`; good enough (aliases of
        // crate items are rare and still resolve to the right module).
        out
    }

    /// Resolves `path` (relative to module `m`) to the module that defines
    /// its item; `None` for a path outside the crate.
    fn resolve(&self, m: usize, path: &[String], depth: usize) -> Option<usize> {
        if depth > 16 || path.is_empty() {
            return None;
        }
        let mut cur = m;
        let mut rest = path;
        match path[0].as_str() {
            "crate" => {
                cur = 0;
                rest = &path[1..];
            }
            "self" => rest = &path[1..],
            "super" => {
                while rest.first().map(String::as_str) == Some("super") {
                    cur = self.modules[cur].parent?;
                    rest = &rest[1..];
                }
            }
            first => {
                if !self.modules[m].children.contains_key(first) {
                    return None;
                }
            }
        }
        // Walk the module segments.
        while let Some(seg) = rest.first() {
            match self.modules[cur].children.get(seg) {
                Some(&c) if rest.len() > 1 || !self.defines(cur, seg) => {
                    cur = c;
                    rest = &rest[1..];
                }
                _ => break,
            }
        }
        let Some(item) = rest.first() else {
            return Some(cur);
        };
        Some(self.item_home(cur, item, depth).unwrap_or(cur))
    }

    /// Whether module `m`'s file defines `name` as an item.
    fn defines(&self, m: usize, name: &str) -> bool {
        let f = self.modules[m].file;
        let code = &self.files[f].code;
        defined_names(code).contains(name)
    }

    /// The module that defines `item`, as seen from module `m`.
    fn item_home(&self, m: usize, item: &str, depth: usize) -> Option<usize> {
        if item == "*" || self.defines(m, item) {
            return Some(m);
        }
        let imports = self.imports_of(m);
        for (name, p) in &imports {
            if name == item {
                if let Some(t) = self.resolve(m, p, depth + 1) {
                    return Some(t);
                }
            }
        }
        for (name, p) in &imports {
            if name == "*" {
                if let Some(g) = self.resolve(m, &p[..p.len() - 1], depth + 1) {
                    if g != m {
                        if let Some(t) = self.item_home(g, item, depth + 1) {
                            if self.defines(t, item) {
                                return Some(t);
                            }
                        }
                    }
                }
            }
        }
        None
    }

    /// Finds the edges: every path in every file, resolved.
    fn link(&mut self) {
        let mut edges = BTreeSet::new();
        let mut why = BTreeMap::new();
        for (fi, f) in self.files.iter().enumerate() {
            let bytes = f.code.as_bytes();
            let mut i = 0;
            while i < bytes.len() {
                let c = bytes[i] as char;
                let starts = is_ident(c)
                    && (i == 0 || {
                        let p = bytes[i - 1] as char;
                        !is_ident(p) && p != '$' && p != ':' && p != '.'
                    });
                if !starts {
                    i += 1;
                    continue;
                }
                let mut j = i;
                while j < bytes.len() && is_ident(bytes[j] as char) {
                    j += 1;
                }
                let word = &f.code[i..j];
                let m = self.inline_at(fi, i, f.module);
                let k = skip_ws(bytes, j);
                let is_path = bytes[k..].starts_with(b"::")
                    && (matches!(word, "crate" | "super" | "self")
                        || self.modules[m].children.contains_key(word));
                if is_path {
                    for p in paths_at(bytes, i) {
                        if let Some(t) = self.resolve(m, &p, 0) {
                            let tf = self.modules[t].file;
                            if tf != fi {
                                edges.insert((fi, tf));
                                why.entry((fi, tf)).or_insert_with(|| p.join("::"));
                            }
                        }
                    }
                }
                i = j;
            }
        }
        self.edges = edges;
        self.why = why;
    }

    /// The edges between sibling modules: an edge between files whose
    /// modules are not nested is lifted to the two children of their
    /// deepest common ancestor that contain them (so `a → b::c` and
    /// `b::d → a` are the loop `a ↔ b`). Returns (from, to) module pairs.
    pub fn sibling_edges(&self) -> BTreeSet<(usize, usize)> {
        let chain = |m: usize| {
            let mut c = vec![m];
            while let Some(p) = self.modules[*c.last().unwrap()].parent {
                c.push(p);
            }
            c.reverse();
            c
        };
        let mut out = BTreeSet::new();
        for &(fa, fb) in &self.edges {
            let (ca, cb) = (chain(self.files[fa].module), chain(self.files[fb].module));
            let common = ca.iter().zip(&cb).take_while(|(x, y)| x == y).count();
            if common < ca.len() && common < cb.len() {
                out.insert((ca[common], cb[common]));
            }
        }
        out
    }

    /// A module's path, `crate` for the root.
    pub fn module_name(&self, m: usize) -> String {
        if self.modules[m].path.is_empty() {
            "crate".into()
        } else {
            self.modules[m].path.join("::")
        }
    }

    /// A file's name relative to `base`.
    pub fn name(&self, f: usize, base: &Path) -> String {
        let p = &self.files[f].path;
        p.strip_prefix(base).unwrap_or(p).display().to_string()
    }

    /// The import loops: the strongly connected components (more than one
    /// module) of the sibling edges ([`ModuleGraph::sibling_edges`]), each
    /// sorted by module path.
    pub fn sibling_loops(&self) -> Vec<Vec<usize>> {
        let mut adj = vec![Vec::new(); self.modules.len()];
        for (a, b) in self.sibling_edges() {
            adj[a].push(b);
        }
        let mut out: Vec<Vec<usize>> = strong_components(&adj)
            .into_iter()
            .filter(|c| c.len() > 1)
            .map(|mut c| {
                c.sort_by_key(|&m| self.modules[m].path.clone());
                c
            })
            .collect();
        out.sort_by_key(|c| self.modules[c[0]].path.clone());
        out
    }

    /// The file edges (with the path that made each) that close loop `l`.
    pub fn loop_evidence(&self, l: &[usize]) -> Vec<(usize, usize, String)> {
        let inside = |f: usize| {
            let mut m = Some(self.files[f].module);
            while let Some(x) = m {
                if l.contains(&x) {
                    return Some(x);
                }
                m = self.modules[x].parent;
            }
            None
        };
        self.why
            .iter()
            .filter_map(|(&(a, b), p)| match (inside(a), inside(b)) {
                (Some(x), Some(y)) if x != y => Some((a, b, p.clone())),
                _ => None,
            })
            .collect()
    }
}

/// Tarjan's strongly connected components of the graph `adj` (iterative).
fn strong_components(adj: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let n = adj.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on = vec![false; n];
    let mut stack = Vec::new();
    let mut next = 0;
    let mut out = Vec::new();
    for s in 0..n {
        if index[s] != usize::MAX {
            continue;
        }
        let mut call: Vec<(usize, usize)> = vec![(s, 0)];
        index[s] = next;
        low[s] = next;
        next += 1;
        stack.push(s);
        on[s] = true;
        while let Some(&mut (v, ref mut k)) = call.last_mut() {
            if *k < adj[v].len() {
                let w = adj[v][*k];
                *k += 1;
                if index[w] == usize::MAX {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on[w] = true;
                    call.push((w, 0));
                } else if on[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut comp = Vec::new();
                    while let Some(w) = stack.pop() {
                        on[w] = false;
                        comp.push(w);
                        if w == v {
                            break;
                        }
                    }
                    out.push(comp);
                }
            }
        }
    }
    out
}

/// The functions of a source file `text` longer than `limit` lines, outside
/// `#[cfg(test)]` items, as `(name, first line, lines)`: from the line of
/// `fn` to the line of the body's closing brace (comments and strings do
/// not count as braces).
pub fn long_functions(text: &str, limit: usize) -> Vec<(String, usize, usize)> {
    let code = strip_strings(&drop_test_items(&strip_comments(text)));
    let b = code.as_bytes();
    let line_of = |i: usize| 1 + b[..i].iter().filter(|&&c| c == b'\n').count();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(off) = code[from..].find("fn ") {
        let at = from + off;
        from = at + 3;
        if at > 0 && is_ident(b[at - 1] as char) {
            continue;
        }
        let name: String = code[at + 3..]
            .trim_start()
            .chars()
            .take_while(|&c| is_ident(c))
            .collect();
        if name.is_empty() {
            continue; // `fn(` of a function pointer type
        }
        // The body starts at the first `{` outside the signature's
        // parentheses and brackets (`[u8; 4]` holds a `;`); a `;` there
        // ends a body-less declaration.
        let mut depth = 0i32;
        let mut body = None;
        for (i, &c) in b.iter().enumerate().skip(at) {
            match c {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b'{' if depth == 0 => {
                    body = Some(i);
                    break;
                }
                b';' if depth == 0 => break,
                _ => {}
            }
        }
        let Some(open) = body else { continue };
        let (first, last) = (line_of(at), line_of(item_end(b, open) - 1));
        if last - first + 1 > limit {
            out.push((name, first, last - first + 1));
        }
    }
    out
}
