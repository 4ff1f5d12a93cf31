//! A small column store for model fitting: numeric or categorical columns read from Parquet
//! (via polars) or CSV, with row filters. Rows with a missing value in a used column are
//! dropped, as R's `na.omit` does.

use std::collections::BTreeMap;
use std::path::Path;

use polars::prelude::DataType;

use crate::base::InputError;

/// One column: numbers (bools become 0/1) or category labels.
#[derive(Debug, Clone, PartialEq)]
pub enum Col {
    /// Numeric values.
    Num(Vec<Option<f64>>),
    /// Labels.
    Str(Vec<Option<String>>),
}

impl Col {
    fn len(&self) -> usize {
        match self {
            Col::Num(v) => v.len(),
            Col::Str(v) => v.len(),
        }
    }

    /// The value at row `i` as a label (numbers print as R prints them: `2`, `0.5`).
    pub fn label(&self, i: usize) -> Option<String> {
        match self {
            Col::Num(v) => v[i].map(fmt_num),
            Col::Str(v) => v[i].clone(),
        }
    }
}

/// Formats a number as a factor label the way R does for integers and simple decimals.
pub fn fmt_num(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        format!("{x}")
    }
}

/// Columns by name, all of one length.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// The file the data came from (for error messages).
    pub source: std::path::PathBuf,
    cols: BTreeMap<String, Col>,
    n: usize,
}

impl Frame {
    /// An empty frame attributed to `source`.
    pub fn new(source: &Path) -> Self {
        Self { source: source.to_path_buf(), ..Default::default() }
    }

    /// Adds (or replaces) a column.
    pub fn insert(&mut self, name: &str, col: Col) {
        self.n = col.len();
        self.cols.insert(name.to_string(), col);
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Column `name`, or an error naming it.
    pub fn col(&self, name: &str) -> Result<&Col, InputError> {
        self.cols.get(name).ok_or_else(|| {
            InputError::new(&self.source, name, format!("no such column (columns: {})", self.cols.keys().cloned().collect::<Vec<_>>().join(", ")))
        })
    }

    /// Numeric (or boolean) column `name`, or an error naming it.
    pub fn num(&self, name: &str) -> Result<&[Option<f64>], InputError> {
        match self.col(name)? {
            Col::Num(v) => Ok(v),
            Col::Str(_) => Err(InputError::new(&self.source, name, "must be numeric")),
        }
    }

    /// Reads Parquet or CSV (by extension), keeping only `columns` when given.
    pub fn read(path: &Path, columns: Option<&[String]>) -> Result<Self, InputError> {
        if !path.exists() {
            return Err(InputError::new(path, "file", "does not exist"));
        }
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
            Self::read_csv(path, columns)
        } else {
            Self::read_parquet(path, columns)
        }
    }

    fn read_parquet(path: &Path, columns: Option<&[String]>) -> Result<Self, InputError> {
        let df = crate::store::read_parquet(path).map_err(|e| InputError::new(path, "file", format!("not a readable Parquet file: {e}")))?;
        Self::from_dataframe(&df, path, columns)
    }

    /// The columns of a polars frame (numbers and bools as numbers, the rest as labels),
    /// keeping only `columns` when given; errors name `source`.
    pub fn from_dataframe(df: &polars::prelude::DataFrame, source: &Path, columns: Option<&[String]>) -> Result<Self, InputError> {
        let path = source;
        let mut f = Frame::new(path);
        f.n = df.height();
        for c in df.columns() {
            let name = c.name().to_string();
            if columns.is_some_and(|cs| !cs.contains(&name)) {
                continue;
            }
            let col = match c.dtype() {
                DataType::String => Col::Str(c.str().map_err(|e| InputError::new(path, &name, e.to_string()))?.iter().map(|v| v.map(str::to_string)).collect()),
                DataType::Boolean => {
                    Col::Num(c.bool().map_err(|e| InputError::new(path, &name, e.to_string()))?.iter().map(|v| v.map(|b| b as u8 as f64)).collect())
                }
                d if d.is_primitive_numeric() => {
                    let cast = c.cast(&DataType::Float64).map_err(|e| InputError::new(path, &name, e.to_string()))?;
                    Col::Num(cast.f64().map_err(|e| InputError::new(path, &name, e.to_string()))?.iter().collect())
                }
                _ => {
                    let cast = c.cast(&DataType::String).map_err(|e| InputError::new(path, &name, format!("unsupported column type {:?}: {e}", c.dtype())))?;
                    Col::Str(cast.str().map_err(|e| InputError::new(path, &name, e.to_string()))?.iter().map(|v| v.map(str::to_string)).collect())
                }
            };
            f.cols.insert(name, col);
        }
        Ok(f)
    }

