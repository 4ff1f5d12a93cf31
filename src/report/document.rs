//! The reproduction's report as a document: `results/report/report.md` and a self-contained
//! `index.html` (figures inline: SVG as markup, PNG as data URIs; no network, no script but
//! the trial viewers), with, per study, the thesis's headline figures beside ours, each thesis
//! table beside our table of the same number, the figures, then the findings with their
//! verdicts, the reconstruction choices and the run's provenance. The sections name the
//! studies ([`STUDIES`], [`BEYOND`]) that `reproduce` runs; Markdown is turned into HTML here
//! ([`md_to_html`], headings anchored by [`slug`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;

use crate::analysis::tables::Table;
use crate::analysis::thesis::{Erratum, ThesisTable};
use crate::base::{IoContext, Layout, Result};
use crate::report::findings::{self, Verdict};
use crate::runner::RunOptions;

/// The studies, in the thesis's order of presentation in the report.
pub const STUDIES: [(&str, &str); 4] = [
    ("smoothing-study", "Preliminary experiment: planning core and smoothing (Appendix I)"),
    ("home-env", "Home environment (chapter 4)"),
    ("apple-harvest", "Apple harvest (Appendix II)"),
    ("hardware", "Hardware stage (chapter 5)"),
];

/// A study beyond the thesis (its chapter 6's future work), run and analysed like the
/// thesis's and reported in the report's own section.
pub struct BeyondStudy {
    /// Study name (experiment and analysis spec file stem).
    pub study: &'static str,
    /// Its heading in the report.
    pub title: &'static str,
    /// What it compares, one paragraph.
    pub what: &'static str,
    /// The goals set for the study's method, judged on the study's inputs (a Markdown table), when it has some.
    pub goals: Option<fn(&Layout) -> Result<String>>,
    /// Its tables: Markdown files in `results/<study>/tables/`, in the order shown.
    pub tables: &'static [&'static str],
    /// Figures of the section kept elsewhere under `results/` (paths relative to it), shown
    /// before the study's own `figures/`.
    pub figures: &'static [&'static str],
}

/// The studies beyond the thesis.
pub const BEYOND: [BeyondStudy; 4] = [
    BeyondStudy {
        study: "beyond-grasp-inference",
        title: "Grasp inference from all graspability data (GR-RRT-all)",
        what: "GR-RRT against GR-RRT-all, whose region draws are kept with their probability of success estimated from the map's successes and failures both (the thesis, ch. 6: \"using all graspability data for inference, including unsuccessful grasps data\"); docs/RECONSTRUCTION.md, \"Beyond the thesis\", gives the method. The figures show each sampler's region draws over the map's successes and failures.",
        goals: Some(|layout| crate::report::draws::beyond_draws_table(layout, &["mug", "pan", "apple"])),
        tables: &["tables.md"],
        figures: &["grasp-models/figures/mug_draws.png", "grasp-models/figures/pan_draws.png", "grasp-models/figures/apple_draws.png"],
    },
    BeyondStudy {
        study: "beyond-reaching",
        title: "Reaching that accounts for the gripper and the object (object-aware approach)",
        what: "The hardware stage with a third approach: object-aware plans to the backed-off grasp as the final approach does, with the target object in the planner's model and each goal's straight approach checked by the planner before the goal is used, so a blocked approach is refused while planning instead of needing a second planning step (the thesis, ch. 6: \"the planning algorithm must account for gripper-object collisions\"). GR-RRT-all's goals reached the object-aware way are its last rows; docs/RECONSTRUCTION.md, \"Beyond the thesis\", gives the method.",
        goals: None, // approaches.md judges them
        tables: &["approaches.md", "account.md", "tables.md"],
        figures: &[],
    },
    BeyondStudy {
        study: "beyond-panda",
        title: "GR-RRT on a redundant 7-DOF arm (the Franka Panda)",
        what: "Chapter 4's home study on the Franka Panda, whose IK has a one-parameter family of solutions (the thesis, ch. 6: \"adjusting GR-RRT for more-DOF manipulators\"): each goal pose's q7 is drawn from the trial's stream and the analytical solver returns every solution for it, so a draw still gives a finite set of goal roots. The six compositions are scaled by 0.6 for the Panda's reach, the mug and the pan held by the Franka Hand; GR-RRT against IKBiRRT, 100 repetitions, the UP6's home-env rows beside the Panda's (first table), then chapter 4's tables. docs/RECONSTRUCTION.md, \"Beyond the thesis\", gives the choices.",
        goals: None,
        tables: &["tables.md"],
        figures: &[],
    },
    BeyondStudy {
        study: "beyond-anytime",
        title: "Grasp-aware anytime planning (gr-rrt-star)",
        what: "The thesis's planners stop at their first path (ch. 6: \"trading planning time for better results ... a cost function that accounts for grasp quality, in addition to path length\"). gr-rrt-star takes GR-RRT's first path, then improves it with RRT* on the cost length + λ·(1 − grade) over GR-RRT's goal roots (λ = 100°), until its wall-clock budget of 0.1, 0.5 or 2 s is spent. It is set against GR-RRT + triple smoothing (which uses milliseconds of each budget) on the home compositions and the orchard. Tables A1–A2 give the lengths (the anytime planner's own path is the raw one), A3–A4 the grades and grasp success; the figures show the median best length, cost and grade against time, from progress.parquet. docs/RECONSTRUCTION.md, \"Beyond the thesis\", gives the method.",
        goals: None,
        tables: &["tables.md"],
        figures: &[],
    },
];

