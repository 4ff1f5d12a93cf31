//! Design matrices from a [`Formula`] and a [`Frame`], coded as R codes them: treatment
//! contrasts (first level is the reference) or sum-to-zero contrasts (`contr.sum`, for
//! Type III ANOVA), columns named as R names them (`algorithmrrt-connect`,
//! `level2:algorithmrrt-connect`, `smoothing1`).

use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;

use nalgebra::{DMatrix, DVector};

use super::formula::Formula;
use super::frame::{Col, Frame};
use crate::base::InputError;

/// Factor coding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Contrasts {
    /// Indicator columns for every level but the reference (R's `contr.treatment`).
    Treatment,
    /// Sum-to-zero coding (R's `contr.sum`): level j → e_j, last level → −1.
    Sum,
}

crate::from_str_by_serde!(Contrasts);

/// How to read the variables: which numeric columns are factors and their reference levels.
#[derive(Debug, Clone, Default)]
pub struct Coding {
    /// Numeric columns to treat as factors (e.g. `level`).
    pub factors: BTreeSet<String>,
    /// Reference level per factor (moved to the front).
    pub reference: BTreeMap<String, String>,
}

/// A model's response, design matrix and bookkeeping.
#[derive(Debug, Clone)]
pub struct Design {
    /// Response.
    pub y: DVector<f64>,
    /// Fixed-effects design matrix (n × p).
    pub x: DMatrix<f64>,
    /// Column names.
    pub names: Vec<String>,
    /// Each term (`(Intercept)`, `a`, `a:b`) with its columns.
    pub terms: Vec<(String, Range<usize>)>,
    /// Group index of each row and the group labels, for a random intercept.
    pub groups: Option<(Vec<usize>, Vec<String>)>,
    /// Levels of every factor used, reference first.
    pub levels: BTreeMap<String, Vec<String>>,
    /// Numeric predictors used, with their means (for marginal means).
    pub covariate_means: BTreeMap<String, f64>,
}

enum Var {
    Factor { levels: Vec<String>, idx: Vec<usize> },
    Numeric(Vec<f64>),
}

/// The contrast-coded row of level `j` of a `k`-level factor: treatment coding gives the
/// indicators of levels 1..k (level 0 is the reference), sum coding e_j for j < k − 1 and
/// −1 everywhere for the last level. `None` averages the codes over all levels with equal
/// weights (emmeans' rule for factors outside the reference grid).
pub fn factor_code(k: usize, level: Option<usize>, contrasts: Contrasts) -> Vec<f64> {
    let one = |j: usize| -> Vec<f64> {
        match contrasts {
            Contrasts::Treatment => (1..k).map(|c| (c == j) as u8 as f64).collect(),
            Contrasts::Sum => (0..k - 1)
                .map(|c| {
                    if j == c {
                        1.0
                    } else if j == k - 1 {
                        -1.0
                    } else {
                        0.0
                    }
                })
                .collect(),
        }
    };
    match level {
        Some(j) => one(j),
        None => (0..k).map(one).fold(vec![0.0; k - 1], |a, b| a.iter().zip(&b).map(|(x, y)| x + y / k as f64).collect()),
    }
}

fn missing(frame: &Frame, col: &str) -> InputError {
    InputError::new(&frame.source, col, "has missing values (drop incomplete rows before building a design)")
}

fn levels_of(labels: &[String], numeric: bool, reference: Option<&String>) -> Vec<String> {
    let mut lv: Vec<String> = labels.iter().cloned().collect::<BTreeSet<_>>().into_iter().collect();
    if numeric {
        lv.sort_by(|a, b| a.parse::<f64>().unwrap_or(0.0).total_cmp(&b.parse::<f64>().unwrap_or(0.0)));
    }
    if let Some(r) = reference {
        if let Some(p) = lv.iter().position(|l| l == r) {
            let v = lv.remove(p);
            lv.insert(0, v);
        }
    }
    lv
}

