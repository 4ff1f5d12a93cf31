//! The source tree is layered: stage folders import only the stages before them, and no two
//! files import each other through any chain. Reads the workspace's two crates (the planning
//! core, `crates/reachgrasp-core/src/**/*.rs`, whose stages the harness re-exports under the
//! same paths, and the harness, `src/**/*.rs`), collects every `crate::…`,
//! `reachgrasp_core::…` and `super::…` path outside comments, resolves it to the file of the
//! module it names, and checks for cycles between files and between stage folders.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The planning core's stage folders, bottom first (the crate `reachgrasp-core`).
const CORE_STAGES: &[&str] = &["base", "world", "robot", "collision", "grasp", "planner", "smoothing", "metrics"];

/// The stage folders, bottom first: a folder may import only folders listed before it. The
/// core's come first; the harness's `error` (the core's errors plus its own) is its lowest.
const STAGES: &[&str] = &[
    "base",
    "world",
    "robot",
    "collision",
    "grasp",
    "planner",
    "smoothing",
    "metrics",
    "error",
    "store",
    "runner",
    "analysis",
    "plots",
    "report",
    "hardware",
    "regress",
    "calibrate",
    "reproduce",
    "kinds",
    "ops",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file: `runner/mod.rs` → [runner], `runner/reach.rs` → [runner, reach].
fn module_of(rel: &str) -> Vec<String> {
    let mut parts: Vec<String> = rel.trim_end_matches(".rs").split('/').map(str::to_string).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts
}

fn ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths after `prefix` (`crate::` or `super::`) in `code`, expanding `a::{b, c::d}`.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before_ok = rest[..i].chars().last().is_none_or(|c| !ident_char(c) && c != ':');
        rest = &rest[i + prefix.len()..];
        if !before_ok {
            continue;
        }
        let mut head = Vec::new();
        let mut s = rest;
        loop {
            let n = s.find(|c: char| !ident_char(c)).unwrap_or(s.len());
            if n == 0 {
                break;
            }
            head.push(s[..n].to_string());
            s = &s[n..];
            if let Some(t) = s.strip_prefix("::") {
                s = t;
            } else {
                break;
            }
        }
        if let Some(group) = s.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let mut p = head.clone();
                p.extend(
                    item.trim().split("::").map(|x| x.trim().split(' ').next().unwrap_or("").to_string()).filter(|x| !x.is_empty() && x != "self" && x != "*"),
                );
                out.push(p);
            }
        } else if !head.is_empty() {
            out.push(head);
        }
    }
    out
}

fn strip_comments(text: &str) -> String {
    let mut code = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("//") {
            continue;
        }
        code.push_str(line.split(" //").next().unwrap_or(line));
        code.push('\n');
    }
    code
}

/// One `use` leaf: the path as written, the name it binds (`as` or its last segment), or a
/// glob (`a::*`, the name `*`).
#[derive(Debug, Clone, PartialEq)]
struct UseLeaf {
    path: Vec<String>,
    name: String,
}

/// Expands a use tree (`a::{b, c::{d as e, *}, self}`) under `prefix`.
fn expand_use(tree: &str, prefix: &[String], out: &mut Vec<UseLeaf>) {
    let tree = tree.trim();
    if tree.is_empty() {
        return;
    }
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open].trim().trim_end_matches("::").split("::").map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect();
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let base: Vec<String> = prefix.iter().cloned().chain(head).collect();
        let (mut depth, mut from) = (0, 0);
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_use(&inner[from..i], &base, out);
                    from = i + 1;
                }
                _ => {}
            }
        }
        expand_use(&inner[from..], &base, out);
        return;
    }
    let (path, alias) = match tree.split_once(" as ") {
        Some((p, a)) => (p.trim(), Some(a.trim().to_string())),
        None => (tree, None),
    };
    let mut full: Vec<String> = prefix.to_vec();
    full.extend(path.split("::").map(|x| x.trim().to_string()).filter(|x| !x.is_empty()));
    if full.last().map(String::as_str) == Some("self") {
        full.pop();
    }
    let name = alias.unwrap_or_else(|| full.last().cloned().unwrap_or_default());
    if name != "_" {
        out.push(UseLeaf { path: full, name });
    }
}

