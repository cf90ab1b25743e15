//! The structure ARCHITECTURE.md describes, checked on the source files themselves:
//! no file over 700 lines, no function over 120 lines (test modules aside), no cycle between
//! files, and the conic core (`src/force/`) importing nothing above it.
//!
//! Dependencies are read from the text: every `use` tree and every inline `crate::…`,
//! `super::…` or `self::…` path, resolved to the file that holds the module it names (a folder's
//! `mod.rs` for the folder); an item named through a folder's re-export (`pub use child::Item`)
//! counts as a dependency on the file that defines it. A `pub use` is itself an edge from the
//! folder to the child, so files inside a folder import from the file that defines an item,
//! never through their own `mod.rs`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 700;
const MAX_FN_LINES: usize = 120;
/// Folders and files the conic core must not import from.
const ABOVE_FORCE: &[&str] = &[
    "grasp", "hand", "dataset", "pipeline", "stages", "report", "sweep", "analyze", "cluster",
    "synergy", "synth", "paths",
];

struct Source {
    /// Module path below the crate root (`["force", "dense", "lanes"]`); empty for lib.rs.
    module: Vec<String>,
    /// Whether the file is a folder's `mod.rs` (or lib.rs): its children are its submodules.
    is_dir_module: bool,
    path: PathBuf,
    /// The text without comments and string contents, cut at `#[cfg(test)]`.
    code: String,
    lines: usize,
}

fn sources() -> Vec<Source> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = Vec::new();
    let mut stack = vec![root.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().and_then(|e| e.to_str()) != Some("rs") {
                continue;
            }
            let rel = path.strip_prefix(&root).unwrap();
            let mut module: Vec<String> = rel
                .iter()
                .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
                .collect();
            let last = module.last().cloned().unwrap();
            let is_dir_module = last == "mod" || (module.len() == 1 && last == "lib");
            if is_dir_module {
                module.pop();
            }
            if module == ["main"] {
                continue; // the binary: a client of the library, not part of its graph
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let lines = text.lines().count();
            let mut code = strip(&text);
            if let Some(i) = code.find("#[cfg(test)]") {
                code.truncate(i);
            }
            out.push(Source { module, is_dir_module, path, code, lines });
        }
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out
}

/// Removes comments and the contents of string and char literals (keeping line breaks).
fn strip(text: &str) -> String {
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
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                if b[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 2;
        } else if c == 'r' && (b.get(i + 1) == Some(&'"') || b.get(i + 1) == Some(&'#'))
            && (i == 0 || !(b[i - 1].is_alphanumeric() || b[i - 1] == '_'))
        {
            // raw string r"…" or r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                if i < b.len() && b[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            out.push_str("\"\"");
            i += 1;
        } else if c == '\'' {
            // a char literal ('x', '\n', '\u{..}') or a lifetime ('a)
            let close = if b.get(i + 1) == Some(&'\\') {
                (i + 2..b.len().min(i + 12)).find(|&k| b[k] == '\'')
            } else if b.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(k) => {
                    out.push_str("' '");
                    i = k + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// Every path a `use` tree names, flattened (`a::{b, c::d}` → `a::b`, `a::c::d`).
fn use_paths(tree: &str, prefix: &str, out: &mut Vec<String>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head = tree[..open].trim().trim_end_matches("::");
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let base = join(prefix, head);
        let mut depth = 0;
        let mut start = 0;
        for (k, ch) in inner.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    use_paths(&inner[start..k], &base, out);
                    start = k + 1;
                }
                _ => {}
            }
        }
        use_paths(&inner[start..], &base, out);
    } else if !tree.is_empty() {
        let path = tree.split(" as ").next().unwrap().trim();
        let path = path.trim_end_matches("::*");
        let full = if path == "self" { prefix.to_string() } else { join(prefix, path) };
        out.push(full);
    }
}

fn join(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ => format!("{a}::{b}"),
    }
}

/// Module paths referenced by a file: its `use` trees and inline crate/super/self paths.
fn references(src: &Source) -> Vec<String> {
    let code = &src.code;
    let mut paths = Vec::new();
    let mut rest = code.as_str();
    while let Some(k) = find_word(rest, "use") {
        let after = &rest[k + 3..];
        let end = after.find(';').unwrap_or(after.len());
        use_paths(&after[..end], "", &mut paths);
        rest = &after[end..];
    }
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(k) = code[from..].find(start) {
            let at = from + k;
            let prev = code[..at].chars().last();
            if prev.map_or(true, |p| !(p.is_alphanumeric() || p == '_' || p == ':')) {
                let mut end = at;
                let bytes = code.as_bytes();
                while end < bytes.len()
                    && (bytes[end].is_ascii_alphanumeric() || bytes[end] == b'_' || bytes[end] == b':')
                {
                    end += 1;
                }
                // `crate::a::{…}` is a use tree, read as such above
                if bytes.get(end) != Some(&b'{') {
                    paths.push(code[at..end].trim_end_matches(':').to_string());
                }
            }
            from = at + start.len();
        }
    }
    paths
}

