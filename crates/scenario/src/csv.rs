//! Reading numeric CSV input (fit files, sweep shards): every bad cell is reported with the
//! file, the 1-based line and the column name.

use crate::error::{Result, ScenarioError};
use std::path::{Path, PathBuf};

/// A numeric CSV table with a header line.
#[derive(Debug, Clone)]
pub struct Table {
    /// The file read.
    pub path: PathBuf,
    /// Column names of the header.
    pub header: Vec<String>,
    /// Rows of cells (text, trimmed).
    pub rows: Vec<Vec<String>>,
    /// 1-based line number of each row.
    pub lines: Vec<usize>,
}

impl Table {
    /// Reads `path`: first non-empty, non-`#` line is the header; blank and `#` lines skipped.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ScenarioError::input(Some(path), None, None, format!("cannot read: {e}"))
        })?;
        Self::parse(&text, path)
    }

    /// Parses CSV text (see [`Table::read`]).
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first column's name.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut header: Option<Vec<String>> = None;
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let l = raw.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let cells: Vec<String> = l.split(',').map(|c| c.trim().to_string()).collect();
            match &header {
                None => header = Some(cells),
                Some(h) => {
                    if cells.len() != h.len() {
                        return Err(ScenarioError::input(
                            Some(path),
                            Some(i + 1),
                            None,
                            format!(
                                "expected {} fields ({}), found {}",
                                h.len(),
                                h.join(","),
                                cells.len()
                            ),
                        ));
                    }
                    rows.push(cells);
                    lines.push(i + 1);
                }
            }
        }
        let header = header.ok_or_else(|| {
            ScenarioError::input(Some(path), Some(1), None, "empty file: no header line")
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
            lines,
        })
    }

    /// Index of column `name`, if present.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Index of a required column (error names the missing column and the header found).
    pub fn require(&self, name: &str) -> Result<usize> {
        self.index(name).ok_or_else(|| {
            ScenarioError::input(
                Some(&self.path),
                Some(self.header_line()),
                Some(name),
                format!(
                    "missing column `{name}` (header is `{}`)",
                    self.header.join(",")
                ),
            )
        })
    }

    fn header_line(&self) -> usize {
        self.lines
            .first()
            .map(|l| l.saturating_sub(1).max(1))
            .unwrap_or(1)
    }

    /// Cell (row r, column c) as a finite float; errors name the line and column.
    pub fn num(&self, r: usize, c: usize) -> Result<f64> {
        let cell = &self.rows[r][c];
        let v: f64 = cell.parse().map_err(|_| {
            ScenarioError::input(
                Some(&self.path),
                Some(self.lines[r]),
                Some(&self.header[c]),
                format!("`{cell}` is not a number"),
            )
        })?;
        if !v.is_finite() {
            return Err(ScenarioError::input(
                Some(&self.path),
                Some(self.lines[r]),
                Some(&self.header[c]),
                format!("`{cell}` is not a finite number"),
            ));
        }
        Ok(v)
    }

    /// Error at row `r`, column `c`.
    pub fn err(&self, r: usize, c: Option<usize>, msg: impl Into<String>) -> ScenarioError {
        ScenarioError::input(
            Some(&self.path),
            self.lines.get(r).copied(),
            c.map(|c| self.header[c].as_str()),
            msg,
        )
    }
}
