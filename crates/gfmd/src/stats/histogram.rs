//! Histograms normalised as probability densities: linear, logarithmic, and logarithmic in
//! whole nodes for cluster areas, with the standard error over runs of each bin's density.

use super::sample::mean_and_standard_error;

/// A histogram bin: [lo, hi), count and density (count / (total · width)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    /// Lower edge (included), in the values' unit.
    pub lo: f64,
    /// Upper edge (excluded), in the values' unit; a histogram's last bin may also count values
    /// at and beyond it (see each histogram).
    pub hi: f64,
    /// Number of values in the bin.
    pub count: usize,
    /// count / (total · (hi − lo)): the probability density, in inverse units of the values,
    /// with total the number of values the histogram counted.
    pub density: f64,
}

/// Logarithmic histogram of the positive finite values, `bins_per_decade` bins a decade (at
/// least 1) from just below the smallest value to past the largest, normalised as a
/// probability density. Empty if no value is positive.
pub fn log_histogram(values: &[f64], bins_per_decade: usize) -> Vec<Bin> {
    let pos: Vec<f64> = values.iter().copied().filter(|v| *v > 0.0 && v.is_finite()).collect();
    if pos.is_empty() {
        return Vec::new();
    }
    let min = pos.iter().copied().fold(f64::INFINITY, f64::min);
    let max = pos.iter().copied().fold(0.0, f64::max);
    let step = 1.0 / bins_per_decade.max(1) as f64;
    // Bin edges at min·10^(k·step); the tiny margin keeps the minimum inside bin 0.
    let lo0 = min * (1.0 - 1e-12);
    let nb = (((max / lo0).log10() / step).floor() as usize) + 1;
    let mut counts = vec![0usize; nb];
    for v in &pos {
        let b = (((v / lo0).log10() / step).floor() as usize).min(nb - 1);
        counts[b] += 1;
    }
    let total = pos.len() as f64;
    counts
        .iter()
        .enumerate()
        .map(|(b, &c)| {
            let lo = lo0 * 10f64.powf(b as f64 * step);
            let hi = lo0 * 10f64.powf((b + 1) as f64 * step);
            Bin { lo, hi, count: c, density: c as f64 / (total * (hi - lo)) }
        })
        .collect()
}

/// Linear histogram with `bins` bins (at least 1) over [lo, hi], normalised as a probability
/// density over the values it counts: non-finite values and values below `lo` are left out,
/// values from `hi` on are counted in the last bin. Bins of width 1 from `lo` if hi ≤ lo.
pub fn linear_histogram(values: &[f64], bins: usize, lo: f64, hi: f64) -> Vec<Bin> {
    let mut h = LinearCounts::new(bins, lo, hi);
    for v in values {
        h.add(*v);
    }
    h.bins()
}

/// A [`linear_histogram`] counted one value at a time (values that are not all in memory).
#[derive(Clone, Debug)]
pub struct LinearCounts {
    lo: f64,
    width: f64,
    counts: Vec<usize>,
    total: usize,
}

impl LinearCounts {
    /// No values yet in `bins` bins over [lo, hi] (as [`linear_histogram`]).
    pub fn new(bins: usize, lo: f64, hi: f64) -> Self {
        let bins = bins.max(1);
        let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
        LinearCounts { lo, width, counts: vec![0; bins], total: 0 }
    }

    /// Count one value (left out if not finite or below `lo`).
    pub fn add(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        let b = ((v - self.lo) / self.width).floor();
        if b >= 0.0 {
            let last = self.counts.len() - 1;
            self.counts[(b as usize).min(last)] += 1;
            self.total += 1;
        }
    }

    /// The bins with the counts so far (their edges do not depend on the counts).
    pub fn bins(&self) -> Vec<Bin> {
        let (lo, width, total) = (self.lo, self.width, self.total);
        self.counts
            .iter()
            .enumerate()
            .map(|(b, &c)| Bin {
                lo: lo + b as f64 * width,
                hi: lo + (b + 1) as f64 * width,
                count: c,
                density: if total > 0 { c as f64 / (total as f64 * width) } else { 0.0 },
            })
            .collect()
    }
}

