//! A CSV file as named columns: numbers, or text for the columns the caller names. Errors are
//! one line naming the file (and the line and column where there is one).

use std::path::{Path, PathBuf};

enum Column {
    Numbers(Vec<f64>),
    Text(Vec<String>),
}

pub struct Table {
    path: PathBuf,
    names: Vec<String>,
    cols: Vec<Column>,
}

impl Table {
    /// Read `path`; the columns called one of `text` are kept as text, all others must hold
    /// numbers (`NaN` and `inf` included).
    pub fn read(path: &Path, text: &[&str]) -> Result<Self, String> {
        let file = path.display();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| format!("{file}: {e}"))?;
        let names: Vec<String> = reader
            .headers()
            .map_err(|e| format!("{file}: {e}"))?
            .iter()
            .map(str::to_string)
            .collect();
        if let Some(dup) =
            names.iter().enumerate().find_map(|(i, n)| names[..i].contains(n).then_some(n))
        {
            return Err(format!("{file}: column `{dup}` appears twice in the header"));
        }
        let mut cols: Vec<Column> = names
            .iter()
            .map(|n| {
                if text.contains(&n.as_str()) {
                    Column::Text(Vec::new())
                } else {
                    Column::Numbers(Vec::new())
                }
            })
            .collect();
        for record in reader.records() {
            let record = record.map_err(|e| format!("{file}: {e}"))?;
            let line = record.position().map_or(0, csv::Position::line);
            for ((field, col), name) in record.iter().zip(&mut cols).zip(&names) {
                match col {
                    Column::Text(v) => v.push(field.to_string()),
                    Column::Numbers(v) => v.push(field.parse::<f64>().map_err(|_| {
                        format!("{file}: line {line}: column `{name}`: not a number: {field:?}")
                    })?),
                }
            }
        }
        if cols.first().is_none_or(|c| c.len() == 0) {
            return Err(format!("{file}: no data rows"));
        }
        Ok(Self { path: path.to_path_buf(), names, cols })
    }

    /// The header, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn has(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// A one-line error about this file.
    pub fn error(&self, reason: impl std::fmt::Display) -> String {
        format!("{}: {reason}", self.path.display())
    }

    fn find(&self, name: &str) -> Result<&Column, String> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.cols[i])
            .ok_or_else(|| self.error(format_args!("missing column `{name}`")))
    }

    /// The numbers of column `name`, or a one-line error naming the file and the column.
    pub fn col(&self, name: &str) -> Result<&[f64], String> {
        match self.find(name)? {
            Column::Numbers(v) => Ok(v),
            Column::Text(_) => Err(self.error(format_args!("column `{name}` is text"))),
        }
    }

    /// The text of column `name` (one of the `text` columns of [`Table::read`]).
    pub fn text(&self, name: &str) -> Result<&[String], String> {
        match self.find(name)? {
            Column::Text(v) => Ok(v),
            Column::Numbers(_) => Err(self.error(format_args!("column `{name}` is numbers"))),
        }
    }
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Self::Numbers(v) => v.len(),
            Self::Text(v) => v.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(tag: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-table-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn bad_number_duplicate_and_empty_file_are_one_line_errors() {
        let csv = file("bad", "t,q_a\n0,1\n0.1,oops\n");
        let err = Table::read(&csv, &[]).err().unwrap();
        assert!(err.contains("line 3") && err.contains("`q_a`") && !err.contains('\n'), "{err}");
        std::fs::write(&csv, "t,q_a\n").unwrap();
        assert_eq!(
            Table::read(&csv, &[]).err().unwrap(),
            format!("{}: no data rows", csv.display())
        );
        std::fs::write(&csv, "t,a,a\n0,1,2\n").unwrap();
        assert_eq!(
            Table::read(&csv, &[]).err().unwrap(),
            format!("{}: column `a` appears twice in the header", csv.display())
        );
        std::fs::remove_dir_all(csv.parent().unwrap()).unwrap();
    }

    #[test]
    fn text_columns_are_kept_as_text() {
        let csv = file("text", "run,outcome,e\n0,converged,1e-4\n1,fault:ContactLost,NaN\n");
        let t = Table::read(&csv, &["outcome"]).unwrap();
        assert_eq!(t.text("outcome").unwrap(), ["converged", "fault:ContactLost"]);
        assert_eq!(t.col("run").unwrap(), [0.0, 1.0]);
        assert!(t.col("e").unwrap()[1].is_nan());
        assert_eq!(t.col("x").unwrap_err(), format!("{}: missing column `x`", csv.display()));
        assert!(t.col("outcome").is_err() && t.text("run").is_err());
        std::fs::remove_dir_all(csv.parent().unwrap()).unwrap();
    }
}