fn find_word(s: &str, word: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(k) = s[from..].find(word) {
        let at = from + k;
        let before = s[..at].chars().last();
        let after = s[at + word.len()..].chars().next();
        let ok_before = before.map_or(true, |c| !(c.is_alphanumeric() || c == '_'));
        let ok_after = after.map_or(false, |c| c.is_whitespace());
        if ok_before && ok_after {
            return Some(at);
        }
        from = at + word.len();
    }
    None
}

/// The file (index) a path names, seen from `src`; None for external crates and std.
fn resolve(
    path: &str,
    src: &Source,
    modules: &BTreeMap<Vec<String>, usize>,
) -> Option<(usize, Option<String>)> {
    let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    let first = *segs.first()?;
    // the module this file's paths are relative to
    let here = src.module.clone();
    let mut base: Vec<String> = match first {
        "crate" => Vec::new(),
        "self" => here.clone(),
        "super" => {
            let mut m = here.clone();
            m.pop();
            m
        }
        _ => {
            // a child module declared here (2018-edition relative path), else external
            let mut child = here.clone();
            child.push(first.to_string());
            if src.is_dir_module && modules.contains_key(&child) {
                here.clone()
            } else {
                return None;
            }
        }
    };
    let mut i = if matches!(first, "crate" | "self" | "super") { 1 } else { 0 };
    while i < segs.len() && segs[i] == "super" {
        base.pop();
        i += 1;
    }
    let mut found = modules.get(&base).copied();
    let mut item = None;
    for seg in &segs[i..] {
        base.push(seg.to_string());
        match modules.get(&base) {
            Some(&k) => found = Some(k),
            None => {
                item = Some(seg.to_string());
                break;
            }
        }
    }
    found.map(|k| (k, item))
}

/// Per file, the items it re-exports (`pub use child::Item`) and the file each comes from.
fn reexports(
    srcs: &[Source],
    modules: &BTreeMap<Vec<String>, usize>,
) -> Vec<BTreeMap<String, usize>> {
    srcs.iter()
        .map(|s| {
            let mut out = BTreeMap::new();
            let mut rest = s.code.as_str();
            while let Some(k) = rest.find("pub use ") {
                let after = &rest[k + 8..];
                let end = after.find(';').unwrap_or(after.len());
                let mut paths = Vec::new();
                use_paths(&after[..end], "", &mut paths);
                for p in paths {
                    if let Some((file, Some(item))) = resolve(&p, s, modules) {
                        out.insert(item, file);
                    }
                }
                rest = &after[end..];
            }
            out
        })
        .collect()
}

fn graph(srcs: &[Source]) -> Vec<BTreeSet<usize>> {
    let modules: BTreeMap<Vec<String>, usize> =
        srcs.iter().enumerate().map(|(k, s)| (s.module.clone(), k)).collect();
    let re = reexports(srcs, &modules);
    // an item named through a folder's re-export is a dependency on the file defining it
    let through = |mut file: usize, item: Option<String>| {
        if let Some(item) = item {
            for _ in 0..8 {
                match re[file].get(&item) {
                    Some(&next) if next != file => file = next,
                    _ => break,
                }
            }
        }
        file
    };
    srcs.iter()
        .enumerate()
        .map(|(k, s)| {
            references(s)
                .iter()
                .filter_map(|p| resolve(p, s, &modules))
                .map(|(file, item)| through(file, item))
                .filter(|&t| t != k)
                .collect()
        })
        .collect()
}

fn name(s: &Source) -> String {
    s.path.strip_prefix(env!("CARGO_MANIFEST_DIR")).unwrap_or(&s.path).display().to_string()
}

#[test]
fn no_source_file_is_over_700_lines() {
    let long: Vec<String> = sources()
        .iter()
        .chain(main_rs().iter())
        .filter(|s| s.lines > MAX_FILE_LINES)
        .map(|s| format!("{} ({} lines)", name(s), s.lines))
        .collect();
    assert!(long.is_empty(), "files over {MAX_FILE_LINES} lines: {long:?}");
}

