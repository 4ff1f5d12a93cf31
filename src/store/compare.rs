//! Row-for-row comparison of two result tables, column by column: what proves that a
//! refactor (or a resumed or sharded sweep) wrote the same rows. Rows are matched by their
//! key (`trial_key` and `smoother` for runs, `trial`, `path` and `vertex` for paths), not by
//! position, so two files that hold the same rows in another order compare equal and a row
//! missing from one side is named.

use std::path::Path;

use polars::prelude::*;

use crate::base::{Error, InputError, Result};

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
    /// The columns rows were matched by (empty: by position).
    pub key: Vec<String>,
    /// Keys only in the first table, and only in the second.
    pub unmatched: (Vec<String>, Vec<String>),
}

/// The key columns of a table: the first set it has all of.
const KEYS: &[&[&str]] = &[&["trial_key", "smoother"], &["trial_key"], &["trial", "path", "vertex"]];

impl Comparison {
    /// Whether every compared column is equal and no column or row went missing.
    pub fn identical(&self) -> bool {
        self.rows.0 == self.rows.1 && self.different.is_empty() && self.missing.is_empty() && self.unmatched.0.is_empty() && self.unmatched.1.is_empty()
    }

    /// The failure of a comparison of files `a` and `b` that are not [`identical`](Self::identical)
    /// (`reachgrasp compare` exits 1 with it); `None` when they are.
    pub fn failure(&self, a: &Path, b: &Path) -> Option<Error> {
        (!self.identical()).then(|| Error::failed(format!("{} and {} differ", a.display(), b.display())))
    }
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "rows: {} vs {}", self.rows.0, self.rows.1)?;
        if self.key.is_empty() {
            writeln!(f, "rows matched by position")?;
        } else {
            writeln!(f, "rows matched by {}", self.key.join(" + "))?;
        }
        for (side, keys) in [("first", &self.unmatched.0), ("second", &self.unmatched.1)] {
            if !keys.is_empty() {
                let shown: Vec<&str> = keys.iter().take(5).map(String::as_str).collect();
                let more = if keys.len() > 5 { format!(" and {} more", keys.len() - 5) } else { String::new() };
                writeln!(f, "  only in the {side}: {} rows ({}{more})", keys.len(), shown.join(", "))?;
            }
        }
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
            writeln!(f, "  different: {c} (first at row {r} of the first table)")?;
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

/// Each row's key (its key columns' values joined by `;`), or None when `df` lacks one.
fn row_keys(df: &DataFrame, key: &[&str]) -> Option<Vec<String>> {
    let cols: Vec<&Series> = key.iter().map(|k| df.column(k).ok().map(|c| c.as_materialized_series())).collect::<Option<_>>()?;
    let text = |v: AnyValue| match v {
        AnyValue::String(s) => s.to_string(),
        AnyValue::StringOwned(s) => s.to_string(),
        other => other.to_string(),
    };
    Some((0..df.height()).map(|i| cols.iter().map(|c| c.get(i).map(text).unwrap_or_default()).collect::<Vec<_>>().join(";")).collect())
}

