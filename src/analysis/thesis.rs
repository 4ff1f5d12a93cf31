//! The thesis's Tables 1–19 as data (`experiments/thesis/`): one CSV per table, transcribed
//! cell for cell (`transcribe.py` beside them), indexed by `tables.toml` with the section and
//! text line each comes from. Cells read as the thesis prints them; [`Coef::parse`] and
//! [`number`] turn the printed forms into numbers.

use std::path::Path;

use serde::Deserialize;

use crate::base::{InputError, Result};

/// One entry of `tables.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableEntry {
    /// The thesis's table number.
    pub number: u32,
    /// Its caption.
    pub title: String,
    /// Where it stands in the thesis.
    pub section: String,
    /// The caption's line in the thesis text.
    pub line: u32,
    /// Our study that reproduces it.
    pub study: String,
    /// Rows in the CSV.
    pub rows: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Index {
    tables: Vec<TableEntry>,
}

/// A table: its index entry and its cells.
#[derive(Debug, Clone)]
pub struct ThesisTable {
    /// Index entry.
    pub entry: TableEntry,
    /// Rows of cells as printed.
    pub cells: Vec<Vec<String>>,
}

/// A printed coefficient: `-5.116 (0.416)***` is the estimate, its standard error and its
/// significance stars (`* **` as the thesis sometimes prints it counts as `***`).
#[derive(Debug, Clone, PartialEq)]
pub struct Coef {
    /// Estimate.
    pub estimate: f64,
    /// Standard error, when printed.
    pub se: Option<f64>,
    /// Number of stars (0: not significant at 5 %).
    pub stars: usize,
}

impl Coef {
    /// Parses a printed coefficient; `None` when the cell is not one.
    pub fn parse(cell: &str) -> Option<Self> {
        let (head, rest) = cell.split_once('(').map_or((cell, ""), |(h, r)| (h, r));
        let estimate = number(head.trim())?;
        let (se, tail) = match rest.split_once(')') {
            Some((se, tail)) => (number(se.trim()), tail),
            None => (None, rest),
        };
        Some(Self { estimate, se, stars: tail.chars().filter(|c| *c == '*').count() })
    }
}

/// A printed number: `.93`, `-0.068`, `[0.006]` (brackets dropped), `433.3%` (the printed
/// number, 433.3, never divided by 100: Table 1's "percentages" are multipliers, an erratum
/// in `errata.toml`), `74.618 ***` (stars dropped); `None` for text.
pub fn number(cell: &str) -> Option<f64> {
    let t = cell.trim().trim_start_matches('[').trim_end_matches(|c: char| c == ']' || c == '*' || c == '%' || c.is_whitespace());
    let t = t.trim_end_matches(']');
    t.replace('\u{2212}', "-").parse().ok()
}

impl ThesisTable {
    /// The row whose first cell is `label` (trimmed, exact).
    pub fn row(&self, label: &str) -> Option<&[String]> {
        self.cells.iter().find(|r| r.first().is_some_and(|c| c.trim() == label)).map(|r| r.as_slice())
    }

    /// The coefficient printed in column 1 of row `label`.
    pub fn coef(&self, label: &str) -> Option<Coef> {
        self.row(label).and_then(|r| r.get(1)).and_then(|c| Coef::parse(c))
    }
}

/// An erratum of the thesis (`experiments/thesis/errata.toml`): a printed table that
/// contradicts itself or the text.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Erratum {
    /// The table.
    pub table: u32,
    /// Its caption's line in the thesis text.
    pub line: u32,
    /// What is printed.
    pub printed: String,
    /// How to read it.
    pub reading: String,
    /// Why.
    pub evidence: String,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ErrataFile {
    errata: Vec<Erratum>,
}

/// The errata of `dir` (`experiments/thesis/errata.toml`; none when the file is absent).
pub fn load_errata(dir: &Path) -> Result<Vec<Erratum>> {
    let path = dir.join("errata.toml");
    if !path.exists() {
        return Ok(Vec::new());
    }
    Ok(crate::base::read_toml::<ErrataFile>(&path, "errata file")?.errata)
}

/// Loads every table of `dir` (`experiments/thesis`), checking each against its index entry.
pub fn load_tables(dir: &Path) -> Result<Vec<ThesisTable>> {
    let index_path = dir.join("tables.toml");
    let index: Index = crate::base::read_toml(&index_path, "thesis table index")?;
    let mut out = Vec::new();
    for entry in index.tables {
        let path = dir.join(format!("table_{:02}.csv", entry.number));
        let mut rdr = csv::ReaderBuilder::new().has_headers(false).from_path(&path).map_err(|e| InputError::new(&path, "file", e.to_string()))?;
        let mut cells = Vec::new();
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| InputError::new(&path, format!("row {}", i + 1), e.to_string()))?;
            cells.push(rec.iter().map(str::to_string).collect::<Vec<_>>());
        }
        if cells.len() != entry.rows {
            return Err(InputError::new(&path, "rows", format!("has {} rows, tables.toml says {}", cells.len(), entry.rows)).into());
        }
        out.push(ThesisTable { entry, cells });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_forms_read_as_numbers() {
        assert_eq!(Coef::parse("-5.116 (0.416)***"), Some(Coef { estimate: -5.116, se: Some(0.416), stars: 3 }));
        assert_eq!(Coef::parse("3.264 (0.239)* **"), Some(Coef { estimate: 3.264, se: Some(0.239), stars: 3 }));
        assert_eq!(Coef::parse("-0.012 (0.029)"), Some(Coef { estimate: -0.012, se: Some(0.029), stars: 0 }));
        assert_eq!(Coef::parse("Intercept"), None);
        assert_eq!(number("[0.006]"), Some(0.006));
        assert_eq!(number("433.3%"), Some(433.3));
        assert_eq!(number(".93"), Some(0.93));
        assert_eq!(number("74.618 ***"), Some(74.618));
        assert_eq!(number("Lower Bound"), None);
    }
}
