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

fn graph() -> Graph {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    // (absolute path, path relative to its crate's src/); the stage names of the two crates
    // do not overlap, so one module namespace holds both.
    let mut paths: Vec<(PathBuf, String)> = Vec::new();
    for root in ROOTS {
        let src = manifest.join(root);
        let mut found = Vec::new();
        rust_files(&src, &mut found);
        paths.extend(found.into_iter().map(|p| {
            let r = p.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
            (p, r)
        }));
    }
    let files: BTreeMap<Vec<String>, String> = paths.iter().filter(|(_, r)| !outside(r)).map(|(_, r)| (module_of(r), r.clone())).collect();
    let resolve = |path: &[String]| (1..=path.len()).rev().find_map(|n| files.get(&path[..n]).cloned());
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (p, r) in &paths {
        if outside(r) {
            continue;
        }
        let code = strip_comments(&std::fs::read_to_string(p).unwrap());
        // Unit tests may reach anywhere; they are not part of the layering.
        let code = code.split("#[cfg(test)]").next().unwrap_or("").to_string();
        let me = module_of(r);
        let parent: Vec<String> = if r.ends_with("mod.rs") { me.clone() } else { me[..me.len().saturating_sub(1)].to_vec() };
        let parent_of_parent: Vec<String> = parent[..parent.len().saturating_sub(1)].to_vec();
        let mut targets: Vec<Vec<String>> = paths_after(&code, "crate::");
        targets.extend(paths_after(&code, "reachgrasp_core::"));
        for p in paths_after(&code, "super::") {
            // `super::` in a mod.rs names the parent folder's module.
            let base = if r.ends_with("mod.rs") { parent_of_parent.clone() } else { parent.clone() };
            targets.push(base.into_iter().chain(p).collect());
        }
        for t in targets {
            if let Some(f) = resolve(&t) {
                if &f != r {
                    edges.entry(r.clone()).or_default().insert(f);
                }
            }
        }
    }
    Graph { files, edges }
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

#[test]
fn the_parser_sees_grouped_and_nested_imports() {
    let p = paths_after("use crate::runner::{self, experiment::Trial, RunOptions};\nlet x = crate::base::seed::trial_seed(1, k);", "crate::");
    assert!(p.contains(&vec!["runner".to_string(), "experiment".into(), "Trial".into()]), "{p:?}");
    assert!(p.contains(&vec!["base".to_string(), "seed".into(), "trial_seed".into()]), "{p:?}");
    let c = BTreeMap::from([("a".to_string(), BTreeSet::from(["b".to_string()])), ("b".to_string(), BTreeSet::from(["a".to_string()]))]);
    assert_eq!(find_cycle(&c), Some(vec!["a".to_string(), "b".to_string()]));
}

#[test]
fn no_cycle_between_files() {
    let g = graph();
    assert!(g.files.len() > 50, "found the source files ({})", g.files.len());
    assert!(g.edges.get("runner/row.rs").is_some_and(|e| e.contains("planner/mod.rs")), "found imports: {:?}", g.edges.get("runner/row.rs"));
    assert_eq!(find_cycle(&g.edges), None);
}

#[test]
fn stage_folders_import_only_earlier_stages() {
    let g = graph();
    let rank = |f: &str| STAGES.iter().position(|s| *s == f);
    let mut folders: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut upward = Vec::new();
    for (a, bs) in &g.edges {
        for b in bs {
            let (fa, fb) = (folder(a), folder(b));
            if fa == fb {
                continue;
            }
            assert!(rank(fa).is_some() && rank(fb).is_some(), "{a} -> {b}: every folder is a listed stage");
            folders.entry(fa.to_string()).or_default().insert(fb.to_string());
            if rank(fb) > rank(fa) {
                upward.push(format!("{a} -> {b}"));
            }
        }
    }
    assert_eq!(find_cycle(&folders), None);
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