/// Compares `a` with `b` column by column, skipping `skip`; rows are matched by key when
/// both tables have one (unique on each side), else by position.
pub fn compare_frames(a: &DataFrame, b: &DataFrame, skip: &[&str]) -> Comparison {
    let mut c = Comparison { rows: (a.height(), b.height()), ..Default::default() };
    let keyed = KEYS.iter().find_map(|k| Some((*k, row_keys(a, k)?, row_keys(b, k)?)));
    let (a, b) = match keyed {
        Some((key, ka, kb)) if unique(&ka) && unique(&kb) => {
            c.key = key.iter().map(|k| k.to_string()).collect();
            let at: std::collections::HashMap<&str, IdxSize> = kb.iter().enumerate().map(|(i, k)| (k.as_str(), i as IdxSize)).collect();
            let in_a: std::collections::HashSet<&str> = ka.iter().map(String::as_str).collect();
            let (mut ia, mut ib) = (Vec::new(), Vec::new());
            for (i, k) in ka.iter().enumerate() {
                match at.get(k.as_str()) {
                    Some(&j) => {
                        ia.push(i as IdxSize);
                        ib.push(j);
                    }
                    None => c.unmatched.0.push(k.clone()),
                }
            }
            c.unmatched.1 = kb.iter().filter(|k| !in_a.contains(k.as_str())).cloned().collect();
            let take = |df: &DataFrame, idx: Vec<IdxSize>| df.take(&IdxCa::from_vec("idx".into(), idx));
            match (take(a, ia), take(b, ib)) {
                (Ok(x), Ok(y)) => (std::borrow::Cow::Owned(x), std::borrow::Cow::Owned(y)),
                _ => (std::borrow::Cow::Borrowed(a), std::borrow::Cow::Borrowed(b)),
            }
        }
        _ => (std::borrow::Cow::Borrowed(a), std::borrow::Cow::Borrowed(b)),
    };
    let (a, b) = (a.as_ref(), b.as_ref());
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

fn unique(keys: &[String]) -> bool {
    let set: std::collections::HashSet<&String> = keys.iter().collect();
    set.len() == keys.len()
}

/// Compares two results files (Parquet, or CSV by extension), wall-clock columns aside.
pub fn compare_files(a: &Path, b: &Path) -> Result<Comparison> {
    let read = |p: &Path| -> Result<DataFrame> {
        if !p.exists() {
            return Err(InputError::new(p, "file", "does not exist").into());
        }
        super::read_table(p).map_err(|e| match e.into_input() {
            Ok(i) => i.into(),
            Err(e) => InputError::new(p, "file", format!("not a readable results file: {e}")).into(),
        })
    };
    Ok(compare_frames(&read(a)?, &read(b)?, TIMING_COLUMNS))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(keys: &[&str], x: &[f64], t: &[f64]) -> DataFrame {
        let cols = vec![
            Column::new("trial_key".into(), keys),
            Column::new("smoother".into(), vec!["triple"; keys.len()]),
            Column::new("x".into(), x),
            Column::new("planning_time_s".into(), t),
        ];
        DataFrame::new(keys.len(), cols).unwrap()
    }

    #[test]
    fn rows_are_matched_by_key_and_unmatched_keys_are_named() {
        let a = frame(&["k1", "k2", "k3"], &[1.0, 2.0, 3.0], &[0.1, 0.2, 0.3]);
        // The same rows in another order, other wall-clock times: identical.
        let b = frame(&["k3", "k1", "k2"], &[3.0, 1.0, 2.0], &[9.0, 9.0, 9.0]);
        let c = compare_frames(&a, &b, TIMING_COLUMNS);
        assert!(c.identical(), "{c}");
        assert!(c.failure(Path::new("a.parquet"), Path::new("b.parquet")).is_none());
        assert_eq!(c.key, ["trial_key", "smoother"]);
        // A row missing on one side and another added on the other: named, not identical,
        // and the rows both have still compared equal.
        let d = frame(&["k1", "k4", "k3"], &[1.0, 4.0, 3.0], &[0.1, 0.2, 0.3]);
        let c = compare_frames(&a, &d, TIMING_COLUMNS);
        assert!(!c.identical());
        let e = c.failure(Path::new("a.parquet"), Path::new("b.parquet")).map(|e| e.to_string());
        assert_eq!(e.as_deref(), Some("a.parquet and b.parquet differ"));
        assert_eq!(c.unmatched, (vec!["k2;triple".to_string()], vec!["k4;triple".to_string()]));
        assert!(c.different.is_empty() && c.equal.contains(&"x".to_string()), "{c}");
        let text = c.to_string();
        assert!(text.contains("only in the first: 1 rows (k2;triple)") && text.contains("only in the second: 1 rows (k4;triple)"), "{text}");
        // A changed value on a matched row.
        let e = frame(&["k2", "k1", "k3"], &[2.5, 1.0, 3.0], &[0.1, 0.2, 0.3]);
        let c = compare_frames(&a, &e, TIMING_COLUMNS);
        assert_eq!(c.different, [("x".to_string(), 1)]);
    }
}
