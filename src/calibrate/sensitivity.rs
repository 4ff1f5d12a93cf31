//! Which of the thesis's conclusions depend on what it left open: every
//! unpublished choice of docs/RECONSTRUCTION.md named in `experiments/sensitivity.toml` is set
//! to the ends of a documented range, the studies it affects are rerun at reduced repetitions
//! in a copy of the tree, analysed and judged, and each finding's verdict is tabulated at
//! low / chosen / high (`reachgrasp sensitivity`, `make sensitivity`; results under
//! `results/sensitivity/`, shown by `make reproduce` as a section of its own).
//!
//! Each variant is a copy of `experiments/` and `analysis/` under
//! `results/sensitivity/trees/<choice>-<level>/` with the choice's key changed in the files it
//! names, and its own results (and grasp-model cache, unless `REACHGRASP_MODEL_CACHE` says
//! otherwise). The chosen level is the tree as it is, at the same reduced repetitions.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde::Deserialize;

use crate::base::{write_bytes_atomically, Error, InputError, IoContext, Layout, Result};
use crate::report::findings::{self, Verdict};
use crate::runner::{OutputOptions, RunOptions};
use crate::store::Format;

/// The sensitivity file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityFile {
    /// Settings of the sweep.
    pub sensitivity: Section,
    /// The choices.
    pub choices: Vec<Choice>,
}

/// `[sensitivity]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// Repetitions of every block, per study.
    pub repetitions: BTreeMap<String, u32>,
}

/// One unpublished choice and its range.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choice {
    /// Name in the table (`apple friction`).
    pub name: String,
    /// Where docs/RECONSTRUCTION.md records it.
    pub cites: String,
    /// The studies it changes (rerun at each end).
    pub studies: Vec<String>,
    /// The files holding it, relative to `experiments/`.
    pub files: Vec<String>,
    /// Its key in those files, dotted (`friction`, `smoothing.triple_k`, `d_min`); or `@file`
    /// for a choice made of whole files: then each level is a folder under `experiments/` whose
    /// files of the same names replace the listed ones (the home compositions' difficulty).
    pub key: String,
    /// The low end.
    pub low: toml::Value,
    /// The value the project uses (for the table; it is the files' own).
    pub chosen: toml::Value,
    /// The high end.
    pub high: toml::Value,
    /// The key may be absent from the files, its default then being the chosen value (the
    /// ends are inserted; the files' own sections refuse a misspelt key when parsed).
    #[serde(default)]
    pub insert: bool,
}

/// Verdicts per finding (in findings order) at one level of one choice; None where the
/// finding reads none of the choice's studies.
pub type Verdicts = Vec<Option<Verdict>>;

/// The sweep's result.
pub struct Sensitivity {
    /// Finding ids, in order.
    pub findings: Vec<String>,
    /// Verdicts of the tree as it is (every study, reduced repetitions).
    pub chosen: Verdicts,
    /// Per choice: its name, range and the verdicts at low and high.
    pub choices: Vec<(Choice, Verdicts, Verdicts)>,
    /// Analyses the reduced data could not fit, as `tree: study: error` (their findings are
    /// judged without them).
    pub failures: Vec<String>,
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' })
        .collect::<String>()
        .split('-')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("-")
}

fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).at(to)?;
    for e in std::fs::read_dir(from).at(from)? {
        let e = e.at(from)?;
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if e.file_type().at(&src)?.is_dir() {
            copy_dir(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).at(&dst)?;
        }
    }
    Ok(())
}

/// Sets dotted `key` to `value` in the TOML file `path` (the rest of the file kept as parsed);
/// a key not in the file is refused unless `insert`.
fn set_key(path: &Path, key: &str, value: &toml::Value, insert: bool) -> Result<()> {
    let mut doc: toml::Table = crate::base::read_toml(path, "experiment file")?;
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = &mut doc;
    for p in &parts[..parts.len() - 1] {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| InputError::new(path, key, format!("`{p}` is not a table")))?;
    }
    if !insert && !t.contains_key(parts[parts.len() - 1]) {
        return Err(InputError::new(path, key, "no such key to vary").into());
    }
    t.insert(parts[parts.len() - 1].to_string(), value.clone());
    let body = toml::to_string(&doc).map_err(|e| Error::failed(format!("cannot write {}: {e}", path.display())))?;
    Ok(write_bytes_atomically(path, body.as_bytes())?)
}

