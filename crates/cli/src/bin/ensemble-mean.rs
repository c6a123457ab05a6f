//! ensemble-mean: mean and standard error over an ensemble of CSV tables (one per seed).

use clap::Parser;
use gfmd::field::write_text;
use gfmd::stats::{mean_and_standard_error, mean_interval_95};
use gfmd::Error;
use gfmd_cli::{key_and_path, KeyEnd};
use std::collections::HashMap;
use std::ffi::OsString;
use std::path::PathBuf;

/// Mean and standard error over seeds: reads one table per seed (same columns), groups the rows
/// of all of them by KEY (given as KEY=FILE, written in a first column named by --key) and the
/// --by columns (matched as written), and writes one row per group with the key, the --by
/// columns, `seeds` (rows in the group), and for every --value column V the mean `V`, its
/// standard error `V_se` (sample standard deviation / √n) and the two-sided 95 % interval of
/// the mean `V_ci_low`, `V_ci_high` (Student t with n − 1 degrees of freedom; all three empty
/// for one seed). Empty or non-finite values are left out of that column's mean; `true` and
/// `false` count as 1 and 0, so a flag's mean is the share of seeds where it holds
/// (--zero-missing counts a missing row as 0 for the columns named, as for the bins of a
/// histogram); any other text in a --value column is refused. Groups keep the order in which
/// they first appear. A row is one seed: a table given twice (under one KEY), and a group that
/// appears twice in one table (and, with --seed-column, with the same seed), are refused.
#[derive(Parser)]
#[command(name = "ensemble-mean", version)]
struct Args {
    /// Tables, one per seed, as FILE or KEY=FILE.
    #[arg(required = true)]
    tables: Vec<OsString>,
    /// Name of the column that holds the KEY of KEY=FILE.
    #[arg(long, default_value = "key")]
    key: String,
    /// Columns that identify a row across seeds (e.g. a bin's centre).
    #[arg(long = "by", value_delimiter = ',')]
    by: Vec<String>,
    /// Columns to average.
    #[arg(long = "value", required = true, value_delimiter = ',')]
    values: Vec<String>,
    /// Columns whose value counts as 0 in a table that lacks the group's row (a histogram's bin
    /// beyond that seed's largest value): their mean is over all tables, while `seeds` still
    /// counts the tables that have the row.
    #[arg(long = "zero-missing", value_delimiter = ',')]
    zero_missing: Vec<String>,
    /// A column that tells apart the seeds of one table that holds several (one row per group
    /// and seed): a group's rows in one table must differ in it.
    #[arg(long)]
    seed_column: Option<String>,
    /// Output CSV ('-' for standard output).
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
}

/// A number, or a flag (`true` 1, `false` 0: its mean is the share of seeds where it holds);
/// `None` for an empty cell; an error for text that is neither.
fn number_or_truth(field: &str) -> Result<Option<f64>, ()> {
    match field.trim() {
        "" => Ok(None),
        "true" => Ok(Some(1.0)),
        "false" => Ok(Some(0.0)),
        v => v.parse::<f64>().map(Some).map_err(|_| ()),
    }
}

struct Group {
    key: Vec<String>,
    rows: usize,
    values: Vec<Vec<f64>>,
}

/// One table of the ensemble: its KEY (empty without one) and its file.
struct Table {
    key: String,
    path: PathBuf,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("ensemble-mean", || {
        let a = gfmd_cli::parse::<Args>();
        let tables = tables_of(&a)?;
        for z in &a.zero_missing {
            if !a.values.contains(z) {
                return Err(Error::input(format!(
                    "--zero-missing {z} is not one of the --value columns"
                )));
            }
        }
        let inputs: Vec<_> = tables.iter().map(|t| gfmd_cli::File::Plain(&t.path)).collect();
        gfmd_cli::check_outputs(&inputs, &[gfmd_cli::File::Plain(&a.output)])?;
        let mut groups = Groups::default();
        for t in &tables {
            groups.read(&a, t)?;
        }
        let mut groups = groups.list;
        for g in &mut groups {
            for (v, name) in g.values.iter_mut().zip(&a.values) {
                if a.zero_missing.contains(name) && g.rows < tables.len() {
                    v.extend(std::iter::repeat_n(0.0, tables.len() - g.rows));
                }
            }
        }
        let keyed = tables.iter().any(|t| !t.key.is_empty());
        let bytes = means_table(&a, &groups, keyed)?;
        if a.output.as_os_str() == "-" {
            gfmd_cli::print_bytes(&bytes)
        } else {
            write_text(&a.output, &String::from_utf8_lossy(&bytes))
        }
    })
}

