//! The hardest compositions of a home search: the high end of the sensitivity choice
//! "composition difficulty" (`experiments/sensitivity.toml`). Per slot with cubes, the candidate
//! of the largest mean of ND_e and ND_cb in the search's `candidates.csv` (over every initial
//! configuration the search tried, with its own q_init); the all-line-of-sight slots (#1, #3)
//! as the search chose them (`experiments/scenes/`). Candidates are rebuilt from the search
//! file and their id (`q03-home-2-017`: initial configuration 3, candidate 17), which the
//! search's seeded rules make reproducible, so the set follows a search without rerunning it.

use std::path::Path;

use serde::Deserialize;

use super::geometry::HomeSearch;
use crate::base::{write_bytes_atomically, Error, InputError, IoContext, Layout, Result};

/// The columns of `candidates.csv` read here.
#[derive(Debug, Deserialize)]
struct Row {
    composition: String,
    candidate: String,
    nd_e: f64,
    nd_cb: f64,
    is_los: f64,
}

/// The hardest candidate per slot: (slot name, candidate id, ND_e, ND_cb, IsLOS).
pub type Hardest = Vec<(String, String, f64, f64, f64)>;

/// Reads `csv` (a search's `candidates.csv`) and picks per slot with cubes the candidate of the
/// largest mean ND (the first of equals, in the file's order).
pub fn pick(search: &HomeSearch, csv: &Path) -> Result<Hardest> {
    let mut reader = csv::Reader::from_path(csv).map_err(|e| InputError::new(csv, "file", e.to_string()))?;
    let mut best: Vec<Option<Row>> = search.file.compositions.iter().map(|_| None).collect();
    for (i, r) in reader.deserialize::<Row>().enumerate() {
        let r = r.map_err(|e| InputError::new(csv, format!("row {}", i + 1), e.to_string()))?;
        let Some(slot) = search.file.compositions.iter().position(|c| c.name == r.composition) else {
            return Err(InputError::new(csv, format!("row {}: composition", i + 1), format!("`{}` is no slot of the search", r.composition)).into());
        };
        let mean = |x: &Row| (x.nd_e + x.nd_cb) / 2.0;
        if best[slot].as_ref().is_none_or(|b| mean(&r) > mean(b)) {
            best[slot] = Some(r);
        }
    }
    let mut out = Vec::new();
    for (c, b) in search.file.compositions.iter().zip(best) {
        if c.all_los {
            continue;
        }
        let b = b.ok_or_else(|| InputError::new(csv, "composition", format!("no candidate of slot `{}`", c.name)))?;
        out.push((c.name.clone(), b.candidate, b.nd_e, b.nd_cb, b.is_los));
    }
    Ok(out)
}

/// `(q, i)` of a candidate id `q03-home-2-017`.
fn parse_id(id: &str, slot: &str) -> Option<(usize, usize)> {
    let rest = id.strip_prefix('q')?;
    let (q, rest) = rest.split_once('-')?;
    let i = rest.strip_prefix(slot)?.strip_prefix('-')?;
    Some((q.parse().ok()?, i.parse().ok()?))
}

/// Writes the hardest set into `out` (one scene file per slot, a header naming where it came
/// from); returns what was written, a line per slot. Every file is built before the first is
/// written, so bad input leaves `out` as it was.
pub fn write(layout: &Layout, search: &HomeSearch, csv: &Path, out: &Path) -> Result<String> {
    let picks = pick(search, csv)?;
    let mut files = Vec::new();
    let s = &search.file.search;
    let intro = |name: &str, what: &str| {
        format!(
            "# The hardest candidate of the home difficulty search for {name} ({}, seed {}):\n# {what}. The high end of `composition difficulty` in experiments/sensitivity.toml;\n# written by `reachgrasp calibrate home --hardest-from {}`.\n",
            search.path.display(),
            s.seed,
            csv.display()
        )
    };
    let mut report = String::new();
    for (slot, c) in search.file.compositions.iter().enumerate() {
        let to = out.join(format!("{}.toml", c.name));
        if c.all_los {
            let from = layout.experiments().join("scenes").join(format!("{}.toml", c.name));
            let text = std::fs::read_to_string(&from).at(&from)?;
            let body: String = text.lines().skip_while(|l| l.starts_with('#')).map(|l| format!("{l}\n")).collect();
            files.push((to, format!("{}{body}", intro(&c.name, "as chosen (an all-line-of-sight slot)"))));
            report += &format!("{}: as chosen (experiments/scenes/{}.toml)\n", c.name, c.name);
            continue;
        }
        let Some((_, id, nd_e, nd_cb, is_los)) = picks.iter().find(|p| p.0 == c.name) else { continue };
        let bad = || Error::from(InputError::new(csv, "candidate", format!("`{id}` is no candidate of slot `{}` of {}", c.name, search.path.display())));
        let (q, i) = parse_id(id, &c.name).ok_or_else(bad)?;
        let cand = search.candidate(q, slot, i).filter(|k| k.id == *id).ok_or_else(bad)?;
        let what = format!("candidate {id}, the largest mean ND of its slot\n# (ND_e {nd_e:.4}, ND_cb {nd_cb:.4}, IsLOS {is_los:.4} on the search seeds, with its own initial configuration)");
        let scene = search.scene(&cand, &c.name, &search.q_init(q));
        let body = toml::to_string(&scene).map_err(|e| Error::failed(format!("cannot write scene {}: {e}", c.name)))?;
        files.push((to, format!("{}{body}", intro(&c.name, &what))));
        report += &format!("{}: {id} (ND_e {nd_e:.4}, ND_cb {nd_cb:.4}, IsLOS {is_los:.4})\n", c.name);
    }
    std::fs::create_dir_all(out).at(out)?;
    for (to, text) in files {
        write_bytes_atomically(&to, text.as_bytes())?;
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::parse_id;

    #[test]
    fn candidate_ids_name_their_initial_configuration_and_index() {
        assert_eq!(parse_id("q03-home-2-017", "home-2"), Some((3, 17)));
        assert_eq!(parse_id("q11-home-6-000", "home-6"), Some((11, 0)));
        assert_eq!(parse_id("q03-home-2-017", "home-3"), None);
        assert_eq!(parse_id("x03-home-2-017", "home-2"), None);
    }
}