/// The standard error over runs of each bin's density: every run's sample is put in the same
/// bins (contiguous, as a histogram of the pooled sample gives them) and its own density taken
/// (count / (its values in range · width)); the spread of those densities over the runs, √n
/// in the denominator. None with fewer than two runs.
pub fn density_standard_errors<R: AsRef<[f64]>>(bins: &[Bin], runs: &[R]) -> Vec<Option<f64>> {
    if bins.is_empty() {
        return Vec::new();
    }
    let per_run: Vec<Vec<f64>> = runs
        .iter()
        .map(|values| {
            let mut d = RunDensity::new(bins);
            for v in values.as_ref() {
                d.add(*v, bins);
            }
            d.densities(bins)
        })
        .collect();
    density_spread(bins.len(), &per_run)
}

/// One run's counts in the bins of a pooled histogram, one value at a time: what
/// [`density_standard_errors`] takes of each run.
#[derive(Clone, Debug)]
pub struct RunDensity {
    counts: Vec<usize>,
    total: usize,
}

impl RunDensity {
    /// No values yet in `bins` (non-empty, contiguous).
    pub fn new(bins: &[Bin]) -> Self {
        RunDensity { counts: vec![0; bins.len()], total: 0 }
    }

    /// Count one value (left out if not finite or outside the bins).
    pub fn add(&mut self, v: f64, bins: &[Bin]) {
        let (Some(first), Some(last)) = (bins.first(), bins.last()) else { return };
        if v.is_finite() && v >= first.lo && v <= last.hi {
            let k = bins.partition_point(|b| b.lo <= v).saturating_sub(1);
            self.counts[k] += 1;
            self.total += 1;
        }
    }

    /// The run's density in each bin (0 where it has no value in range).
    pub fn densities(&self, bins: &[Bin]) -> Vec<f64> {
        let total = self.total;
        self.counts
            .iter()
            .zip(bins)
            .map(|(&c, b)| if total > 0 { c as f64 / (total as f64 * (b.hi - b.lo)) } else { 0.0 })
            .collect()
    }
}

/// The standard error over runs of the density in each of `bins` bins, from each run's
/// densities ([`RunDensity::densities`]); None with fewer than two runs.
pub fn density_spread(bins: usize, per_run: &[Vec<f64>]) -> Vec<Option<f64>> {
    (0..bins)
        .map(|k| {
            let densities: Vec<f64> = per_run.iter().map(|d| d[k]).collect();
            if densities.len() < 2 {
                None
            } else {
                mean_and_standard_error(&densities).1
            }
        })
        .collect()
}

/// Logarithmic histogram of cluster areas in whole nodes: bins of `bins_per_decade` per decade
/// where that is wider than a node, one node count per bin below (areas are whole numbers of
/// nodes of area `node_area`, so narrower log bins would alternate between holding a count and
/// holding none). Edges lie halfway between node counts, from half a node on (the same for
/// every table); `density` is count / (total · width),
/// and each bin's `mean` is the mean area of its clusters (the geometric centre when empty).
pub fn whole_node_log_histogram(
    areas: &[f64],
    bins_per_decade: usize,
    node_area: f64,
) -> Vec<(Bin, f64)> {
    let nodes: Vec<f64> = areas
        .iter()
        .filter(|a| **a > 0.0 && a.is_finite())
        .map(|a| (a / node_area).round().max(1.0))
        .collect();
    if nodes.is_empty() || !(node_area > 0.0) {
        return Vec::new();
    }
    let max = nodes.iter().fold(0.0f64, |hi, v| hi.max(*v));
    let ratio = 10f64.powf(1.0 / bins_per_decade.max(1) as f64);
    // The edges start at half a node whatever the data, so that the tables of several seeds
    // share their bins (bins below the smallest cluster are empty).
    let mut edges = vec![0.5];
    while *edges.last().expect("one edge") < max + 0.5 {
        let last = *edges.last().expect("one edge");
        // The next log edge, moved to the half-integer below it, but at least one node on.
        let next = ((last * ratio).floor() + 0.5).max(last + 1.0);
        edges.push(next);
    }
    let mut counts = vec![(0usize, 0.0f64); edges.len() - 1];
    for v in &nodes {
        let k = (edges.partition_point(|e| e <= v) - 1).min(counts.len() - 1);
        counts[k].0 += 1;
        counts[k].1 += v;
    }
    let total = nodes.len() as f64;
    counts
        .iter()
        .zip(edges.windows(2))
        .map(|(&(c, sum), e)| {
            let (lo, hi) = (e[0] * node_area, e[1] * node_area);
            // The geometric middle, taken root by root so that areas near 1e200 do not overflow.
            let mean = if c > 0 { sum / c as f64 * node_area } else { lo.sqrt() * hi.sqrt() };
            (Bin { lo, hi, count: c, density: c as f64 / (total * (hi - lo)) }, mean)
        })
        .collect()
}
