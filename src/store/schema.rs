//! Defines a result-row struct and its columnar (Parquet/CSV) schema from one declaration.
//!
//! `row_schema!` expands to the struct (serde for CSV) plus `to_dataframe` and
//! `from_dataframe`, so the column names and types exist in exactly one place.

use polars::prelude::*;

/// A value type that can be a column: how to build it and how to read it back.
pub trait ColumnValue: Sized + Clone {
    /// Builds a column named `name` from `values`.
    fn column(name: &str, values: Vec<Self>) -> Column;
    /// Reads every value of column `c`; errors if the type does not match.
    fn extract(c: &Column) -> PolarsResult<Vec<Self>>;
    /// The column's type as the docs name it (`uint64`, `float64?` for a nullable one).
    fn type_name() -> String;
    /// The values of a column the file does not have: all null for an optional column (one
    /// added after the file was written), else none (reading fails naming the column).
    fn absent(_rows: usize) -> Option<Vec<Self>> {
        None
    }
}

fn missing(name: &str) -> PolarsError {
    PolarsError::ComputeError(format!("column `{name}` has a null where a value is required").into())
}

macro_rules! plain_column {
    ($t:ty, $acc:ident, $doc:literal) => {
        impl ColumnValue for $t {
            fn column(name: &str, values: Vec<Self>) -> Column {
                Column::new(name.into(), values)
            }
            fn type_name() -> String {
                $doc.into()
            }
            fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
                c.$acc()?.iter().map(|v| v.ok_or_else(|| missing(c.name()))).collect()
            }
        }
        impl ColumnValue for Option<$t> {
            fn column(name: &str, values: Vec<Self>) -> Column {
                Column::new(name.into(), values)
            }
            fn type_name() -> String {
                concat!($doc, "?").into()
            }
            fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
                Ok(c.$acc()?.iter().collect())
            }
            fn absent(rows: usize) -> Option<Vec<Self>> {
                Some(vec![None; rows])
            }
        }
    };
}
plain_column!(u64, u64, "uint64");
plain_column!(i64, i64, "int64");
plain_column!(f64, f64, "float64");
plain_column!(bool, bool, "bool");

impl ColumnValue for String {
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn type_name() -> String {
        "string".into()
    }
    fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
        c.str()?.iter().map(|v| v.map(str::to_string).ok_or_else(|| missing(c.name()))).collect()
    }
}

impl ColumnValue for Option<String> {
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn type_name() -> String {
        "string?".into()
    }
    fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
        Ok(c.str()?.iter().map(|v| v.map(str::to_string)).collect())
    }
    fn absent(rows: usize) -> Option<Vec<Self>> {
        Some(vec![None; rows])
    }
}

/// One column's documentation: what `docs/RESULTS.md` lists.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnDoc {
    /// Column name.
    pub name: &'static str,
    /// Type (`float64?` when nullable).
    pub ty: String,
    /// Meaning: the field's doc comment, on one line.
    pub doc: String,
}

impl ColumnDoc {
    /// The doc comment lines of a field joined on one line.
    pub fn new(name: &'static str, ty: String, lines: &[&str]) -> Self {
        Self { name, ty, doc: lines.iter().map(|l| l.trim()).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" ") }
    }
}

/// A Markdown table of columns: `| column | type | meaning |` (`|` in a cell escaped).
pub fn markdown_table(docs: &[ColumnDoc]) -> String {
    let mut out = String::from("| column | type | meaning |\n| --- | --- | --- |\n");
    for d in docs {
        out.push_str(&format!("| {} | {} | {} |\n", d.name, d.ty, d.doc.replace('|', "\\|")));
    }
    out
}

/// A value that can be a CSV field: written as text, read back by serde.
pub trait CsvValue {
    /// The field's text (empty for a null).
    fn csv(&self) -> String;
}

