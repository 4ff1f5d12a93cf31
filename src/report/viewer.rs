//! The trial viewer's page: [`TrialView`]s (drawn by the study kinds, `runner::view`) as a
//! self-contained HTML page with a WebGL view built on three.js: play, pause and scrub over
//! time, orbit and zoom, a trial picker and a legend (`viewer.js`). three.js comes from the
//! npm registry, pinned to [`THREE_VERSION`], installed once into the user's cache (like the
//! report check's playwright-core) and inlined into the page through an import map of
//! `data:` URLs, so the page needs no network when it is opened. [`choose`] picks the trials
//! a study is shown by (the median and the slowest plan, one per hardware outcome, the two
//! solutions of Fig. 29).

use std::path::{Path, PathBuf};
use std::process::Command;

use base64::Engine as _;

use crate::analysis::frame::Frame;
use crate::base::{Error, InputError, Result};
use crate::runner::view::TrialView;

/// The three.js release the viewer is written against.
pub const THREE_VERSION: &str = "0.160.1";
/// The environment variable naming the folder three.js is installed in (its
/// `node_modules/three`); default `$HOME/.cache/reachgrasp-viewer`.
pub const THREE_DIR_VAR: &str = "REACHGRASP_VIEWER_DIR";

const SCRIPT: &str = include_str!("viewer.js");
const CSS: &str = include_str!("viewer.css");

/// three.js's module build and its orbit controls, as the page inlines them.
pub struct ThreeJs {
    module: Vec<u8>,
    orbit: Vec<u8>,
}

impl ThreeJs {
    /// Where three.js is installed: `$REACHGRASP_VIEWER_DIR`, else `$HOME/.cache/reachgrasp-viewer`.
    pub fn dir() -> PathBuf {
        std::env::var_os(THREE_DIR_VAR).map(PathBuf::from).unwrap_or_else(|| {
            let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
            home.join(".cache").join("reachgrasp-viewer")
        })
    }

    /// Reads the pinned three.js from `dir` (its `node_modules/three`); `None` when it is not
    /// there or is another version.
    pub fn read(dir: &Path) -> Option<Self> {
        let pkg = dir.join("node_modules").join("three");
        let version = std::fs::read_to_string(pkg.join("package.json")).ok().and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())?;
        if version.get("version")?.as_str()? != THREE_VERSION {
            return None;
        }
        let module = std::fs::read(pkg.join("build").join("three.module.min.js")).ok()?;
        let orbit = std::fs::read(pkg.join("examples").join("jsm").join("controls").join("OrbitControls.js")).ok()?;
        Some(Self { module, orbit })
    }

    /// The pinned three.js, installed into [`Self::dir`] with npm when it is not there yet.
    pub fn locate_or_install() -> Result<Self> {
        let dir = Self::dir();
        if let Some(t) = Self::read(&dir) {
            return Ok(t);
        }
        eprintln!("viewer: installing three@{THREE_VERSION} from the npm registry into {}", dir.display());
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::io(path, source)
        };
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let pkg = dir.join("package.json");
        if !pkg.exists() {
            std::fs::write(&pkg, "{\"name\":\"reachgrasp-viewer\",\"private\":true}\n").map_err(io(&pkg))?;
        }
        let status = Command::new("npm")
            .args(["install", &format!("three@{THREE_VERSION}"), "--no-audit", "--no-fund", "--silent"])
            .current_dir(&dir)
            .status()
            .map_err(|e| Error::failed(format!("viewer: three.js is not in {} and npm could not run ({e}); install Node's npm, or set {THREE_DIR_VAR} to a folder holding node_modules/three {THREE_VERSION}", dir.display())))?;
        if !status.success() {
            return Err(Error::failed(format!("viewer: `npm install three@{THREE_VERSION}` in {} failed ({status})", dir.display())));
        }
        Self::read(&dir).ok_or_else(|| Error::failed(format!("viewer: npm ran but {} holds no three {THREE_VERSION}", dir.display())))
    }

    /// The `<head>` part every page with viewers needs: their style and the import map that
    /// inlines three.js.
    pub fn head(&self) -> String {
        let b64 = |bytes: &[u8]| base64::engine::general_purpose::STANDARD.encode(bytes);
        format!(
            "<style>{CSS}</style><script type=\"importmap\">{{\"imports\":{{\"three\":\"data:text/javascript;base64,{}\",\"three/addons/controls/OrbitControls.js\":\"data:text/javascript;base64,{}\"}}}}</script>",
            b64(&self.module),
            b64(&self.orbit)
        )
    }
}