/// What happened to one study.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// Study name.
    pub study: String,
    /// Results reused (inputs unchanged) rather than rerun.
    pub reused: bool,
    /// Seconds spent (run and analysis).
    pub seconds: f64,
    /// Rows in its runs table.
    pub rows: usize,
    /// The commit and master seed its results record.
    pub commit: String,
    /// Master seed.
    pub seed: String,
}

/// The report's views of chosen trials ([`crate::report::viewer::choose`]), one viewer per
/// study, three.js inlined once in the page's head. A study whose trials cannot be drawn, or
/// a machine where three.js cannot be installed, gets a line saying why instead (and one on
/// stderr); the rest of the report does not depend on it.
pub struct Viewers {
    /// The page head's import map and style; `None` without three.js.
    head: Option<String>,
    /// Per study: the section's HTML, or why there is none.
    sections: std::collections::BTreeMap<String, std::result::Result<(String, usize), String>>,
}

impl Viewers {
    pub fn draw(layout: &Layout, kinds: &std::sync::Arc<crate::runner::kind::Kinds>, studies: &[&str]) -> Self {
        use crate::report::viewer;
        let mut sections = std::collections::BTreeMap::new();
        let three = match viewer::ThreeJs::locate_or_install() {
            Ok(t) => t,
            Err(e) => {
                eprintln!("reproduce: the report goes without its trial viewers: {e}");
                for study in studies {
                    sections.insert(study.to_string(), Err(format!("not drawn: {e}")));
                }
                return Self { head: None, sections };
            }
        };
        let run_opts = RunOptions { quiet: true, kinds: kinds.clone(), ..Default::default() };
        for &study in studies {
            let runs = layout.study_runs(study);
            let drawn = viewer::choose(&runs)
                .and_then(|chosen| viewer::draw_chosen(Some(layout), &runs, &chosen, &run_opts))
                .and_then(|views| Ok((viewer::widget(&format!("rgv-{study}"), &views)?, views.len())));
            if let Err(e) = &drawn {
                eprintln!("reproduce: {study}: no trial viewer: {e}");
            }
            sections.insert(study.to_string(), drawn.map_err(|e| format!("not drawn: {e}")));
        }
        Self { head: Some(three.head()), sections }
    }

    /// The section of `study` under a heading of `level`, and its line in the Markdown.
    fn section(&self, study: &str, level: u8) -> (String, String) {
        let what = "the median and the slowest plan, one trial per hardware outcome, and in the home environment Fig. 29's two solutions, each re-run (deterministic) with its trees recorded: play, pause or scrub the motion, drag to orbit, wheel to zoom, pick a trial and switch the legend's layers";
        match self.sections.get(study) {
            Some(Ok((html, n))) => (
                format!("<h{level}>Motion: chosen trials</h{level}><p>{n} trials: {what}.</p>{html}"),
                format!("\n*Motion: {n} chosen trials are drawn in the HTML report's 3D viewer ({what}).*\n"),
            ),
            Some(Err(why)) => (format!("<h{level}>Motion: chosen trials</h{level}><p><em>{}</em></p>", escape(why)), format!("\n*Motion: {why}*\n")),
            None => (String::new(), String::new()),
        }
    }
}

/// Points by which a rate of ours may differ from the thesis's before the report marks it
/// (the findings' tolerance for rates).
const RATE_POINTS: f64 = 5.0;