/// Runs and analyses `studies` in the tree `layout`, at the file's repetitions; then judges
/// every finding there.
fn judge_tree(
    layout: &Layout,
    file: &SensitivityFile,
    studies: &[String],
    opts: &RunOptions,
    failures: &mut Vec<String>,
) -> Result<Vec<findings::JudgedFinding>> {
    for s in studies {
        let reps = *file.sensitivity.repetitions.get(s).ok_or_else(|| Error::failed(format!("no repetitions for study `{s}` in [sensitivity]")))?;
        let exp = layout.experiments().join(format!("{s}.toml"));
        let run = RunOptions { repetitions: Some(reps), quiet: true, ..opts.clone() };
        let mut out = OutputOptions::new(Some(layout.study_results(s)), Format::Parquet);
        out.resume = crate::runner::checkpoint::ResumeMode::Restart;
        crate::runner::run_experiment(&exp, &run, &out)?;
        if layout.analysis_spec(s).exists() {
            // A model the reduced data cannot fit is a result of this level (its findings are
            // then judged without it), not the end of the sweep.
            if let Err(e) = crate::report::analyze(layout, s, None, None) {
                failures.push(format!("{s}: {e}"));
            }
        }
    }
    let f = findings::read_findings(&layout.experiments().join("thesis/findings.toml"))?;
    Ok(findings::judge(layout, &f))
}

/// The studies a finding reads, and `learn:<object>` for each grasp model it reads.
fn studies_of(f: &findings::Finding) -> Vec<String> {
    f.checks.iter().filter_map(|c| c.study.clone().or_else(|| c.object.as_ref().map(|o| format!("learn:{o}")))).collect()
}

/// Whether a choice that reruns `studies` and edits `files` (paths under experiments/) can
/// move what a finding reading `reads` judges: it reruns one of its studies, or edits the
/// object file of a grasp model it reads (`objects/<object>.toml`; a model of another object
/// is learned from other files and stays as it was).
fn touches(reads: &[String], studies: &[String], files: &[String]) -> bool {
    reads.iter().any(|s| match s.strip_prefix("learn:") {
        Some(object) => files.iter().any(|f| f == &format!("objects/{object}.toml")),
        None => studies.contains(s),
    })
}