/// The `use` statements of `code` (any visibility), expanded; and the code without them.
fn uses_of(code: &str) -> (Vec<UseLeaf>, String) {
    let mut leaves = Vec::new();
    let mut rest = String::new();
    let mut s = code;
    loop {
        // A statement-level `use` (after a line start, `pub`, `pub(crate)` …).
        let found = s.match_indices("use ").find(|(i, _)| {
            let before = s[..*i].rsplit('\n').next().unwrap_or("").trim();
            before.is_empty() || before == "pub" || (before.starts_with("pub(") && before.ends_with(')'))
        });
        let Some((i, _)) = found else {
            rest.push_str(s);
            break;
        };
        let Some(end) = s[i..].find(';') else {
            rest.push_str(s);
            break;
        };
        rest.push_str(&s[..i]);
        expand_use(&s[i + 4..i + end], &[], &mut leaves);
        s = &s[i + end + 1..];
    }
    (leaves, rest)
}

/// The names a file defines at any visibility: structs, enums, unions, traits, type aliases,
/// functions, constants, statics, macros and inline modules.
fn items_of(code: &str) -> BTreeSet<String> {
    let mut items = BTreeSet::new();
    for line in code.lines() {
        let mut words =
            line.split(|c: char| c.is_whitespace() || c == '(' || c == '<' || c == '{' || c == ':' || c == ';' || c == '!').filter(|w| !w.is_empty());
        while let Some(w) = words.next() {
            match w {
                "pub" | "crate" | "super" | "self" | "async" | "unsafe" | "extern" | "default" | ")" | "in" => continue,
                "struct" | "enum" | "union" | "trait" | "type" | "fn" | "const" | "static" | "mod" | "macro_rules" => {
                    if let Some(n) = words.next() {
                        let n = n.trim_start_matches("mut ").trim_end_matches(')');
                        if n.chars().all(ident_char) && !n.is_empty() && n != "fn" {
                            items.insert(n.to_string());
                        }
                    }
                    break;
                }
                _ => break,
            }
        }
    }
    items
}

/// `code` without its unit tests, which may reach anywhere and are not part of the layering:
/// an inline `#[cfg(test)] mod tests { … }` (by convention the file's last item) is cut to the
/// end; a `#[cfg(test)] mod tests;` declaration drops only its two lines (the file after it is
/// still the module's code).
fn without_unit_tests(code: &str) -> String {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() == "#[cfg(test)]" {
            let next = lines.get(i + 1).map(|l| l.trim()).unwrap_or("");
            if next.starts_with("mod ") && next.ends_with(';') {
                i += 2;
                continue;
            }
            if next.starts_with("mod ") {
                break;
            }
        }
        out.push_str(lines[i]);
        out.push('\n');
        i += 1;
    }
    out
}

/// What one file holds for the resolver.
struct FileInfo {
    module: Vec<String>,
    items: BTreeSet<String>,
    uses: Vec<UseLeaf>,
    /// The code without comments, unit tests and `use` statements.
    body: String,
}

struct Graph {
    files: BTreeMap<Vec<String>, String>,
    edges: BTreeMap<String, BTreeSet<String>>,
}

/// The roots of the two crates, relative to the harness's manifest.
const ROOTS: &[&str] = &["crates/reachgrasp-core/src", "src"];

/// Files outside the layering: the crates' roots, the binary and the command line over
/// every stage (`cli/`, the library's top).
fn outside(rel: &str) -> bool {
    rel == "main.rs" || rel == "cli.rs" || rel == "lib.rs" || rel.starts_with("cli/")
}

