//! What a newcomer ran into, each kept from coming back: Ctrl-C in a sweep, repetitions that
//! cannot be, a maps folder that is not there, a runs file of another study, a busy
//! controller port, the help that names what is there, and a planned trial sent to a running
//! controller.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_reachgrasp"));
    c.env_remove("REACHGRASP_ROOT");
    c
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A child process killed when the test ends, passed or failed.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Exit 2 and one line on stderr containing every `part`.
fn assert_bad(o: &Output, parts: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
    for p in parts {
        assert!(e.contains(p), "names {p}: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn ctrl_c_saves_the_finished_trials_says_how_to_resume_and_the_rerun_completes() {
    let dir = common::tempdir();
    // Many short trials, one thread, a part per trial: the sweep is still running when the
    // first part is on disk.
    let study = common::small_study(dir.path(), 150);
    let out = dir.path().join("res");
    let args = ["run", study.to_str().unwrap(), "--threads", "1", "--checkpoint-every", "1", "--out", out.to_str().unwrap()];
    let mut child = Killed(bin().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap());
    let parts = out.join(".parts");
    let started = Instant::now();
    let has_part = || std::fs::read_dir(&parts).map(|d| d.flatten().any(|e| e.file_name().to_string_lossy().ends_with(".runs.parquet"))).unwrap_or(false);
    while !has_part() {
        assert!(started.elapsed() < Duration::from_secs(60), "no part written within 60 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.0.id() as libc::pid_t, libc::SIGINT) }, 0);
    // Its stderr to the end (it closes when the process ends), then its status.
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.0.stderr.take().unwrap(), &mut err).unwrap();
    let status = child.0.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    // Off a terminal, the first progress line comes with the first trial, not seconds later.
    assert!(err.lines().find(|l| l.contains(" trials (")).is_some_and(|l| l.starts_with("tiny-study: 1/1200 trials (")), "{err}");
    let line = err.lines().find(|l| l.contains("interrupted")).unwrap_or_else(|| panic!("says it was interrupted: {err}"));
    assert!(line.starts_with("tiny-study: interrupted; ") && line.contains("run the same command again to resume"), "{line}");
    assert!(line.contains(parts.to_str().unwrap()), "names the parts folder: {line}");
    // "N trial(s) of this run saved … (N of 1200 done in all)"
    let saved: usize = line.split("interrupted; ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    // 2 planners x 2 maps x 2 smoothers (each its own plan) x 150 repetitions.
    assert!((1..1200).contains(&saved), "{line}");
    assert!(line.contains(&format!("({saved} of 1200 done in all)")), "{line}");
    assert!(!out.join("runs.parquet").exists(), "no results file from an interrupted run");
    // The same command resumes: the saved trials are not run again, and the results are whole.
    let o = bin().args(args).arg("--quiet").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains(&format!("running the remaining {} of 1200", 1200 - saved)), "{err}");
    let rows: Vec<reachgrasp::runner::planar::RunRow> = reachgrasp::runner::read_rows(&out.join("runs.parquet")).unwrap();
    // One smoother per trial: one row each.
    assert_eq!(rows.len(), 1200);
    let trials: Vec<u64> = rows.iter().map(|r| r.core.trial).collect();
    assert_eq!(trials, (0..1200).collect::<Vec<u64>>(), "every trial once, in design order");
}

#[test]
fn repetitions_that_cannot_be_are_refused_saying_what_they_must_be() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    let s = study.to_str().unwrap();
    let want = "must be a whole number from 1 to 4294967295";
    for (flag, got) in [(vec!["--repetitions", "-1"], "got `-1`"), (vec!["--repetitions=-1"], "got `-1`"), (vec!["--repetitions", "0"], "got `0`")] {
        let o = bin().args(["run", s, "--quiet"]).args(&flag).output().unwrap();
        assert_bad(&o, &["--repetitions", want, got]);
        assert!(!String::from_utf8_lossy(&o.stderr).contains("-- -1"), "no tip to write `-- -1`");
    }
    // In the file: the block's field, the same words.
    let text = std::fs::read_to_string(&study).unwrap().replace("repetitions = 1", "repetitions = -5");
    std::fs::write(&study, text).unwrap();
    let out = dir.path().join("out");
    let o = bin().args(["run", s, "--quiet", "--out", out.to_str().unwrap()]).output().unwrap();
    assert_bad(&o, &["study.toml", "repetitions", &format!("{want}, got -5")]);
    assert!(!out.exists());
}

#[test]
fn a_maps_folder_that_is_not_there_names_world_maps_dir() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    std::fs::write(&study, std::fs::read_to_string(&study).unwrap().replace("maps_dir = \"maps\"", "maps_dir = \"mapz\"")).unwrap();
    let out = dir.path().join("out");
    let o = bin().args(["run", study.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()]).output().unwrap();
    assert_bad(&o, &["study.toml", "world.maps_dir", "`mapz` is not a folder"]);
    assert!(!out.exists());
}

#[test]
fn analyze_names_the_study_a_runs_file_holds_when_it_is_another() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    let out = dir.path().join("res");
    let o = bin().args(["run", study.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The tiny study's rows given to the home environment's spec.
    let o = bin()
        .current_dir(root())
        .args(["analyze", "home-env", "--data"])
        .arg(out.join("runs.parquet"))
        .arg("--out")
        .arg(dir.path().join("analysis"))
        .output()
        .unwrap();
    assert_bad(&o, &["runs.parquet", "study", "holds rows of study `tiny-study`", "analyses study `home-env`"]);
    assert!(!dir.path().join("analysis").exists(), "nothing written");
}

#[test]
fn help_names_the_mixed_models_and_every_object_of_the_tree() {
    let o = bin().current_dir(root()).args(["fit", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && h.to_lowercase().contains("mixed"), "{h}");
    let o = bin().current_dir(root()).args(["learn", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&o.stdout);
    for name in Path::new(&root().join("experiments/objects")).read_dir().unwrap().flatten().filter_map(|e| {
        let p = e.path();
        (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
    }) {
        assert!(h.contains(&name), "learn --help names `{name}`: {h}");
    }
}

/// A controller of the tree at `root` on free ports; returns it with its motion and state
/// ports, read from its first line.
fn serve(root: &Path, args: &[&str]) -> (Killed, u16, u16) {
    let mut child = Killed(
        bin()
            .current_dir(root)
            .args(["controller", "serve", "--motion-port", "0", "--state-port", "0", "--seconds", "60"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut err = BufReader::new(child.0.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    // The rest of its stderr is drained, so that it never writes into a closed pipe.
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    let port = |key: &str| -> u16 {
        let addr = line.split_whitespace().skip_while(|w| *w != key).nth(1).unwrap_or_else(|| panic!("{line}"));
        addr.rsplit(':').next().unwrap().parse().unwrap()
    };
    let (m, s) = (port("motion"), port("state"));
    (child, m, s)
}

#[test]
fn a_planned_trial_runs_on_a_running_controller_and_a_busy_port_names_its_flags() {
    let dir = common::tempdir();
    let exp = crate::hardware::mini(dir.path());
    let o = bin().current_dir(dir.path()).args(["run", exp.to_str().unwrap(), "--quiet", "--out", "out"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = dir.path().join("out/runs.parquet");

    // The report says which figures it leaves out and why, or draws them.
    let o = bin().current_dir(dir.path()).args(["hardware", "report", "--experiment"]).arg(&exp).args(["--results", "out"]).output().unwrap();
    let rep = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in ["fig33-wire-collision", "finger-object-collision"] {
        let drawn = rep.contains(&format!("{stem}.png"));
        let said = rep.lines().any(|l| l.starts_with(&format!("not drawn: {stem} (")) && l.contains("no execution of these 6 rows ended in a"));
        assert!(drawn != said, "{stem} drawn or said to be left out: {rep}");
    }

    // A trial whose execution in the study completed, sent to a controller of its scene.
    let rows: Vec<reachgrasp::hardware::study::HardwareRow> = reachgrasp::runner::read_rows(&runs).unwrap();
    let done = rows.iter().find(|r| r.kind.1.execution == "completed").expect("a completed execution");
    let (ctrl, m, s) = serve(dir.path(), &["--scene", "bench", "--target", "can", "--speedup", "10"]);
    let o = bin()
        .current_dir(dir.path())
        .args(["hardware", "send", "out/runs.parquet", "--trial", &done.core.trial_key, "--speed-scale", "1"])
        .args(["--motion-port", &m.to_string(), "--state-port", &s.to_string()])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(said.starts_with(&format!("trial {} (triple, ", done.core.trial_key)) && said.contains("): completed; "), "{said}");
    // It ends where the planned path ends.
    let last = rows.iter().find(|r| r.core.trial_key == done.core.trial_key).unwrap().core.trial;
    let paths = reachgrasp::store::read_parquet(&dir.path().join("out/paths.parquet")).unwrap();
    let paths = reachgrasp::store::PathRow::from_dataframe(&paths).unwrap();
    let want = paths.iter().rfind(|p| p.trial == last && p.path.starts_with("triple")).unwrap();
    let fin: Vec<f64> = said.split("final position [").nth(1).unwrap().split(']').next().unwrap().split(", ").map(|v| v.parse().unwrap()).collect();
    assert_eq!(fin.len(), 6);
    for (a, b) in fin.iter().zip(&want.q_deg) {
        assert!((a - b).abs() < 0.05, "final {fin:?} vs planned {:?}", want.q_deg);
    }

    // A second controller on the ports the first holds: exit 2 naming the flags that move it.
    let o =
        bin().current_dir(dir.path()).args(["controller", "serve", "--motion-port", &m.to_string(), "--state-port", "0", "--seconds", "1"]).output().unwrap();
    assert_bad(&o, &["--motion-port/--state-port", &format!(":{m}"), "choose free ports"]);
    // A trial it does not hold, and a controller not there: the flag named.
    let o = bin().current_dir(dir.path()).args(["hardware", "send", "out/runs.parquet", "--trial", "nope"]).output().unwrap();
    assert_bad(&o, &["--trial", "no trial `nope`"]);
    drop(ctrl);
    let o = bin()
        .current_dir(dir.path())
        .args(["hardware", "send", "out/runs.parquet", "--trial", &done.core.trial_key])
        .args(["--motion-port", &m.to_string(), "--state-port", &s.to_string()])
        .output()
        .unwrap();
    assert_bad(&o, &["--motion-port/--state-port", "no controller at", "reachgrasp controller serve"]);
}