/// Runs the sweep of `path` under `layout`.
pub fn run(layout: &Layout, path: &Path, opts: &RunOptions) -> Result<(Sensitivity, String)> {
    let file: SensitivityFile = crate::base::read_toml(path, "sensitivity file")?;
    let out = layout.results().join("sensitivity");
    let trees = out.join("trees");
    let started = std::time::Instant::now();
    let all: Vec<String> = file.sensitivity.repetitions.keys().cloned().collect();
    let make_tree = |name: &str| -> Result<Layout> {
        let root = trees.join(name);
        if root.exists() {
            std::fs::remove_dir_all(&root).at(&root)?;
        }
        copy_dir(&layout.experiments(), &root.join("experiments"))?;
        copy_dir(&layout.at("analysis"), &root.join("analysis"))?;
        // The learned models, so an unchanged object is not learned again (a changed one has
        // another input key and is).
        let models = layout.model_cache().join("grasp-models");
        let tree = Layout::new(&root);
        if let Ok(rd) = std::fs::read_dir(&models) {
            let to = tree.model_cache().join("grasp-models");
            if to != models {
                std::fs::create_dir_all(&to).at(&to)?;
                for e in rd.flatten() {
                    if e.path().extension().is_some_and(|x| x == "json") {
                        std::fs::copy(e.path(), to.join(e.file_name())).at(&to)?;
                    }
                }
            }
        }
        Ok(tree)
    };
    let note = |what: &str| {
        if !opts.quiet {
            eprintln!("sensitivity: {what} ({:.0} s)", started.elapsed().as_secs_f64());
        }
    };
    let chosen_tree = make_tree("chosen")?;
    let mut failures = Vec::new();
    let mut failed = Vec::new();
    let base = judge_tree(&chosen_tree, &file, &all, opts, &mut failed)?;
    failures.extend(failed.drain(..).map(|f| format!("chosen: {f}")));
    note("the chosen settings judged");
    let ids: Vec<String> = base.iter().map(|j| j.finding.id.clone()).collect();
    let reads: Vec<Vec<String>> = base.iter().map(|j| studies_of(&j.finding)).collect();
    let mut choices = Vec::new();
    for c in &file.choices {
        let mut levels = Vec::new();
        for (level, v) in [("low", &c.low), ("high", &c.high)] {
            let affected = |i: usize| touches(&reads[i], &c.studies, &c.files);
            if v == &c.chosen {
                // An end of the range that is the chosen value (the gripper in the home model is on):
                // the chosen tree's verdicts, not a second run of the same tree.
                levels.push((0..base.len()).map(|i| affected(i).then_some(base[i].verdict)).collect::<Verdicts>());
                note(&format!("{} = {v}: the chosen value", c.name));
                continue;
            }
            let tree = make_tree(&format!("{}-{level}", slug(&c.name)))?;
            for f in &c.files {
                let at = tree.experiments().join(f);
                if c.key == "@file" {
                    let dir =
                        v.as_str().ok_or_else(|| InputError::new(path, "choices.low", format!("`{}`: a folder under experiments/ for key `@file`", c.name)))?;
                    let name = Path::new(f).file_name().unwrap_or_default();
                    let from = tree.experiments().join(dir).join(name);
                    if !from.is_file() {
                        return Err(InputError::new(path, "choices.low", format!("`{}`: no file {}", c.name, from.display())).into());
                    }
                    std::fs::copy(&from, &at).at(&at)?;
                } else {
                    set_key(&at, &c.key, v, c.insert)?;
                }
            }
            let judged = judge_tree(&tree, &file, &c.studies, opts, &mut failed)?;
            failures.extend(failed.drain(..).map(|f| format!("{} {level}: {f}", c.name)));
            levels.push((0..judged.len()).map(|i| affected(i).then_some(judged[i].verdict)).collect::<Verdicts>());
            note(&format!("{} = {v} judged", c.name));
        }
        let high = levels.pop().unwrap_or_default();
        let low = levels.pop().unwrap_or_default();
        choices.push((c.clone(), low, high));
    }
    let s = Sensitivity { findings: ids, chosen: base.iter().map(|j| Some(j.verdict)).collect(), choices, failures };
    let md = render(&s, &file, started.elapsed().as_secs_f64());
    write_bytes_atomically(&out.join("table.md"), md.as_bytes())?;
    for ext in ["png", "svg"] {
        crate::base::fs::produce_atomically(&out.join(format!("sensitivity.{ext}")), |p| figure(&s, p, ext == "svg"))?;
    }
    Ok((s, md))
}

fn cell(v: Option<Verdict>) -> &'static str {
    match v {
        None => "·",
        Some(Verdict::Reproduced) => "R",
        Some(Verdict::Partly) => "p",
        Some(Verdict::NotReproduced) => "N",
        Some(Verdict::NotRun) => "–",
        Some(Verdict::Context) => "c",
        Some(Verdict::Calibrated) => "C",
        Some(Verdict::Undecided) => "U",
    }
}

