//! The CSV row writer: one line built field by field.

use std::io::{self, Write};

/// One CSV line built field by field: the one row writer of every table
/// kilobee writes. Floats take their shortest round-trip form ([`push_f64`]),
/// text is quoted when it holds a comma, quote or line break (RFC 4180).
#[derive(Debug, Clone)]
pub struct Row {
    line: String,
    /// No field yet on this line (the next one takes no comma).
    empty: bool,
}

impl Default for Row {
    fn default() -> Self {
        Row::new()
    }
}

impl Row {
    /// An empty line.
    pub fn new() -> Self {
        Row { line: String::new(), empty: true }
    }

    fn sep(&mut self) -> &mut String {
        if !self.empty {
            self.line.push(',');
        }
        self.empty = false;
        &mut self.line
    }

    /// Appends a field written by `Display` as is: integers, and any value
    /// whose text needs no quoting.
    pub fn int(&mut self, v: impl std::fmt::Display) -> &mut Self {
        use std::fmt::Write as _;
        let _ = write!(self.sep(), "{v}");
        self
    }

    /// Appends a float field in its shortest round-trip form ([`push_f64`]).
    pub fn float(&mut self, v: f64) -> &mut Self {
        push_f64(self.sep(), v);
        self
    }

    /// Each of `values` as a float field.
    pub fn floats(&mut self, values: &[f64]) -> &mut Self {
        values.iter().for_each(|&v| {
            self.float(v);
        });
        self
    }

    /// Appends a text field, quoted (with quotes doubled) when it holds a
    /// comma, quote or line break.
    pub fn text(&mut self, s: &str) -> &mut Self {
        let line = self.sep();
        if s.contains([',', '"', '\n', '\r']) {
            line.push('"');
            line.push_str(&s.replace('"', "\"\""));
            line.push('"');
        } else {
            line.push_str(s);
        }
        self
    }

    /// The line with its line break; the row is empty again afterwards.
    pub fn finish(&mut self) -> &str {
        self.line.push('\n');
        self.empty = true;
        &self.line
    }

    /// Writes the finished line to `w` and starts a new one.
    ///
    /// # Errors
    ///
    /// When writing fails.
    pub fn write_to(&mut self, w: &mut (impl Write + ?Sized)) -> io::Result<()> {
        w.write_all(self.finish().as_bytes())?;
        self.line.clear();
        Ok(())
    }

    /// Appends the finished line to `out` and starts a new one.
    pub fn append_to(&mut self, out: &mut String) {
        out.push_str(self.finish());
        self.line.clear();
    }
}

/// Appends `x` in the shortest form that reads back to the same f64;
/// `inf`, `-inf` and `NaN` otherwise (as pandas, polars and Rust read them).
pub fn push_f64(buf: &mut String, x: f64) {
    if x.is_finite() {
        buf.push_str(ryu::Buffer::new().format_finite(x));
    } else if x.is_nan() {
        buf.push_str("NaN");
    } else if x > 0.0 {
        buf.push_str("inf");
    } else {
        buf.push_str("-inf");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_separate_and_quote() {
        let mut r = Row::new();
        r.int(3u64).float(0.5).text("a, b").text("plain").float(f64::NEG_INFINITY);
        let mut out = String::new();
        r.append_to(&mut out);
        r.int(-1i64);
        r.append_to(&mut out);
        assert_eq!(out, "3,0.5,\"a, b\",plain,-inf\n-1\n");
        // A default row starts a line as a new one does.
        let mut d = Row::default();
        d.int(1u8).int(2u8);
        let mut line = Vec::new();
        d.write_to(&mut line).unwrap();
        assert_eq!(line, b"1,2\n");
    }

    #[test]
    fn floats_round_trip() {
        let mut s = String::new();
        for x in [0.1, 1.0 / 3.0, 1e-20, 0.0, 1.0, -2.5, f64::INFINITY, f64::NEG_INFINITY] {
            s.clear();
            push_f64(&mut s, x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        s.clear();
        push_f64(&mut s, f64::NAN);
        assert!(s.parse::<f64>().unwrap().is_nan());
    }
}
