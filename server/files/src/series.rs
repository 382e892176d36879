//! series.csv: one row per sample of a run's time series. The columns are `t`, the scalars of
//! [`Scalars::FIELDS`] in their order, `residual` and `step`; integer columns are written
//! without exponent, the others in `{:e}` form. [`series_csv`] writes it, [`read_series`] reads
//! it back (for `GET /api/runs/{id}/series`).

use serde::Serialize;
use sim_core::{Scalars, SeriesRow};
use std::fmt::Write as _;

/// A column of series.csv.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    pub name: &'static str,
    /// Whether its values are whole numbers.
    pub integer: bool,
}

/// The columns of series.csv, in order.
pub fn series_columns() -> Vec<Column> {
    let float = |name| Column {
        name,
        integer: false,
    };
    let mut c = vec![float("t")];
    c.extend(Scalars::FIELDS.iter().map(|f| Column {
        name: f.name,
        integer: f.integer,
    }));
    c.push(float("residual"));
    c.push(Column {
        name: "step",
        integer: true,
    });
    c
}

/// The column names of series.csv, in order.
pub fn series_column_names() -> Vec<&'static str> {
    series_columns().iter().map(|c| c.name).collect()
}

/// series.csv text.
pub fn series_csv(rows: &[SeriesRow]) -> String {
    let mut s = series_column_names().join(",");
    s.push('\n');
    for r in rows {
        let _ = write!(s, "{:e}", r.t);
        for (f, v) in Scalars::FIELDS.iter().zip(r.scalars.values()) {
            let _ = if f.integer {
                write!(s, ",{v}")
            } else {
                write!(s, ",{v:e}")
            };
        }
        let _ = writeln!(s, ",{:e},{}", r.residual, r.step);
    }
    s
}

/// One value of series.csv as read back: integer columns as integers; a non-finite number
/// (a diverged run) serialises as JSON `null`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Cell {
    Integer(u64),
    Number(f64),
}

/// The rows of series.csv text, each cell typed by its column; an error names the row and
/// what is wrong (a header other than [`series_columns`], a row with too few cells, a cell
/// that is not a number of its column's kind).
pub fn read_series(text: &str) -> Result<Vec<Vec<Cell>>, String> {
    let columns = series_columns();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    if header != series_column_names() {
        return Err(format!("unexpected header {header:?}"));
    }
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns.len() {
            return Err(format!("row {}: {} cells", k + 1, cells.len()));
        }
        let row: Result<Vec<Cell>, String> = cells
            .iter()
            .zip(&columns)
            .map(|(c, col)| match col.integer {
                true => c
                    .parse::<u64>()
                    .map(Cell::Integer)
                    .map_err(|e| e.to_string()),
                false => c
                    .parse::<f64>()
                    .map(Cell::Number)
                    .map_err(|e| e.to_string()),
            })
            .collect();
        rows.push(row.map_err(|e| format!("row {}: {e}", k + 1))?);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_csv_reads_back_with_integer_columns_as_integers() {
        let row = SeriesRow {
            t: 0.5,
            scalars: Scalars {
                kinetic: 1.5,
                broken_bonds: 7,
                n_fragments: 2,
                ..Scalars::default()
            },
            residual: f64::NAN,
            step: 12,
        };
        let text = series_csv(&[row]);
        let rows = read_series(&text).unwrap();
        let names = series_column_names();
        let at = |name: &str| rows[0][names.iter().position(|c| *c == name).unwrap()];
        assert_eq!(at("t"), Cell::Number(0.5));
        assert_eq!(at("kinetic"), Cell::Number(1.5));
        assert_eq!(at("broken_bonds"), Cell::Integer(7));
        assert_eq!(at("n_fragments"), Cell::Integer(2));
        assert_eq!(at("step"), Cell::Integer(12));
        assert!(matches!(at("residual"), Cell::Number(x) if x.is_nan()));
        assert_eq!(
            serde_json::to_string(&at("residual")).unwrap(),
            "null",
            "a non-finite number is null in JSON"
        );
        // Every scalar has its column, in the table's order, between t and residual.
        let scalar_names: Vec<&str> = Scalars::FIELDS.iter().map(|f| f.name).collect();
        assert_eq!(names[1..names.len() - 2], scalar_names[..]);
        assert!(read_series("t,x\n1,2\n").is_err());
        let torn = text.trim_end().rsplit_once(',').unwrap().0.to_string();
        assert!(read_series(&torn).unwrap_err().starts_with("row 1:"));
    }
}
