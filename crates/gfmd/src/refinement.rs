//! One surface solved at several resolutions q_a/q_s (the nested surfaces of
//! [`surface`](crate::surface)): what each run gives (A/A0, κ, clusters per area, the Hertzian
//! share of each estimator, the small-p end of P(p) in units of the mean contact pressure p_c),
//! the L1 distance between the P(p) of successive resolutions of one seed, the mean and 95 %
//! interval of every quantity over the seeds, and the resolution from which each quantity
//! changes by less than its interval on refinement.
//!
//! A run is a folder of the pipeline: `summary.csv` (gfmd-relax), `totals.csv` (cluster-stats
//! --summary), `hertz.csv` (hertz-fraction) and `pressure-dist-pc.csv` (cluster-stats
//! --pressure-dist --pressure-unit contact, the same bins for every run).

use crate::stats::{linear_fit, mean_and_standard_error, mean_interval_95};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One run of the study: its resolution, its seed, its folder.
#[derive(Clone, Debug)]
pub struct RunDir {
    /// q_a/q_s of the run.
    pub ratio: f64,
    /// The seed of its surface, as written in the tables.
    pub seed: String,
    /// The run's folder.
    pub dir: PathBuf,
}

/// Where the small-p end of P(p) is read, in units of p_c.
#[derive(Clone, Copy, Debug)]
pub struct SmallP {
    /// The share of the real area below this pressure is reported.
    pub below: f64,
    /// P(p) = P(0) + s·p is fitted to the bins below this pressure.
    pub fit_to: f64,
}

/// A CSV table as text cells under a header.
struct Csv {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Result<Csv> {
        crate::output::note_input(path);
        let fail = |e: csv::Error| Error::input(format!("{}: {e}", path.display()));
        let mut rdr = csv::Reader::from_path(path).map_err(fail)?;
        let header = rdr.headers().map_err(fail)?.iter().map(str::to_string).collect();
        let mut rows = Vec::new();
        for rec in rdr.records() {
            rows.push(rec.map_err(fail)?.iter().map(str::to_string).collect());
        }
        Ok(Csv { path: path.to_path_buf(), header, rows })
    }

    fn column(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| Error::input(format!("{}: no column {name}", self.path.display())))
    }

    /// The finite number in `row` under `name`; None for an empty or non-finite cell.
    fn number(&self, row: usize, name: &str) -> Result<Option<f64>> {
        let cell = self.rows.get(row).and_then(|r| r.get(self.column(name).ok()?));
        match cell.map(|c| c.trim()) {
            None | Some("") => Ok(None),
            Some(c) => c.parse::<f64>().map(|v| v.is_finite().then_some(v)).map_err(|_| {
                Error::input(format!("{}: {name} = {c:?} is not a number", self.path.display()))
            }),
        }
    }

    fn only_row(&self) -> Result<usize> {
        match self.rows.len() {
            0 => Err(Error::input(format!("{}: no rows", self.path.display()))),
            n => Ok(n - 1),
        }
    }
}

/// One bin of a run's P(p): [lo, hi) in units of p_c and its density per p_c.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PressureBin {
    lo: f64,
    hi: f64,
    density: f64,
}

/// What one run gives.
struct RunRow {
    run: RunDir,
    /// (quantity, value) in the order of the table's columns.
    values: Vec<(String, Option<f64>)>,
    /// (estimator, Hertzian share) as hertz.csv lists them: none where it found too few
    /// clusters to fit.
    hertz: Vec<(String, Option<f64>)>,
    bins: Vec<PressureBin>,
}

fn pressure_bins(dir: &Path) -> Result<Vec<PressureBin>> {
    let t = Csv::read(&dir.join("pressure-dist-pc.csv"))?;
    (0..t.rows.len())
        .map(|i| {
            let get = |name| {
                t.number(i, name)?.ok_or_else(|| {
                    Error::input(format!("{}: row {} has no {name}", t.path.display(), i + 1))
                })
            };
            Ok(PressureBin { lo: get("p_lo")?, hi: get("p_hi")?, density: get("density")? })
        })
        .collect()
}

/// The small-p end of P(p): the density of the first bin, the share of the area below
/// `small.below`, and P(0) and the slope of a straight line fitted to the bins below
/// `small.fit_to` (None with fewer than two such bins).
fn small_p(bins: &[PressureBin], small: SmallP) -> Vec<(String, Option<f64>)> {
    let tol = 1e-9;
    let below: f64 =
        bins.iter().filter(|b| b.hi <= small.below + tol).map(|b| b.density * (b.hi - b.lo)).sum();
    let fit: Vec<&PressureBin> = bins.iter().filter(|b| b.hi <= small.fit_to + tol).collect();
    let (slope, at_zero) = if fit.len() >= 2 {
        let x: Vec<f64> = fit.iter().map(|b| 0.5 * (b.lo + b.hi)).collect();
        let y: Vec<f64> = fit.iter().map(|b| b.density).collect();
        let (s, c) = linear_fit(&x, &y);
        (Some(s), Some(c))
    } else {
        (None, None)
    };
    vec![
        ("p_density_first_bin".into(), bins.first().map(|b| b.density)),
        ("area_share_below".into(), (!bins.is_empty()).then_some(below)),
        ("p_density_at_zero".into(), at_zero),
        ("p_density_slope".into(), slope),
    ]
}

