//! A recorder of named columns, pre-allocated for the expected number of rows, written as CSV.
//!
//! Rows are pushed once per logged step; as long as no more than the announced number of rows
//! is pushed, [`Recorder::push`] does not allocate. Numbers are written with Rust's shortest
//! round-trip formatting (`{}` of `f64`), so reading the CSV back gives the same bits.

use crate::error::{Result, SimError};
use std::io::Write;

/// Named columns of `f64`, one row per logged step.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorder {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Recorder {
    /// Columns `names` (distinct, non-empty, no commas, quotes or line breaks) with room for
    /// `capacity` rows.
    pub fn new<S: AsRef<str>>(names: &[S], capacity: usize) -> Result<Self> {
        let mut out: Vec<String> = Vec::with_capacity(names.len());
        for n in names {
            let n = n.as_ref();
            if n.is_empty() || n.contains([',', '"', '\n', '\r']) {
                return Err(SimError::Invalid(format!(
                    "column name {n:?} must be non-empty without commas, quotes or line breaks"
                )));
            }
            if out.iter().any(|o| o == n) {
                return Err(SimError::Invalid(format!("column {n:?} is named twice")));
            }
            out.push(n.to_string());
        }
        let columns = (0..out.len())
            .map(|_| Vec::with_capacity(capacity))
            .collect();
        Ok(Recorder {
            names: out,
            columns,
        })
    }

    /// The column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Rows recorded.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// True before the first row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index of column `name`.
    pub fn index(&self, name: &str) -> Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            SimError::Invalid(format!(
                "no column {name:?}; the columns are {}",
                self.names.join(", ")
            ))
        })
    }

    /// Append a row (one value per column, in order). Panics on a wrong length (an internal
    /// contract of the loop that owns the recorder).
    #[track_caller]
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.columns.len(), "row length");
        for (c, &v) in self.columns.iter_mut().zip(row) {
            c.push(v);
        }
    }

    /// The column `name`.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        Ok(&self.columns[self.index(name)?])
    }

    /// The column at `index`.
    pub fn column_at(&self, index: usize) -> &[f64] {
        &self.columns[index]
    }

    /// The first `rows` rows (all of them if there are fewer).
    pub fn truncated(&self, rows: usize) -> Recorder {
        Recorder {
            names: self.names.clone(),
            columns: self
                .columns
                .iter()
                .map(|c| c[..rows.min(c.len())].to_vec())
                .collect(),
        }
    }

    /// Write a header line of the names and one line per row.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", self.names.join(","))?;
        let mut line = String::new();
        for r in 0..self.len() {
            line.clear();
            for (j, c) in self.columns.iter().enumerate() {
                if j > 0 {
                    line.push(',');
                }
                use std::fmt::Write as _;
                let _ = write!(line, "{}", c[r]);
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    }

    /// Write the CSV to `path`.
    pub fn write_csv_file(&self, path: &std::path::Path) -> Result<()> {
        let io = |e: std::io::Error| SimError::Io {
            file: path.display().to_string(),
            message: e.to_string(),
        };
        let f = std::fs::File::create(path).map_err(io)?;
        let mut b = std::io::BufWriter::new(f);
        self.write_csv(&mut b).map_err(io)?;
        b.flush().map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_and_writes_round_trip_csv() {
        let mut r = Recorder::new(&["t", "x_o", "f_h"], 4).unwrap();
        assert!(r.is_empty());
        let vals = [
            [0.0, 0.1, -1e-300],
            [0.001, 1.0 / 3.0, 2.5e10],
            [0.002, -0.0, f64::MAX],
        ];
        for v in &vals {
            r.push(v);
        }
        assert_eq!(r.len(), 3);
        assert_eq!(r.column("x_o").unwrap()[1], 1.0 / 3.0);
        assert!(r
            .column("v")
            .unwrap_err()
            .to_string()
            .contains("t, x_o, f_h"));
        let mut buf = Vec::new();
        r.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,x_o,f_h"));
        for v in &vals {
            let parsed: Vec<f64> = lines
                .next()
                .unwrap()
                .split(',')
                .map(|s| s.parse().unwrap())
                .collect();
            for (a, b) in parsed.iter().zip(v) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
        assert_eq!(lines.next(), None);
        assert!(Recorder::new(&["a", "a"], 1).is_err());
        assert!(Recorder::new(&["a,b"], 1).is_err());
        let dir = std::env::temp_dir().join(format!("teleop-sim-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("r.csv");
        r.write_csv_file(&p).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), text);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(r
            .write_csv_file(std::path::Path::new("/nonexistent/dir/r.csv"))
            .is_err());
    }
}