/// The viewer's script (after every viewer's element).
pub fn script() -> String {
    format!("<script type=\"module\">{SCRIPT}</script>")
}

/// One viewer of `trials`: its element and its data in a script element `id`: the trials'
/// JSON with each distinct scene once (`{"scenes": [...], "trials": [...]}`, a trial's
/// `scene` the index of its own), gzipped and in base64 (a quarter of the JSON's size; the
/// page inflates it with the browser's own `DecompressionStream`).
pub fn widget(id: &str, trials: &[TrialView]) -> Result<String> {
    use std::io::Write as _;
    let mut scenes: Vec<serde_json::Value> = Vec::new();
    let mut shown = Vec::with_capacity(trials.len());
    for t in trials {
        // Through the text: an f32 becomes the f64 of its shortest decimal ("0.7071", not
        // "0.707099974155426"), as `--json` writes it.
        let mut v: serde_json::Value = serde_json::from_str(&serde_json::to_string(t)?)?;
        let scene = v.get_mut("scene").map(serde_json::Value::take).unwrap_or_default();
        let k = scenes.iter().position(|s| s == &scene).unwrap_or_else(|| {
            scenes.push(scene);
            scenes.len() - 1
        });
        v["scene"] = k.into();
        shown.push(v);
    }
    let json = serde_json::to_vec(&serde_json::json!({ "scenes": scenes, "trials": shown }))?;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    let packed = gz.write_all(&json).and_then(|_| gz.finish()).map_err(|e| Error::failed(format!("viewer: compressing the trials: {e}")))?;
    let b64 = base64::engine::general_purpose::STANDARD.encode(packed);
    Ok(format!("<div class=\"rgv\" data-trials=\"{id}\"></div><script type=\"application/gzip+base64\" id=\"{id}\">{b64}</script>"))
}

/// A whole page of one viewer of `trials`.
pub fn page(title: &str, trials: &[TrialView], three: &ThreeJs) -> Result<String> {
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    Ok(format!(
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title>\
         <style>body{{font-family:system-ui,sans-serif;margin:0 auto;max-width:1400px;padding:0 .8em}}h1{{font-size:1.2em;overflow-wrap:anywhere}}</style>{}</head>\
         <body><h1>{}</h1>{}{}</body></html>\n",
        esc(title),
        three.head(),
        esc(title),
        widget("rgv-trials", trials)?,
        script()
    ))
}

/// A trial chosen to be shown, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Chosen {
    /// Its key.
    pub key: String,
    /// Why (`median plan`, …).
    pub label: String,
    /// The smoother whose execution plays first (hardware outcomes).
    pub smoother: Option<String>,
}

/// Column `name` as labels (numbers as R prints them), `""` for a missing value.
fn strs(f: &Frame, name: &str) -> Option<Vec<String>> {
    let col = f.col(name).ok()?;
    Some((0..f.len()).map(|i| col.label(i).unwrap_or_default()).collect())
}