fn read_run(run: &RunDir) -> Result<RunRow> {
    let summary = Csv::read(&run.dir.join("summary.csv"))?;
    let totals = Csv::read(&run.dir.join("totals.csv"))?;
    let hertz = Csv::read(&run.dir.join("hertz.csv"))?;
    let (s, t) = (summary.only_row()?, totals.only_row()?);
    let values = vec![
        ("area_fraction".to_string(), summary.number(s, "area_fraction")?),
        ("kappa".to_string(), summary.number(s, "kappa")?),
        ("contacts_per_area".to_string(), totals.number(t, "contacts_per_area")?),
    ];
    let est = hertz.column("estimator")?;
    let hertz = (0..hertz.rows.len())
        .map(|i| Ok((hertz.rows[i][est].clone(), hertz.number(i, "hertz_fraction")?)))
        .collect::<Result<_>>()?;
    let bins = pressure_bins(&run.dir)?;
    Ok(RunRow { run: run.clone(), values, hertz, bins })
}

/// ∫ |P_a(p) − P_b(p)| dp over bins that must be the same.
fn l1_distance(a: &[PressureBin], b: &[PressureBin], what: &str) -> Result<f64> {
    let same = a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| (x.lo - y.lo).abs() < 1e-12 && (x.hi - y.hi).abs() < 1e-12);
    if !same {
        return Err(Error::input(format!(
            "{what}: the P(p) tables have different bins; give every run the same \
             --bins and --pressure-max"
        )));
    }
    Ok(a.iter().zip(b).map(|(x, y)| (x.density - y.density).abs() * (x.hi - x.lo)).sum())
}

/// The study's tables, each as CSV text.
pub struct RefinementTables {
    /// One row per run: q_a/q_s, seed and every quantity.
    pub per_seed: String,
    /// One row per q_a/q_s: `seeds`, then for each quantity its mean, `_se`, `_ci_low`,
    /// `_ci_high` over the seeds (the interval empty for one seed).
    pub ensemble: String,
    /// P(p) per q_a/q_s, the mean density over the seeds per bin: qa_over_qs, p_lo, p_hi, p,
    /// density, density_se, seeds.
    pub pressure_dist: String,
    /// Per quantity, the q_a/q_s from which no refinement changes its mean by more than the
    /// half-width of its 95 % interval at the finer resolution (empty if the last one does),
    /// with the last change and interval.
    pub settled: String,
}

