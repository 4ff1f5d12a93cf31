//! Result storage: typed row schemas written to Parquet (with key-value metadata) or CSV.
//!
//! Every file is written under a temporary name in its destination folder and renamed when
//! complete, so a crash or a bad-input exit never leaves a partial file behind.

pub mod compare;
pub mod models;
pub mod ompl_log;
pub mod rows;
pub mod schema;

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use polars::prelude::*;
use serde::{Deserialize, Serialize};

use crate::base::{write_atomically, IoContext, Result};

pub use rows::{CoreRow, PathColumns, PathRow, ProgressRow, Row};
pub use schema::{Columns, Raw, Smoothed};

/// Output format of the runner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Apache Parquet (typed columns, metadata in the file).
    Parquet,
    /// Comma-separated values (metadata in a `.meta.json` beside the file).
    Csv,
}

crate::from_str_by_serde!(Format);

impl Format {
    /// Every format, for flag parsers.
    pub const ALL: [Format; 2] = [Format::Parquet, Format::Csv];

    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Parquet => "parquet",
            Self::Csv => "csv",
        }
    }
}

/// Writes a DataFrame as Parquet with file-level key-value metadata, atomically.
pub fn write_parquet(path: &Path, df: &mut DataFrame, metadata: &BTreeMap<String, String>) -> Result<()> {
    let kv = KeyValueMetadata::from_static(metadata.iter().map(|(k, v)| (k.clone(), v.clone())).collect());
    write_atomically(path, |w| {
        ParquetWriter::new(w).with_key_value_metadata(Some(kv)).finish(df)?;
        Ok(())
    })
}

/// Writes a DataFrame as Parquet in row groups of at most `rows` rows (no metadata),
/// atomically: a file read back in slices ([`read_parquet_slice`]) decodes only the groups a
/// slice touches.
pub fn write_parquet_grouped(path: &Path, df: &mut DataFrame, rows: usize) -> Result<()> {
    write_atomically(path, |w| {
        ParquetWriter::new(w).with_row_group_size(Some(rows.max(1))).finish(df)?;
        Ok(())
    })
}

/// Reads rows `offset .. offset + len` of a Parquet file, only `columns` if given.
pub fn read_parquet_slice(path: &Path, columns: Option<&[&str]>, slice: Option<(usize, usize)>) -> Result<DataFrame> {
    let f = File::open(path).at(path)?;
    let columns = columns.map(|c| c.iter().map(|s| s.to_string()).collect());
    Ok(ParquetReader::new(f).with_columns(columns).with_slice(slice).finish()?)
}

/// Writes a Parquet file with file-level key-value metadata from batches of rows of the
/// schema of `empty`, atomically: `produce` is handed a sink and calls it once per batch, so
/// the file is written without ever holding all of it.
pub fn write_parquet_batches(
    path: &Path,
    empty: &DataFrame,
    metadata: &BTreeMap<String, String>,
    produce: impl FnOnce(&mut dyn FnMut(DataFrame) -> Result<()>) -> Result<()>,
) -> Result<()> {
    let kv = KeyValueMetadata::from_static(metadata.iter().map(|(k, v)| (k.clone(), v.clone())).collect());
    write_atomically(path, |w| {
        let mut writer = ParquetWriter::new(w).with_key_value_metadata(Some(kv)).batched(empty.schema())?;
        produce(&mut |mut df: DataFrame| {
            df.rechunk_mut();
            Ok(writer.write_batch(&df)?)
        })?;
        writer.finish()?;
        Ok(())
    })
}

/// Writes serde rows as CSV, atomically.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    write_atomically(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        for r in rows {
            c.serialize(r)?;
        }
        c.flush().at(path)?;
        Ok(())
    })
}

/// Writes CSV records (the first is the header), atomically.
pub fn write_records(path: &Path, records: &[Vec<String>]) -> Result<()> {
    write_atomically(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        for r in records {
            c.write_record(r)?;
        }
        c.flush().at(path)?;
        Ok(())
    })
}

/// Reads a whole Parquet file.
pub fn read_parquet(path: &Path) -> Result<DataFrame> {
    let f = File::open(path).at(path)?;
    Ok(ParquetReader::new(f).finish()?)
}

/// Reads a results table in the format its extension names: Parquet, or CSV as the runner
/// writes it (a header, `true`/`false`, empty cells for missing values), each CSV column
/// typed as the narrowest of integer, float, boolean and text that holds every value.
/// (polars reads CSV only with its `csv` feature, which would rebuild it with a larger
/// feature set for the two commands that need this; the `csv` crate is already built.)
pub fn read_table(path: &Path) -> Result<DataFrame> {
    if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        return read_parquet(path);
    }
    let bad = |e: String| crate::base::InputError::new(path, "file", format!("not a readable CSV file: {e}"));
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let names: Vec<String> = r.headers().map_err(|e| bad(e.to_string()))?.iter().map(str::to_string).collect();
    let mut cells: Vec<Vec<Option<String>>> = vec![Vec::new(); names.len()];
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        for (i, col) in cells.iter_mut().enumerate() {
            col.push(rec.get(i).filter(|v| !v.is_empty()).map(str::to_string));
        }
    }
    let height = cells.first().map_or(0, Vec::len);
    let columns: Vec<Column> = names.iter().zip(cells).map(|(n, v)| typed_column(n, &v)).collect();
    Ok(DataFrame::new(height, columns)?)
}

/// A CSV column as the narrowest type that parses every present value.
fn typed_column(name: &str, v: &[Option<String>]) -> Column {
    fn all<T>(v: &[Option<String>], f: impl Fn(&str) -> Option<T>) -> Option<Vec<Option<T>>> {
        v.iter().map(|x| x.as_deref().map_or(Some(None), |s| f(s).map(Some))).collect()
    }
    let name = PlSmallStr::from(name);
    if let Some(x) = all(v, |s| s.parse::<i64>().ok()) {
        Column::new(name, x)
    } else if let Some(x) = all(v, |s| s.parse::<f64>().ok()) {
        Column::new(name, x)
    } else if let Some(x) = all(v, |s| s.parse::<bool>().ok()) {
        Column::new(name, x)
    } else {
        Column::new(name, v.to_vec())
    }
}

/// The metadata of a results table: a Parquet file's key-value metadata, or the
/// `<stem>.meta.json` the runner writes beside a CSV file (empty when there is none).
pub fn read_table_metadata(path: &Path) -> Result<BTreeMap<String, String>> {
    if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        return read_parquet_metadata(path);
    }
    let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let m = path.with_file_name(format!("{stem}.meta.json"));
    Ok(std::fs::read_to_string(&m).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_default())
}

/// Reads a Parquet file's key-value metadata.
pub fn read_parquet_metadata(path: &Path) -> Result<BTreeMap<String, String>> {
    let f = File::open(path).at(path)?;
    let mut r = ParquetReader::new(f);
    let md = r.get_metadata()?;
    Ok(md.key_value_metadata().iter().flatten().map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default())).collect())
}
