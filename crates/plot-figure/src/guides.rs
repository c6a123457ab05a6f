//! Reference power laws (guides) y ∝ x^S: where each passes and over which part of the axis.

use crate::args::Lines;
use crate::legend::Stroke;
use crate::series::{Drawn, Series};
use gfmd::Error;

/// Which points a guide passes through.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Anchor {
    /// The middle of the axes (drawn across the panel).
    Mid,
    /// The points of smallest x (drawn over the lower side of the x axis).
    Low,
    /// The points of largest x (drawn over the upper side).
    High,
}

/// One --slope with its legend text and line.
pub struct Guide {
    pub exponent: f64,
    pub anchor: Anchor,
    pub label: String,
    pub stroke: Stroke,
}

/// The guides of --slope EXP[@low|@mid|@high], --slope-label and --slope-style.
pub fn guides(a: &Lines) -> gfmd::Result<Vec<Guide>> {
    a.slopes
        .iter()
        .enumerate()
        .map(|(n, spec)| {
            let (exp, anchor) = spec.split_once('@').unwrap_or((spec.as_str(), "mid"));
            let exponent =
                exp.trim().parse::<f64>().ok().filter(|s| s.is_finite()).ok_or_else(|| {
                    Error::input(format!("--slope must be a finite exponent, got {exp}"))
                })?;
            let anchor = match anchor {
                "mid" => Anchor::Mid,
                "low" => Anchor::Low,
                "high" => Anchor::High,
                other => {
                    return Err(Error::input(format!(
                        "--slope {spec}: the anchor is low, mid or high, got '{other}'"
                    )))
                }
            };
            let label = a.slope_label.get(n).cloned().unwrap_or_else(|| format!("∝ x^{exponent}"));
            let stroke = a.slope_style.get(n).copied().unwrap_or(Stroke::Dashed);
            Ok(Guide { exponent, anchor, label, stroke })
        })
        .collect()
}

/// The share of the points (in x order) an end anchor averages over, and the fewest.
const END_SHARE: usize = 10;
const END_FEWEST: usize = 3;

/// The mean of these values: geometric on a log axis, arithmetic on a linear one.
fn centre(v: impl Iterator<Item = f64>, log: bool) -> f64 {
    let v: Vec<f64> = v.collect();
    let n = v.len() as f64;
    if log {
        (v.iter().map(|x| x.ln()).sum::<f64>() / n).exp()
    } else {
        v.iter().sum::<f64>() / n
    }
}

impl Guide {
    /// The point the guide passes through in panel k and the x range it is drawn over, on axes
    /// spanning `x` and `y`: the middle of both axes for Mid; for Low (High) the centre of the
    /// tenth of the panel's points (at least three) with the smallest (largest) x, drawn from
    /// that end of the x axis over 65 % of it (in log x on a log axis).
    pub fn placement(
        &self,
        a: &Lines,
        series: &[Series],
        k: usize,
        x: (f64, f64),
        y: (f64, f64),
    ) -> ((f64, f64), (f64, f64)) {
        let mid = |(lo, hi): (f64, f64), log: bool| {
            if log {
                (lo * hi).sqrt()
            } else {
                0.5 * (lo + hi)
            }
        };
        let mut pts: Vec<(f64, f64)> = series
            .iter()
            .filter(|s| s.drawn == Drawn::Points)
            .flat_map(|s| s.xy(k, a.log_y))
            .collect();
        if self.anchor == Anchor::Mid || pts.is_empty() {
            return ((mid(x, a.log_x), mid(y, a.log_y)), x);
        }
        pts.sort_by(|p, q| p.0.total_cmp(&q.0));
        let n = (pts.len() / END_SHARE).max(END_FEWEST).min(pts.len());
        let end = if self.anchor == Anchor::Low { &pts[..n] } else { &pts[pts.len() - n..] };
        let at =
            (centre(end.iter().map(|p| p.0), a.log_x), centre(end.iter().map(|p| p.1), a.log_y));
        // The point 65 % of the way along the x axis from one end.
        let along = |t: f64| {
            if a.log_x {
                x.0 * (x.1 / x.0).powf(t)
            } else {
                x.0 + t * (x.1 - x.0)
            }
        };
        let span = if self.anchor == Anchor::Low { (x.0, along(0.65)) } else { (along(0.35), x.1) };
        (at, span)
    }
}