fn cell(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// The rows of `runs` ordered by q_a/q_s then seed, with the L1 distance of each run's P(p)
/// to the next coarser resolution of the same seed.
fn per_seed_rows(runs: &[RunDir], small: SmallP) -> Result<Vec<RunRow>> {
    let mut rows: Vec<RunRow> = runs.iter().map(read_run).collect::<Result<_>>()?;
    rows.sort_by(|a, b| a.run.ratio.total_cmp(&b.run.ratio).then(a.run.seed.cmp(&b.run.seed)));
    // Every estimator any run fitted is a column; a run that fitted none leaves it empty.
    let mut estimators: Vec<String> = Vec::new();
    for (name, _) in rows.iter().flat_map(|r| &r.hertz) {
        if !estimators.contains(name) {
            estimators.push(name.clone());
        }
    }
    for r in &mut rows {
        for e in &estimators {
            let share = r.hertz.iter().find(|(n, _)| n == e).and_then(|(_, v)| *v);
            r.values.push((format!("hertz_fraction_{e}"), share));
        }
        let tail = small_p(&r.bins, small);
        r.values.extend(tail);
    }
    for i in 0..rows.len() {
        let coarser = (0..i).rev().find(|&j| {
            rows[j].run.seed == rows[i].run.seed && rows[j].run.ratio < rows[i].run.ratio
        });
        let d = match coarser {
            Some(j) => Some(l1_distance(
                &rows[j].bins,
                &rows[i].bins,
                &rows[i].run.dir.display().to_string(),
            )?),
            None => None,
        };
        rows[i].values.push(("l1_to_coarser".into(), d));
    }
    Ok(rows)
}

/// Mean, standard error and 95 % interval of one quantity over the seeds.
struct Spread {
    mean: Option<f64>,
    se: Option<f64>,
    interval: Option<(f64, f64)>,
}

/// Every quantity's spread at one resolution.
struct Level {
    ratio: f64,
    seeds: usize,
    stats: Vec<Spread>,
}

fn levels(rows: &[RunRow]) -> Vec<Level> {
    let mut out: Vec<Level> = Vec::new();
    let mut start = 0;
    while start < rows.len() {
        let ratio = rows[start].run.ratio;
        let end = start + rows[start..].iter().take_while(|r| r.run.ratio == ratio).count();
        let group = &rows[start..end];
        let stats = (0..group[0].values.len())
            .map(|q| {
                let v: Vec<f64> = group.iter().filter_map(|r| r.values[q].1).collect();
                let (mean, se) = mean_and_standard_error(&v);
                Spread { mean, se, interval: mean_interval_95(&v) }
            })
            .collect();
        out.push(Level { ratio, seeds: group.len(), stats });
        start = end;
    }
    out
}

/// The q_a/q_s from which quantity `q` stays within its interval, the last change and the
/// last interval's half-width.
fn settled_from(levels: &[Level], q: usize) -> (Option<f64>, Option<f64>, Option<f64>) {
    let step = |i: usize| -> Option<(f64, f64)> {
        let (a, b) = (levels[i].stats[q].mean?, levels[i + 1].stats[q].mean?);
        let (lo, hi) = levels[i + 1].stats[q].interval?;
        Some(((b - a).abs(), 0.5 * (hi - lo)))
    };
    let steps: Vec<Option<(f64, f64)>> = (0..levels.len().saturating_sub(1)).map(step).collect();
    let last = steps.last().copied().flatten();
    let mut from = None;
    for (i, s) in steps.iter().enumerate().rev() {
        match s {
            Some((change, half)) if change <= half => from = Some(levels[i].ratio),
            _ => break,
        }
    }
    (from, last.map(|s| s.0), last.map(|s| s.1))
}

fn pressure_table(rows: &[RunRow]) -> String {
    let mut out = String::from("qa_over_qs,p_lo,p_hi,p,density,density_se,seeds\n");
    let mut start = 0;
    while start < rows.len() {
        let ratio = rows[start].run.ratio;
        let end = start + rows[start..].iter().take_while(|r| r.run.ratio == ratio).count();
        let group = &rows[start..end];
        for (k, bin) in group[0].bins.iter().enumerate() {
            let v: Vec<f64> =
                group.iter().filter_map(|r| r.bins.get(k)).map(|b| b.density).collect();
            let (mean, se) = mean_and_standard_error(&v);
            let _ = writeln!(
                out,
                "{ratio},{},{},{},{},{},{}",
                bin.lo,
                bin.hi,
                0.5 * (bin.lo + bin.hi),
                cell(mean),
                cell(se),
                v.len()
            );
        }
        start = end;
    }
    out
}

/// The study's tables from its runs.
pub fn refinement_tables(runs: &[RunDir], small: SmallP) -> Result<RefinementTables> {
    if runs.is_empty() {
        return Err(Error::input("no runs given"));
    }
    let rows = per_seed_rows(runs, small)?;
    let names: Vec<String> = rows[0].values.iter().map(|(n, _)| n.clone()).collect();

    let mut per_seed = format!("qa_over_qs,seed,{}\n", names.join(","));
    for r in &rows {
        let cells: Vec<String> = r.values.iter().map(|(_, v)| cell(*v)).collect();
        let _ = writeln!(per_seed, "{},{},{}", r.run.ratio, r.run.seed, cells.join(","));
    }

    let levels = levels(&rows);
    let mut ensemble = String::from("qa_over_qs,seeds");
    for n in &names {
        let _ = write!(ensemble, ",{n},{n}_se,{n}_ci_low,{n}_ci_high");
    }
    ensemble.push('\n');
    for l in &levels {
        let _ = write!(ensemble, "{},{}", l.ratio, l.seeds);
        for st in &l.stats {
            let _ = write!(
                ensemble,
                ",{},{},{},{}",
                cell(st.mean),
                cell(st.se),
                cell(st.interval.map(|c| c.0)),
                cell(st.interval.map(|c| c.1))
            );
        }
        ensemble.push('\n');
    }

    let mut settled = String::from(
        "quantity,settled_from_qa_over_qs,last_change,last_half_interval,resolutions\n",
    );
    for (q, n) in names.iter().enumerate() {
        let (from, change, half) = settled_from(&levels, q);
        let _ = writeln!(
            settled,
            "{n},{},{},{},{}",
            cell(from),
            cell(change),
            cell(half),
            levels.len()
        );
    }

    Ok(RefinementTables { per_seed, ensemble, pressure_dist: pressure_table(&rows), settled })
}
