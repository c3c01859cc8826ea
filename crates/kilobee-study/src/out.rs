//! The output directory of a reproduction: tables built row by row, CSV and
//! figure files written atomically, and the index page that lists them.

use std::fmt::Write as _;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use kilobee_plot::{Figure, Heatmap, PlotError};
use kilobee_run::output::AtomicFile;
use kilobee_run::table::{Column, Table};

use crate::{ReproduceError, Study};

/// One cell of a table being built row by row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Cell {
    I(i64),
    F(f64),
    T(String),
}

impl From<f64> for Cell {
    fn from(x: f64) -> Self {
        Cell::F(x)
    }
}

impl From<u64> for Cell {
    fn from(x: u64) -> Self {
        Cell::I(x as i64)
    }
}

impl From<usize> for Cell {
    fn from(x: usize) -> Self {
        Cell::I(x as i64)
    }
}

impl From<&str> for Cell {
    fn from(x: &str) -> Self {
        Cell::T(x.to_string())
    }
}

impl From<String> for Cell {
    fn from(x: String) -> Self {
        Cell::T(x)
    }
}

/// A table built row by row; each column's type is that of its first cell.
#[derive(Debug, Clone, Default)]
pub(crate) struct Rows {
    names: Vec<String>,
    rows: Vec<Vec<Cell>>,
}

impl Rows {
    pub fn new<S: AsRef<str>>(names: &[S]) -> Self {
        Rows { names: names.iter().map(|s| s.as_ref().to_string()).collect(), rows: Vec::new() }
    }

    /// # Panics
    ///
    /// When the row has the wrong length (a programming error).
    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(row.len(), self.names.len(), "row of {:?}", self.names);
        self.rows.push(row);
    }

    pub fn table(&self) -> Table {
        let mut t = Table::default();
        for (c, name) in self.names.iter().enumerate() {
            let cells = self.rows.iter().map(|r| &r[c]);
            let column = match self.rows.first().map(|r| &r[c]) {
                Some(Cell::I(_)) => Column::Int(cells.map(|x| if let Cell::I(v) = x { *v } else { 0 }).collect()),
                Some(Cell::T(_)) => Column::Text(
                    cells
                        .map(|x| match x {
                            Cell::T(s) => s.clone(),
                            Cell::I(v) => v.to_string(),
                            Cell::F(v) => v.to_string(),
                        })
                        .collect(),
                ),
                _ => Column::Float(
                    cells
                        .map(|x| match x {
                            Cell::F(v) => *v,
                            Cell::I(v) => *v as f64,
                            Cell::T(_) => f64::NAN,
                        })
                        .collect(),
                ),
            };
            t.push(name.clone(), column);
        }
        t
    }
}

/// A figure or heat map, saved as `stem.svg` and `stem.png`.
pub(crate) trait Plot {
    fn save(&self, stem: &Path) -> Result<(PathBuf, PathBuf), PlotError>;
}

impl Plot for Figure {
    fn save(&self, stem: &Path) -> Result<(PathBuf, PathBuf), PlotError> {
        Figure::save(self, stem)
    }
}

impl Plot for Heatmap {
    fn save(&self, stem: &Path) -> Result<(PathBuf, PathBuf), PlotError> {
        Heatmap::save(self, stem)
    }
}

/// A drawn figure waiting to be written: its file stem and caption.
#[derive(Debug, Clone)]
pub(crate) struct Drawn<P = Figure> {
    pub name: String,
    pub caption: String,
    pub plot: P,
}

impl<P> Drawn<P> {
    pub fn new(name: impl Into<String>, caption: impl Into<String>, plot: P) -> Self {
        Drawn { name: name.into(), caption: caption.into(), plot }
    }
}

#[derive(Debug, Clone)]
pub(crate) struct Item {
    /// File stem (figure) or file name (CSV).
    name: String,
    caption: String,
    figure: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct Section {
    pub(crate) number: usize,
    pub(crate) title: String,
    pub(crate) seconds: f64,
    pub(crate) items: Vec<Item>,
}

/// The output directory and what has been written to it.
pub(crate) struct Out {
    pub(crate) dir: PathBuf,
    pub(crate) sections: Vec<Section>,
}

impl Out {
    pub(crate) fn section(&mut self, number: usize, title: &str) {
        self.sections.push(Section { number, title: title.into(), seconds: 0.0, items: Vec::new() });
    }

    pub(crate) fn current(&mut self) -> &mut Section {
        self.sections.last_mut().expect("a section is open")
    }