/// Resolves paths to the file that defines what they name: through modules (files), then
/// the item's definition, a `use` of the module holding it (re-exports and private imports
/// alike, as child modules may name both through `super::`), or a glob.
struct Resolver {
    files: BTreeMap<Vec<String>, String>,
    info: BTreeMap<String, FileInfo>,
}

impl Resolver {
    fn is_module(&self, m: &[String]) -> bool {
        self.files.contains_key(m)
    }

    /// The absolute module path `path` (as written in module `from`) starts at, and the rest.
    fn anchor(&self, from: &[String], path: &[String], depth: usize) -> Option<(Vec<String>, Vec<String>)> {
        let first = path.first()?.as_str();
        match first {
            "crate" | "reachgrasp_core" | "reachgrasp" => Some((Vec::new(), path[1..].to_vec())),
            "self" => Some((from.to_vec(), path[1..].to_vec())),
            "super" => {
                let mut m = from.to_vec();
                let mut i = 0;
                while path.get(i).map(String::as_str) == Some("super") {
                    m.pop();
                    i += 1;
                }
                Some((m, path[i..].to_vec()))
            }
            _ => {
                let child: Vec<String> = from.iter().cloned().chain([first.to_string()]).collect();
                if self.is_module(&child) {
                    return Some((from.to_vec(), path.to_vec()));
                }
                // A name the file imported (`use crate::runner; runner::x()`).
                let file = self.files.get(from)?;
                let leaf = self.info[file].uses.iter().find(|u| u.name == first && u.path.first().map(String::as_str) != Some(first))?;
                if depth > 8 {
                    return None;
                }
                let mut p = leaf.path.clone();
                p.extend(path[1..].iter().cloned());
                self.anchor(from, &p, depth + 1)
            }
        }
    }

    /// The file defining what `path`, written in module `from`, names; None outside the
    /// crates (std, other crates).
    fn resolve(&self, from: &[String], path: &[String], depth: usize) -> Option<String> {
        if depth > 8 {
            return None;
        }
        let (mut cur, rest) = self.anchor(from, path, depth)?;
        for (i, seg) in rest.iter().enumerate() {
            let next: Vec<String> = cur.iter().cloned().chain([seg.clone()]).collect();
            if self.is_module(&next) {
                cur = next;
                continue;
            }
            let file = self.files.get(&cur)?;
            let info = &self.info[file];
            if info.items.contains(seg) {
                return Some(file.clone());
            }
            if let Some(u) = info.uses.iter().find(|u| &u.name == seg) {
                let mut p = u.path.clone();
                p.extend(rest[i + 1..].iter().cloned());
                return self.resolve(&cur, &p, depth + 1).or_else(|| Some(file.clone()));
            }
            for g in info.uses.iter().filter(|u| u.name == "*") {
                let mut p = g.path[..g.path.len() - 1].to_vec();
                p.extend(rest[i..].iter().cloned());
                if let Some(f) = self.resolve(&cur, &p, depth + 1) {
                    return Some(f);
                }
            }
            return Some(file.clone());
        }
        self.files.get(&cur).cloned()
    }
}

/// Whether `name` occurs as a whole word in `code`.
fn mentions(code: &str, name: &str) -> bool {
    code.match_indices(name).any(|(i, _)| {
        let before = code[..i].chars().last().is_none_or(|c| !ident_char(c));
        let after = code[i + name.len()..].chars().next().is_none_or(|c| !ident_char(c));
        before && after
    })
}

