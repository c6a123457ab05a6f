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

use crate::hertz::Estimator;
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

    /// The finite number in `row` under `name`; None for an empty or non-finite cell, an error
    /// for a missing column.
    fn number(&self, row: usize, name: &str) -> Result<Option<f64>> {
        let k = self.column(name)?;
        let cell = self.rows.get(row).and_then(|r| r.get(k));
        match cell.map(|c| c.trim()) {
            None | Some("") => Ok(None),
            Some(c) => c.parse::<f64>().map(|v| v.is_finite().then_some(v)).map_err(|_| {
                Error::input(format!("{}: {name} = {c:?} is not a number", self.path.display()))
            }),
        }
    }

    fn only_row(&self) -> Result<usize> {
        match self.rows.len() {
            1 => Ok(0),
            n => Err(Error::input(format!(
                "{}: {n} rows where one run's table has one",
                self.path.display()
            ))),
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
/// `small.fit_to` (None with fewer than two such bins). Both pressures must be bin edges.
fn small_p(bins: &[PressureBin], small: SmallP, what: &Path) -> Result<Vec<(String, Option<f64>)>> {
    let tol = 1e-9;
    for (name, edge) in [("--below", small.below), ("--fit-to", small.fit_to)] {
        let on_edge = bins.iter().any(|b| (b.hi - edge).abs() <= tol * edge.max(1.0));
        if !bins.is_empty() && !on_edge {
            return Err(Error::input(format!(
                "{}: {name} {edge} is not an edge of its P(p) bins",
                what.display()
            )));
        }
    }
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
    Ok(vec![
        ("p_density_first_bin".into(), bins.first().map(|b| b.density)),
        ("area_share_below".into(), (!bins.is_empty()).then_some(below)),
        ("p_density_at_zero".into(), at_zero),
        ("p_density_slope".into(), slope),
    ])
}

fn read_run(run: &RunDir) -> Result<RunRow> {
    let summary = Csv::read(&run.dir.join("summary.csv"))?;
    let totals = Csv::read(&run.dir.join("totals.csv"))?;
    let hertz = Csv::read(&run.dir.join("hertz.csv"))?;
    let (s, t) = (summary.only_row()?, totals.only_row()?);
    let values = vec![
        ("area_fraction".to_string(), summary.number(s, "area_fraction")?),
        ("kappa".to_string(), summary.number(s, "kappa")?),
        // Clusters in the whole box L² (per a² the count would shrink with the grid spacing).
        ("clusters".to_string(), totals.number(t, "clusters")?),
    ];
    let est = hertz.column("estimator")?;
    let hertz = (0..hertz.rows.len())
        .map(|i| Ok((hertz.rows[i][est].clone(), hertz.number(i, "hertz_fraction")?)))
        .collect::<Result<_>>()?;
    let bins = pressure_bins(&run.dir)?;
    Ok(RunRow { run: run.clone(), values, hertz, bins })
}

/// Refuses two P(p) tables with different bins (a run without contact has none, which fits).
fn same_bins(a: &[PressureBin], b: &[PressureBin], what: &Path) -> Result<()> {
    let same = a.is_empty()
        || b.is_empty()
        || (a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x.lo - y.lo).abs() < 1e-12 && (x.hi - y.hi).abs() < 1e-12));
    if same {
        return Ok(());
    }
    Err(Error::input(format!(
        "{}: its P(p) table has other bins than the others; give every run the same --bins \
         and --pressure-max",
        what.display()
    )))
}

/// ∫ |P_a(p) − P_b(p)| dp over the same bins; None if either run has no contact.
fn l1_distance(a: &[PressureBin], b: &[PressureBin]) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    Some(a.iter().zip(b).map(|(x, y)| (x.density - y.density).abs() * (x.hi - x.lo)).sum())
}