/// The trials a study is shown by, from its runs file: the median and the slowest plan by
/// planning time (among solved trials; the slowest of all when none solved), for a hardware
/// study one row per outcome (execution and contact class, the first in design order), and
/// in the home-env study the most and least convoluted GR-RRT solutions for the mug in scene
/// 5 (ND_e of the triple-smoothed path; thesis Fig. 29). Each trial once, in that order.
pub fn choose(runs: &Path) -> Result<Vec<Chosen>> {
    let f = Frame::read(runs, None)?;
    let missing = |c: &str| InputError::new(runs, c, "no such column (not a runs file of reachgrasp?)");
    let keys = strs(&f, "trial_key").ok_or_else(|| missing("trial_key"))?;
    let status = strs(&f, "status").ok_or_else(|| missing("status"))?;
    let smoother = strs(&f, "smoother").ok_or_else(|| missing("smoother"))?;
    let time = f.num("planning_time_s")?;
    let mut out: Vec<Chosen> = Vec::new();
    // A trial chosen twice is shown once, under both labels.
    let mut add = |key: &str, label: String, smoother: Option<String>| match out.iter_mut().find(|c| c.key == key) {
        Some(c) => {
            c.label = format!("{}; {label}", c.label);
            c.smoother = c.smoother.take().or(smoother);
        }
        None => out.push(Chosen { key: key.to_string(), label, smoother }),
    };
    // One row per trial: its first.
    let mut first: Vec<usize> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (i, k) in keys.iter().enumerate() {
        if seen.insert(k.as_str()) {
            first.push(i);
        }
    }
    let t = |i: usize| time[i].unwrap_or(0.0);
    let mut solved: Vec<usize> = first.iter().copied().filter(|&i| status[i] == "solved").collect();
    solved.sort_by(|&a, &b| t(a).total_cmp(&t(b)).then(a.cmp(&b)));
    if let Some(&m) = solved.get(solved.len().saturating_sub(1) / 2) {
        add(&keys[m], format!("median plan ({:.3} s)", t(m)), None);
    }
    let pool = if solved.is_empty() { &first } else { &solved };
    if let Some(&s) = pool.iter().max_by(|&&a, &&b| t(a).total_cmp(&t(b)).then(b.cmp(&a))) {
        add(&keys[s], format!("slowest plan ({:.3} s)", t(s)), None);
    }
    if let (Some(exec), Some(contact)) = (strs(&f, "execution"), strs(&f, "contact")) {
        let mut classes: Vec<String> = Vec::new();
        for i in 0..keys.len() {
            let class = if contact[i].is_empty() { exec[i].clone() } else { format!("{}, {}", exec[i], contact[i]) };
            if !classes.contains(&class) {
                classes.push(class.clone());
                add(&keys[i], format!("{class} ({})", smoother[i]), Some(smoother[i].clone()));
            }
        }
    }
    let study = strs(&f, "study").ok_or_else(|| missing("study"))?;
    if let (Some(alg), Some(env), Some(target), Ok(nde)) = (strs(&f, "algorithm"), strs(&f, "environment"), strs(&f, "target"), f.num("nd_e")) {
        let fig: Vec<(usize, f64)> = (0..keys.len())
            .filter(|&i| study[i] == "home-env" && alg[i] == "gr-rrt" && env[i] == "home-5" && target[i] == "mug" && smoother[i] == "triple")
            .filter_map(|i| Some((i, nde[i]?)))
            .collect();
        let hi = fig.iter().max_by(|a, b| a.1.total_cmp(&b.1));
        let lo = fig.iter().filter(|x| x.1 > 0.0).min_by(|a, b| a.1.total_cmp(&b.1));
        for (which, p) in [("most", hi), ("least", lo)] {
            if let Some(&(i, v)) = p {
                add(&keys[i], format!("Fig. 29, the {which} convoluted solution (ND_e {v:.2})"), None);
            }
        }
    }
    Ok(out)
}