macro_rules! display_csv {
    ($($t:ty),*) => {$(
        impl CsvValue for $t {
            fn csv(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
display_csv!(u64, i64, f64, bool, String);

impl<T: CsvValue> CsvValue for Option<T> {
    fn csv(&self) -> String {
        self.as_ref().map(CsvValue::csv).unwrap_or_default()
    }
}

/// A group of columns: a row struct declared with [`row_schema!`](crate::row_schema), or a
/// composition of such groups (a study's [`Row`](crate::store::Row) is the shared core plus
/// its kind's columns).
pub trait Columns: Sized + Clone + Send + Sync {
    /// Column names, in file order.
    fn names() -> Vec<&'static str>;
    /// Each column's name, type and meaning (its field's doc comment), in file order: the
    /// column documentation is generated from them (`reachgrasp schema --markdown`).
    fn docs() -> Vec<ColumnDoc>;
    /// One typed column per field, over `rows`.
    fn columns<'a>(rows: impl Iterator<Item = &'a Self> + Clone) -> Vec<Column>
    where
        Self: 'a;
    /// Reads the group's columns of `df` back (other columns are ignored).
    fn from_frame(df: &DataFrame) -> PolarsResult<Vec<Self>>;
    /// The row's CSV fields, in column order.
    fn csv_fields(&self, out: &mut Vec<String>);
    /// Reads the group's fields from a CSV record by header name.
    fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> csv::Result<Self>;
}

/// Declares a row struct whose fields are its columns, in order, and implements
/// [`Columns`] for it.
#[macro_export]
macro_rules! row_schema {
    ($(#[$m:meta])* pub struct $name:ident { $( $(#[doc = $d:literal])* pub $f:ident : $t:ty ),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $name { $( $(#[doc = $d])* pub $f: $t ),* }

        impl $name {
            /// Rows → a DataFrame with one typed column per field.
            pub fn to_dataframe(rows: &[Self]) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
                polars::prelude::DataFrame::new(rows.len(), <Self as $crate::store::schema::Columns>::columns(rows.iter()))
            }

            /// A DataFrame with these columns → rows (the round trip of `to_dataframe`).
            pub fn from_dataframe(df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<Self>> {
                <Self as $crate::store::schema::Columns>::from_frame(df)
            }
        }

        $crate::row_columns! { for $name { $( $(#[doc = $d])* $f : $t ),* } }
    };
}

/// Implements [`Columns`] for a row struct declared elsewhere (the planning core's
/// `grasp::model::MapRow`, which cannot depend on polars): its fields, in column order.
#[macro_export]
macro_rules! row_columns {
    (for $ty:path { $( $(#[doc = $d:literal])* $f:ident : $t:ty ),* $(,)? }) => {
        impl $crate::store::schema::Columns for $ty {
            fn names() -> Vec<&'static str> {
                vec![$(stringify!($f)),*]
            }

            #[allow(unused_imports)]
            fn docs() -> Vec<$crate::store::schema::ColumnDoc> {
                use $crate::store::schema::ColumnValue;
                vec![$( $crate::store::schema::ColumnDoc::new(stringify!($f), <$t as ColumnValue>::type_name(), &[$($d),*]) ),*]
            }

            #[allow(unused_variables, unused_imports)]
            fn columns<'a>(rows: impl Iterator<Item = &'a Self> + Clone) -> Vec<polars::prelude::Column> {
                use $crate::store::schema::ColumnValue;
                vec![$(
                    <$t as ColumnValue>::column(stringify!($f), rows.clone().map(|r| r.$f.clone()).collect())
                ),*]
            }

            #[allow(unused_variables, unused_imports)]
            fn from_frame(df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<Self>> {
                use $crate::store::schema::ColumnValue;
                $( let mut $f = match df.column(stringify!($f)) {
                    Ok(c) => <$t as ColumnValue>::extract(c)?,
                    Err(e) => <$t as ColumnValue>::absent(df.height()).ok_or(e)?,
                }.into_iter(); )*
                let mut out = Vec::with_capacity(df.height());
                let short = || polars::prelude::PolarsError::ShapeMismatch("a column is shorter than the frame".into());
                for _ in 0..df.height() {
                    out.push(Self { $( $f: $f.next().ok_or_else(short)? ),* });
                }
                Ok(out)
            }

            #[allow(unused_variables, unused_imports)]
            fn csv_fields(&self, out: &mut Vec<String>) {
                use $crate::store::schema::CsvValue;
                $( out.push(self.$f.csv()); )*
            }

            fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> csv::Result<Self> {
                record.deserialize(Some(headers))
            }
        }
    };
}

/// Rows of any [`Columns`] group → a DataFrame with one typed column per field.
pub fn to_frame<C: Columns>(rows: &[C]) -> PolarsResult<DataFrame> {
    DataFrame::new(rows.len(), C::columns(rows.iter()))
}