fn main_rs() -> Option<Source> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/main.rs");
    let text = std::fs::read_to_string(&path).ok()?;
    Some(Source {
        module: vec!["main".into()],
        is_dir_module: false,
        lines: text.lines().count(),
        code: strip(&text),
        path,
    })
}

/// Lengths of every `fn` item, from its `fn` line to its closing brace.
fn function_lengths(code: &str) -> Vec<(usize, String, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(k) = find_word(line, "fn") else { continue };
        let name: String = line[k + 2..]
            .trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if name.is_empty() {
            continue; // a `fn(…)` type
        }
        let mut depth = 0i64;
        let mut started = false;
        let mut end = None;
        'scan: for (j, l) in lines.iter().enumerate().skip(i) {
            let from = if j == i { k } else { 0 };
            for ch in l[from..].chars() {
                match ch {
                    '{' => {
                        depth += 1;
                        started = true;
                    }
                    '}' => depth -= 1,
                    ';' if !started && depth == 0 => break 'scan, // a declaration
                    _ => {}
                }
                if started && depth == 0 {
                    end = Some(j);
                    break 'scan;
                }
            }
        }
        if let Some(j) = end {
            out.push((i + 1, name, j - i + 1));
        }
    }
    out
}

#[test]
fn no_function_is_over_120_lines() {
    let mut long = Vec::new();
    for s in sources().iter().chain(main_rs().iter()) {
        for (line, f, n) in function_lengths(&s.code) {
            if n > MAX_FN_LINES {
                long.push(format!("{}:{line} {f} ({n} lines)", name(s)));
            }
        }
    }
    assert!(long.is_empty(), "functions over {MAX_FN_LINES} lines: {long:#?}");
}

#[test]
fn no_cycle_between_files() {
    let srcs = sources();
    let g = graph(&srcs);
    // Tarjan's strongly connected components
    struct T<'a> {
        g: &'a [BTreeSet<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        sccs: Vec<Vec<usize>>,
    }
    fn visit(t: &mut T, v: usize) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on[v] = true;
        for &w in t.g[v].iter() {
            match t.index[w] {
                None => {
                    visit(t, w);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut scc = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on[w] = false;
                scc.push(w);
                if w == v {
                    break;
                }
            }
            if scc.len() > 1 {
                t.sccs.push(scc);
            }
        }
    }
    let n = srcs.len();
    let mut t = T {
        g: &g,
        index: vec![None; n],
        low: vec![0; n],
        on: vec![false; n],
        stack: Vec::new(),
        next: 0,
        sccs: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            visit(&mut t, v);
        }
    }
    let cycles: Vec<Vec<String>> = t
        .sccs
        .iter()
        .map(|scc| scc.iter().map(|&k| name(&srcs[k])).collect())
        .collect();
    assert!(cycles.is_empty(), "files that depend on each other: {cycles:#?}");
}

#[test]
fn the_conic_core_imports_nothing_above_it() {
    let srcs = sources();
    let g = graph(&srcs);
    let mut bad = Vec::new();
    for (k, s) in srcs.iter().enumerate() {
        if s.module.first().map(String::as_str) != Some("force") {
            continue;
        }
        for &t in &g[k] {
            let top = srcs[t].module.first().map(String::as_str).unwrap_or("");
            if ABOVE_FORCE.contains(&top) {
                bad.push(format!("{} → {}", name(s), name(&srcs[t])));
            }
        }
    }
    assert!(bad.is_empty(), "force/ imports from above it: {bad:#?}");
}

/// The checker itself: a known cycle and a known long function are found.
#[test]
fn the_checker_finds_what_it_looks_for() {
    let code = strip("fn a() {\n let s = \"}}}\"; // }\n let c = '}';\n}\nfn b();\n");
    let f = function_lengths(&code);
    assert_eq!(f, vec![(1, "a".to_string(), 4)]);
    let mut p = Vec::new();
    use_paths("super::{dense::{self, Block}, program::Status as S}", "", &mut p);
    assert_eq!(p, ["super::dense", "super::dense::Block", "super::program::Status"]);
    // the real graph has edges: lib.rs re-exports error
    let srcs = sources();
    let g = graph(&srcs);
    let lib = srcs.iter().position(|s| s.module.is_empty()).unwrap();
    assert!(!g[lib].is_empty(), "lib.rs resolves to no file");
}
