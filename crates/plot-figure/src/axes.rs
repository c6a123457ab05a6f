//! Axis ranges, tick labels and units of the figures.

/// The range of an axis over these (finite) values, padded (a factor 1.5 on a log axis, 5 % on a
/// linear one); 1 to 10 without values. `None` where the padded range or its width is not a
/// finite number (values near ±1.8e308), or a log axis would reach down to zero: such an axis
/// cannot be drawn.
pub fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return Some((1.0, 10.0));
    }
    let (lo, hi) = if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-12 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    };
    let drawable = lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && (!log || lo > 0.0);
    drawable.then_some((lo, hi))
}

/// Tick labels: plain numbers (0.002, 20, 500) from 10⁻³ to 10⁵, powers of ten beyond.
pub fn tick(v: f64, log: bool) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let decade = v.abs().log10().floor();
    let mantissa = v.abs() / 10f64.powf(decade);
    let (mantissa, decade) =
        if mantissa >= 9.999_999 { (1.0, decade + 1.0) } else { (mantissa, decade) };
    if (-3.0..5.0).contains(&decade) {
        // Enough decimals for the first significant digits, none trailing.
        let decimals =
            if log { (-decade).max(0.0) as usize } else { (2.0 - decade).max(0.0) as usize };
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else if log {
        let sign = if v < 0.0 { "-" } else { "" };
        format!("{sign}{mantissa:.0}e{decade:.0}")
    } else {
        format!("{v:.1e}")
    }
}

/// The labelled and the light ticks of a log axis over [lo, hi]: 1, 2 and 5 of each decade over
/// up to four decades (1 of each beyond, so that labels do not run into each other), every
/// digit where fewer than three of those fall inside, so that both ends of a short range are
/// labelled; the light ones at every digit.
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let at = |mantissas: &[f64]| -> Vec<f64> {
        (d0..=d1)
            .flat_map(|d| mantissas.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
            .collect()
    };
    let digits: Vec<f64> = (1..10).map(f64::from).collect();
    let mut bold = at(if d1 - d0 > 4 { &[1.0] } else { &[1.0, 2.0, 5.0] });
    if bold.len() < 3 {
        bold = at(&digits);
    }
    (bold, at(&digits))
}

/// The length unit a map's axes or heights are drawn in: the SI prefix of metres that puts
/// `span` (in metres) between 1 and 1000, as (metres per unit, its name); metres beyond.
pub fn length_unit(span: f64) -> (f64, &'static str) {
    const UNITS: [(f64, &str); 5] =
        [(1.0, "m"), (1e-3, "mm"), (1e-6, "µm"), (1e-9, "nm"), (1e-12, "pm")];
    UNITS.into_iter().find(|(f, _)| span.abs() / f >= 1.0).unwrap_or(UNITS[4])
}