/// The headline table (`headlines.csv`: algorithm, plans, then ours and the thesis's path
/// success, grasp success and planning time) with every rate of ours marked: `same` within
/// [`RATE_POINTS`] of the thesis's, `diff` beyond (in Markdown, `≠` after the value). Times
/// are not marked: they compare machines and languages, not methods.
pub fn headline_tables(csv_text: &str) -> Option<(String, String)> {
    let mut rdr = csv::ReaderBuilder::new().has_headers(true).from_reader(csv_text.as_bytes());
    let header: Vec<String> = rdr.headers().ok()?.iter().map(str::to_string).collect();
    let rows: Vec<Vec<String>> = rdr.records().filter_map(|r| r.ok()).map(|r| r.iter().map(str::to_string).collect()).collect();
    if header.len() < 6 {
        return None;
    }
    let pct = |c: &str| c.trim().trim_end_matches('%').trim().parse::<f64>().ok();
    let mut md_rows = Vec::new();
    let mut html = String::from("<table class=\"headlines\"><tr>");
    for h in &header {
        let _ = write!(html, "<th>{}</th>", escape(h));
    }
    html += "</tr>";
    for r in &rows {
        html += "<tr>";
        let mut cells = Vec::new();
        for (i, c) in r.iter().enumerate() {
            // Ours in columns 2 and 4, the thesis's beside them.
            let mark = if i == 2 || i == 4 {
                match (pct(c), r.get(i + 1).and_then(|t| pct(t))) {
                    (Some(a), Some(b)) => Some((a - b).abs() <= RATE_POINTS),
                    _ => None,
                }
            } else {
                None
            };
            match mark {
                Some(true) => {
                    let _ = write!(html, "<td class=\"same\">{}</td>", escape(c));
                    cells.push(c.clone());
                }
                Some(false) => {
                    let _ = write!(html, "<td class=\"diff\">{}</td>", escape(c));
                    cells.push(format!("{c} ≠"));
                }
                None => {
                    let _ = write!(html, "<td>{}</td>", escape(c));
                    cells.push(c.clone());
                }
            }
        }
        html += "</tr>";
        md_rows.push(cells);
    }
    html += "</table>";
    let md = Table { name: String::new(), title: String::new(), header, rows: md_rows, notes: Vec::new() }.markdown_table();
    Some((md, html))
}

/// The thesis tables a finding's source names: "Table 4 and Table 10" → [4, 10],
/// "Tables 8, 9, 14, 15" → [8, 9, 14, 15].
pub fn tables_in_source(source: &str) -> Vec<u32> {
    let mut out = Vec::new();
    let mut listing = false;
    for tok in source.split(|c: char| !c.is_ascii_alphanumeric()).filter(|t| !t.is_empty()) {
        if tok == "Table" || tok == "Tables" {
            listing = true;
        } else if let (true, Ok(n)) = (listing, tok.parse::<u32>()) {
            out.push(n);
        } else if tok != "and" {
            listing = false;
        }
    }
    out
}

/// The report in both forms.
pub struct Document {
    /// `report.md`.
    pub markdown: String,
    /// `index.html`.
    pub html: String,
}

fn md_to_html(md: &str) -> String {
    let mut o = pulldown_cmark::Options::empty();
    o.insert(pulldown_cmark::Options::ENABLE_TABLES);
    let mut html = String::new();
    pulldown_cmark::html::push_html(&mut html, pulldown_cmark::Parser::new_ext(md, o));
    html
}

/// docs/RECONSTRUCTION.md as the report's appendix: its `# ` title dropped (the appendix has
/// its own), every other heading one level down (`## Sensitivity` becomes an `<h3>` under the
/// appendix), lines inside code fences left alone.
fn appendix_notes(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 64);
    let mut fenced = false;
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        }
        if !fenced && line.starts_with("# ") {
            continue;
        }
        if !fenced && line.starts_with("##") {
            out.push('#');
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// The page with an anchor on every `<h2>` and `<h3>` (a thesis table's is `table-<n>`, the
/// others a slug of their text, made unique), a way back to the contents on each `<h2>`, and
/// the contents (every `<h2>`, its `<h3>`s under it) after the page's introduction, before
/// its first `<h2>`.
fn with_contents(html: &str) -> String {
    let mut out = String::with_capacity(html.len() + 16 * 1024);
    let mut toc: Vec<(u8, String, String)> = Vec::new();
    let mut used = std::collections::BTreeSet::new();
    let mut rest = html;
    loop {
        let next = [("<h2>", 2u8), ("<h3>", 3u8)].into_iter().filter_map(|(tag, level)| rest.find(tag).map(|i| (i, level))).min();
        let Some((at, level)) = next else { break };
        let close = format!("</h{level}>");
        let Some(end) = rest[at..].find(&close).map(|e| at + e) else { break };
        let inner = &rest[at + 4..end];
        let text = strip_tags(inner);
        let base = match text.strip_prefix("Table ").and_then(|t| t.split(':').next()).filter(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit())) {
            Some(n) => format!("table-{n}"),
            None => slug(&text),
        };
        let mut id = base.clone();
        let mut k = 2;
        while !used.insert(id.clone()) {
            id = format!("{base}-{k}");
            k += 1;
        }
        out.push_str(&rest[..at]);
        let back = if level == 2 { " <a class=\"top\" href=\"#contents\" title=\"back to the contents\">↑</a>" } else { "" };
        let _ = write!(out, "<h{level} id=\"{id}\">{inner}{back}{close}");
        toc.push((level, id, text));
        rest = &rest[end + close.len()..];
    }
    out.push_str(rest);
    let mut nav = String::from("<nav id=\"contents\"><h2 id=\"contents-heading\">Contents</h2><ol>");
    let mut open_sub = false;
    for (i, (level, id, text)) in toc.iter().enumerate() {
        if *level == 2 {
            if open_sub {
                nav += "</ol>";
                open_sub = false;
            }
            if i > 0 {
                nav += "</li>";
            }
            let _ = write!(nav, "<li><a href=\"#{id}\">{}</a>", escape(text));
        } else {
            if !open_sub {
                nav += "<ol>";
                open_sub = true;
            }
            let _ = write!(nav, "<li><a href=\"#{id}\">{}</a></li>", escape(text));
        }
    }
    if open_sub {
        nav += "</ol>";
    }
    if !toc.is_empty() {
        nav += "</li>";
    }
    nav += "</ol></nav>";
    match out.find("<h2 id=") {
        Some(i) => out.insert_str(i, &nav),
        None => out.push_str(&nav),
    }
    out
}

