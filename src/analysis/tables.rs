//! Result tables laid out as the thesis prints them, rendered to Markdown and CSV, plus the
//! descriptive statistics (mean, SD, N by group) of Tables 4–7.

use std::collections::BTreeMap;

use serde::Serialize;

use super::fit::stars;
use super::frame::{Col, Frame};
use super::glm::Coef;
use super::lm::{AnovaRow, Emm};
use crate::base::InputError;

/// A titled table of strings.
#[derive(Debug, Clone, Serialize)]
pub struct Table {
    /// File stem, e.g. `table_13`.
    pub name: String,
    /// Heading, e.g. "Table 13 - GLM for planning time".
    pub title: String,
    /// Column headings.
    pub header: Vec<String>,
    /// Cells.
    pub rows: Vec<Vec<String>>,
    /// Lines printed under the table.
    pub notes: Vec<String>,
}

/// The significance legend the thesis prints under every table.
pub const STARS_NOTE: &str = "*** p<0.001 ** p<0.01 * p<0.05";

impl Table {
    /// Markdown with a heading.
    pub fn markdown(&self) -> String {
        let mut s = format!("### {}\n\n{}", self.title, self.markdown_table());
        for n in &self.notes {
            s += &format!("\n{n}\n");
        }
        s
    }

    /// The header and rows alone as a Markdown table, `|` in cells escaped (labels such as
    /// `IKBiRRT|Bounded` would otherwise split a cell).
    pub fn markdown_table(&self) -> String {
        let row = |cells: &[String]| format!("| {} |\n", cells.iter().map(|c| c.replace('|', "\\|")).collect::<Vec<_>>().join(" | "));
        let mut s = row(&self.header);
        s += &format!("|{}|\n", self.header.iter().map(|_| " --- ").collect::<Vec<_>>().join("|"));
        for r in &self.rows {
            s += &row(r);
        }
        s
    }

    /// CSV (header row, then cells).
    pub fn csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record(&self.header);
        for r in &self.rows {
            let _ = w.write_record(r);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }
}

/// Three decimals, or three significant digits in scientific notation for small magnitudes
/// (planning times in seconds, sums of squares of them), so no value prints as 0.000.
fn f3(x: f64) -> String {
    if x != 0.0 && x.abs() < 0.01 {
        format!("{x:.3e}")
    } else {
        format!("{x:.3}")
    }
}

/// A coefficient table: `Coef. (SE)` with stars, then the 95 % CI (as ratios on log/logit links).
pub fn coefficient_table(name: &str, title: &str, coefs: &[Coef], ratio: bool, extra_notes: Vec<String>) -> Table {
    let (lo, hi) = if ratio { ("95% CI lower (ratio)", "95% CI upper (ratio)") } else { ("95% CI lower", "95% CI upper") };
    let mut header = vec!["Fixed Effects".to_string(), "Coef. (Standard Error)".to_string()];
    if ratio {
        header.push("exp(Coef.)".into());
    }
    header.extend([lo.to_string(), hi.to_string(), "p".to_string()]);
    let rows = coefs
        .iter()
        .map(|c| {
            let mut r = vec![c.term.clone(), format!("{} ({}){}", f3(c.estimate), f3(c.std_error), stars(c.p_value))];
            if ratio {
                r.push(f3(c.estimate.exp()));
                r.extend([f3(c.ci_low.exp()), f3(c.ci_high.exp())]);
            } else {
                r.extend([f3(c.ci_low), f3(c.ci_high)]);
            }
            r.push(format!("{:.3e}", c.p_value));
            r
        })
        .collect();
    let mut notes = vec![STARS_NOTE.to_string()];
    notes.extend(extra_notes);
    Table { name: name.into(), title: title.into(), header, rows, notes }
}

/// A Type III ANOVA table in SPSS's "Tests of Between-Subjects Effects" layout.
pub fn anova_table(name: &str, title: &str, rows: &[AnovaRow]) -> Table {
    let header = ["Source", "Type III Sum of Squares", "df", "Mean Square", "F", "p"].map(String::from).to_vec();
    let order = |r: &AnovaRow| match r.source.as_str() {
        "Corrected Model" => 0,
        "(Intercept)" => 1,
        "Error" => 3,
        "Total" => 4,
        "Corrected Total" => 5,
        _ => 2,
    };
    let mut sorted: Vec<&AnovaRow> = rows.iter().collect();
    sorted.sort_by_key(|r| order(r));
    let rows = sorted
        .iter()
        .map(|r| {
            let label = if r.source == "(Intercept)" { "Intercept".to_string() } else { r.source.replace(':', " * ") };
            vec![
                label,
                f3(r.sum_sq),
                r.df.to_string(),
                if r.mean_sq.is_finite() { f3(r.mean_sq) } else { String::new() },
                r.f.map_or(String::new(), |f| format!("{}{}", f3(f), stars(r.p_value.unwrap_or(1.0)))),
                r.p_value.map_or(String::new(), |p| format!("{p:.3e}")),
            ]
        })
        .collect();
    Table { name: name.into(), title: title.into(), header, rows, notes: vec![STARS_NOTE.into()] }
}

