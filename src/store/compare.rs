//! Row-for-row comparison of two result tables, column by column: what proves that a
//! refactor (or a resumed or sharded sweep) wrote the same rows.

use std::path::Path;

use polars::prelude::*;

use super::read_parquet;
use crate::base::{InputError, Result};

/// The wall-clock columns, which differ between any two runs.
pub const TIMING_COLUMNS: &[&str] = &["planning_time_s", "smoothing_time_s", "total_time_s"];

/// How two tables compare.
#[derive(Debug, Clone, Default)]
pub struct Comparison {
    /// Rows in each table.
    pub rows: (usize, usize),
    /// Columns of the first table found equal in the second (nulls equal nulls).
    pub equal: Vec<String>,
    /// Columns present in both whose values differ, with the first differing row.
    pub different: Vec<(String, usize)>,
    /// Columns of the first table missing from the second.
    pub missing: Vec<String>,
    /// Columns only in the second table.
    pub added: Vec<String>,
    /// Columns skipped (wall-clock times).
    pub skipped: Vec<String>,
}

impl Comparison {
    /// Whether every compared column is equal and no column or row went missing.
    pub fn identical(&self) -> bool {
        self.rows.0 == self.rows.1 && self.different.is_empty() && self.missing.is_empty()
    }
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "rows: {} vs {}", self.rows.0, self.rows.1)?;
        writeln!(
            f,
            "{} columns equal, {} different, {} missing, {} added, {} skipped (wall clock)",
            self.equal.len(),
            self.different.len(),
            self.missing.len(),
            self.added.len(),
            self.skipped.len()
        )?;
        for (c, r) in &self.different {
            writeln!(f, "  different: {c} (first at row {r})")?;
        }
        for c in &self.missing {
            writeln!(f, "  missing: {c}")?;
        }
        if !self.added.is_empty() {
            writeln!(f, "  added: {}", self.added.join(", "))?;
        }
        write!(f, "{}", if self.identical() { "identical (timing columns aside)\n" } else { "NOT identical\n" })
    }
}

/// Compares `a` with `b` column by column, skipping `skip`.
pub fn compare_frames(a: &DataFrame, b: &DataFrame, skip: &[&str]) -> Comparison {
    let mut c = Comparison { rows: (a.height(), b.height()), ..Default::default() };
    for col in a.columns() {
        let name = col.name().to_string();
        if skip.contains(&name.as_str()) {
            c.skipped.push(name);
            continue;
        }
        match b.column(&name) {
            Err(_) => c.missing.push(name),
            Ok(other) => {
                let (x, y) = (col.as_materialized_series(), other.as_materialized_series());
                if x.len() == y.len() && x.equals_missing(y) {
                    c.equal.push(name);
                } else {
                    let first = (0..x.len().min(y.len())).find(|&i| x.get(i).ok() != y.get(i).ok()).unwrap_or(x.len().min(y.len()));
                    c.different.push((name, first));
                }
            }
        }
    }
    c.added = b.get_column_names().iter().map(|n| n.to_string()).filter(|n| a.column(n).is_err()).collect();
    c
}

/// Compares two Parquet files, wall-clock columns aside.
pub fn compare_files(a: &Path, b: &Path) -> Result<Comparison> {
    let read = |p: &Path| read_parquet(p).map_err(|e| InputError::new(p, "file", format!("not a readable Parquet file: {e}")));
    Ok(compare_frames(&read(a)?, &read(b)?, TIMING_COLUMNS))
}
