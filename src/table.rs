//! A plain column table: what a figure stage hands to the store (which writes it
//! as CSV or Parquet) and to the plot. No I/O and no polars here.

/// One column: numbers or text.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    F64(Vec<f64>),
    Str(Vec<String>),
}

impl Column {
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Named columns of equal length.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub columns: Vec<(String, Column)>,
}

impl Table {
    pub fn new() -> Self {
        Table::default()
    }
    /// Append a numeric column.
    pub fn f64(mut self, name: &str, values: Vec<f64>) -> Self {
        self.columns.push((name.to_string(), Column::F64(values)));
        self
    }
    /// Append a text column.
    pub fn str(mut self, name: &str, values: Vec<String>) -> Self {
        self.columns.push((name.to_string(), Column::Str(values)));
        self
    }
    pub fn rows(&self) -> usize {
        self.columns.first().map(|(_, c)| c.len()).unwrap_or(0)
    }
    /// A numeric column by name.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, c)| match c {
                Column::F64(v) => Some(v.as_slice()),
                Column::Str(_) => None,
            })
    }
}

/// Builds a long-format table row by row: a text `series` column and numeric columns.
pub struct LongTable {
    names: Vec<String>,
    series: Vec<String>,
    values: Vec<Vec<f64>>,
}

impl LongTable {
    pub fn new(names: &[&str]) -> Self {
        LongTable {
            names: names.iter().map(|s| s.to_string()).collect(),
            series: Vec::new(),
            values: vec![Vec::new(); names.len()],
        }
    }
    pub fn push(&mut self, series: &str, row: &[f64]) {
        assert_eq!(row.len(), self.names.len(), "row width");
        self.series.push(series.to_string());
        for (col, v) in self.values.iter_mut().zip(row) {
            col.push(*v);
        }
    }
    pub fn finish(self) -> Table {
        let mut t = Table::new().str("series", self.series);
        for (name, col) in self.names.iter().zip(self.values) {
            t = t.f64(name, col);
        }
        t
    }
}