/// The import graph of the Rust files under `roots` (each a crate's src/): an edge from a file
/// to every file defining an item its code names by path or brings in by `use` (a `use`
/// counts where its name is used in the file, so a module's re-exports for others do not).
fn graph_of(roots: &[PathBuf]) -> Graph {
    // (absolute path, path relative to its crate's src/); the stage names of the two crates
    // do not overlap, so one module namespace holds both.
    let mut paths: Vec<(PathBuf, String)> = Vec::new();
    for src in roots {
        let mut found = Vec::new();
        rust_files(src, &mut found);
        paths.extend(found.into_iter().map(|p| {
            let r = p.strip_prefix(src).unwrap().to_string_lossy().replace('\\', "/");
            (p, r)
        }));
    }
    let files: BTreeMap<Vec<String>, String> = paths.iter().filter(|(_, r)| !outside(r)).map(|(_, r)| (module_of(r), r.clone())).collect();
    let mut info = BTreeMap::new();
    for (p, r) in &paths {
        if outside(r) {
            continue;
        }
        let code = strip_comments(&std::fs::read_to_string(p).unwrap());
        let code = without_unit_tests(&code);
        let (uses, body) = uses_of(&code);
        info.insert(r.clone(), FileInfo { module: module_of(r), items: items_of(&body), uses, body });
    }
    // The harness's `crate::base` is the core's base with the harness's own error types in
    // place of the core's (lib.rs: `pub mod base { pub use crate::error::{…}; … }`), and its
    // root re-exports them (`crate::Error`): those names go to the harness's error.rs.
    let mut own_errors: BTreeSet<String> = BTreeSet::new();
    let mut harness: BTreeSet<String> = BTreeSet::new();
    for src in roots {
        let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap_or_default();
        let Some(names) = lib.split_once("pub mod base {").and_then(|(_, b)| b.split_once("pub use crate::error::{")).and_then(|(_, n)| n.split_once('}'))
        else {
            continue;
        };
        own_errors.extend(names.0.split(',').map(|n| n.trim().to_string()).filter(|n| !n.is_empty()));
        harness.extend(paths.iter().filter(|(p, _)| p.starts_with(src)).map(|(_, r)| r.clone()));
    }
    let own_error = |t: &[String]| match t {
        [c, b, name, ..] if c == "crate" && b == "base" => own_errors.contains(name),
        [c, name, ..] if c == "crate" => own_errors.contains(name),
        _ => false,
    };
    let res = Resolver { files: files.clone(), info };
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (r, fi) in &res.info {
        let me = &fi.module;
        let mut targets: Vec<Vec<String>> = fi.uses.iter().filter(|u| u.name == "*" || mentions(&fi.body, &u.name)).map(|u| u.path.clone()).collect();
        for prefix in ["crate::", "reachgrasp_core::", "super::", "self::"] {
            let head = prefix.trim_end_matches("::").to_string();
            targets.extend(paths_after(&fi.body, prefix).into_iter().map(|p| std::iter::once(head.clone()).chain(p).collect()));
        }
        // Paths through a child module (`goal_regions::GoalStats` in planner/mod.rs).
        for (m, _) in files.iter().filter(|(m, _)| m.len() == me.len() + 1 && m.starts_with(me)) {
            let child = m.last().unwrap();
            targets.extend(paths_after(&fi.body, &format!("{child}::")).into_iter().map(|p| std::iter::once(child.clone()).chain(p).collect()));
        }
        for t in targets {
            let t: Vec<String> = t.into_iter().filter(|x| x != "*").collect();
            if harness.contains(r) && own_error(&t) {
                if r != "error.rs" {
                    edges.entry(r.clone()).or_default().insert("error.rs".to_string());
                }
                continue;
            }
            if let Some(f) = res.resolve(me, &t, 0) {
                if &f != r {
                    edges.entry(r.clone()).or_default().insert(f);
                }
            }
        }
    }
    Graph { files, edges }
}

fn graph() -> Graph {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    graph_of(&ROOTS.iter().map(|r| manifest.join(r)).collect::<Vec<_>>())
}

fn folder(file: &str) -> &str {
    file.split('/').next().unwrap_or(file).trim_end_matches(".rs")
}