/// The tables as given (every one KEY=FILE, or none), each file once under its key.
fn tables_of(a: &Args) -> gfmd::Result<Vec<Table>> {
    let keyed = a.tables.iter().any(|t| key_and_path(t, KeyEnd::First).is_some());
    let mut tables: Vec<Table> = Vec::new();
    for spec in &a.tables {
        let table = match key_and_path(spec, KeyEnd::First) {
            Some((key, path)) => Table { key, path },
            None if keyed => {
                return Err(Error::input(format!(
                    "give every table as KEY=FILE or none: '{}' has no key",
                    spec.to_string_lossy()
                )))
            }
            None => Table { key: String::new(), path: PathBuf::from(spec) },
        };
        tables.push(table);
    }
    // The same file under two keys is two groups; under one key, it would be two seeds.
    let mut keys: Vec<&str> = tables.iter().map(|t| t.key.as_str()).collect();
    keys.sort_unstable();
    keys.dedup();
    for key in keys {
        let paths = tables.iter().filter(|t| t.key == key).map(|t| t.path.as_path());
        gfmd_cli::refuse_repeated_inputs("table", paths)?;
    }
    Ok(tables)
}

/// The groups of every table read so far, in the order they first appear.
#[derive(Default)]
struct Groups {
    list: Vec<Group>,
    /// Where each key's group is in `list`.
    index: HashMap<Vec<String>, usize>,
}

impl Groups {
    /// Add the rows of one table: each group (with --seed-column, each group and seed) once.
    fn read(&mut self, a: &Args, table: &Table) -> gfmd::Result<()> {
        let path = table.path.as_path();
        gfmd::output::note_input(path);
        let mut rdr = csv::Reader::from_path(path)
            .map_err(|e| Error::input_at(format!("cannot read CSV: {e}"), path))?;
        let headers = rdr.headers().map_err(|e| Error::input_at(e.to_string(), path))?.clone();
        let col = |name: &String| {
            headers
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| Error::input_at(format!("no column '{name}'"), path))
        };
        let by = a.by.iter().map(col).collect::<gfmd::Result<Vec<_>>>()?;
        let values = a.values.iter().map(col).collect::<gfmd::Result<Vec<_>>>()?;
        let seed = a.seed_column.as_ref().map(col).transpose()?;
        // The line (the header's is 1) where each group, and seed, of this table was seen.
        let mut here: HashMap<(usize, String), usize> = HashMap::new();
        for (r, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| Error::input_at(e.to_string(), path))?;
            let cell = |i: usize| rec.get(i).unwrap_or("").trim().to_string();
            let key: Vec<String> =
                std::iter::once(table.key.clone()).chain(by.iter().map(|&i| cell(i))).collect();
            let k = self.group(key, values.len());
            let seed_text = seed.map(cell).unwrap_or_default();
            if let Some(first) = here.insert((k, seed_text.clone()), r + 2) {
                return Err(Error::input_at(
                    format!(
                        "rows {first} and {} are one group{}: a table holds one row per group and seed{}",
                        r + 2,
                        seed.map_or(String::new(), |_| format!(" and seed {seed_text:?}")),
                        if seed.is_some() { "" } else { " (--seed-column names a column that tells seeds apart)" }
                    ),
                    path,
                ));
            }
            self.list[k].rows += 1;
            for (slot, (&i, name)) in values.iter().zip(&a.values).enumerate() {
                let text = rec.get(i).unwrap_or("");
                let v = number_or_truth(text).map_err(|()| {
                    Error::input_at(
                        format!("row {}: {name} = {text:?} is not a number", r + 2),
                        path,
                    )
                })?;
                if let Some(v) = v.filter(|v| v.is_finite()) {
                    self.list[k].values[slot].push(v);
                }
            }
        }
        Ok(())
    }

    /// The index of the group of `key`, made where it is new.
    fn group(&mut self, key: Vec<String>, values: usize) -> usize {
        if let Some(&k) = self.index.get(&key) {
            return k;
        }
        self.index.insert(key.clone(), self.list.len());
        self.list.push(Group { key, rows: 0, values: vec![Vec::new(); values] });
        self.list.len() - 1
    }
}

/// The output table: one row per group, with the mean, standard error and interval of every
/// --value column.
fn means_table(a: &Args, groups: &[Group], keyed: bool) -> gfmd::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = if keyed { vec![a.key.clone()] } else { Vec::new() };
    header.extend(a.by.iter().cloned());
    header.push("seeds".into());
    for v in &a.values {
        header.push(v.clone());
        header.push(format!("{v}_se"));
        header.push(format!("{v}_ci_low"));
        header.push(format!("{v}_ci_high"));
    }
    let fail = |e: csv::Error| Error::Failed(format!("cannot write a CSV row: {e}"));
    w.write_record(&header).map_err(fail)?;
    for g in groups {
        let mut row: Vec<String> = g.key.iter().skip(if keyed { 0 } else { 1 }).cloned().collect();
        row.push(g.rows.to_string());
        for v in &g.values {
            // A statistic that overflows (values near f64::MAX) is left empty, never inf.
            let cell = |x: Option<f64>| {
                x.filter(|x| x.is_finite()).map_or(String::new(), |x| x.to_string())
            };
            let (mean, se) = mean_and_standard_error(v);
            row.push(cell(mean));
            row.push(cell(se));
            let interval = mean_interval_95(v);
            row.push(cell(interval.map(|i| i.0)));
            row.push(cell(interval.map(|i| i.1)));
        }
        w.write_record(&row).map_err(fail)?;
    }
    w.into_inner().map_err(|e| Error::Failed(format!("cannot write a CSV table: {e}")))
}
