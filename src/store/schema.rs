//! Defines a result-row struct and its columnar (Parquet/CSV) schema from one declaration.
//!
//! `row_schema!` expands to the struct plus `to_dataframe` and `from_dataframe`, so the
//! column names, types and docs exist in exactly one place; `column_group!` declares a group
//! of columns that a row holds several times under different names (the raw and the
//! smoothed path's metrics).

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

/// A value that can be a CSV field: written as text, read back from text.
pub trait CsvValue: Sized {
    /// The field's text (empty for a null).
    fn csv(&self) -> String;
    /// The value of a field's text (`None`: the file has no such column). A missing or empty
    /// field is a null for an optional value and an error otherwise.
    fn parse(text: Option<&str>) -> Result<Self, String>;
}

macro_rules! display_csv {
    ($($t:ty),*) => {$(
        impl CsvValue for $t {
            fn csv(&self) -> String {
                self.to_string()
            }
            fn parse(text: Option<&str>) -> Result<Self, String> {
                let text = text.ok_or("no such column")?;
                text.parse().map_err(|e| format!("`{text}`: {e}"))
            }
        }
    )*};
}
display_csv!(u64, i64, f64, bool, String);

impl<T: CsvValue> CsvValue for Option<T> {
    fn csv(&self) -> String {
        self.as_ref().map(CsvValue::csv).unwrap_or_default()
    }
    fn parse(text: Option<&str>) -> Result<Self, String> {
        match text {
            None | Some("") => Ok(None),
            Some(t) => T::parse(Some(t)).map(Some),
        }
    }
}

/// The text of column `name` in a CSV record, by header (`None`: no such column).
pub fn csv_field<'r>(name: &str, headers: &csv::StringRecord, record: &'r csv::StringRecord) -> Option<&'r str> {
    headers.iter().position(|h| h == name).and_then(|i| record.get(i))
}