/// A cycle through `edges`, if any (depth-first search with colours).
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(v: &str, edges: &BTreeMap<String, BTreeSet<String>>, state: &mut BTreeMap<String, u8>, stack: &mut Vec<String>) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        stack.push(v.to_string());
        for w in edges.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                0 => {
                    if let Some(c) = visit(w, edges, state, stack) {
                        return Some(c);
                    }
                }
                1 => {
                    let start = stack.iter().position(|x| x == w).unwrap_or(0);
                    return Some(stack[start..].to_vec());
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in edges.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, edges, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// The groups of files that reach each other through imports (strongly connected components
/// of more than one file), each with the edges inside it, for the failure message.
fn tangles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    let reach = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.to_string()];
        while let Some(v) = todo.pop() {
            for w in edges.get(&v).into_iter().flatten() {
                if seen.insert(w.clone()) {
                    todo.push(w.clone());
                }
            }
        }
        seen
    };
    let reached: BTreeMap<&String, BTreeSet<String>> = edges.keys().map(|v| (v, reach(v))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for v in edges.keys() {
        if done.contains(v) || !reached[v].contains(v) {
            continue;
        }
        let group: Vec<String> = reached[v].iter().filter(|w| reached.get(w).is_some_and(|r| r.contains(v))).cloned().collect();
        done.extend(group.iter().cloned());
        let inside: BTreeSet<&String> = group.iter().collect();
        out.push(group.iter().flat_map(|a| edges[a].iter().filter(|b| inside.contains(b)).map(move |b| format!("{a} -> {b}"))).collect());
    }
    out
}

#[test]
fn the_parser_sees_grouped_and_nested_imports() {
    let p = paths_after("use crate::runner::{self, experiment::Trial, RunOptions};\nlet x = crate::base::seed::trial_seed(1, k);", "crate::");
    assert!(p.contains(&vec!["runner".to_string(), "experiment".into(), "Trial".into()]), "{p:?}");
    assert!(p.contains(&vec!["base".to_string(), "seed".into(), "trial_seed".into()]), "{p:?}");
    let c = BTreeMap::from([("a".to_string(), BTreeSet::from(["b".to_string()])), ("b".to_string(), BTreeSet::from(["a".to_string()]))]);
    assert_eq!(find_cycle(&c), Some(vec!["a".to_string(), "b".to_string()]));
}