    /// Column names.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.cols.keys().map(String::as_str)
    }

    fn read_csv(path: &Path, columns: Option<&[String]>) -> Result<Self, InputError> {
        let mut rdr = csv::Reader::from_path(path).map_err(|e| InputError::new(path, "file", e.to_string()))?;
        let headers: Vec<String> = rdr.headers().map_err(|e| InputError::new(path, "header", e.to_string()))?.iter().map(str::to_string).collect();
        let mut raw: Vec<Vec<Option<String>>> = vec![Vec::new(); headers.len()];
        for (line, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| InputError::new(path, format!("row {}", line + 2), e.to_string()))?;
            for (k, cell) in rec.iter().enumerate().take(headers.len()) {
                let t = cell.trim();
                raw[k].push(if t.is_empty() || t == "NA" { None } else { Some(t.to_string()) });
            }
        }
        let mut f = Frame::new(path);
        f.n = raw.first().map_or(0, |c| c.len());
        for (name, vals) in headers.into_iter().zip(raw) {
            if columns.is_some_and(|cs| !cs.contains(&name)) {
                continue;
            }
            let numeric = vals.iter().flatten().all(|v| v.parse::<f64>().is_ok() || v == "true" || v == "false" || v == "TRUE" || v == "FALSE");
            let col = if numeric {
                Col::Num(
                    vals.iter()
                        .map(|v| {
                            v.as_deref().map(|s| match s {
                                "true" | "TRUE" => 1.0,
                                "false" | "FALSE" => 0.0,
                                _ => s.parse().expect("checked numeric"),
                            })
                        })
                        .collect(),
                )
            } else {
                Col::Str(vals)
            };
            f.cols.insert(name, col);
        }
        Ok(f)
    }

    /// Keeps the rows where `keep` is true.
    pub fn filter_rows(&self, keep: &[bool]) -> Frame {
        let pick = |c: &Col| match c {
            Col::Num(v) => Col::Num(v.iter().zip(keep).filter(|(_, k)| **k).map(|(x, _)| *x).collect()),
            Col::Str(v) => Col::Str(v.iter().zip(keep).filter(|(_, k)| **k).map(|(x, _)| x.clone()).collect()),
        };
        Frame { source: self.source.clone(), cols: self.cols.iter().map(|(k, c)| (k.clone(), pick(c))).collect(), n: keep.iter().filter(|k| **k).count() }
    }

    /// Drops rows with a missing value in any of `names`.
    pub fn complete_cases(&self, names: &[String]) -> Result<Frame, InputError> {
        let mut keep = vec![true; self.n];
        for n in names {
            let c = self.col(n)?;
            for (i, k) in keep.iter_mut().enumerate() {
                let missing = match c {
                    Col::Num(v) => v[i].is_none_or(|x| !x.is_finite()),
                    Col::Str(v) => v[i].is_none(),
                };
                if missing {
                    *k = false;
                }
            }
        }
        Ok(self.filter_rows(&keep))
    }

    /// Applies filters such as `success == true`, `environment_id != 6`, `level >= 2`,
    /// `algorithm == "rrt-connect"`: `<column> <op> <value>` with op in == != < <= > >=.
    pub fn apply_filters(&self, filters: &[String], file: &Path, field: &str) -> Result<Frame, InputError> {
        let mut keep = vec![true; self.n];
        for f in filters {
            let bad = |m: &str| InputError::new(file, field, format!("filter `{f}`: {m}"));
            let ops = ["==", "!=", "<=", ">=", "<", ">"];
            let (pos, op) = ops
                .iter()
                .filter_map(|op| f.find(op).map(|p| (p, *op)))
                .min_by_key(|(p, op)| (*p, usize::MAX - op.len()))
                .ok_or_else(|| bad("expected `column op value`"))?;
            let name = f[..pos].trim();
            let value = f[pos + op.len()..].trim().trim_matches('"');
            let col = self.col(name).map_err(|_| bad(&format!("no column `{name}`")))?;
            for (i, k) in keep.iter_mut().enumerate() {
                let pass = match col {
                    Col::Num(v) => {
                        let rhs: f64 = match value {
                            "true" => 1.0,
                            "false" => 0.0,
                            s => s.parse().map_err(|_| bad(&format!("`{value}` is not a number")))?,
                        };
                        v[i].is_some_and(|x| cmp(x.partial_cmp(&rhs), op))
                    }
                    Col::Str(v) => v[i].as_deref().is_some_and(|x| cmp(Some(x.cmp(value)), op)),
                };
                *k &= pass;
            }
        }
        Ok(self.filter_rows(&keep))
    }
}

fn cmp(o: Option<std::cmp::Ordering>, op: &str) -> bool {
    use std::cmp::Ordering::*;
    matches!((o, op), (Some(Equal), "==" | "<=" | ">=") | (Some(Less), "<" | "<=" | "!=") | (Some(Greater), ">" | ">=" | "!="))
}