/// One field of a row struct: a value, which is one column named after the field, or a
/// [`column_group!`](crate::column_group), which is several columns with names of its own.
/// [`row_schema!`] goes through this trait for every field, so a group sits in a row like
/// any other field.
pub trait Field: Sized + Clone {
    /// Appends the field's column names (`name`: the field's name).
    fn names(name: &'static str, out: &mut Vec<&'static str>);
    /// Appends the field's column docs (`lines`: the field's doc comment; a group has its own).
    fn docs(name: &'static str, lines: &[&str], out: &mut Vec<ColumnDoc>);
    /// Appends the field's columns over `values`.
    fn columns(name: &'static str, values: Vec<Self>, out: &mut Vec<Column>);
    /// Reads the field of every row of `df`.
    fn extract(name: &'static str, df: &DataFrame) -> PolarsResult<Vec<Self>>;
    /// Appends the field's CSV texts.
    fn csv_fields(&self, out: &mut Vec<String>);
    /// Reads the field from a CSV record by header.
    fn parse_csv(name: &'static str, headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String>;
}

impl<T: ColumnValue + CsvValue> Field for T {
    fn names(name: &'static str, out: &mut Vec<&'static str>) {
        out.push(name);
    }
    fn docs(name: &'static str, lines: &[&str], out: &mut Vec<ColumnDoc>) {
        out.push(ColumnDoc::new(name, T::type_name(), lines));
    }
    fn columns(name: &'static str, values: Vec<Self>, out: &mut Vec<Column>) {
        out.push(T::column(name, values));
    }
    fn extract(name: &'static str, df: &DataFrame) -> PolarsResult<Vec<Self>> {
        match df.column(name) {
            Ok(c) => <T as ColumnValue>::extract(c),
            Err(e) => T::absent(df.height()).ok_or(e),
        }
    }
    fn csv_fields(&self, out: &mut Vec<String>) {
        out.push(self.csv());
    }
    fn parse_csv(name: &'static str, headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String> {
        T::parse(csv_field(name, headers, record)).map_err(|e| format!("column `{name}`: {e}"))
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
    fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String>;
}

/// Declares a row struct whose fields are its columns, in order, and implements
/// [`Columns`] for it. A field is a value (one column, named after the field, documented
/// by its `///` lines) or a [`column_group!`](crate::column_group) (its own columns).
#[macro_export]
macro_rules! row_schema {
    ($(#[$m:meta])* pub struct $name:ident { $( $(#[doc = $d:literal])* pub $f:ident : $t:ty ),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq)]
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
            #[allow(unused_mut)]
            fn names() -> Vec<&'static str> {
                let mut out = Vec::new();
                $( <$t as $crate::store::schema::Field>::names(stringify!($f), &mut out); )*
                out
            }

            #[allow(unused_mut)]
            fn docs() -> Vec<$crate::store::schema::ColumnDoc> {
                let mut out = Vec::new();
                $( <$t as $crate::store::schema::Field>::docs(stringify!($f), &[$($d),*], &mut out); )*
                out
            }

            #[allow(unused_variables, unused_mut)]
            fn columns<'a>(rows: impl Iterator<Item = &'a Self> + Clone) -> Vec<polars::prelude::Column> {
                let mut out = Vec::new();
                $( <$t as $crate::store::schema::Field>::columns(stringify!($f), rows.clone().map(|r| r.$f.clone()).collect(), &mut out); )*
                out
            }

            #[allow(unused_variables, unused_mut)]
            fn from_frame(df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<Self>> {
                $( let mut $f = <$t as $crate::store::schema::Field>::extract(stringify!($f), df)?.into_iter(); )*
                let mut out = Vec::with_capacity(df.height());
                let short = || polars::prelude::PolarsError::ShapeMismatch("a column is shorter than the frame".into());
                for _ in 0..df.height() {
                    out.push(Self { $( $f: $f.next().ok_or_else(short)? ),* });
                }
                Ok(out)
            }

            #[allow(unused_variables)]
            fn csv_fields(&self, out: &mut Vec<String>) {
                $( $crate::store::schema::Field::csv_fields(&self.$f, out); )*
            }

            #[allow(unused_variables)]
            fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String> {
                Ok(Self { $( $f: <$t as $crate::store::schema::Field>::parse_csv(stringify!($f), headers, record)? ),* })
            }
        }
    };
}

/// Which column names a [`column_group!`](crate::column_group) is written under: one of
/// the name lists of its declaration.
pub trait Names: std::fmt::Debug + Clone + Copy + PartialEq + Default + Send + Sync + 'static {
    /// The name list's position in the declaration, from 0.
    const INDEX: usize;
    /// The word the group's docs use for these columns (`raw`, `smoothed`): it replaces
    /// `{path}` in a field's doc comment, and `{Path}` capitalised.
    const WORD: &'static str;
}

/// The raw path's column names: the first list of a [`column_group!`](crate::column_group).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Raw;

impl Names for Raw {
    const INDEX: usize = 0;
    const WORD: &'static str = "raw";
}

/// The smoothed path's column names: the second list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Smoothed;

impl Names for Smoothed {
    const INDEX: usize = 1;
    const WORD: &'static str = "smoothed";
}

/// A group field's doc comment under names `N`: `{path}` → `N::WORD`, `{Path}` → it capitalised.
pub fn group_doc<N: Names>(name: &'static str, ty: String, lines: &[&str]) -> ColumnDoc {
    let mut cap = N::WORD.chars();
    let upper: String = cap.next().map(|c| c.to_uppercase().chain(cap).collect()).unwrap_or_default();
    let mut d = ColumnDoc::new(name, ty, lines);
    d.doc = d.doc.replace("{path}", N::WORD).replace("{Path}", &upper);
    d
}

/// A group field's column name under name list `N` (its `[...]` names), `None` for `_`.
#[doc(hidden)]
#[macro_export]
macro_rules! __group_column {
    ($n:ident; $($col:tt),+) => {
        (&[$($crate::__column_name!($col)),+] as &[Option<&'static str>])[<$n as $crate::store::schema::Names>::INDEX]
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __column_name {
    (_) => {
        None
    };
    ($n:ident) => {
        Some(stringify!($n))
    };
}

/// Declares a group of columns filled from one value (e.g. a path's
/// [`PathMetrics`](crate::metrics::PathMetrics)), written several times in a row under
/// different names: the raw and the smoothed path's metrics come from one declaration.
///
/// ```text
/// reachgrasp::column_group! {
///     /// One path's metrics as columns.
///     pub struct PathColumns from PathMetrics {
///         /// Vertices of the {path} path.
///         vertices: u64 => [vertices_raw, vertices_smoothed],
///         /// Line of sight start→goal (written once, with the smoothed path).
///         los_deg: f64 => [_, los_deg],
///     }
/// }
/// ```
///
/// Each field lists one column name per name list, in the lists' order (`_`: not written
/// under that list): [`Raw`] is the first list, [`Smoothed`] the second (a group with other
/// lists declares its own [`Names`] types). The group is `PathColumns<Raw>` or
/// `PathColumns<Smoothed>` in a
/// [`row_schema!`](crate::row_schema) row; every field is an `Option` (null without a
/// value, and always null where its list writes no column); `of(Option<&Source>)` fills it
/// from the source's fields of the same names.
#[macro_export]
macro_rules! column_group {
    (
        $(#[$m:meta])*
        pub struct $name:ident from $src:ty {
            $( $(#[doc = $d:literal])* $f:ident : $t:ty => [$($col:tt),+ $(,)?] ),* $(,)?
        }
    ) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $name<N> {
            $( $(#[doc = $d])* pub $f: Option<$t>, )*
            names: std::marker::PhantomData<N>,
        }


        #[allow(dead_code)]
        impl<N: $crate::store::schema::Names> $name<N> {
            /// The group filled from `source` (all null without one), every field its list
            /// writes no column for left null.
            pub fn of(source: Option<&$src>) -> Self {
                Self {
                    $( $f: if $crate::__group_column!(N; $($col),+).is_some() {
                        source.map(|s| s.$f.clone())
                    } else {
                        None
                    }, )*
                    names: std::marker::PhantomData,
                }
            }
        }

        impl<N: $crate::store::schema::Names> Default for $name<N> {
            fn default() -> Self {
                Self::of(None)
            }
        }

        impl<N: $crate::store::schema::Names> $crate::store::schema::Field for $name<N> {
            fn names(_: &'static str, out: &mut Vec<&'static str>) {
                $( if let Some(c) = $crate::__group_column!(N; $($col),+) { out.push(c); } )*
            }

            #[allow(unused_imports)]
            fn docs(_: &'static str, _: &[&str], out: &mut Vec<$crate::store::schema::ColumnDoc>) {
                use $crate::store::schema::ColumnValue;
                $( if let Some(c) = $crate::__group_column!(N; $($col),+) {
                    out.push($crate::store::schema::group_doc::<N>(c, <Option<$t> as ColumnValue>::type_name(), &[$($d),*]));
                } )*
            }

            #[allow(unused_imports)]
            fn columns(_: &'static str, values: Vec<Self>, out: &mut Vec<polars::prelude::Column>) {
                use $crate::store::schema::ColumnValue;
                $( if let Some(c) = $crate::__group_column!(N; $($col),+) {
                    out.push(<Option<$t> as ColumnValue>::column(c, values.iter().map(|v| v.$f.clone()).collect()));
                } )*
            }

            fn extract(_: &'static str, df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<Self>> {
                $( let $f: Vec<Option<$t>> = match $crate::__group_column!(N; $($col),+) {
                    Some(c) => <Option<$t> as $crate::store::schema::Field>::extract(c, df)?,
                    None => vec![None; df.height()],
                }; )*
                Ok((0..df.height()).map(|i| Self { $( $f: $f[i].clone(), )* names: std::marker::PhantomData }).collect())
            }

            fn csv_fields(&self, out: &mut Vec<String>) {
                $( if $crate::__group_column!(N; $($col),+).is_some() {
                    $crate::store::schema::Field::csv_fields(&self.$f, out);
                } )*
            }

            fn parse_csv(_: &'static str, headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String> {
                Ok(Self {
                    $( $f: match $crate::__group_column!(N; $($col),+) {
                        Some(c) => <Option<$t> as $crate::store::schema::Field>::parse_csv(c, headers, record)?,
                        None => None,
                    }, )*
                    names: std::marker::PhantomData,
                })
            }
        }
    };
}

/// Rows of any [`Columns`] group → a DataFrame with one typed column per field.
pub fn to_frame<C: Columns>(rows: &[C]) -> PolarsResult<DataFrame> {
    DataFrame::new(rows.len(), C::columns(rows.iter()))
}