/// Writes `files` (relative path, text) under a fresh folder and returns its graph.
fn planted(files: &[(&str, &str)]) -> Graph {
    let dir = crate::common::tempdir();
    for (rel, text) in files {
        let p = dir.path().join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    graph_of(&[dir.path().to_path_buf()])
}

#[test]
fn relative_paths_super_and_re_exports_resolve_to_the_defining_file() {
    // planner/mod.rs holds a record of goal.rs by a relative path, and goal.rs names the
    // context of mod.rs through `super::`: a cycle the file graph must show.
    let g = planted(&[
        ("planner/mod.rs", "pub mod goal;\npub mod tree;\npub use goal::Stats;\npub struct Context { pub stats: Stats, pub t: tree::Tree }\n"),
        ("planner/goal.rs", "use super::Context;\npub struct Stats;\npub fn step(c: &mut Context) {}\n"),
        ("planner/tree.rs", "pub struct Tree;\n"),
    ]);
    assert_eq!(g.edges["planner/mod.rs"], BTreeSet::from(["planner/goal.rs".to_string(), "planner/tree.rs".to_string()]));
    assert_eq!(g.edges["planner/goal.rs"], BTreeSet::from(["planner/mod.rs".to_string()]));
    assert!(find_cycle(&g.edges).is_some(), "the planted cycle is found");
    // Through a re-export: `super::TrialOutput` in study.rs names checkpoint.rs, where it is
    // defined, not mod.rs, which re-exports it; a re-export no one in mod.rs uses is no edge.
    let g = planted(&[
        ("runner/mod.rs", "pub mod checkpoint;\npub mod study;\npub use checkpoint::{merge, TrialOutput as Out};\npub use study::RunOptions;\n"),
        ("runner/checkpoint.rs", "use crate::runner::study::ResumeMode;\npub struct TrialOutput;\npub fn merge(m: ResumeMode) {}\n"),
        ("runner/study.rs", "pub enum ResumeMode { A }\npub struct RunOptions;\npub fn run() -> super::Out { todo!() }\n"),
    ]);
    assert_eq!(g.edges.get("runner/mod.rs"), None, "{:?}", g.edges);
    assert_eq!(g.edges["runner/study.rs"], BTreeSet::from(["runner/checkpoint.rs".to_string()]));
    assert_eq!(find_cycle(&g.edges).map(|c| c.len()), Some(2), "{:?}", g.edges);
    // The same files without the back edge: no cycle.
    let g = planted(&[
        ("runner/mod.rs", "pub mod checkpoint;\npub mod study;\npub use checkpoint::{merge, TrialOutput as Out};\n"),
        ("runner/checkpoint.rs", "pub struct TrialOutput;\npub fn merge() {}\n"),
        ("runner/study.rs", "pub fn run() -> super::Out { todo!() }\n"),
    ]);
    assert_eq!(find_cycle(&g.edges), None);
    // A test module declared at the top of a file does not hide the code after it.
    let g = planted(&[
        ("f/mod.rs", "#[cfg(test)]\nmod tests;\nmod judge;\npub enum Verdict { A }\npub fn run() { judge::value(); }\n"),
        ("f/judge.rs", "use super::Verdict;\npub fn value() -> Verdict { Verdict::A }\n"),
        ("f/tests.rs", "use super::*;\n"),
    ]);
    assert_eq!(g.edges.get("f/mod.rs"), Some(&BTreeSet::from(["f/judge.rs".to_string()])));
    assert!(find_cycle(&g.edges).is_some());
}

#[test]
fn no_cycle_between_files() {
    let g = graph();
    assert!(g.files.len() > 50, "found the source files ({})", g.files.len());
    assert!(g.edges.get("runner/row.rs").is_some_and(|e| e.contains("planner/mod.rs")), "found imports: {:?}", g.edges.get("runner/row.rs"));
    assert_eq!(tangles(&g.edges), Vec::<Vec<String>>::new(), "files that import each other through a chain");
    assert_eq!(find_cycle(&g.edges), None);
}

#[test]
fn stage_folders_import_only_earlier_stages() {
    let g = graph();
    let rank = |f: &str| STAGES.iter().position(|s| *s == f);
    let mut upward = Vec::new();
    for (a, bs) in &g.edges {
        for b in bs {
            let (fa, fb) = (folder(a), folder(b));
            if fa == fb {
                continue;
            }
            assert!(rank(fa).is_some() && rank(fb).is_some(), "{a} -> {b}: every folder is a listed stage");
            if rank(fb) > rank(fa) {
                upward.push(format!("{a} -> {b}"));
            }
        }
    }
    assert_eq!(find_cycle(&stage_imports(&g)), None);
    assert!(upward.is_empty(), "imports of a later stage: {upward:?}");
}

#[test]
fn the_core_crate_holds_exactly_the_core_stages() {
    let core = Path::new(env!("CARGO_MANIFEST_DIR")).join(ROOTS[0]);
    let mut dirs: Vec<String> = std::fs::read_dir(&core)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    dirs.sort();
    let mut want: Vec<String> = CORE_STAGES.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(dirs, want);
    // No harness stage folder shadows a core one (the harness re-exports the core's stages).
    for s in CORE_STAGES {
        assert!(!Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(s).exists(), "src/{s} would shadow the core's {s}");
    }
    // The core's manifest names neither the table nor the plotting stack.
    let manifest = std::fs::read_to_string(core.parent().unwrap().join("Cargo.toml")).unwrap();
    for dep in ["polars", "plotters", "csv", "clap"] {
        assert!(!manifest.lines().any(|l| l.trim_start().starts_with(dep)), "reachgrasp-core depends on {dep}");
    }
}

/// Each stage folder and the stage folders its files import directly, from the code.
fn stage_imports(g: &Graph) -> BTreeMap<String, BTreeSet<String>> {
    let mut folders: BTreeMap<String, BTreeSet<String>> = STAGES.iter().map(|s| (s.to_string(), BTreeSet::new())).collect();
    for (a, bs) in &g.edges {
        for b in bs {
            let (fa, fb) = (folder(a), folder(b));
            if fa != fb {
                folders.entry(fa.to_string()).or_default().insert(fb.to_string());
            }
        }
    }
    folders
}

/// The stage graph as docs/ARCHITECTURE.md shows it, between its markers: a Mermaid picture
/// of the direct imports that no longer chain implies (the transitive reduction), and the
/// table of every direct import.
fn stage_graph_markdown(imports: &BTreeMap<String, BTreeSet<String>>) -> String {
    let reach = |from: &str, skip: &str| {
        let mut seen = BTreeSet::new();
        let mut todo: Vec<String> = imports[from].iter().filter(|b| b.as_str() != skip).cloned().collect();
        while let Some(v) = todo.pop() {
            if seen.insert(v.clone()) {
                todo.extend(imports.get(&v).into_iter().flatten().cloned());
            }
        }
        seen
    };
    let mut s = String::from("```mermaid\nflowchart BT\n");
    for a in STAGES {
        for b in &imports[*a] {
            if !reach(a, b).contains(b) {
                s += &format!("    {a} --> {b}\n");
            }
        }
    }
    s += "```\n\n| stage | imports directly |\n| --- | --- |\n";
    for a in STAGES {
        let list: Vec<&str> = STAGES.iter().copied().filter(|b| imports[*a].contains(*b)).collect();
        s += &format!("| {a} | {} |\n", if list.is_empty() { "—".to_string() } else { list.join(", ") });
    }
    s
}

#[test]
fn the_readme_table_and_the_architecture_picture_follow_the_code() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The README's stage table lists the stages in the order this test enforces.
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let table: Vec<&str> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| Stage | Folder |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_start_matches('|').split('|').next().unwrap_or("").trim())
        .collect();
    assert_eq!(table, STAGES.to_vec(), "README.md's stage table, in order");
    // docs/ARCHITECTURE.md's stage graph is the one the code has.
    let doc = std::fs::read_to_string(root.join("docs/ARCHITECTURE.md")).unwrap();
    let (begin, end) = ("<!-- stage-graph:begin (written by tests/it/layering.rs) -->\n", "<!-- stage-graph:end -->");
    let inside = doc.split_once(begin).and_then(|(_, rest)| rest.split_once(end)).map(|(g, _)| g).unwrap_or("");
    let want = stage_graph_markdown(&stage_imports(&graph()));
    assert!(inside == want, "docs/ARCHITECTURE.md's stage graph differs from the code's; between its markers it should read:\n{want}");
}

#[test]
fn the_stage_graph_drops_the_imports_a_chain_implies() {
    let g = planted(&[
        ("runner/mod.rs", "pub mod a;\n"),
        ("runner/a.rs", "use crate::store::b::B;\nuse crate::error::E;\npub fn f(_: B, _: E) {}\n"),
        ("store/mod.rs", "pub mod b;\n"),
        ("store/b.rs", "use crate::error::E;\npub struct B(pub E);\n"),
        ("error.rs", "pub struct E;\n"),
    ]);
    let imports = stage_imports(&g);
    assert_eq!(imports["runner"], BTreeSet::from(["error".to_string(), "store".to_string()]));
    let md = stage_graph_markdown(&imports);
    assert!(md.contains("    runner --> store\n") && md.contains("    store --> error\n"), "{md}");
    assert!(!md.contains("runner --> error"), "{md}");
    assert!(md.contains("| runner | error, store |"), "{md}");
}
