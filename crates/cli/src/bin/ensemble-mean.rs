//! ensemble-mean: mean and standard error over an ensemble of CSV tables (one per seed).

use clap::Parser;
use gfmd::field::write_text;
use gfmd::stats::{mean_and_standard_error, mean_interval_95};
use gfmd::Error;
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
/// histogram). Groups keep the order in which they first appear.
#[derive(Parser)]
#[command(name = "ensemble-mean", version)]
struct Args {
    /// Tables, one per seed, as FILE or KEY=FILE.
    #[arg(required = true)]
    tables: Vec<String>,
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
    /// Output CSV ('-' for standard output).
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
}

/// A number, or a flag (`true` 1, `false` 0: its mean is the share of seeds where it holds).
fn number_or_truth(field: &str) -> Option<f64> {
    match field.trim() {
        "true" => Some(1.0),
        "false" => Some(0.0),
        v => v.parse::<f64>().ok(),
    }
}

struct Group {
    key: Vec<String>,
    rows: usize,
    values: Vec<Vec<f64>>,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("ensemble-mean", || {
        let a = gfmd_cli::parse::<Args>();
        let mut groups: Vec<Group> = Vec::new();
        // Where each key's group is in `groups` (which keeps the order of first appearance).
        let mut index: std::collections::HashMap<Vec<String>, usize> =
            std::collections::HashMap::new();
        let keyed = a.tables.iter().any(|t| t.contains('='));
        for spec in &a.tables {
            let (key, path) = match spec.split_once('=') {
                Some((k, f)) => (k.to_string(), std::path::Path::new(f)),
                None if keyed => {
                    return Err(Error::input(format!(
                        "give every table as KEY=FILE or none: '{spec}' has no key"
                    )))
                }
                None => (String::new(), std::path::Path::new(spec.as_str())),
            };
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
            for rec in rdr.records() {
                let rec = rec.map_err(|e| Error::input_at(e.to_string(), path))?;
                let key: Vec<String> = std::iter::once(key.clone())
                    .chain(by.iter().map(|&i| rec.get(i).unwrap_or("").trim().to_string()))
                    .collect();
                let k = match index.get(&key) {
                    Some(&k) => k,
                    None => {
                        index.insert(key.clone(), groups.len());
                        groups.push(Group { key, rows: 0, values: vec![Vec::new(); values.len()] });
                        groups.len() - 1
                    }
                };
                groups[k].rows += 1;
                for (slot, &i) in values.iter().enumerate() {
                    if let Some(v) = rec.get(i).and_then(number_or_truth).filter(|v| v.is_finite())
                    {
                        groups[k].values[slot].push(v);
                    }
                }
            }
        }
        for z in &a.zero_missing {
            if !a.values.contains(z) {
                return Err(Error::input(format!(
                    "--zero-missing {z} is not one of the --value columns"
                )));
            }
        }
        let tables = a.tables.len();
        for g in &mut groups {
            for (v, name) in g.values.iter_mut().zip(&a.values) {
                if a.zero_missing.contains(name) && g.rows < tables {
                    v.extend(std::iter::repeat_n(0.0, tables - g.rows));
                }
            }
        }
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
        for g in &groups {
            let mut row: Vec<String> =
                g.key.iter().skip(if keyed { 0 } else { 1 }).cloned().collect();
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
        let bytes =
            w.into_inner().map_err(|e| Error::Failed(format!("cannot write a CSV table: {e}")))?;
        if a.output.as_os_str() == "-" {
            gfmd_cli::print_bytes(&bytes)
        } else {
            write_text(&a.output, &String::from_utf8_lossy(&bytes))
        }
    })
}
