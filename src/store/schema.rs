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
}

fn missing(name: &str) -> PolarsError {
    PolarsError::ComputeError(format!("column `{name}` has a null where a value is required").into())
}

macro_rules! plain_column {
    ($t:ty, $acc:ident) => {
        impl ColumnValue for $t {
            fn column(name: &str, values: Vec<Self>) -> Column {
                Column::new(name.into(), values)
            }
            fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
                c.$acc()?.iter().map(|v| v.ok_or_else(|| missing(c.name()))).collect()
            }
        }
        impl ColumnValue for Option<$t> {
            fn column(name: &str, values: Vec<Self>) -> Column {
                Column::new(name.into(), values)
            }
            fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
                Ok(c.$acc()?.iter().collect())
            }
        }
    };
}
plain_column!(u64, u64);
plain_column!(i64, i64);
plain_column!(f64, f64);
plain_column!(bool, bool);

impl ColumnValue for String {
    fn column(name: &str, values: Vec<Self>) -> Column {
        Column::new(name.into(), values)
    }
    fn extract(c: &Column) -> PolarsResult<Vec<Self>> {
        c.str()?.iter().map(|v| v.map(str::to_string).ok_or_else(|| missing(c.name()))).collect()
    }
}

/// Declares a row struct whose fields are its columns, in order.
#[macro_export]
macro_rules! row_schema {
    ($(#[$m:meta])* pub struct $name:ident { $( $(#[doc = $d:literal])* pub $f:ident : $t:ty ),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $name { $( $(#[doc = $d])* pub $f: $t ),* }

        impl $name {
            /// Column names, in file order.
            pub const COLUMNS: &'static [&'static str] = &[$(stringify!($f)),*];

            /// Rows → a DataFrame with one typed column per field.
            pub fn to_dataframe(rows: &[Self]) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
                use $crate::store::schema::ColumnValue;
                let cols = vec![$(
                    <$t as ColumnValue>::column(stringify!($f), rows.iter().map(|r| r.$f.clone()).collect())
                ),*];
                polars::prelude::DataFrame::new(rows.len(), cols)
            }

            /// A DataFrame with these columns → rows (the round trip of `to_dataframe`).
            pub fn from_dataframe(df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<Self>> {
                use $crate::store::schema::ColumnValue;
                $( let mut $f = <$t as ColumnValue>::extract(df.column(stringify!($f))?)?.into_iter(); )*
                let mut out = Vec::with_capacity(df.height());
                for _ in 0..df.height() {
                    out.push(Self { $( $f: $f.next().expect("column length equals frame height") ),* });
                }
                Ok(out)
            }
        }
    };
}