impl Design {
    /// Builds the design of `formula` on `frame` (complete cases already taken).
    pub fn build(formula: &Formula, frame: &Frame, coding: &Coding, contrasts: Contrasts, field: &str) -> Result<Self, InputError> {
        let n = frame.len();
        let y = match frame.col(&formula.response)? {
            Col::Num(v) => DVector::from_vec(v.iter().map(|x| x.ok_or_else(|| missing(frame, &formula.response))).collect::<Result<Vec<_>, _>>()?),
            Col::Str(_) => return Err(InputError::new(&frame.source, &formula.response, "the response must be numeric (or boolean)")),
        };
        let mut vars: BTreeMap<String, Var> = BTreeMap::new();
        let mut levels = BTreeMap::new();
        let mut covariate_means = BTreeMap::new();
        for t in &formula.terms {
            for v in t {
                if vars.contains_key(v) {
                    continue;
                }
                let col = frame.col(v).map_err(|_| InputError::new(&frame.source, field, format!("unknown term `{v}`: no such column")))?;
                let var = match col {
                    Col::Num(x) if !coding.factors.contains(v) => {
                        let xs: Vec<f64> = x.iter().map(|a| a.ok_or_else(|| missing(frame, v))).collect::<Result<_, _>>()?;
                        covariate_means.insert(v.clone(), xs.iter().sum::<f64>() / n.max(1) as f64);
                        Var::Numeric(xs)
                    }
                    c => {
                        let labels: Vec<String> = (0..n).map(|i| c.label(i).ok_or_else(|| missing(frame, v))).collect::<Result<_, _>>()?;
                        let lv = levels_of(&labels, matches!(c, Col::Num(_)), coding.reference.get(v));
                        if lv.len() < 2 {
                            return Err(InputError::new(
                                &frame.source,
                                v,
                                format!("factor has {} level(s) after filtering; a factor needs at least 2", lv.len()),
                            ));
                        }
                        if let Some(r) = coding.reference.get(v) {
                            if !lv.contains(r) {
                                return Err(InputError::new(&frame.source, v, format!("reference level `{r}` does not occur")));
                            }
                        }
                        // Every label is one of the levels, by construction.
                        let idx = labels.iter().map(|l| lv.iter().position(|x| x == l).unwrap_or(0)).collect();
                        levels.insert(v.clone(), lv.clone());
                        Var::Factor { levels: lv, idx }
                    }
                };
                vars.insert(v.clone(), var);
            }
        }
        // Columns of each variable: (names, values per row).
        let var_cols = |name: &str| -> Vec<(String, Vec<f64>)> {
            match &vars[name] {
                Var::Numeric(x) => vec![(name.to_string(), x.clone())],
                Var::Factor { levels, idx } => {
                    let k = levels.len();
                    let codes: Vec<Vec<f64>> = (0..k).map(|j| factor_code(k, Some(j), contrasts)).collect();
                    (0..k - 1)
                        .map(|c| {
                            let name = match contrasts {
                                Contrasts::Treatment => format!("{name}{}", levels[c + 1]),
                                Contrasts::Sum => format!("{name}{}", c + 1),
                            };
                            (name, idx.iter().map(|&i| codes[i][c]).collect())
                        })
                        .collect()
                }
            }
        };
        let mut names = Vec::new();
        let mut cols: Vec<Vec<f64>> = Vec::new();
        let mut terms = Vec::new();
        if formula.intercept {
            names.push("(Intercept)".to_string());
            cols.push(vec![1.0; n]);
            terms.push(("(Intercept)".to_string(), 0..1));
        }
        for t in &formula.terms {
            let start = names.len();
            // R: the first variable varies fastest.
            let mut acc: Vec<(String, Vec<f64>)> = vec![(String::new(), vec![1.0; n])];
            for v in t {
                let vc = var_cols(v);
                let mut next = Vec::new();
                for (bn, bv) in &vc {
                    for (an, av) in &acc {
                        let name = if an.is_empty() { bn.clone() } else { format!("{an}:{bn}") };
                        next.push((name, av.iter().zip(bv).map(|(a, b)| a * b).collect()));
                    }
                }
                acc = next;
            }
            for (nm, v) in acc {
                names.push(nm);
                cols.push(v);
            }
            terms.push((t.join(":"), start..names.len()));
        }
        let x = DMatrix::from_fn(n, cols.len(), |i, j| cols[j][i]);
        let groups = match &formula.random_intercept {
            None => None,
            Some(g) => {
                let c = frame.col(g).map_err(|_| InputError::new(&frame.source, field, format!("unknown grouping variable `{g}`")))?;
                let labels: Vec<String> = (0..n).map(|i| c.label(i).ok_or_else(|| missing(frame, g))).collect::<Result<_, _>>()?;
                let lv = levels_of(&labels, matches!(c, Col::Num(_)), None);
                let idx = labels.iter().map(|l| lv.iter().position(|x| x == l).unwrap_or(0)).collect();
                Some((idx, lv))
            }
        };
        Ok(Self { y, x, names, terms, groups, levels, covariate_means })
    }
}
