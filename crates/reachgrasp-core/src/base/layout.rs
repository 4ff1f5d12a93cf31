//! Where things live: one [`Layout`] knows the folders of a reachgrasp tree (experiment and
//! scene files, objects, grippers, robots, analysis specs, results and caches), so no other
//! module spells out `"results/..."` or `"experiments/..."`.

use std::path::{Path, PathBuf};

use super::InputError;

/// The environment variable that names the tree commands work in ([`Layout::discover`]).
pub const ROOT_VAR: &str = "REACHGRASP_ROOT";

/// The environment variable that moves the grasp-model cache ([`Layout::model_cache`]).
pub const MODEL_CACHE_VAR: &str = "REACHGRASP_MODEL_CACHE";

/// The folders of a reachgrasp tree, relative to its root.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    root: PathBuf,
}

impl Default for Layout {
    /// The working directory as the root (the CLI's default: commands run from the clone).
    fn default() -> Self {
        Self::new(".")
    }
}

impl Layout {
    /// A tree rooted at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The tree an experiment file belongs to: the parent of `experiments/` when the file
    /// lives there, else the working directory.
    pub fn of_experiment(exp_path: &Path) -> Self {
        let dir = exp_path.parent().unwrap_or(Path::new("."));
        match dir.parent() {
            Some(p) if dir.file_name().is_some_and(|n| n == "experiments") => Self::new(if p.as_os_str().is_empty() { Path::new(".") } else { p }),
            _ => Self::default(),
        }
    }

    /// The tree the command line works in: `explicit` (a `--root` flag, else the
    /// [`ROOT_VAR`] environment variable) when given, else the nearest folder at or above the
    /// working directory that holds `experiments/` (so commands work from any subfolder of a
    /// clone). The root is written relative (`.`, `..`, `../..`) when it is found by walking
    /// up, so the paths commands print stay short.
    pub fn discover(explicit: Option<&Path>) -> Result<Self, InputError> {
        let from_env = std::env::var_os(ROOT_VAR).filter(|v| !v.is_empty()).map(PathBuf::from);
        if let Some(root) = explicit.map(Path::to_path_buf).or(from_env) {
            let what = if explicit.is_some() { "--root" } else { ROOT_VAR };
            if !root.join("experiments").is_dir() {
                return Err(InputError::new(&root, what, "holds no experiments/ folder (not a reachgrasp tree)"));
            }
            return Ok(Self::new(root));
        }
        let cwd = std::env::current_dir().map_err(|e| InputError::new(".", "working directory", e.to_string()))?;
        let mut rel = PathBuf::from(".");
        for (up, dir) in cwd.ancestors().enumerate() {
            if dir.join("experiments").is_dir() {
                return Ok(Self::new(rel));
            }
            rel = if up == 0 { PathBuf::from("..") } else { rel.join("..") };
        }
        Err(InputError::new(
            &cwd,
            "working directory",
            format!("no reachgrasp tree here or above (a folder holding experiments/); run from a clone, or name one with --root or {ROOT_VAR}"),
        ))
    }

    /// The names of the `.toml` files in `dir` (sorted), for "known: ..." in error messages.
    pub fn names_in(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map(|rd| {
                rd.filter_map(|e| e.ok())
                    .filter_map(|e| {
                        let p = e.path();
                        (p.extension().is_some_and(|x| x == "toml")).then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned())).flatten()
                    })
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    }

    /// The root.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `rel` under the root (as given, without a leading `./`, when the root is `.`).
    pub fn at(&self, rel: impl AsRef<Path>) -> PathBuf {
        if self.root == Path::new(".") {
            rel.as_ref().to_path_buf()
        } else {
            self.root.join(rel)
        }
    }

    /// `experiments/`: study files and the data they name.
    pub fn experiments(&self) -> PathBuf {
        self.at("experiments")
    }

    /// `results/`: everything the harness writes (git-ignored).
    pub fn results(&self) -> PathBuf {
        self.at("results")
    }

    /// The default experiment of commands that need a planar arm: the smoothing study.
    pub fn default_experiment(&self) -> PathBuf {
        self.experiments().join("smoothing-study.toml")
    }

    /// A robot file: `experiments/robots/<name>.toml`.
    pub fn robot(&self, name: &str) -> PathBuf {
        self.experiments().join("robots").join(format!("{name}.toml"))
    }

