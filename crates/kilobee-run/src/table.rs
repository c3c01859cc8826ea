//! Tidy tables written both as CSV and as Parquet (pandas and polars read
//! either).

use std::io::Write;
use std::sync::Arc;

use parquet::basic::{ConvertedType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use kilobee_format::Row;

/// One column of a table.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Whole numbers.
    Int(Vec<i64>),
    /// Numbers.
    Float(Vec<f64>),
    /// Text.
    Text(Vec<String>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::Int(v) => v.len(),
            Column::Float(v) => v.len(),
            Column::Text(v) => v.len(),
        }
    }

    fn push_cell(&self, row: usize, out: &mut Row) {
        match self {
            Column::Int(v) => out.int(v[row]),
            Column::Float(v) => out.float(v[row]),
            Column::Text(v) => out.text(&v[row]),
        };
    }
}

/// Named columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Column names, in order.
    pub names: Vec<String>,
    /// The columns, as long as each other.
    pub columns: Vec<Column>,
}

impl Table {
    /// Appends a column named `name`.
    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        self.names.push(name.into());
        self.columns.push(column);
    }

    /// Rows: the length of the first column (0 without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    /// CSV with a header row; floats in their shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let mut row = Row::new();
        for name in &self.names {
            row.text(name);
        }
        row.append_to(&mut s);
        for r in 0..self.rows() {
            for c in &self.columns {
                c.push_cell(r, &mut row);
            }
            row.append_to(&mut s);
        }
        s
    }

    /// One uncompressed row group of required columns (INT64, DOUBLE, UTF8).
    ///
    /// # Errors
    ///
    /// When writing fails.
    pub fn write_parquet<W: Write + Send>(&self, w: W) -> Result<(), ParquetError> {
        let fields = self
            .names
            .iter()
            .zip(&self.columns)
            .map(|(name, c)| {
                let (physical, converted) = match c {
                    Column::Int(_) => (Physical::INT64, ConvertedType::NONE),
                    Column::Float(_) => (Physical::DOUBLE, ConvertedType::NONE),
                    Column::Text(_) => (Physical::BYTE_ARRAY, ConvertedType::UTF8),
                };
                Type::primitive_type_builder(name, physical)
                    .with_repetition(Repetition::REQUIRED)
                    .with_converted_type(converted)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let schema = Arc::new(Type::group_type_builder("schema").with_fields(fields).build()?);
        let props = Arc::new(WriterProperties::builder().set_created_by("kilobee".into()).build());
        let mut writer = SerializedFileWriter::new(w, schema, props)?;
        let mut group = writer.next_row_group()?;
        let mut columns = self.columns.iter();
        while let Some(mut col) = group.next_column()? {
            match columns.next().expect("one column per field") {
                Column::Int(v) => {
                    col.typed::<Int64Type>().write_batch(v, None, None)?;
                }
                Column::Float(v) => {
                    col.typed::<DoubleType>().write_batch(v, None, None)?;
                }
                Column::Text(v) => {
                    let bytes: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(s.as_bytes().to_vec())).collect();
                    col.typed::<ByteArrayType>().write_batch(&bytes, None, None)?;
                }
            }
            col.close()?;
        }
        group.close()?;
        writer.close()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    #[test]
    fn csv_quotes_text_with_commas_and_quotes() {
        let mut t = Table::default();
        t.push("title", Column::Text(vec!["a, b".into(), "say \"hi\"".into(), "plain".into()]));
        assert_eq!(t.to_csv(), "title\n\"a, b\"\n\"say \"\"hi\"\"\"\nplain\n");
        let text = t.to_csv();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let back: Vec<String> = r.records().map(|x| x.unwrap()[0].to_string()).collect();
        assert_eq!(back, ["a, b", "say \"hi\"", "plain"]);
    }

    #[test]
    fn parquet_round_trip() {
        let mut t = Table::default();
        t.push("point", Column::Int(vec![0, 1]));
        t.push("model.lambda", Column::Float(vec![0.25, 0.5]));
        t.push("level", Column::Text(vec!["well-mixed".into(), "quenched".into()]));
        assert_eq!(t.to_csv(), "point,model.lambda,level\n0,0.25,well-mixed\n1,0.5,quenched\n");
        let path = std::env::temp_dir().join(format!("kilobee-table-{}.parquet", std::process::id()));
        t.write_parquet(std::fs::File::create(&path).unwrap()).unwrap();
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        assert_eq!(reader.metadata().file_metadata().num_rows(), 2);
        let rows: Vec<_> = reader.get_row_iter(None).unwrap().map(|r| r.unwrap()).collect();
        let cols: Vec<(String, Field)> = rows[1].get_column_iter().map(|(n, f)| (n.clone(), f.clone())).collect();
        assert_eq!(cols[0], ("point".into(), Field::Long(1)));
        assert_eq!(cols[1], ("model.lambda".into(), Field::Double(0.5)));
        assert_eq!(cols[2], ("level".into(), Field::Str("quenched".into())));
        std::fs::remove_file(&path).unwrap();
    }
}
