//! Result storage: typed row schemas written to Parquet (with key-value metadata) or CSV.
//!
//! Every file is written under a temporary name in its destination folder and renamed when
//! complete, so a crash or a bad-input exit never leaves a partial file behind.

pub mod rows;
pub mod schema;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use polars::prelude::*;
use serde::{Deserialize, Serialize};

pub use rows::{PathRow, ReachRow, RunRow};

/// Output format of the runner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Apache Parquet (typed columns, metadata in the file).
    Parquet,
    /// Comma-separated values (metadata in a `.meta.json` beside the file).
    Csv,
}

impl Format {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Parquet => "parquet",
            Self::Csv => "csv",
        }
    }
}

/// Writes `path` atomically: `write` fills a temporary file in the same folder, which is
/// renamed over `path` only when `write` succeeds, and removed otherwise.
pub fn write_atomically(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> anyhow::Result<()>) -> anyhow::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    // Unique per process and call, so two writers of one file (threads of one process
    // included) never share a temporary; the last rename wins with a complete file.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp: PathBuf = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let result = (|| {
        let f = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut w = BufWriter::new(f);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        Ok::<_, anyhow::Error>(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display())),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes a DataFrame as Parquet with file-level key-value metadata, atomically.
pub fn write_parquet(path: &Path, df: &mut DataFrame, metadata: &BTreeMap<String, String>) -> anyhow::Result<()> {
    let kv = KeyValueMetadata::from_static(metadata.iter().map(|(k, v)| (k.clone(), v.clone())).collect());
    write_atomically(path, |w| {
        ParquetWriter::new(w).with_key_value_metadata(Some(kv)).finish(df)?;
        Ok(())
    })
}

/// Writes serde rows as CSV, atomically.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        for r in rows {
            c.serialize(r)?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Reads a whole Parquet file.
pub fn read_parquet(path: &Path) -> anyhow::Result<DataFrame> {
    let f = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    Ok(ParquetReader::new(f).finish()?)
}

/// Reads a Parquet file's key-value metadata.
pub fn read_parquet_metadata(path: &Path) -> anyhow::Result<BTreeMap<String, String>> {
    let f = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut r = ParquetReader::new(f);
    let md = r.get_metadata()?;
    Ok(md
        .key_value_metadata()
        .iter()
        .flatten()
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect())
}