/// The study's tables, each as CSV text.
pub struct RefinementTables {
    /// One row per run: q_a/q_s, seed and every quantity.
    pub per_seed: String,
    /// One row per q_a/q_s: `seeds` (runs), then for each quantity its mean, `_se`, `_ci_low`,
    /// `_ci_high` over the seeds that have a value (the interval empty for one) and `_seeds`.
    pub ensemble: String,
    /// P(p) per q_a/q_s, the mean density over the seeds per bin: qa_over_qs, p_lo, p_hi, p,
    /// density, density_se, seeds.
    pub pressure_dist: String,
    /// Per quantity, the q_a/q_s from which no refinement changes it by more than the
    /// half-width of its 95 % interval over the seeds (at whichever of the two resolutions has
    /// more seeds with a value, the finer on a tie), the change being
    /// the mean over the seeds solved at both of their paired differences (one surface per
    /// seed); empty if the last refinement does. With the last change, its seeds and the
    /// interval it is held against.
    pub settled: String,
}

fn cell(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// The rows of `runs` ordered by q_a/q_s then seed, with every estimator's Hertzian share, the
/// small-p end of P(p) and the L1 distance of each run's P(p) to the next coarser resolution of
/// the same seed. Refuses a run given twice and P(p) tables of different bins.
fn per_seed_rows(runs: &[RunDir], small: SmallP) -> Result<Vec<RunRow>> {
    let mut rows: Vec<RunRow> = runs.iter().map(read_run).collect::<Result<_>>()?;
    rows.sort_by(|a, b| a.run.ratio.total_cmp(&b.run.ratio).then(a.run.seed.cmp(&b.run.seed)));
    for w in rows.windows(2) {
        if w[0].run.ratio == w[1].run.ratio && w[0].run.seed == w[1].run.seed {
            return Err(Error::input(format!(
                "q_a/q_s = {} and seed {} are given twice ({} and {})",
                w[0].run.ratio,
                w[0].run.seed,
                w[0].run.dir.display(),
                w[1].run.dir.display()
            )));
        }
    }
    if let Some(reference) = rows.iter().find(|r| !r.bins.is_empty()) {
        for r in &rows {
            same_bins(&reference.bins, &r.bins, &r.run.dir)?;
        }
    }
    // The fitted estimators are always columns, and any other a table names (eq4, where the
    // runs' q_s/q_l was known).
    let mut estimators: Vec<String> =
        Estimator::FITTED.iter().map(|e| e.name().to_string()).collect();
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
        let tail = small_p(&r.bins, small, &r.run.dir)?;
        r.values.extend(tail);
    }
    for i in 0..rows.len() {
        let coarser = (0..i).rev().find(|&j| {
            rows[j].run.seed == rows[i].run.seed && rows[j].run.ratio < rows[i].run.ratio
        });
        let d = coarser.and_then(|j| l1_distance(&rows[j].bins, &rows[i].bins));
        rows[i].values.push((L1.into(), d));
    }
    Ok(rows)
}

/// The column of the L1 distance: a distance, read as it is, not as a quantity that settles.
const L1: &str = "l1_to_coarser";

/// Mean, standard error and 95 % interval of one quantity over the seeds that have it.
struct Spread {
    mean: Option<f64>,
    se: Option<f64>,
    interval: Option<(f64, f64)>,
    seeds: usize,
}

impl Spread {
    fn of(v: &[f64]) -> Spread {
        let (mean, se) = mean_and_standard_error(v);
        Spread { mean, se, interval: mean_interval_95(v), seeds: v.len() }
    }
}

/// One resolution: its runs and every quantity's spread.
struct Level<'a> {
    ratio: f64,
    runs: &'a [RunRow],
    stats: Vec<Spread>,
}

fn levels(rows: &[RunRow]) -> Vec<Level<'_>> {
    let mut out: Vec<Level> = Vec::new();
    let mut start = 0;
    while start < rows.len() {
        let ratio = rows[start].run.ratio;
        let end = start + rows[start..].iter().take_while(|r| r.run.ratio == ratio).count();
        let group = &rows[start..end];
        let stats = (0..group[0].values.len())
            .map(|q| Spread::of(&group.iter().filter_map(|r| r.values[q].1).collect::<Vec<_>>()))
            .collect();
        out.push(Level { ratio, runs: group, stats });
        start = end;
    }
    out
}