/// The text of an HTML fragment: tags dropped, the entities [`escape`] writes decoded.
fn strip_tags(html: &str) -> String {
    let mut text = String::new();
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' => in_tag = false,
            c if !in_tag => text.push(c),
            _ => {}
        }
    }
    text.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&amp;", "&").trim().to_string()
}

/// An anchor name: lower-case letters and digits, other runs as one `-`.
fn slug(text: &str) -> String {
    let mut s = String::new();
    for c in text.chars().flat_map(char::to_lowercase) {
        if c.is_ascii_alphanumeric() {
            s.push(c);
        } else if !s.ends_with('-') && !s.is_empty() {
            s.push('-');
        }
    }
    let s = s.trim_end_matches('-').to_string();
    if s.is_empty() {
        "section".into()
    } else {
        s
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A thesis table as Markdown (its first row as the header) and as HTML (every row).
fn thesis_table(t: &ThesisTable) -> (String, String) {
    let header = t.cells.first().cloned().unwrap_or_default();
    let md = Table { name: String::new(), title: String::new(), header, rows: t.cells.iter().skip(1).cloned().collect(), notes: Vec::new() }.markdown_table();
    let mut html = String::from("<table class=\"thesis\">");
    for (i, r) in t.cells.iter().enumerate() {
        let tag = if i == 0 { "th" } else { "td" };
        html += "<tr>";
        for c in r {
            let _ = write!(html, "<{tag}>{}</{tag}>", escape(c));
        }
        html += "</tr>";
    }
    html += "</table>";
    (md, html)
}

/// The study's figures: every SVG, and every PNG without an SVG twin.
fn figures(dir: &Path) -> Vec<PathBuf> {
    let mut all: Vec<PathBuf> = std::fs::read_dir(dir).map(|d| d.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    all.sort();
    all.iter()
        // Each figure once: the SVG where there is one, unless its PNG is the smaller file
        // (a scene's point cloud), so the page stays light.
        .filter(|p| {
            let size = |q: &Path| std::fs::metadata(q).map(|m| m.len()).ok();
            match p.extension().and_then(|e| e.to_str()) {
                Some("svg") => size(&p.with_extension("png")).is_none_or(|png| size(p).is_some_and(|svg| svg <= png)),
                Some("png") => size(&p.with_extension("svg")).is_none_or(|svg| size(p).is_some_and(|png| png < svg)),
                _ => false,
            }
        })
        .cloned()
        .collect()
}

fn inline_figure(p: &Path) -> Result<String> {
    let name = escape(&p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
    if p.extension().is_some_and(|e| e == "svg") {
        let text = std::fs::read_to_string(p).at(p)?;
        let start = text.find("<svg").unwrap_or(0);
        Ok(format!("<figure>{}<figcaption>{name}</figcaption></figure>", &text[start..]))
    } else {
        let b64 = base64::engine::general_purpose::STANDARD.encode(std::fs::read(p).at(p)?);
        Ok(format!("<figure><img alt=\"{name}\" src=\"data:image/png;base64,{b64}\"><figcaption>{name}</figcaption></figure>"))
    }
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;max-width:1100px;margin:auto;padding:0 1em;line-height:1.4}\
table{border-collapse:collapse;margin:.5em 0;font-size:.85em;display:block;overflow-x:auto;max-width:100%}pre,code{white-space:pre-wrap;overflow-wrap:anywhere}p,li,h1,h2,h3,h4,figcaption{overflow-wrap:anywhere}td,th{border:1px solid #bbb;padding:.2em .4em;vertical-align:top}\
th{background:#eee}.wrap{overflow-x:auto}.side{display:flex;flex-wrap:wrap;gap:1em}.side>div{flex:1 1 420px;min-width:0;overflow-x:auto}\
figure{margin:.5em 0;max-width:100%}figure svg,figure img{max-width:100%;height:auto}figcaption{font-size:.8em;color:#555}\
span[class^=\"v-\"]{padding:0 .3em;margin-right:.3em}.v-reproduced{background:#d9f2d9}.v-partly{background:#fff2cc}.v-not-reproduced{background:#f8d0d0}.v-not-run{background:#e6e6e6}.v-calibrated{background:#dde8f6}.v-undecided{background:#ead9f2}p.erratum{background:#fdf1dc;padding:.3em .5em;border-left:3px solid #d9a030}td.same{background:#d9f2d9}td.diff{background:#f8d0d0;font-weight:bold}\
nav#contents ol{margin:.2em 0;padding-left:1.4em}nav#contents>ol>li{margin:.2em 0}a.top{font-size:.6em;text-decoration:none;margin-left:.4em}\
@media print{.side{display:block}figure{break-inside:avoid}}";

impl Document {
    /// The report of `runs` with the findings `judged`, the thesis's `tables` and `errata`
    /// beside ours, the trial `viewers`, and the sensitivity sweep's table and figure when it
    /// has run (`crate::calibrate::sensitivity::section`).
    pub fn build(
        layout: &Layout,
        runs: &[StudyRun],
        judged: &[findings::JudgedFinding],
        tables: &[ThesisTable],
        errata: &[Erratum],
        viewers: &Viewers,
        sensitivity: Option<(String, PathBuf)>,
    ) -> Result<Self> {
        let mut md = String::from(
            "# reachgrasp: the thesis reproduced\n\nThesis: *Planning Reach-to-Grasp Motion for a Robotic Arm using Rapid-exploring Random Trees* (M.Sc.).\n\n",
        );
        let mut html = format!("<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>reachgrasp: the thesis reproduced</title><style>{STYLE}</style>{}</head><body><h1>reachgrasp: the thesis reproduced</h1><p>Thesis: <em>Planning Reach-to-Grasp Motion for a Robotic Arm using Rapid-exploring Random Trees</em> (M.Sc.).</p>", viewers.head.as_deref().unwrap_or(""));

        // Findings first: what held.
        let fmd = findings::render(judged);
        md += "## Findings\n\n";
        md += &fmd;
        html += "<h2>Findings</h2><div class=\"wrap\"><table><tr><th>finding</th><th>claim (thesis)</th><th>verdict</th><th>checks passed</th></tr>";
        let shown: std::collections::BTreeSet<u32> = tables.iter().map(|t| t.entry.number).collect();
        for j in judged {
            let passed = j.checks.iter().filter(|c| c.verdict == Verdict::Reproduced).count();
            // The verdict links to the finding's checks, the source to the tables judged.
            let on: Vec<String> = tables_in_source(&j.finding.source)
                .into_iter()
                .filter(|n| shown.contains(n))
                .map(|n| format!("<a href=\"#table-{n}\">Table {n}</a>"))
                .collect();
            let _ = write!(
                html,
                "<tr><td>{}</td><td>{} ({}){}</td><td class=\"v-{}\"><b><a href=\"#checks-{}\">{}</a></b></td><td>{}/{}</td></tr>",
                escape(&j.display_id()),
                escape(&j.finding.claim),
                escape(&j.finding.source),
                if on.is_empty() { String::new() } else { format!("<br>judged on: {}", on.join(", ")) },
                j.verdict.name().replace(' ', "-"),
                slug(&j.finding.id),
                j.verdict.name(),
                passed,
                j.checks.iter().filter(|c| !matches!(c.verdict, Verdict::Context | Verdict::Calibrated)).count()
            );
        }
        html += "</table></div>";
        let _ = write!(html, "<p>{} findings: {}.</p>", judged.len(), escape(&findings::counts(judged)));
        let _ = write!(html, "<p>{}</p>", escape(findings::VERDICT_NOTE));
        let whys = findings::whys(judged);
        if !whys.is_empty() {
            html += "<p>Why a finding is not (fully) reproduced:</p><ul>";
            for (id, why) in &whys {
                let _ = write!(html, "<li><b>{}</b>: {}</li>", escape(id), escape(why));
            }
            html += "</ul>";
        }
        html += "<details id=\"checks\"><summary>Every check</summary><div class=\"wrap\"><table><tr><th>finding</th><th>check</th><th>ours</th><th>rule</th><th>band from</th><th>verdict</th></tr>";
        for j in judged {
            for (k, c) in j.checks.iter().enumerate() {
                let ours = &c.shown;
                // The finding's first check row is where its verdict links to.
                let anchor = if k == 0 { format!(" id=\"checks-{}\"", slug(&j.finding.id)) } else { String::new() };
                let _ = write!(
                    html,
                    "<tr{anchor}><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"v-{}\">{}</td></tr>",
                    escape(&j.finding.id),
                    escape(&if c.timing { format!("{} (timing)", c.label) } else { c.label.clone() }),
                    escape(ours),
                    escape(&c.rule),
                    escape(&c.band_source),
                    c.verdict.name().replace(' ', "-"),
                    c.verdict.name()
                );
            }
        }
        html += "</table></div></details>";

        for (study, title) in STUDIES {
            let dir = layout.study_results(study);
            let _ = write!(md, "\n## {title}\n\n");
            let _ = write!(html, "<h2>{}</h2>", escape(title));
            if let Some((hmd, hhtml)) = std::fs::read_to_string(dir.join("tables/headlines.csv")).ok().and_then(|t| headline_tables(&t)) {
                let _ = write!(md, "Ours beside the thesis's headline figures (≠: a rate more than {RATE_POINTS} points from the thesis's):\n\n{hmd}\n");
                let _ = write!(
                    html,
                    "<p>Ours beside the thesis's headline figures (marked: a rate within {RATE_POINTS} points of the thesis's, or beyond):</p><div class=\"wrap\">{hhtml}</div>"
                );
            }
            for extra in ["tables/account.md"] {
                if let Ok(text) = std::fs::read_to_string(dir.join(extra)) {
                    md += &text;
                    md += "\n";
                    let _ = write!(html, "<div class=\"wrap\">{}</div>", md_to_html(&text));
                }
            }
            for t in tables.iter().filter(|t| t.entry.study == study) {
                let n = t.entry.number;
                let (tmd, thtml) = thesis_table(t);
                let ours = std::fs::read_to_string(dir.join(format!("tables/table_{n}.md"))).unwrap_or_else(|_| "*(no table of ours for this one)*\n".into());
                // Where ours and the thesis's say different things: the findings judged on this table.
                let on: Vec<&findings::JudgedFinding> = judged.iter().filter(|j| tables_in_source(&j.finding.source).contains(&n)).collect();
                let judged_md: String = if on.is_empty() {
                    String::new()
                } else {
                    format!("Judged by: {}\n\n", on.iter().map(|j| format!("{} ({})", j.finding.id, j.verdict.name())).collect::<Vec<_>>().join(", "))
                };
                let judged_html: String = if on.is_empty() {
                    String::new()
                } else {
                    let spans: Vec<String> = on
                        .iter()
                        .map(|j| format!("<span class=\"v-{}\">{} {}</span>", j.verdict.name().replace(' ', "-"), escape(&j.finding.id), j.verdict.name()))
                        .collect();
                    format!("<p>Judged by: {}</p>", spans.join(" "))
                };
                // Errata of the thesis beside the table they concern.
                let mine: Vec<&Erratum> = errata.iter().filter(|e| e.table == n).collect();
                let errata_md: String =
                    mine.iter().map(|e| format!("> **Erratum of the thesis** (printed: {}): {}. {}\n\n", e.printed, e.reading, e.evidence)).collect();
                let errata_html: String = mine
                    .iter()
                    .map(|e| {
                        format!(
                            "<p class=\"erratum\"><b>Erratum of the thesis</b> (printed: {}): {}. {}</p>",
                            escape(&e.printed),
                            escape(&e.reading),
                            escape(&e.evidence)
                        )
                    })
                    .collect();
                let _ = write!(
                    md,
                    "\n### Table {n}: {} ({}, text line {})\n\n{judged_md}{errata_md}**Thesis**\n\n{tmd}\n**Ours**\n\n{ours}\n",
                    t.entry.title, t.entry.section, t.entry.line
                );
                let _ = write!(
                    html,
                    "<h3>Table {n}: {}</h3><p>{}, thesis text line {}</p>{judged_html}{errata_html}<div class=\"side\"><div><h4>Thesis</h4>{thtml}</div><div><h4>Ours</h4>{}</div></div>",
                    escape(&t.entry.title),
                    escape(&t.entry.section),
                    t.entry.line,
                    // Our table's own title below the h4 (the h3 above names it; the contents
                    // list each table once).
                    md_to_html(&ours.lines().map(|l| if l.starts_with('#') { format!("###{l}") } else { l.to_string() }).collect::<Vec<_>>().join("\n"))
                );
            }
            let figs = figures(&dir.join("figures"));
            if !figs.is_empty() {
                md += "\n### Figures\n\n";
                html += "<h3>Figures</h3>";
                for f in figs {
                    let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                    let _ = writeln!(md, "![{name}](../{study}/figures/{name})");
                    html += &inline_figure(&f)?;
                }
            }
            let (vhtml, vmd) = viewers.section(study, 3);
            html += &vhtml;
            md += &vmd;
        }

        // The studies beyond the thesis: what each compares, its tables and figures.
        md += "\n## Beyond the thesis\n\nThe thesis's future work (chapter 6), run through the same machinery.\n";
        html += "<h2>Beyond the thesis</h2><p>The thesis's future work (chapter 6), run through the same machinery.</p>";
        for BeyondStudy { study, title, what, goals, tables, figures: elsewhere, .. } in &BEYOND {
            let dir = layout.study_results(study);
            let _ = write!(md, "\n### {title}\n\n{what}\n\n");
            let _ = write!(html, "<h3>{}</h3><p>{}</p>", escape(title), escape(what));
            // The study's tables without their files' own titles.
            for table in tables.iter() {
                match std::fs::read_to_string(dir.join("tables").join(table)).map(|t| t.lines().filter(|l| !l.starts_with("# ")).collect::<Vec<_>>().join("\n"))
                {
                    Ok(text) => {
                        md += &text;
                        md += "\n";
                        let _ = write!(html, "<div class=\"wrap\">{}</div>", md_to_html(&text));
                    }
                    Err(_) => {
                        let _ = writeln!(md, "*(no {table}: `make {study}` writes it)*");
                        let _ = write!(html, "<p><em>(no {table}: <code>make {study}</code> writes it)</em></p>");
                    }
                }
            }
            for f in elsewhere.iter().map(|f| layout.results().join(f)).filter(|f| f.exists()) {
                let name = f.strip_prefix(layout.results()).unwrap_or(&f).to_string_lossy().into_owned();
                let _ = writeln!(md, "![{name}](../{name})");
                html += &inline_figure(&f)?;
            }
            for f in figures(&dir.join("figures")) {
                let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                let _ = writeln!(md, "![{name}](../{study}/figures/{name})");
                html += &inline_figure(&f)?;
            }
            // Judged on the study's inputs (its grasp models, learned when missing): only
            // for a study this reproduction ran or reused, so a report of other studies
            // (`--study`) learns no model.
            if let Some(goals) = goals.filter(|_| runs.iter().any(|r| r.study == *study)) {
                let goals = goals(layout)?;
                let _ = write!(md, "\n#### Goals\n\n{goals}\n");
                let _ = write!(html, "<h4>Goals</h4><div class=\"wrap\">{}</div>", md_to_html(&goals));
            }
            let (vhtml, vmd) = viewers.section(study, 4);
            html += &vhtml;
            md += &vmd;
        }

        // Which findings depend on what the thesis left open (make sensitivity), when run.
        md += "\n## Sensitivity: which findings depend on the reconstruction's choices\n\n";
        html += "<h2>Sensitivity: which findings depend on the reconstruction's choices</h2>";
        match sensitivity {
            Some((table, fig)) => {
                md += &table;
                md += "\n![sensitivity](../sensitivity/sensitivity.svg)\n";
                html += &md_to_html(&table);
                if fig.exists() {
                    html += &inline_figure(&fig)?;
                }
            }
            None => {
                md += "*Not run: `make sensitivity` reruns the studies with each unpublished choice at the ends of its range (about 15 minutes) and this section shows the verdicts.*\n";
                html += "<p><em>Not run: <code>make sensitivity</code> reruns the studies with each unpublished choice at the ends of its range (about 15 minutes) and this section shows the verdicts.</em></p>";
            }
        }

        // The notes' own title is the appendix's heading; their sections go one level down,
        // so the contents list them under the appendix, apart from the report's own
        // "Sensitivity" and "Beyond the thesis" sections.
        let recon = appendix_notes(&std::fs::read_to_string(layout.at("docs/RECONSTRUCTION.md")).unwrap_or_default());
        md += "\n## Appendix: what we chose where the thesis is silent\n\n(docs/RECONSTRUCTION.md)\n\n";
        md += &recon;
        html += "<h2>Appendix: what we chose where the thesis is silent</h2><p>(docs/RECONSTRUCTION.md)</p>";
        html += &md_to_html(&recon);

        let mut prov = format!(
            "\n## Provenance\n\nreachgrasp {} (commit {}), {}, host {}, report written {}\n\n| study | rows | master seed | results from commit | this run | seconds |\n| --- | --- | --- | --- | --- | --- |\n",
            env!("CARGO_PKG_VERSION"),
            crate::runner::checkpoint::COMMIT,
            crate::base::provenance::cpu_description(),
            crate::base::provenance::hostname(),
            crate::base::provenance::utc_date(std::time::SystemTime::now())
        );
        for r in runs {
            let _ = writeln!(prov, "| {} | {} | {} | {} | {} | {:.1} |", r.study, r.rows, r.seed, r.commit, if r.reused { "reused" } else { "run" }, r.seconds);
        }
        md += &prov;
        html += &md_to_html(&prov);
        if viewers.head.is_some() {
            html += &crate::report::viewer::script();
        }
        html += "</body></html>\n";
        Ok(Self { markdown: md, html: with_contents(&html) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::thesis::TableEntry;

    #[test]
    fn thesis_tables_render_with_their_header_row_and_escaped_cells() {
        let t = ThesisTable {
            entry: TableEntry { number: 1, title: "t".into(), section: "s".into(), line: 1, study: "home-env".into(), rows: 2 },
            cells: vec![vec!["Fixed Effects".into(), "Coef".into()], vec!["a<b".into(), "-5.116 (0.416)***".into()]],
        };
        let (md, html) = thesis_table(&t);
        assert_eq!(md, "| Fixed Effects | Coef |\n| --- | --- |\n| a<b | -5.116 (0.416)*** |\n");
        assert_eq!(html, "<table class=\"thesis\"><tr><th>Fixed Effects</th><th>Coef</th></tr><tr><td>a&lt;b</td><td>-5.116 (0.416)***</td></tr></table>");
        assert!(md_to_html(&md).contains("<table>"), "GFM tables are on");
    }

    #[test]
    fn headline_rates_are_marked_against_the_thesis() {
        let csv = "Algorithm,Plans,Path success,Thesis,Grasp success,Thesis,Mean planning time [s],Thesis [s]\nGR-RRT,1200,100.0 %,100.0 %,28.7 %,85.5 %,0.001,1.656\n";
        let (md, html) = headline_tables(csv).unwrap();
        assert!(html.contains("<td class=\"same\">100.0 %</td><td>100.0 %</td><td class=\"diff\">28.7 %</td>"), "{html}");
        assert!(html.contains("<td>0.001</td>"), "times are not marked");
        assert!(md.contains("| GR-RRT | 1200 | 100.0 % | 100.0 % | 28.7 % ≠ | 85.5 % | 0.001 | 1.656 |"), "{md}");
        assert_eq!(headline_tables("a,b\n1,2\n"), None);
    }

    #[test]
    fn the_notes_sit_under_the_appendix_one_level_down() {
        let notes = "# Reconstruction notes\n\nintro\n\n## Sensitivity\n\ntext\n\n### Detail\n\n```sh\n# a shell comment\n## not a heading\n```\n";
        assert_eq!(appendix_notes(notes), "\nintro\n\n### Sensitivity\n\ntext\n\n#### Detail\n\n```sh\n# a shell comment\n## not a heading\n```\n");
    }

    #[test]
    fn every_heading_gets_an_anchor_and_the_contents_link_to_them() {
        let page = "<h1>t</h1><p>intro</p><h2>Findings</h2><p><a href=\"#table-7\">Table 7</a></p><h2>Smoothing study</h2><h3>Table 7: time &amp; CD</h3>\
                    <h3>Figures</h3><h2>Home</h2><h3>Figures</h3><h2>Findings</h2>";
        let out = with_contents(page);
        // Ids: thesis tables by number, the rest by slug, repeats numbered.
        for id in ["findings", "smoothing-study", "table-7", "figures", "home", "figures-2", "findings-2"] {
            assert!(out.contains(&format!(" id=\"{id}\">")), "{id} in {out}");
        }
        // The contents come after the introduction, before the first section, nested.
        let nav = out.find("<nav id=\"contents\">").unwrap();
        assert!(out.find("<p>intro</p>").unwrap() < nav && nav < out.find("<h2 id=\"findings\">").unwrap());
        assert!(out.contains("<li><a href=\"#smoothing-study\">Smoothing study</a><ol><li><a href=\"#table-7\">Table 7: time &amp; CD</a></li>"), "{out}");
        // Every section leads back to the contents; every in-page link has its target.
        assert_eq!(out.matches("href=\"#contents\"").count(), 4);
        for href in out.split("href=\"#").skip(1).map(|h| &h[..h.find('"').unwrap()]) {
            assert!(out.contains(&format!("id=\"{href}\"")), "no target for #{href}");
        }
        assert_eq!(slug("F7: GR-RRT ≈ 85.5 %"), "f7-gr-rrt-85-5");
    }

    #[test]
    fn sources_name_their_tables() {
        assert_eq!(tables_in_source("Appendix I, Table 4 and Table 10"), vec![4, 10]);
        assert_eq!(tables_in_source("Appendix I, Tables 8, 9, 14, 15"), vec![8, 9, 14, 15]);
        assert_eq!(tables_in_source("chapter 4, §4.6 and Table 1"), vec![1]);
        assert_eq!(tables_in_source("Appendix I, Tables 11 and 12 (Type III ANOVA)"), vec![11, 12]);
        assert_eq!(tables_in_source("chapter 5"), Vec::<u32>::new());
    }
}
