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

/// Reads a Parquet file's key-value metadata.
pub fn read_parquet_metadata(path: &Path) -> Result<BTreeMap<String, String>> {
    let f = File::open(path).at(path)?;
    let mut r = ParquetReader::new(f);
    let md = r.get_metadata()?;
    Ok(md.key_value_metadata().iter().flatten().map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default())).collect())
}