    /// Writes `name` (with `.csv`) atomically.
    ///
    /// # Errors
    ///
    /// [`ReproduceError::Io`] when the file cannot be written.
    pub fn csv(&mut self, name: &str, caption: &str, rows: &Rows) -> Result<(), ReproduceError> {
        let file = format!("{name}.csv");
        write(&self.dir.join(&file), rows.table().to_csv().as_bytes())?;
        self.current().items.push(Item { name: file, caption: caption.into(), figure: false });
        Ok(())
    }

    /// Writes `name.svg` and `name.png` (drawn to temporary names, then renamed).
    ///
    /// # Errors
    ///
    /// [`ReproduceError::Plot`] when the figure cannot be drawn or saved,
    /// [`ReproduceError::Io`] when a file cannot be renamed into place.
    pub fn figure(&mut self, name: &str, caption: &str, plot: &impl Plot) -> Result<(), ReproduceError> {
        let temp = self.dir.join(format!(".{name}.tmp"));
        let (svg, png) = plot.save(&temp)?;
        fs::rename(svg, self.dir.join(format!("{name}.svg")))?;
        fs::rename(png, self.dir.join(format!("{name}.png")))?;
        self.current().items.push(Item { name: name.into(), caption: caption.into(), figure: true });
        Ok(())
    }

    /// Lists `name`, a file or directory the section wrote itself, among its data.
    pub fn listed(&mut self, name: &str, caption: &str) {
        self.current().items.push(Item { name: name.into(), caption: caption.into(), figure: false });
    }

    /// Writes each figure in order, stopping at the first that fails.
    ///
    /// # Errors
    ///
    /// As [`Out::figure`].
    pub fn figures<P: Plot>(&mut self, drawn: &[Drawn<P>]) -> Result<(), ReproduceError> {
        drawn.iter().try_for_each(|d| self.figure(&d.name, &d.caption, &d.plot))
    }

    /// Every file listed in the index, in order.
    pub fn files(&self) -> Vec<String> {
        let mut v = vec!["index.html".to_string(), "timings.csv".to_string()];
        for s in &self.sections {
            for i in &s.items {
                if i.figure {
                    v.push(format!("{}.svg", i.name));
                    v.push(format!("{}.png", i.name));
                } else {
                    v.push(i.name.clone());
                }
            }
        }
        v
    }

    pub(crate) fn write_index(&self, study: Study, total: f64) -> Result<(), ReproduceError> {
        let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
        let mut h = String::new();
        let mode = if study.quick { "quick (few replicates: for checks, not for conclusions)" } else { "full" };
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>kilobee reproduce</title>\n\
             <style>body{{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em}}\
             figure{{margin:1.5em 0}}img{{max-width:100%;border:1px solid #ddd}}figcaption{{margin-top:.3em}}</style>\n\
             </head>\n<body>\n<h1>kilobee reproduce</h1>\n<p>kilobee {} &middot; mode: {} &middot; {:.1} s in total. \
             The analyses of the study (docs/study.md in the kilobee repository); each figure links its SVG, each table its CSV.</p>\n",
            kilobee_run::VERSION,
            mode,
            total
        );
        for s in &self.sections {
            let _ = writeln!(h, "<h2>{}. {}</h2>\n<p>{:.1} s</p>", s.number, esc(&s.title), s.seconds);
            let mut tables = Vec::new();
            for i in &s.items {
                if i.figure {
                    let _ = writeln!(
                        h,
                        "<figure><a href=\"{n}.svg\"><img src=\"{n}.png\" alt=\"{c}\"></a><figcaption>{c}</figcaption></figure>",
                        n = i.name,
                        c = esc(&i.caption)
                    );
                } else {
                    tables.push(format!("<li><a href=\"{}\">{}</a>: {}</li>", i.name, i.name, esc(&i.caption)));
                }
            }
            if !tables.is_empty() {
                let _ = writeln!(h, "<p>Data:</p>\n<ul>\n{}\n</ul>", tables.join("\n"));
            }
        }
        h.push_str("</body>\n</html>\n");
        write(&self.dir.join("index.html"), h.as_bytes())?;
        let mut rows = Rows::new(&["section", "title", "seconds"]);
        for s in &self.sections {
            rows.push(vec![s.number.into(), s.title.as_str().into(), s.seconds.into()]);
        }
        write(&self.dir.join("timings.csv"), rows.table().to_csv().as_bytes())
    }
}

/// Writes `bytes` to `path` atomically.
fn write(path: &Path, bytes: &[u8]) -> Result<(), ReproduceError> {
    let mut f = AtomicFile::create(path)?;
    f.writer().write_all(bytes)?;
    f.commit()?;
    Ok(())
}