/// Estimated marginal means (Tables 8–9).
pub fn emm_table(name: &str, title: &str, emms: &[Emm]) -> Table {
    let mut header: Vec<String> = emms.first().map(|e| e.cell.iter().map(|(f, _)| f.clone()).collect()).unwrap_or_default();
    header.extend(["Mean", "Std. Error", "95% CI Lower Bound", "95% CI Upper Bound"].map(String::from));
    let rows = emms
        .iter()
        .map(|e| {
            let mut r: Vec<String> = e.cell.iter().map(|(_, l)| l.clone()).collect();
            r.extend([e.mean, e.std_error, e.ci_low, e.ci_high].map(f3));
            r
        })
        .collect();
    Table { name: name.into(), title: title.into(), header, rows, notes: vec![] }
}

/// One row of a descriptive table: the group's levels, mean, N and SD.
pub type DescriptiveRow = (Vec<String>, f64, usize, f64);

/// Mean, N and SD of `response` by the groups of `by` (in level order), plus a Total row per
/// combination of all but the last grouping column when there are two or more.
pub fn descriptives(frame: &Frame, response: &str, by: &[String]) -> Result<Vec<DescriptiveRow>, InputError> {
    let y = match frame.col(response)? {
        Col::Num(v) => v.clone(),
        Col::Str(_) => return Err(InputError::new(&frame.source, response, "descriptives need a numeric column")),
    };
    let cols: Vec<&Col> = by.iter().map(|b| frame.col(b)).collect::<Result<_, _>>()?;
    let mut groups: BTreeMap<Vec<String>, Vec<f64>> = BTreeMap::new();
    for (i, yi) in y.iter().enumerate() {
        let (Some(v), Some(key)) = (*yi, cols.iter().map(|c| c.label(i)).collect::<Option<Vec<_>>>()) else { continue };
        groups.entry(key).or_default().push(v);
    }
    let stat = |v: &[f64]| {
        let n = v.len();
        let m = v.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 { (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
        (m, n, sd)
    };
    // Rows in level order; after each run of rows sharing all but the last key, a Total row
    // over that run (as SPSS prints "Total" per combination).
    let mut out = Vec::new();
    let keys: Vec<Vec<String>> = groups.keys().cloned().collect();
    let mut i = 0;
    while i < keys.len() {
        let prefix = &keys[i][..keys[i].len() - 1];
        let mut all = Vec::new();
        while i < keys.len() && keys[i][..keys[i].len() - 1] == *prefix {
            let v = &groups[&keys[i]];
            let (m, n, sd) = stat(v);
            out.push((keys[i].clone(), m, n, sd));
            all.extend_from_slice(v);
            i += 1;
        }
        if by.len() > 1 {
            let (m, n, sd) = stat(&all);
            let mut key = prefix.to_vec();
            key.push("Total".to_string());
            out.push((key, m, n, sd));
        }
    }
    Ok(out)
}

/// Renders descriptives as a table.
pub fn descriptive_table(name: &str, title: &str, by: &[String], rows: &[(Vec<String>, f64, usize, f64)]) -> Table {
    let mut header: Vec<String> = by.to_vec();
    header.extend(["Mean", "N", "Std. Deviation"].map(String::from));
    let rows = rows
        .iter()
        .map(|(k, m, n, sd)| {
            let mut r = k.clone();
            r.extend([f3(*m), n.to_string(), f3(*sd)]);
            r
        })
        .collect();
    Table { name: name.into(), title: title.into(), header, rows, notes: vec![] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_cells_keep_their_pipes() {
        let t = Table {
            name: "t".into(),
            title: "T".into(),
            header: vec!["a".into(), "b".into()],
            rows: vec![vec!["IKBiRRT|Bounded".into(), "7.2 %".into()]],
            notes: vec!["n".into()],
        };
        assert_eq!(t.markdown_table(), "| a | b |\n| --- | --- |\n| IKBiRRT\\|Bounded | 7.2 % |\n");
        assert_eq!(t.markdown(), "### T\n\n| a | b |\n| --- | --- |\n| IKBiRRT\\|Bounded | 7.2 % |\n\nn\n");
    }
}