    /// An object file: `experiments/objects/<name>.toml`.
    pub fn object(&self, name: &str) -> PathBuf {
        self.experiments().join("objects").join(format!("{name}.toml"))
    }

    /// A gripper file: `experiments/grippers/<name>.toml`.
    pub fn gripper(&self, name: &str) -> PathBuf {
        self.experiments().join("grippers").join(format!("{name}.toml"))
    }

    /// A scene given by file path (ending in `.toml`) or by name (`experiments/scenes/<name>.toml`).
    pub fn scene(&self, name_or_path: &str) -> PathBuf {
        if name_or_path.ends_with(".toml") {
            PathBuf::from(name_or_path)
        } else {
            self.experiments().join("scenes").join(format!("{name_or_path}.toml"))
        }
    }

    /// An analysis spec given by file path (ending in `.toml`) or by study name
    /// (`analysis/<study>.toml`).
    pub fn analysis_spec(&self, study_or_path: &str) -> PathBuf {
        if study_or_path.ends_with(".toml") {
            PathBuf::from(study_or_path)
        } else {
            self.at("analysis").join(format!("{study_or_path}.toml"))
        }
    }

    /// A study's results folder: `results/<study>/`.
    pub fn study_results(&self, study: &str) -> PathBuf {
        self.results().join(study)
    }

    /// A study's rows: `results/<study>/runs.parquet`.
    pub fn study_runs(&self, study: &str) -> PathBuf {
        self.study_results(study).join("runs.parquet")
    }

    /// The grasp-model cache: `results/grasp-models/`.
    pub fn grasp_models(&self) -> PathBuf {
        self.results().join("grasp-models")
    }

    /// Where learned grasp models and maps are cached: `results/`, or the folder named by
    /// the environment variable `REACHGRASP_MODEL_CACHE` (CI keeps them outside the clone,
    /// like the build).
    pub fn model_cache(&self) -> PathBuf {
        match std::env::var_os(MODEL_CACHE_VAR) {
            Some(d) if !d.is_empty() => PathBuf::from(d),
            _ => self.results(),
        }
    }

    /// A cached grasp model: `results/grasp-models/<object>.json` (under [`Self::model_cache`]).
    pub fn grasp_model(&self, object: &str) -> PathBuf {
        self.model_cache().join("grasp-models").join(format!("{object}.json"))
    }

    /// Figures of the grasp models: `results/grasp-models/figures/`.
    pub fn grasp_figures(&self) -> PathBuf {
        self.grasp_models().join("figures")
    }

    /// An object's graspability map: `results/grasp-maps/<object>.parquet`.
    pub fn grasp_map(&self, object: &str) -> PathBuf {
        self.model_cache().join("grasp-maps").join(format!("{object}.parquet"))
    }

    /// Scene drawings: `results/scenes/`.
    pub fn scene_renders(&self) -> PathBuf {
        self.results().join("scenes")
    }

    /// Map drawings: `results/maps/`.
    pub fn map_renders(&self) -> PathBuf {
        self.results().join("maps")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn experiment_files_find_their_tree() {
        assert_eq!(Layout::of_experiment(Path::new("/x/y/experiments/a.toml")).root(), Path::new("/x/y"));
        assert_eq!(Layout::of_experiment(Path::new("experiments/a.toml")).root(), Path::new("."));
        assert_eq!(Layout::of_experiment(Path::new("/tmp/q/study.toml")).root(), Path::new("."));
        let l = Layout::new("/r");
        assert_eq!(l.scene("home-1"), Path::new("/r/experiments/scenes/home-1.toml"));
        assert_eq!(l.scene("my/own.toml"), Path::new("my/own.toml"));
        assert_eq!(l.grasp_model("mug"), Path::new("/r/results/grasp-models/mug.json"));
        assert_eq!(Layout::default().study_runs("s"), Path::new("results/s/runs.parquet"));
    }

    #[test]
    fn an_explicit_root_must_be_a_tree() {
        // The repository's tree: two folders above this crate's manifest.
        let here = &Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        assert_eq!(Layout::discover(Some(here)).unwrap().root(), here);
        let e = Layout::discover(Some(&here.join("src"))).unwrap_err();
        assert_eq!(e.field, "--root");
        assert!(e.message.contains("experiments/"), "{e}");
        assert!(Layout::names_in(&here.join("experiments/robots")).contains(&"up6".to_string()));
    }
}
