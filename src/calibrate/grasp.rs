//! One unpublished grasp parameter of the home objects (the pads' friction μ by default),
//! swept so uniform draws from IKBiRRT's shape-based WGRs succeed as often as the thesis's
//! IKBiRRT does (Table 1: about 0.6 %), with GR-RRT's region draws staying above named
//! floors. The apple's μ = 0.3 was chosen the same way (docs/RECONSTRUCTION.md).
//!
//! `experiments/calibration/home-grasp.toml`, `reachgrasp calibrate grasp`: for each value,
//! a copy of each object file with that value (under its own name, so no cached model of the
//! real object is touched) is learned, and 4,000 seeded draws from its WGRs and from its grasp
//! regions are graded, as `reachgrasp learn` reports them. The value whose pooled WGR share
//! comes closest to the target, among those meeting every floor, is chosen; `--write` puts it
//! into the object files. Held-out figures (the home study's grasp success, F7, Table 1) are
//! not read.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use crate::base::{parse_toml, write_bytes_atomically, Error, InputError, IoContext, Layout, Result};
use crate::grasp::learn::{sampler_success, LearnSettings};
use crate::store::models::load_or_learn_with;

/// The search file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspSearchFile {
    /// What to sweep.
    pub search: GraspSearch,
    /// What to meet.
    pub targets: GraspTargets,
}

/// `[search]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspSearch {
    /// Name of the run (its results folder).
    pub name: String,
    /// The numeric field swept (e.g. `friction` of the object files, `finger_length` of
    /// their gripper's).
    pub parameter: String,
    /// Which file holds it: `object` (default) or `gripper`.
    #[serde(default = "object_file")]
    pub file: String,
    /// Its values.
    pub values: Vec<f64>,
    /// The objects (`experiments/objects/<name>.toml`).
    pub objects: Vec<String>,
    /// Draws per sampler.
    pub draws: usize,
    /// Seed of the draws.
    pub seed: u64,
}

fn object_file() -> String {
    "object".into()
}

/// `[targets]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspTargets {
    /// Share of successful uniform WGR draws, pooled over the objects.
    pub wgr_success: f64,
    /// Least share of successful region draws, per object.
    pub region_success_min: BTreeMap<String, f64>,
}

/// One value's measurements: per object (region share, WGR share).
#[derive(Debug, Clone)]
pub struct Point {
    /// The parameter's value.
    pub value: f64,
    /// Per object: successful region draws, successful WGR draws (shares).
    pub shares: Vec<(String, f64, f64)>,
}

impl Point {
    /// The WGR share pooled over the objects.
    pub fn wgr(&self) -> f64 {
        self.shares.iter().map(|s| s.2).sum::<f64>() / self.shares.len().max(1) as f64
    }
}

/// The value chosen among `points`: meeting every region floor, WGR share closest to the
/// target (on a log scale, since the shares are small); None when none meets the floors.
pub fn choose(t: &GraspTargets, points: &[Point]) -> Option<usize> {
    let dist = |p: &Point| (p.wgr().max(1e-6) / t.wgr_success).ln().abs();
    (0..points.len())
        .filter(|&i| points[i].shares.iter().all(|(o, r, _)| t.region_success_min.get(o).is_none_or(|m| r >= m)))
        .min_by(|&a, &b| dist(&points[a]).total_cmp(&dist(&points[b])))
}

