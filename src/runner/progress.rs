//! Progress reporting: an indicatif bar with rate and ETA on a terminal, plain periodic
//! lines otherwise (CI logs, pipes).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Thread-safe progress over a known number of units.
pub struct Progress {
    bar: Option<ProgressBar>,
    total: u64,
    done: AtomicU64,
    /// Units done before this run (resumed): counted, but not in the rate.
    before: AtomicU64,
    started: Instant,
    /// When the last plain line was printed (`None`: not yet, so the first trial done prints
    /// one at once); plain lines are off with a bar or `quiet`.
    last_line: Mutex<Option<Instant>>,
    lines: bool,
    label: String,
}

impl Progress {
    /// A reporter for `total` units; a bar when stderr is a terminal and `quiet` is false.
    pub fn new(label: &str, total: u64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total);
            // The template is a constant; should indicatif ever reject it, the default bar stays.
            if let Ok(style) = ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, ETA {eta})") {
                b.set_style(style);
            }
            b.set_message(label.to_string());
            b
        });
        let lines = !quiet && bar.is_none();
        Self {
            bar,
            total,
            done: AtomicU64::new(0),
            before: AtomicU64::new(0),
            started: Instant::now(),
            last_line: Mutex::new(None),
            lines,
            label: label.to_string(),
        }
    }

    /// Counts `n` units done before this run (a resumed sweep's).
    pub fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
        self.before.fetch_add(n, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.inc(n);
        }
    }

    /// Marks one unit done.
    pub fn inc(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(b) = &self.bar {
            b.inc(1);
            return;
        }
        if !self.lines {
            return;
        }
        let mut last = self.last_line.lock().unwrap_or_else(|p| p.into_inner());
        let now = Instant::now();
        // The first trial done, then every 5 s, and the last.
        if last.is_none_or(|l| now >= l + Duration::from_secs(5)) || done == self.total {
            *last = Some(now);
            let el = self.started.elapsed().as_secs_f64();
            let rate = (done - self.before.load(Ordering::Relaxed)) as f64 / el.max(1e-9);
            let eta = (self.total - done) as f64 / rate.max(1e-9);
            eprintln!("{}: {done}/{} trials ({rate:.1}/s, elapsed {el:.1} s, ETA {eta:.1} s)", self.label, self.total);
        }
    }

    /// Ends the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}
