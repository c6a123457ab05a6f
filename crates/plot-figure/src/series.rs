//! Reading the series of the `lines` figure from CSV tables.

use crate::args::Lines;
use gfmd::Error;
use gfmd_cli::{key_and_path, KeyEnd};
use std::ffi::OsStr;

/// One row of an input table, as drawn.
pub struct Point {
    pub x: f64,
    /// One value per panel (NaN where the row has none) and its error bar (NaN: none).
    pub y: Vec<f64>,
    pub err: Vec<f64>,
    pub fit: f64,
    /// How many seeds the point is a mean over (the input's `seeds` or `runs`; NaN: not said).
    pub seeds: f64,
    /// How many seeds each panel's value is a mean over, where the input says it per quantity
    /// (its column `Y_seeds`; NaN: not said).
    pub panel_seeds: Vec<f64>,
}

impl Point {
    /// How many seeds panel k's value is a mean over (NaN: not said).
    pub fn seeds_of(&self, k: usize) -> f64 {
        if self.panel_seeds[k].is_finite() {
            self.panel_seeds[k]
        } else {
            self.seeds
        }
    }

    /// Whether panel k's value is a mean over one seed only (it has no spread to show).
    pub fn single_seed(&self, k: usize) -> bool {
        self.seeds_of(k) == 1.0
    }
}

/// How a series is drawn: which option gave it.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Drawn {
    /// --input: coloured markers, error bars, joined with --join.
    Points,
    /// --curve: a line without markers.
    Curve,
    /// --reference: quoted values, black open markers, never joined.
    Reference,
}

impl Drawn {
    /// The `kind` column of the plotted data.
    pub fn name(self) -> &'static str {
        match self {
            Drawn::Points => "points",
            Drawn::Curve => "curve",
            Drawn::Reference => "reference",
        }
    }
}

/// The points of one --input (or one group of it), one --curve or one --reference.
pub struct Series {
    pub label: String,
    pub drawn: Drawn,
    pub points: Vec<Point>,
}

impl Series {
    /// The (x, y) of panel k that can be drawn on these axes.
    pub fn xy(&self, k: usize, log_y: bool) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points.iter().filter(move |p| ok(p.y[k], log_y)).map(move |p| (p.x, p.y[k]))
    }
}

/// Whether a value can be drawn on a linear (any finite value) or a log axis (positive ones).
pub fn ok(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// Where each quantity of a table is: the columns of x, the y's, their errors, the fit, the
/// seed counts, the groups (with their label parts) and the `--where` filters.
struct Columns {
    ix: usize,
    iy: Vec<usize>,
    ierr: Vec<Option<usize>>,
    ifit: Option<usize>,
    iseeds: Option<usize>,
    ipanel_seeds: Vec<Option<usize>>,
    igroup: Vec<(String, usize)>,
    filters: Vec<(usize, String)>,
}

impl Columns {
    fn of(
        a: &Lines,
        headers: &csv::StringRecord,
        drawn: Drawn,
        path: &std::path::Path,
    ) -> gfmd::Result<Columns> {
        let find = |name: &str| headers.iter().position(|h| h == name);
        let col = |name: &str| {
            find(name).ok_or_else(|| Error::input_at(format!("no column '{name}'"), path))
        };
        let ix = col(&a.x)?;
        let iy = a.y.iter().map(|y| col(y)).collect::<gfmd::Result<Vec<_>>>()?;
        let mut ierr = vec![None; a.y.len()];
        for e in &a.errors {
            let (y, c) = e
                .split_once('=')
                .ok_or_else(|| Error::input(format!("--err wants Y=COLUMN, got '{e}'")))?;
            let k = a.y.iter().position(|v| v == y).ok_or_else(|| {
                Error::input(format!("--err {e}: '{y}' is not one of the --y columns"))
            })?;
            ierr[k] = find(c);
        }
        let ifit =
            if drawn == Drawn::Points { a.fit.as_deref().map(col).transpose()? } else { None };
        let iseeds = find("seeds").or_else(|| find("runs"));
        let ipanel_seeds: Vec<Option<usize>> =
            a.y.iter().map(|y| find(&format!("{y}_seeds"))).collect();
        // Each group's label part: "COLUMN=" or "NAME = " (--group-label).
        let igroup: Vec<(String, usize)> = a
            .group
            .iter()
            .enumerate()
            .filter_map(|(n, g)| {
                let part = a.group_label.get(n).map_or(format!("{g}="), |l| format!("{l} = "));
                find(g).map(|i| (part, i))
            })
            .collect();
        let filters = a
            .filters
            .iter()
            .map(|f| {
                let (c, v) = f.split_once('=').ok_or_else(|| {
                    Error::input(format!("--where wants COLUMN=VALUE, got '{f}'"))
                })?;
                Ok((col(c)?, v.to_string()))
            })
            .collect::<gfmd::Result<Vec<_>>>()?;
        Ok(Columns { ix, iy, ierr, ifit, iseeds, ipanel_seeds, igroup, filters })
    }
}

/// The series of one LABEL=FILE (several with --group), the rows that --where keeps and that
/// have a drawable x.
pub fn read_series(a: &Lines, spec: &OsStr, drawn: Drawn) -> gfmd::Result<Vec<Series>> {
    let lossy = spec.to_string_lossy();
    let bad =
        || Error::input(format!("--input, --curve and --reference want LABEL=FILE, got '{lossy}'"));
    let (label, file) = key_and_path(spec, KeyEnd::Last).ok_or_else(bad)?;
    let path = file.as_path();
    gfmd::output::note_input(path);
    // '-' reads the table from standard input (one series can come from a pipe).
    let source: Box<dyn std::io::Read> = if path.as_os_str() == "-" {
        Box::new(std::io::stdin())
    } else {
        Box::new(std::fs::File::open(path).map_err(|e| Error::io("cannot read CSV", path, e))?)
    };
    let mut rdr = csv::Reader::from_reader(source);
    let headers = rdr.headers().map_err(|e| Error::input_at(e.to_string(), path))?.clone();
    let c = Columns::of(a, &headers, drawn, path)?;
    let mut out: Vec<Series> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| Error::input_at(e.to_string(), path))?;
        if c.filters.iter().any(|(c, v)| rec.get(*c) != Some(v.as_str())) {
            continue;
        }
        let mut name = label.to_string();
        for (g, i) in &c.igroup {
            name = format!("{name} {g}{}", rec.get(*i).unwrap_or(""));
        }
        let name = name.trim().to_string();
        let k = match out.iter().position(|s| s.label == name) {
            Some(k) => k,
            None => {
                out.push(Series { label: name, drawn, points: Vec::new() });
                out.len() - 1
            }
        };
        let get = |i: Option<usize>| {
            i.and_then(|i| rec.get(i))
                .and_then(|v| v.trim().parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let x = get(Some(c.ix));
        if ok(x, a.log_x) {
            out[k].points.push(Point {
                x,
                y: c.iy.iter().map(|i| get(Some(*i))).collect(),
                err: c.ierr.iter().map(|i| get(*i)).collect(),
                fit: get(c.ifit),
                seeds: get(c.iseeds),
                panel_seeds: c.ipanel_seeds.iter().map(|i| get(*i)).collect(),
            });
        }
    }
    Ok(out)
}
