//! What a search run writes: scene files with a header naming the run, `candidates.csv`
//! (every candidate with its scores) and the Markdown report.

use std::fmt::Write as _;
use std::path::Path;

use super::geometry::HomeSearch;
use super::scoring::{Scores, SearchRun};
use crate::base::{write_bytes_atomically, Error, Result};
use crate::world::scene::SceneFile;

pub(super) fn write_scene(path: &Path, header: &str, s: &SceneFile) -> Result<()> {
    let body = toml::to_string(s).map_err(|e| Error::failed(format!("cannot write scene {}: {e}", s.name)))?;
    Ok(write_bytes_atomically(path, format!("{header}{body}").as_bytes())?)
}

pub(super) fn fmt_q(q: &[f64]) -> String {
    q.iter().map(|v| format!("{v:.1}")).collect::<Vec<_>>().join(", ")
}

pub(super) fn candidates_csv(search: &HomeSearch, run: &SearchRun) -> String {
    let mut s = String::from("q_init_index,q_init_deg,composition,candidate,object_x,object_y,object_yaw_deg,cube_edge,towers,plans,success,is_los,nd_e,nd_cb,median_iterations,p90_iterations,median_planning_ms,chosen\n");
    let chosen: std::collections::BTreeSet<usize> = run.chosen.iter().flat_map(|(p, _)| p.iter().copied()).collect();
    for (i, (c, sc)) in run.candidates.iter().enumerate() {
        let towers: Vec<String> =
            c.towers.iter().map(|t| format!("{:.0}:{:.0}:{}x{}{}", t.at[0], t.at[1], t.length, t.height, if t.along_x { "x" } else { "y" })).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{:.1},{:.1},{:.1},{:.1},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{:.3},{}",
            c.q,
            fmt_q(&run.per_q[c.q].0).replace(", ", " "),
            search.file.compositions[c.slot].name,
            c.id,
            c.at[0],
            c.at[1],
            c.yaw_deg,
            c.edge,
            towers.join(" "),
            sc.plans,
            sc.success,
            sc.is_los,
            sc.nd_e,
            sc.nd_cb,
            sc.median_iterations,
            sc.p90_iterations,
            sc.median_planning_ms,
            chosen.contains(&i)
        );
    }
    s
}

pub(super) fn render(search: &HomeSearch, run: &SearchRun, wrote: bool, seconds: f64) -> String {
    let t = &search.file.targets;
    let s = &search.file.search;
    let mut o = format!(
        "# Calibration search `{}`\n\n{} initial configurations × ({} candidates per composition with obstacles, {} per open one), {} plans per algorithm × object each; seed {}; {:.0} s.\n\nTargets (thesis §4.6): IsLOS {:.1} ± {:.1} %, {} at ≥ {:.0} %; mean ND_e and ND_cb {:.2} ± {:.2}.\n\n",
        s.name,
        s.q_init_candidates,
        s.candidates,
        s.open_candidates,
        s.repetitions,
        s.seed,
        seconds,
        100.0 * t.is_los,
        100.0 * t.is_los_tolerance,
        search.file.compositions.iter().filter(|c| c.all_los).map(|c| c.name.as_str()).collect::<Vec<_>>().join(" and "),
        100.0 * t.all_los_min,
        t.nd,
        t.nd_tolerance
    );
    o += "| q_init | angles (deg) | objective |\n| --- | --- | --- |\n";
    for (q, (angles, c)) in run.per_q.iter().enumerate() {
        let j = c.as_ref().map_or("— (no candidate for a composition, or an open one below its minimum)".to_string(), |c| format!("{:.3}", c.1));
        let mark = if run.best_q == Some(q) {
            if s.q_init_per_composition {
                " (best alone)"
            } else {
                " (chosen)"
            }
        } else {
            ""
        };
        let _ = writeln!(o, "| {q}{mark} | {} | {j} |", fmt_q(angles));
    }
    if let (Some((picks, j)), Some((per, all))) = (&run.chosen, &run.recheck) {
        let how = if s.q_init_per_composition {
            "each composition with the initial configuration of its candidate".to_string()
        } else {
            format!("q_init {}", run.best_q.unwrap_or_default())
        };
        let _ = write!(
            o,
            "\nChosen ({how}; objective {j:.3} on the search's plans), rechecked with {} plans per algorithm × object on seed {}:\n\n| composition | candidate | plans | IsLOS | mean ND_e | mean ND_cb | iterations median / p90 | planning time median (ms) | path success |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
            s.final_repetitions, s.final_seed
        );
        for (k, sc) in per.iter().enumerate() {
            let c = &run.candidates[picks[k]].0;
            let _ = writeln!(o, "| {} | {} | {} | {} |", search.file.compositions[k].name, c.id, sc.plans, score_cells(sc));
        }
        let _ = writeln!(o, "| all | | {} | {} |", all.plans, score_cells(all));
        let ok = (all.is_los - t.is_los).abs() <= t.is_los_tolerance
            && (all.nd_e - t.nd).abs() <= t.nd_tolerance
            && (all.nd_cb - t.nd).abs() <= t.nd_tolerance
            && search.file.compositions.iter().zip(per).all(|(c, sc)| !c.all_los || sc.is_los >= t.all_los_min);
        let _ = writeln!(o, "\nTargets {} on the recheck. Path success is recorded, not scored (finding F6 is held out).", if ok { "met" } else { "NOT met" });
        let _ =
            writeln!(o, "{}", if wrote { "Written to experiments/scenes/." } else { "Not written (run with --write to put them into experiments/scenes/)." });
    } else {
        o += "\nNo initial configuration had every open composition at its line-of-sight minimum: nothing chosen.\n";
    }
    o
}

fn score_cells(s: &Scores) -> String {
    format!(
        "{:.1} % | {:.3} | {:.3} | {:.0} / {:.0} | {:.2} | {:.1} %",
        100.0 * s.is_los,
        s.nd_e,
        s.nd_cb,
        s.median_iterations,
        s.p90_iterations,
        s.median_planning_ms,
        100.0 * s.success
    )
}
