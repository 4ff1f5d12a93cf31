//! `reachgrasp hardware send`: one planned trial of a runs file executed on a running
//! controller (the simulated one of `controller serve`, or a real Motoman through MotoROS)
//! by the MotoROS [`client`](super::client) in real time: its smoothed path (and its final
//! approach, when it has one) time-parameterised at a share of the robot's speeds, streamed,
//! watched until the arm rests or an alarm stops it.

use std::net::SocketAddr;
use std::path::Path;

use super::client::{time_parameterize, MotoClient, Outcome, Profile, WallClock};
use crate::base::{InputError, Layout, Result};
use crate::store::{self, PathRow};

/// What to send, and where.
#[derive(Debug, Clone)]
pub struct SendOptions {
    /// The trial (its `trial_key`).
    pub trial: String,
    /// Which path: a smoother's name (default: the runs file's first smoother) or `raw`.
    pub path: Option<String>,
    /// The controller's motion port.
    pub motion: SocketAddr,
    /// Its state port.
    pub state: SocketAddr,
    /// The robot whose maximum speeds time the path (experiments/robots/<name>.toml).
    pub robot: String,
    /// Share of each axis's maximum speed.
    pub speed_scale: f64,
}

/// Sends the trial's path; returns the account (outcome, points, duration, final position).
pub fn send(layout: &Layout, runs: &Path, o: &SendOptions) -> Result<String> {
    if !(o.speed_scale > 0.0 && o.speed_scale <= 1.0) {
        return Err(InputError::flag("--speed-scale", format!("must lie in (0, 1], got {}", o.speed_scale)).into());
    }
    let df = store::read_table(runs)?;
    let col = |name: &str| df.column(name).map_err(|_| InputError::new(runs, name, "no such column (not a runs file of reachgrasp?)"));
    let keys = col("trial_key")?.str().map_err(|_| InputError::new(runs, "trial_key", "must be text"))?.clone();
    let at = keys
        .iter()
        .position(|k| k == Some(o.trial.as_str()))
        .ok_or_else(|| InputError::flag("--trial", format!("no trial `{}` in {}", o.trial, runs.display())))?;
    let trial = col("trial")?
        .cast(&polars::prelude::DataType::UInt64)
        .ok()
        .and_then(|c| c.u64().ok().and_then(|c| c.get(at)))
        .ok_or_else(|| InputError::new(runs, "trial", "must be a whole number"))?;
    let smoother = match &o.path {
        Some(p) => p.clone(),
        None => col("smoother")?.str().ok().and_then(|c| c.get(at).map(str::to_string)).unwrap_or_else(|| "raw".into()),
    };
    let ext = runs.extension().and_then(|e| e.to_str()).unwrap_or("parquet");
    let paths_file = runs.with_file_name(format!("paths.{ext}"));
    let paths = if ext == "csv" {
        read_paths_csv(&paths_file)?
    } else {
        let pdf = store::read_parquet(&paths_file).map_err(|e| InputError::new(&paths_file, "file", format!("not a readable Parquet file: {e}")))?;
        PathRow::from_dataframe(&pdf).map_err(|e| InputError::new(&paths_file, "columns", e.to_string()))?
    };
    let of = |name: &str| paths.iter().filter(|p| p.trial == trial && p.path == name).map(|p| p.q_deg.clone()).collect::<Vec<_>>();
    let mut q = of(&smoother);
    if q.is_empty() {
        let kinds: std::collections::BTreeSet<&str> = paths.iter().filter(|p| p.trial == trial).map(|p| p.path.as_str()).collect();
        let why = if kinds.is_empty() {
            format!("trial `{}` found no path (nothing to send)", o.trial)
        } else {
            format!("trial `{}` has no `{smoother}` path (it has: {})", o.trial, kinds.into_iter().collect::<Vec<_>>().join(", "))
        };
        return Err(InputError::flag("--path", why).into());
    }
    let approach = of(&format!("{smoother}+approach"));
    let planned = q.len();
    q.extend(approach.into_iter().skip(1));
    let arm = crate::robot::SerialChain::load(&layout.robot(&o.robot))?;
    let points = time_parameterize(&q, &arm.file.max_speed_deg_s, o.speed_scale, Profile::StopAtVertices, 0.05);
    let duration = points.last().map_or(0.0, |p| p.time as f64);
    let unreachable = |e: super::client::ClientError| -> crate::base::Error {
        InputError::flag("--motion-port/--state-port", format!("no controller at {} / {}: {e} (start one: reachgrasp controller serve)", o.motion, o.state))
            .into()
    };
    let mut client = MotoClient::connect(o.motion, o.state, WallClock).map_err(unreachable)?;
    let e = client.execute(&points).map_err(|e| crate::base::Error::failed(format!("executing trial `{}`: {e}", o.trial)))?;
    let _ = client.close();
    let outcome = match e.outcome {
        Outcome::Completed => "completed".to_string(),
        Outcome::Alarm { code } => format!("alarm {code}"),
        Outcome::Rejected { at, result, subcode } => format!("rejected at point {at} (result {result}, subcode {subcode})"),
    };
    let dof = q[0].len();
    let last: Vec<String> = e.final_position.iter().take(dof).map(|r| format!("{:.2}", r.to_degrees())).collect();
    Ok(format!(
        "trial {} ({smoother}, {planned} vertices{}): {outcome}; {} points over {duration:.2} s at {:.0} % speed, {} state messages, {} busy replies; final position [{}] deg\n",
        o.trial,
        if q.len() > planned { format!(" + {} of the final approach", q.len() - planned) } else { String::new() },
        points.len(),
        100.0 * o.speed_scale,
        e.states.len(),
        e.busy,
        last.join(", ")
    ))
}

/// A paths CSV as the runner writes it (trial, path, vertex, q1..qn).
fn read_paths_csv(file: &Path) -> Result<Vec<PathRow>> {
    let bad = |e: String| InputError::new(file, "file", format!("not a readable paths CSV: {e}"));
    let mut r = csv::Reader::from_path(file).map_err(|e| bad(e.to_string()))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |i: usize| rec.get(i).and_then(|v| v.parse::<f64>().ok());
        let (Some(trial), Some(path), Some(vertex)) = (num(0), rec.get(1), num(2)) else {
            return Err(bad("a row without trial, path and vertex".into()).into());
        };
        let q_deg = (3..rec.len()).map(|i| num(i).ok_or_else(|| bad(format!("q{} is not a number", i - 2)))).collect::<Result<Vec<_>, _>>()?;
        out.push(PathRow { trial: trial as u64, path: path.to_string(), vertex: vertex as u64, q_deg });
    }
    Ok(out)
}