/// The mean over the seeds of both levels of quantity `q`'s change from `a` to `b`, and the
/// number of those seeds.
fn paired_change(a: &Level, b: &Level, q: usize) -> Option<(f64, usize)> {
    let diffs: Vec<f64> = b
        .runs
        .iter()
        .filter_map(|fine| {
            let coarse = a.runs.iter().find(|r| r.run.seed == fine.run.seed)?;
            Some(fine.values[q].1? - coarse.values[q].1?)
        })
        .collect();
    let n = diffs.len();
    (n > 0).then(|| (diffs.iter().sum::<f64>() / n as f64, n))
}

/// Where quantity `q` settles: (q_a/q_s from which it does, the last change, its seeds, the
/// last interval's half-width).
fn settled_from(levels: &[Level], q: usize) -> (Option<f64>, Option<(f64, usize)>, Option<f64>) {
    let step = |i: usize| -> (Option<(f64, usize)>, Option<f64>) {
        let change = paired_change(&levels[i], &levels[i + 1], q);
        // The spread over surfaces barely depends on the resolution: it is taken where more
        // seeds measure it, the finer resolution on a tie.
        let (coarse, fine) = (&levels[i].stats[q], &levels[i + 1].stats[q]);
        let spread = if coarse.seeds > fine.seeds { coarse } else { fine };
        let half = spread.interval.map(|(lo, hi)| 0.5 * (hi - lo));
        (change, half)
    };
    let steps: Vec<_> = (0..levels.len().saturating_sub(1)).map(step).collect();
    let mut from = None;
    for (i, s) in steps.iter().enumerate().rev() {
        match s {
            (Some((change, _)), Some(half)) if change.abs() <= *half => {
                from = Some(levels[i].ratio)
            }
            _ => break,
        }
    }
    let (change, half) = steps.last().copied().unwrap_or((None, None));
    (from, change.map(|(c, n)| (c.abs(), n)), half)
}

fn pressure_table(levels: &[Level]) -> String {
    let mut out = String::from("qa_over_qs,p_lo,p_hi,p,density,density_se,seeds\n");
    for level in levels {
        let Some(with_bins) = level.runs.iter().find(|r| !r.bins.is_empty()) else { continue };
        for (k, bin) in with_bins.bins.iter().enumerate() {
            let v: Vec<f64> =
                level.runs.iter().filter_map(|r| r.bins.get(k)).map(|b| b.density).collect();
            let (mean, se) = mean_and_standard_error(&v);
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{}",
                level.ratio,
                bin.lo,
                bin.hi,
                0.5 * (bin.lo + bin.hi),
                cell(mean),
                cell(se),
                v.len()
            );
        }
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
        let _ = write!(ensemble, ",{n},{n}_se,{n}_ci_low,{n}_ci_high,{n}_seeds");
    }
    ensemble.push('\n');
    for l in &levels {
        let _ = write!(ensemble, "{},{}", l.ratio, l.runs.len());
        for st in &l.stats {
            let _ = write!(
                ensemble,
                ",{},{},{},{},{}",
                cell(st.mean),
                cell(st.se),
                cell(st.interval.map(|c| c.0)),
                cell(st.interval.map(|c| c.1)),
                st.seeds
            );
        }
        ensemble.push('\n');
    }

    let mut settled = String::from(
        "quantity,settled_from_qa_over_qs,last_change,last_change_seeds,last_half_interval,resolutions\n",
    );
    for (q, n) in names.iter().enumerate().filter(|(_, n)| *n != L1) {
        let (from, change, half) = settled_from(&levels, q);
        let _ = writeln!(
            settled,
            "{n},{},{},{},{},{}",
            cell(from),
            cell(change.map(|c| c.0)),
            change.map(|c| c.1.to_string()).unwrap_or_default(),
            cell(half),
            levels.len()
        );
    }

    Ok(RefinementTables { per_seed, ensemble, pressure_dist: pressure_table(&levels), settled })
}
