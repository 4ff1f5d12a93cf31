//! k of triple smoothing ("a predetermined constant", thesis Appendix I, line 777) and the
//! reading of Fig. 34's step 4.3 it is used with. The thesis gives no k, and its prose ("the
//! subset of nodes V contains up to k nodes") and pseudo-code (`|V| < k`) differ
//! ([`TripleReading`]). The sweep (`experiments/calibration/triple-k.toml`, `reachgrasp
//! calibrate smoothing`) reruns every listed study with triple smoothing on its own seed for
//! each candidate k and each reading, and measures only whether the method does what makes it
//! triple: on what share of the paths that smoothing has to split (the raw path's ends not
//! directly connectable, so the smoothed path keeps ≥ 3 vertices, and ≥ 4 raw vertices, so a
//! shifted split can lie inside) at least one shifted split is evaluated.
//!
//! Chosen: the file's first reading and the smallest k at which that share exceeds
//! `min_share` in every study. Nothing the findings judge is read: not CD calls, not times,
//! not kept vertices (Table 9's and Fig. 35's quantities). A k chosen on those would make
//! finding F4 a calibrated check; the earlier rule of this sweep did (it scored smoothing CD
//! calls, which a method whose shifted splits never run wins by construction).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::analysis::frame::Frame;
use crate::base::{write_bytes_atomically, InputError, IoContext, Layout, Result};
use crate::regress::{patched_experiment, Override};
use crate::runner::RunOptions;
use crate::smoothing::TripleReading;

/// The sweep file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingSweepFile {
    /// `[search]`.
    pub search: SmoothingSweep,
    /// The studies swept, each at its own repetitions.
    pub studies: Vec<SweptStudy>,
}

/// `[search]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingSweep {
    /// Name of the run (its results folder).
    pub name: String,
    /// Candidate k.
    pub values: Vec<u32>,
    /// Readings swept; the first is the one chosen with, the others are shown beside it.
    pub readings: Vec<TripleReading>,
    /// The share of splitting paths with a shifted split that every study must exceed.
    pub min_share: f64,
    /// Master seed of the sweep's runs (not the studies' own).
    pub seed: u64,
    /// Experiment files whose `smoothing.triple_k` and `triple_reading` `--write` sets,
    /// relative to this file.
    #[serde(default)]
    pub write_to: Vec<String>,
}

/// `[[studies]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweptStudy {
    /// Its experiment file, relative to the sweep file.
    pub experiment: String,
    /// Repetitions of every block.
    pub repetitions: u32,
}

/// What triple smoothing did in one study at one (reading, k).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SplitCounts {
    /// Solved plans smoothed by the triple method.
    pub paths: usize,
    /// Of them, those smoothing had to split that could hold a shifted split.
    pub splitting: usize,
    /// Of those, the paths on which at least one shifted split was evaluated.
    pub tried: usize,
    /// Paths on which at least one shifted split won.
    pub won: usize,
    /// Shifted splits evaluated, all paths.
    pub evaluated: u64,
}

impl SplitCounts {
    /// `tried / splitting` (0 when nothing had to split).
    pub fn share(&self) -> f64 {
        if self.splitting == 0 {
            0.0
        } else {
            self.tried as f64 / self.splitting as f64
        }
    }
}

/// One (reading, k): the counts per study, in the file's order.
#[derive(Debug, Clone, PartialEq)]
pub struct KPoint {
    /// The reading.
    pub reading: TripleReading,
    /// k.
    pub k: u32,
    /// Per study name.
    pub by_study: Vec<(String, SplitCounts)>,
}

/// The chosen point: among the points of `reading`, the smallest k whose share exceeds
/// `min_share` in every study.
pub fn choose(points: &[KPoint], reading: TripleReading, min_share: f64) -> Option<usize> {
    (0..points.len())
        .filter(|&i| points[i].reading == reading && !points[i].by_study.is_empty() && points[i].by_study.iter().all(|(_, c)| c.share() > min_share))
        .min_by_key(|&i| points[i].k)
}

/// Counts what triple smoothing did on the rows of `f` (any study kind's columns).
pub fn count(f: &Frame) -> Result<SplitCounts, InputError> {
    let smoother = f.col("smoother")?;
    let (success, raw, smoothed) = (f.num("success")?, f.num("vertices_raw")?, f.num("vertices_smoothed")?);
    let (tried, won) = (f.num("shifted_splits_tried")?, f.num("shifted_splits_won")?);
    let mut c = SplitCounts::default();
    for i in 0..f.len() {
        if smoother.label(i).as_deref() != Some("triple") || success[i] != Some(1.0) {
            continue;
        }
        c.paths += 1;
        let t = tried[i].unwrap_or(0.0);
        c.evaluated += t as u64;
        if won[i].unwrap_or(0.0) > 0.0 {
            c.won += 1;
        }
        if raw[i].unwrap_or(0.0) >= 4.0 && smoothed[i].unwrap_or(0.0) >= 3.0 {
            c.splitting += 1;
            if t > 0.0 {
                c.tried += 1;
            }
        }
    }
    Ok(c)
}