/// The table: per finding, its verdict with the chosen settings, then per choice low / high
/// (· where the choice does not touch the finding's studies); a finding whose verdict moves
/// within a choice's range is marked.
pub fn render(s: &Sensitivity, file: &SensitivityFile, seconds: f64) -> String {
    let mut o = format!(
        "Each unpublished choice at the ends of its range, the studies it affects rerun at reduced repetitions ({}) and judged; R reproduced, C calibrated, p partly, U undecided (a timing check's share in its band between 20 and 80 %), N not reproduced, – not run, · not affected. Cells are low / high; a finding whose verdict changes with a choice is marked ⚑. {:.0} s.\n\n",
        file.sensitivity.repetitions.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "),
        seconds
    );
    o += "| choice | range (low / chosen / high) | recorded in |\n| --- | --- | --- |\n";
    for (c, _, _) in &s.choices {
        let _ = writeln!(o, "| {} | {} / {} / {} | {} |", c.name, c.low, c.chosen, c.high, c.cites);
    }
    let mut header = vec!["finding".to_string(), "chosen".to_string()];
    header.extend(s.choices.iter().map(|(c, _, _)| c.name.clone()));
    let mut rows = Vec::new();
    for (i, id) in s.findings.iter().enumerate() {
        let mut row = vec![id.clone(), cell(s.chosen[i]).to_string()];
        for (_, lo, hi) in &s.choices {
            let (l, h) = (lo.get(i).copied().flatten(), hi.get(i).copied().flatten());
            let moved = [l, h].iter().flatten().any(|v| Some(*v) != s.chosen[i]);
            row.push(format!("{} / {}{}", cell(l), cell(h), if moved { " ⚑" } else { "" }));
        }
        rows.push(row);
    }
    o += "\n";
    o += &crate::analysis::tables::Table { name: String::new(), title: String::new(), header, rows, notes: Vec::new() }.markdown_table();
    if !s.failures.is_empty() {
        o += "\nAnalyses the reduced data could not fit (their findings judged without them):\n\n";
        for f in &s.failures {
            let _ = writeln!(o, "- {f}");
        }
    }
    o
}

fn colour(v: Option<Verdict>) -> RGBColor {
    match v {
        None => RGBColor(245, 245, 245),
        Some(Verdict::Reproduced) => RGBColor(120, 190, 120),
        Some(Verdict::Partly) => RGBColor(240, 205, 90),
        Some(Verdict::NotReproduced) => RGBColor(220, 110, 110),
        Some(Verdict::Undecided) => RGBColor(190, 150, 215),
        _ => RGBColor(190, 190, 190),
    }
}

/// A grid: findings down, (chosen, then each choice's low and high) across, coloured by
/// verdict.
fn figure(s: &Sensitivity, out: &Path, svg: bool) -> Result<()> {
    let cols = 1 + 2 * s.choices.len();
    let (w, h) = (220 + 90 * cols as u32, 120 + 34 * s.findings.len() as u32);
    crate::plots::charts::ensure_font();
    let r =
        if svg { draw_grid(&SVGBackend::new(out, (w, h)).into_drawing_area(), s) } else { draw_grid(&BitMapBackend::new(out, (w, h)).into_drawing_area(), s) };
    r.map_err(Error::Plot)
}