fn label(v: f64) -> String {
    format!("{v:.3}").trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Runs the sweep at `path`; with `write`, sets the chosen value in the object files.
pub fn run(layout: &Layout, path: &Path, write: bool, quiet: bool) -> Result<(Vec<Point>, Option<usize>, String)> {
    let file: GraspSearchFile = crate::base::read_toml(path, "grasp search file")?;
    let s = &file.search;
    if s.values.is_empty() || s.objects.is_empty() || s.draws == 0 {
        return Err(InputError::new(path, "search", "needs values, objects and draws").into());
    }
    if !["object", "gripper"].contains(&s.file.as_str()) {
        return Err(InputError::new(path, "search.file", format!("`{}`: known are object, gripper", s.file)).into());
    }
    let in_gripper = s.file == "gripper";
    let out = layout.results().join("calibration").join(&s.name);
    let tree = out.join("tree");
    let exp = tree.join("experiments");
    std::fs::create_dir_all(exp.join("objects")).at(&exp)?;
    std::fs::create_dir_all(exp.join("grippers")).at(&exp)?;
    let variant = Layout::new(&tree);
    let started = std::time::Instant::now();
    let mut points = Vec::new();
    for &v in &s.values {
        let mut shares = Vec::new();
        for o in &s.objects {
            let src = layout.object(o);
            let text = std::fs::read_to_string(&src).map_err(|e| InputError::new(&src, "file", e.to_string()))?;
            let mut doc: toml::Table = parse_toml(&src, &text)?;
            let name = format!("{o}-{}-{}", s.parameter, label(v));
            doc.insert("name".into(), name.clone().into());
            let g = doc.get("gripper").and_then(|g| g.as_str()).map(str::to_string).ok_or_else(|| InputError::new(&src, "gripper", "is required"))?;
            let gp = layout.gripper(&g);
            let gt = std::fs::read_to_string(&gp).map_err(|e| InputError::new(&gp, "file", e.to_string()))?;
            let mut gdoc: toml::Table = parse_toml(&gp, &gt)?;
            let (target, where_) = if in_gripper { (&mut gdoc, &gp) } else { (&mut doc, &src) };
            if !target.get(&s.parameter).is_some_and(|x| x.is_float() || x.is_integer()) {
                return Err(InputError::new(path, "search.parameter", format!("`{}` is not a number in {}", s.parameter, where_.display())).into());
            }
            target.insert(s.parameter.clone(), v.into());
            // The variant's gripper under a name of its own when it is the one changed.
            let gname = if in_gripper { format!("{g}-{}-{}", s.parameter, label(v)) } else { g.clone() };
            gdoc.insert("name".into(), gname.clone().into());
            doc.insert("gripper".into(), gname.clone().into());
            let gbody = toml::to_string(&gdoc).map_err(|e| Error::failed(format!("cannot write {gname}: {e}")))?;
            write_bytes_atomically(&variant.gripper(&gname), gbody.as_bytes())?;
            let body = toml::to_string(&doc).map_err(|e| Error::failed(format!("cannot write {name}: {e}")))?;
            write_bytes_atomically(&variant.object(&name), body.as_bytes())?;
            let learned = load_or_learn_with(&variant, &name, &LearnSettings::default(), false, false)?;
            let (gr, wgr) = sampler_success(&learned.object, &learned.model, s.draws, s.seed);
            if !quiet {
                eprintln!(
                    "{}: {o} at {} = {}: regions {:.1} %, WGRs {:.2} % ({:.0} s)",
                    s.name,
                    s.parameter,
                    label(v),
                    100.0 * gr,
                    100.0 * wgr,
                    started.elapsed().as_secs_f64()
                );
            }
            shares.push((o.clone(), gr, wgr));
        }
        points.push(Point { value: v, shares });
    }
    let chosen = choose(&file.targets, &points);
    let mut report = format!(
        "# Calibration sweep `{}`\n\n`{}` of {} over {} values; {} seeded draws (seed {}) per sampler. Target: uniform WGR draws {:.2} % successful (pooled), region draws at least {}.\n\n| {} | {} | pooled WGR |\n| --- | {}--- |\n",
        s.name,
        s.parameter,
        s.objects.join(", "),
        s.values.len(),
        s.draws,
        s.seed,
        100.0 * file.targets.wgr_success,
        file.targets.region_success_min.iter().map(|(o, m)| format!("{:.0} % ({o})", 100.0 * m)).collect::<Vec<_>>().join(", "),
        s.parameter,
        s.objects.iter().map(|o| format!("{o}: regions / WGRs")).collect::<Vec<_>>().join(" | "),
        s.objects.iter().map(|_| "--- | ").collect::<String>(),
    );
    for (i, p) in points.iter().enumerate() {
        let cells: Vec<String> = p.shares.iter().map(|(_, r, w)| format!("{:.1} % / {:.2} %", 100.0 * r, 100.0 * w)).collect();
        let mark = if chosen == Some(i) { " (chosen)" } else { "" };
        let _ = writeln!(report, "| {}{mark} | {} | {:.2} % |", label(p.value), cells.join(" | "), 100.0 * p.wgr());
    }
    match chosen {
        Some(i) => {
            let v = points[i].value;
            let _ = writeln!(report, "\nChosen: {} = {}.", s.parameter, label(v));
            if write {
                let mut files: Vec<std::path::PathBuf> = Vec::new();
                for o in &s.objects {
                    let src = layout.object(o);
                    let f = if in_gripper {
                        let text = std::fs::read_to_string(&src).at(&src)?;
                        let doc: toml::Table = parse_toml(&src, &text)?;
                        layout.gripper(doc.get("gripper").and_then(|g| g.as_str()).unwrap_or_default())
                    } else {
                        src
                    };
                    if !files.contains(&f) {
                        files.push(f);
                    }
                }
                for src in &files {
                    let text = std::fs::read_to_string(src).at(src)?;
                    let key = format!("{} = ", s.parameter);
                    let mut done = false;
                    let lines: Vec<String> = text
                        .lines()
                        .map(|l| {
                            if !done && l.starts_with(&key) {
                                done = true;
                                let comment = l.find('#').map(|k| format!("  {}", &l[k..])).unwrap_or_default();
                                format!("{key}{}{comment}", label(v))
                            } else {
                                l.to_string()
                            }
                        })
                        .collect();
                    write_bytes_atomically(src, (lines.join("\n") + "\n").as_bytes())?;
                }
                let _ = writeln!(report, "Written to {}.", files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
            }
        }
        None => report += "\nNo value meets every region floor: nothing chosen.\n",
    }
    let mut csv = format!("{},object,region_success,wgr_success\n", s.parameter);
    for p in &points {
        for (o, r, w) in &p.shares {
            let _ = writeln!(csv, "{},{o},{r:.5},{w:.5}", p.value);
        }
    }
    write_bytes_atomically(&out.join("sweep.csv"), csv.as_bytes())?;
    write_bytes_atomically(&out.join("report.md"), report.as_bytes())?;
    Ok((points, chosen, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_value_closest_to_the_target_among_those_meeting_the_floors_is_chosen() {
        let t = GraspTargets { wgr_success: 0.006, region_success_min: BTreeMap::from([("mug".into(), 0.8), ("pan".into(), 0.7)]) };
        let p = |v: f64, rm: f64, rp: f64, w: f64| Point { value: v, shares: vec![("mug".into(), rm, w), ("pan".into(), rp, w)] };
        let points = [p(0.5, 0.85, 0.81, 0.0005), p(0.7, 0.86, 0.80, 0.004), p(0.9, 0.87, 0.69, 0.0065), p(1.1, 0.88, 0.75, 0.02)];
        // 0.9 is nearest to 0.6 % but drops the pan's regions below 70 %; 0.7 (0.4 %) is
        // nearer on the log scale than 1.1 (2 %).
        assert_eq!(choose(&t, &points), Some(1));
        assert_eq!(choose(&t, &[p(0.5, 0.5, 0.5, 0.006)]), None);
    }
}
