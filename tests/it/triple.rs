//! Triple smoothing as the committed studies use it evaluates its shifted splits (thesis
//! Fig. 34, step 4.3): a reading or k under which none runs makes "triple" classical
//! smoothing with a memory matrix, and every finding about it a finding about that.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use reachgrasp::runner::RunOptions;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The committed experiment files that smooth by the triple method, split by whether they
/// plan in the orchard (and so learn the apple's model) and leaving out the example study
/// whose planner lives in `examples/` (tests/it/extending.rs checks it).
fn triple_studies(apple: bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(root().join("experiments")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") || p.file_stem().is_some_and(|s| s == "sensitivity" || s == "home-own-planner") {
            continue;
        }
        let doc: toml::Table = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let methods = doc.get("smoothing").and_then(|s| s.get("methods")).and_then(|m| m.as_array()).cloned().unwrap_or_default();
        if !methods.iter().any(|m| m.as_str() == Some("triple")) {
            continue;
        }
        let orchard = std::fs::read_to_string(&p).unwrap().contains("\"orchard\"");
        if orchard == apple {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// Shifted splits evaluated over the triple-smoothed rows of `path` at `reps` repetitions.
fn shifted_splits(path: &Path, reps: u32) -> (u64, usize) {
    let opts = RunOptions { quiet: true, repetitions: Some(reps), kinds: Arc::new(reachgrasp::kinds::all()), ..Default::default() };
    let text = std::fs::read_to_string(path).unwrap();
    let df = opts.kinds.frame(path, text, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let smoother = df.column("smoother").unwrap().str().unwrap().clone();
    let tried = df.column("shifted_splits_tried").unwrap().u64().unwrap().clone();
    let mut sum = 0;
    let mut paths = 0;
    for (m, t) in smoother.iter().zip(tried.iter()) {
        if m == Some("triple") {
            if let Some(t) = t {
                paths += 1;
                sum += t;
            }
        }
    }
    (sum, paths)
}

/// Repetitions each study runs at: one, or more where one repetition's paths are nearly all
/// straight (the Panda's scaled homes: one repetition's 24 paths split too rarely).
fn repetitions(path: &Path, reps: u32) -> u32 {
    if path.file_stem().is_some_and(|s| s == "beyond-panda") {
        reps * 8
    } else {
        reps
    }
}

fn check(apple: bool, reps: u32) {
    let studies = triple_studies(apple);
    assert!(!studies.is_empty());
    for p in &studies {
        let started = std::time::Instant::now();
        let (sum, paths) = shifted_splits(p, repetitions(p, reps));
        eprintln!("{}: {paths} triple-smoothed paths, {sum} shifted splits ({:.1} s)", p.display(), started.elapsed().as_secs_f64());
        assert!(paths > 0, "{}: no triple-smoothed path", p.display());
        assert!(sum > 0, "{}: {paths} triple-smoothed paths and not one shifted split evaluated", p.display());
    }
}

#[test]
fn every_committed_study_with_triple_smoothing_evaluates_shifted_splits() {
    let names: Vec<String> = triple_studies(false).iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    // The planar study and the home ones at least.
    assert!(names.iter().any(|n| n == "smoothing-study") && names.iter().any(|n| n == "home-env"), "{names:?}");
    check(false, 1);
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn every_committed_orchard_study_with_triple_smoothing_evaluates_shifted_splits() {
    let names: Vec<String> = triple_studies(true).iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert!(names.iter().any(|n| n == "apple-harvest"), "{names:?}");
    check(true, 1);
}