fn draw_grid<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, s: &Sensitivity) -> std::result::Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let style = ("sans-serif", 15).into_font();
    root.draw(&Text::new("Verdicts with each unpublished choice at its low and high end", (10, 10), ("sans-serif", 20).into_font())).map_err(e)?;
    let mut labels = vec!["chosen".to_string()];
    for (c, _, _) in &s.choices {
        labels.push(format!("{} low", c.name));
        labels.push(format!("{} high", c.name));
    }
    for (j, l) in labels.iter().enumerate() {
        let x = 200 + 90 * j as i32;
        root.draw(&Text::new(l.clone(), (x, 40 + (j as i32 % 2) * 18), style.clone())).map_err(e)?;
    }
    for (i, id) in s.findings.iter().enumerate() {
        let y = 90 + 34 * i as i32;
        root.draw(&Text::new(id.clone(), (20, y + 8), style.clone())).map_err(e)?;
        let mut vs = vec![s.chosen[i]];
        for (_, lo, hi) in &s.choices {
            vs.push(lo.get(i).copied().flatten());
            vs.push(hi.get(i).copied().flatten());
        }
        for (j, v) in vs.iter().enumerate() {
            let x = 200 + 90 * j as i32;
            root.draw(&Rectangle::new([(x, y), (x + 84, y + 28)], colour(*v).filled())).map_err(e)?;
            root.draw(&Text::new(cell(*v), (x + 36, y + 6), style.clone())).map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// The sensitivity section a report shows, when a sweep has been run under `layout`.
pub fn section(layout: &Layout) -> Option<(String, PathBuf)> {
    let dir = layout.results().join("sensitivity");
    let md = std::fs::read_to_string(dir.join("table.md")).ok()?;
    Some((md, dir.join("sensitivity.svg")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("reachgrasp-sensitivity-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_grasp_model_finding_is_touched_only_by_its_own_object_s_file() {
        let v = |xs: &[&str]| xs.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let apple = v(&["learn:apple"]);
        let mug_pan = v(&["learn:mug", "learn:pan"]);
        let friction = v(&["objects/mug.toml", "objects/pan.toml"]);
        assert!(!touches(&apple, &v(&["home-env"]), &friction), "the mug's and pan's friction leaves the apple's model");
        assert!(touches(&mug_pan, &v(&["home-env"]), &friction));
        assert!(touches(&apple, &[], &v(&["objects/apple.toml"])));
        assert!(!touches(&mug_pan, &[], &v(&["objects/apple.toml"])));
        // A study a finding reads is touched when the choice reruns it, whatever its files.
        assert!(touches(&v(&["home-env", "learn:mug"]), &v(&["home-env"]), &v(&["scenes/home-1.toml"])));
        assert!(!touches(&v(&["smoothing-study"]), &v(&["home-env"]), &v(&["home-env.toml"])));
    }

    #[test]
    fn a_dotted_key_is_set_and_a_missing_one_refused() {
        let d = scratch("key");
        let f = d.join("e.toml");
        std::fs::write(&f, "name = \"x\"\n[smoothing]\ntriple_k = 3\nmethod = \"triple\"\n").unwrap();
        set_key(&f, "smoothing.triple_k", &toml::Value::Integer(16), false).unwrap();
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        assert_eq!(t["smoothing"]["triple_k"].as_integer(), Some(16));
        assert_eq!(t["smoothing"]["method"].as_str(), Some("triple"));
        let e = set_key(&f, "smoothing.tripel_k", &toml::Value::Integer(4), false).unwrap_err().to_string();
        assert!(e.contains("smoothing.tripel_k") && e.contains("no such key"), "{e}");
        set_key(&f, "smoothing.max_passes", &toml::Value::Integer(1), true).unwrap();
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        assert_eq!(t["smoothing"]["max_passes"].as_integer(), Some(1));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_table_marks_a_finding_whose_verdict_moves() {
        let c = Choice {
            name: "k".into(),
            cites: "here".into(),
            studies: vec!["s".into()],
            files: vec![],
            key: "k".into(),
            low: 3.into(),
            chosen: 3.into(),
            high: 16.into(),
            insert: false,
        };
        let s = Sensitivity {
            findings: vec!["F1".into(), "F2".into()],
            chosen: vec![Some(Verdict::Reproduced), Some(Verdict::Partly)],
            choices: vec![(c, vec![Some(Verdict::Reproduced), None], vec![Some(Verdict::NotReproduced), None])],
            failures: vec!["k high: apple-harvest: perfect separation".into()],
        };
        let file = SensitivityFile { sensitivity: Section { repetitions: BTreeMap::from([("s".to_string(), 4)]) }, choices: vec![] };
        let md = render(&s, &file, 1.0);
        assert!(md.contains("| F1 | R | R / N ⚑ |"), "{md}");
        assert!(md.contains("| F2 | p | · / · |"), "{md}");
        assert!(md.contains("- k high: apple-harvest: perfect separation"), "{md}");
        assert_eq!(slug("Triple k (6-DOF)"), "triple-k-6-dof");
    }
}