fn study_name(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// Runs the sweep at `path`; with `write`, sets the chosen k and reading in the `write_to`
/// files.
pub fn run(layout: &Layout, path: &Path, write: bool, opts: &RunOptions) -> Result<(Vec<KPoint>, Option<usize>, String)> {
    let file: SmoothingSweepFile = crate::base::read_toml(path, "smoothing sweep file")?;
    let s = &file.search;
    if s.values.is_empty() || s.values.contains(&0) {
        return Err(InputError::new(path, "search.values", "needs values of k from 1").into());
    }
    if s.readings.is_empty() {
        return Err(InputError::new(path, "search.readings", "needs at least one reading").into());
    }
    if file.studies.is_empty() || file.studies.iter().any(|st| st.repetitions == 0) {
        return Err(InputError::new(path, "studies", "needs studies with repetitions from 1").into());
    }
    if !(0.0..1.0).contains(&s.min_share) {
        return Err(InputError::new(path, "search.min_share", "must lie in [0, 1)").into());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let started = std::time::Instant::now();
    let mut points = Vec::new();
    for &reading in &s.readings {
        let reading_name = reading_name(reading);
        for &k in &s.values {
            let mut by_study = Vec::new();
            for st in &file.studies {
                let exp = dir.join(&st.experiment);
                let overrides = [
                    Override { key: "study.master_seed".into(), value: ((s.seed >> 1) as i64).into() },
                    Override { key: "smoothing.triple_k".into(), value: (k as i64).into() },
                    Override { key: "smoothing.triple_reading".into(), value: reading_name.clone().into() },
                ];
                let text = patched_experiment(&exp, &overrides)?;
                let quiet = RunOptions { quiet: true, repetitions: Some(st.repetitions), ..opts.clone() };
                let df = opts.kinds.frame(&exp, text, &quiet)?;
                let c = count(&Frame::from_dataframe(&df, &exp, None)?)?;
                by_study.push((study_name(&exp), c));
            }
            if !opts.quiet {
                eprintln!("{}: {reading_name}, k = {k} ({:.0} s)", s.name, started.elapsed().as_secs_f64());
            }
            points.push(KPoint { reading, k, by_study });
        }
    }
    let chosen = choose(&points, s.readings[0], s.min_share);
    let mut report = render(&file, &points, chosen, started.elapsed().as_secs_f64());
    if let (Some(i), true) = (chosen, write) {
        let written = write_choice(dir, &s.write_to, points[i].k, points[i].reading)?;
        let _ = writeln!(report, "Written to {}.", written.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let out = layout.results().join("calibration").join(&s.name);
    let mut csv = String::from("reading,k,study,paths,splitting,tried,won,evaluated,share\n");
    for p in &points {
        for (name, c) in &p.by_study {
            let _ =
                writeln!(csv, "{},{},{name},{},{},{},{},{},{:.4}", reading_name(p.reading), p.k, c.paths, c.splitting, c.tried, c.won, c.evaluated, c.share());
        }
    }
    write_bytes_atomically(&out.join("sweep.csv"), csv.as_bytes())?;
    write_bytes_atomically(&out.join("report.md"), report.as_bytes())?;
    Ok((points, chosen, report))
}

fn reading_name(r: TripleReading) -> String {
    serde_json::to_value(r).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
}

/// The report: the rule, then per (reading, k) each study's counts.
pub fn render(file: &SmoothingSweepFile, points: &[KPoint], chosen: Option<usize>, seconds: f64) -> String {
    let s = &file.search;
    let studies = file.studies.iter().map(|st| format!("{} ({} repetitions)", st.experiment, st.repetitions)).collect::<Vec<_>>().join(", ");
    let mut o = format!(
        "# Calibration sweep `{}`\n\nStudies: {studies}; seed {}; {:.0} s. Per (reading, k) and study: solved triple-smoothed paths, those smoothing had to split that could hold a shifted split (raw ≥ 4 vertices, smoothed ≥ 3), the share of these on which a shifted split was evaluated, and the paths where one won. Chosen: reading `{}` (the first listed) and the smallest k whose share exceeds {:.0} % in every study. Not read: CD calls, times, kept vertices.\n\n| reading | k | study | paths | splitting | shifted tried | share | won |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
        s.name,
        s.seed,
        seconds,
        reading_name(s.readings[0]),
        100.0 * s.min_share
    );
    for (i, p) in points.iter().enumerate() {
        let mark = if chosen == Some(i) { " (chosen)" } else { "" };
        for (name, c) in &p.by_study {
            let _ = writeln!(
                o,
                "| {} | {}{mark} | {name} | {} | {} | {} | {:.1} % | {} |",
                reading_name(p.reading),
                p.k,
                c.paths,
                c.splitting,
                c.tried,
                100.0 * c.share(),
                c.won
            );
        }
    }
    match chosen {
        Some(i) => {
            let _ = writeln!(o, "\nChosen: `{}`, k = {}.", reading_name(points[i].reading), points[i].k);
        }
        None => {
            let _ = writeln!(o, "\nNo k of `{}` exceeds the share in every study: nothing chosen.", reading_name(s.readings[0]));
        }
    }
    o
}

/// Sets `triple_k = k` and `triple_reading` on the line after it in each of `files` (relative
/// to `dir`) that has a `triple_k` line; returns the files written.
fn write_choice(dir: &Path, files: &[String], k: u32, reading: TripleReading) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for w in files {
        let f = dir.join(w);
        let text = std::fs::read_to_string(&f).at(&f)?;
        let mut out: Vec<String> = Vec::new();
        let mut done = false;
        for l in text.lines() {
            if l.starts_with("triple_reading = ") {
                continue;
            }
            if !done && l.starts_with("triple_k = ") {
                done = true;
                let comment = l.find('#').map(|c| format!("  {}", &l[c..])).unwrap_or_default();
                out.push(format!("triple_k = {k}{comment}"));
                out.push(format!("triple_reading = \"{}\"", reading_name(reading)));
            } else {
                out.push(l.to_string());
            }
        }
        if done {
            write_bytes_atomically(&f, (out.join("\n") + "\n").as_bytes())?;
            written.push(f);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(splitting: usize, tried: usize) -> SplitCounts {
        SplitCounts { paths: splitting + 5, splitting, tried, won: 0, evaluated: tried as u64 }
    }

    #[test]
    fn the_smallest_k_above_the_share_in_every_study_is_chosen() {
        let up = TripleReading::SubPathUpToK;
        let p = |reading, k: u32, a: (usize, usize), b: (usize, usize)| KPoint {
            reading,
            k,
            by_study: vec![("planar".into(), counts(a.0, a.1)), ("home".into(), counts(b.0, b.1))],
        };
        let points = [
            p(up, 3, (100, 0), (40, 0)),
            // Most planar paths, but only half of the home ones (not more than half).
            p(up, 4, (100, 92), (40, 20)),
            p(up, 5, (100, 96), (40, 31)),
            p(up, 6, (100, 97), (40, 33)),
            // The other reading passes at a smaller k; only the first reading is chosen from.
            p(TripleReading::PathBelowK, 2, (100, 99), (40, 40)),
        ];
        assert_eq!(choose(&points, up, 0.5), Some(2));
        assert_eq!(choose(&points, up, 0.9), None);
        assert_eq!(choose(&points, TripleReading::SubPathBelowK, 0.5), None);
        assert_eq!(counts(0, 0).share(), 0.0);
        assert!((counts(40, 31).share() - 0.775).abs() < 1e-12);
    }

    #[test]
    fn the_choice_is_written_beside_k_and_replaces_an_old_reading() {
        let d = std::env::temp_dir().join(format!("reachgrasp-triple-write-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("a.toml"), "[smoothing]\ntriple_k = 3  # why\ntriple_reading = \"path-below-k\"\nmethods = [\"triple\"]\n").unwrap();
        std::fs::write(d.join("b.toml"), "[smoothing]\nmethods = [\"triple\"]\n").unwrap();
        let w = write_choice(&d, &["a.toml".into(), "b.toml".into()], 5, TripleReading::SubPathUpToK).unwrap();
        assert_eq!(w, vec![d.join("a.toml")]);
        assert_eq!(
            std::fs::read_to_string(d.join("a.toml")).unwrap(),
            "[smoothing]\ntriple_k = 5  # why\ntriple_reading = \"sub-path-up-to-k\"\nmethods = [\"triple\"]\n"
        );
        assert_eq!(std::fs::read_to_string(d.join("b.toml")).unwrap(), "[smoothing]\nmethods = [\"triple\"]\n");
        let _ = std::fs::remove_dir_all(&d);
    }
}