/// The trials `chosen` of the runs file `runs` re-run and drawn, labelled, each hardware
/// outcome's execution first.
pub fn draw_chosen(layout: Option<&crate::base::Layout>, runs: &Path, chosen: &[Chosen], opts: &crate::runner::RunOptions) -> Result<Vec<TrialView>> {
    let keys: Vec<String> = chosen.iter().map(|c| c.key.clone()).collect();
    let mut views = crate::runner::kind::view_file(&opts.kinds, layout, runs, &keys, opts)?;
    for (v, c) in views.iter_mut().zip(chosen) {
        v.label = c.label.clone();
        if let Some(s) = &c.smoother {
            let prefix = format!("execution ({s})");
            v.first_motion = v.motions.iter().position(|m| m.name.starts_with(&prefix)).unwrap_or(0);
        }
    }
    Ok(views)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_widget_carries_its_trials_gzipped() {
        use std::io::Read as _;
        let w = widget("x", &[]).unwrap();
        // (An empty list: no scene.)
        let b64 = w
            .strip_prefix("<div class=\"rgv\" data-trials=\"x\"></div><script type=\"application/gzip+base64\" id=\"x\">")
            .and_then(|r| r.strip_suffix("</script>"))
            .unwrap();
        let bytes = base64::engine::general_purpose::STANDARD.decode(b64).unwrap();
        let mut json = String::new();
        flate2::read::GzDecoder::new(&bytes[..]).read_to_string(&mut json).unwrap();
        assert_eq!(json, r#"{"scenes":[],"trials":[]}"#);
    }

    fn chosen_from(csv: &str) -> Vec<(String, String)> {
        let dir = std::env::temp_dir().join(format!("rg-choose-{}-{}", std::process::id(), csv.len()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("runs.csv");
        std::fs::write(&p, csv).unwrap();
        let out = choose(&p).unwrap().into_iter().map(|c| (c.key, c.label)).collect();
        std::fs::remove_dir_all(&dir).unwrap();
        out
    }

    #[test]
    fn the_chosen_trials_are_the_median_the_slowest_each_outcome_and_fig_29s_two() {
        // Home-env rows: k4 is the slowest but unsolved, so the slowest solved is k3; k1, k2
        // and k5 are GR-RRT in home-5 with the mug (triple), ND_e 0.8, 0 and 2.5.
        let head = "study,trial_key,status,smoother,planning_time_s,algorithm,environment,target,nd_e\n";
        let rows = "home-env,k1,solved,triple,0.2,gr-rrt,home-5,mug,0.8\nhome-env,k2,solved,triple,0.1,gr-rrt,home-5,mug,0\nhome-env,k3,solved,triple,0.9,gr-rrt,home-1,mug,1.0\n\
                    home-env,k4,iteration_limit,triple,5.0,gr-rrt,home-5,mug,\nhome-env,k5,solved,triple,0.3,gr-rrt,home-5,mug,2.5\n";
        let got = chosen_from(&format!("{head}{rows}"));
        // Solved by time: k2 0.1, k1 0.2, k5 0.3, k3 0.9; the median is the lower middle one.
        let want = [
            ("k1", "median plan (0.200 s); Fig. 29, the least convoluted solution (ND_e 0.80)"),
            ("k3", "slowest plan (0.900 s)"),
            ("k5", "Fig. 29, the most convoluted solution (ND_e 2.50)"),
        ];
        assert_eq!(got, want.map(|(k, l)| (k.to_string(), l.to_string())));
        // The same rows in another study are no Fig. 29.
        assert_eq!(chosen_from(&format!("{head}{}", rows.replace("home-env,", "beyond-x,"))).len(), 2);
        // Hardware rows: one per outcome class (row by row), under both labels when shared.
        let hw = "study,trial_key,status,smoother,planning_time_s,execution,contact\nhw,a,solved,triple,0.1,completed,\nhw,b,solved,triple,0.2,alarm,finger-object\n\
                  hw,c,solved,triple,0.3,alarm,finger-object\nhw,d,no_path,triple,0.4,no_path,\n";
        let labels: Vec<String> = chosen_from(hw).into_iter().map(|(k, l)| format!("{k}: {l}")).collect();
        assert_eq!(
            labels,
            ["b: median plan (0.200 s); alarm, finger-object (triple)", "c: slowest plan (0.300 s)", "a: completed (triple)", "d: no_path (triple)"]
        );
    }

    #[test]
    fn three_js_of_another_version_is_not_taken() {
        let dir = std::env::temp_dir().join(format!("rg-three-{}", std::process::id()));
        let pkg = dir.join("node_modules/three");
        std::fs::create_dir_all(pkg.join("build")).unwrap();
        std::fs::create_dir_all(pkg.join("examples/jsm/controls")).unwrap();
        std::fs::write(pkg.join("build/three.module.min.js"), "export const A = 1;").unwrap();
        std::fs::write(pkg.join("examples/jsm/controls/OrbitControls.js"), "export const B = 2;").unwrap();
        std::fs::write(pkg.join("package.json"), "{\"version\":\"0.150.0\"}").unwrap();
        assert!(ThreeJs::read(&dir).is_none());
        std::fs::write(pkg.join("package.json"), format!("{{\"version\":\"{THREE_VERSION}\"}}")).unwrap();
        let t = ThreeJs::read(&dir).expect("the pinned version is read");
        let head = t.head();
        // The library travels as base64 data: URLs of the import map.
        assert!(
            head.contains(&format!("\"three\":\"data:text/javascript;base64,{}\"", base64::engine::general_purpose::STANDARD.encode("export const A = 1;")))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
