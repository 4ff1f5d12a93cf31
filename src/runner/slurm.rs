//! Slurm job arrays for a sharded sweep: task k of an array runs shard k/N of the
//! experiment, and a merge job that depends on the whole array writes the unsharded files.
//! The harness uses the cluster's scheduler rather than one of its own.

use std::path::{Path, PathBuf};

use crate::base::{write_bytes_atomically, Error, InputError, Result};

/// The sbatch settings.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// Shards (array tasks).
    pub shards: u32,
    /// Partition (`--partition`), if any.
    pub partition: Option<String>,
    /// Time limit per task (`--time`, e.g. `01:00:00`).
    pub time: Option<String>,
    /// CPUs per task (also the sweep's threads).
    pub cpus_per_task: u32,
    /// Submit with sbatch after writing.
    pub submit: bool,
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// Writes `<results>/slurm/array.sbatch` and `merge.sbatch` for the experiment at `exp`
/// (`results`: the study's folder, by default `results/<study>/`) and, with `submit`,
/// submits both (the merge after the array succeeds). Returns what it did.
pub fn write_jobs(exp: &Path, results: Option<PathBuf>, o: &SlurmOptions) -> Result<String> {
    #[derive(serde::Deserialize)]
    struct Head {
        study: super::experiment::StudySection,
    }
    let (source, _) = super::experiment::read_kind(exp)?;
    let head: Head = crate::base::parse_toml(exp, &source)?;
    let study = head.study.name.as_str();
    let results = results.unwrap_or_else(|| crate::base::Layout::of_experiment(exp).study_results(study));
    let results = results.as_path();
    if o.shards == 0 {
        return Err(InputError::flag("--shards", "must be at least 1").into());
    }
    if o.cpus_per_task == 0 {
        return Err(InputError::flag("--cpus-per-task", "must be at least 1").into());
    }
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let exe = std::env::current_exe().map_err(|e| Error::failed(format!("cannot find this binary: {e}")))?;
    let exp = abs(exp);
    std::fs::create_dir_all(results).map_err(|e| InputError::new(results, "output", format!("cannot write here: {e}")))?;
    let results = abs(results);
    let dir: PathBuf = results.join("slurm");
    // The jobs run the binary that wrote them, pinned: a copy beside the job files named by
    // its commit and content, so a later build (in this clone or another sharing the build
    // folder) cannot change what a queued task runs.
    let exe = pin_binary(&exe, &dir)?;
    let n = o.shards;
    let mut head = format!("#!/bin/bash\n#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
    if let Some(p) = &o.partition {
        head += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &o.time {
        head += &format!("#SBATCH --time={t}\n");
    }
    let shard_dir = |k: &str| results.join(format!("shard-{k}-of-{n}"));
    let task_out = format!("{}/\"shard-$SLURM_ARRAY_TASK_ID-of-{n}\"", quote(&results));
    let guard = format!(
        "[ -x {0} ] || {{ echo \"reachgrasp: the pinned binary {1} is missing; write the jobs again with reachgrasp slurm\" >&2; exit 2; }}\n",
        quote(&exe),
        exe.display().to_string().replace('"', "")
    );
    let array = format!(
        "{head}#SBATCH --job-name={study}-shards\n#SBATCH --array=1-{n}\n#SBATCH --output={}/shard-%a.log\nset -euo pipefail\n{guard}\
         # Task k runs shard k/{n}; rerunning a task resumes its partial results.\n\
         exec {} run {} --quiet --threads {} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --out {}\n",
        dir.display(),
        quote(&exe),
        quote(&exp),
        o.cpus_per_task,
        task_out,
    );
    let shards: Vec<String> = (1..=n).map(|k| quote(&shard_dir(&k.to_string()))).collect();
    let merge = format!(
        "{head}#SBATCH --job-name={study}-merge\n#SBATCH --output={}/merge.log\nset -euo pipefail\n{guard}exec {} merge {} --out {}\n",
        dir.display(),
        quote(&exe),
        shards.join(" "),
        quote(&results)
    );
    let (ap, mp) = (dir.join("array.sbatch"), dir.join("merge.sbatch"));
    write_bytes_atomically(&ap, array.as_bytes())?;
    write_bytes_atomically(&mp, merge.as_bytes())?;
    let mut out = format!("wrote {} and {}\n", ap.display(), mp.display());
    if o.submit {
        let sbatch = |args: &[&str]| -> Result<String> {
            let r = std::process::Command::new("sbatch").args(args).output().map_err(|e| Error::failed(format!("cannot run sbatch: {e}")))?;
            if !r.status.success() {
                return Err(Error::failed(format!("sbatch {}: {}", args.join(" "), String::from_utf8_lossy(&r.stderr).trim())));
            }
            Ok(String::from_utf8_lossy(&r.stdout).trim().split(';').next().unwrap_or_default().to_string())
        };
        let a = sbatch(&["--parsable", &ap.to_string_lossy()])?;
        let m = sbatch(&["--parsable", &format!("--dependency=afterok:{a}"), &mp.to_string_lossy()])?;
        out += &format!("submitted array job {a} ({n} tasks) and merge job {m}\n");
    }
    Ok(out)
}

/// Copies `exe` to `dir/reachgrasp-<commit>-<content hash>` (atomically; kept when already
/// there) and returns the copy's path.
fn pin_binary(exe: &Path, dir: &Path) -> Result<PathBuf> {
    use crate::base::IoContext;
    let bytes = std::fs::read(exe).at(exe)?;
    let commit: String = super::checkpoint::COMMIT.chars().take(12).collect();
    let pinned = dir.join(format!("reachgrasp-{commit}-{:016x}", crate::base::seed::fnv1a(&bytes)));
    if !pinned.exists() {
        write_bytes_atomically(&pinned, &bytes)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&pinned, std::fs::Permissions::from_mode(0o755)).at(&pinned)?;
        }
    }
    Ok(pinned)
}
