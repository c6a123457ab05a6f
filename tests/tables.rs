//! The table and plot tools from the outside: asperity-model, ensemble-mean, convergence-table, plot-figure.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{assert_refused, csv_rows, npy_f64, num, run, surface, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("tables", name)
}

/// asperity-model from a generated surface and from its PSD table: one row per model and load,
/// the closed-form limits, Persson's P(p) integrating to its area.
#[test]
fn asperity_model_meets_its_closed_form_limits() {
    let d = tmp("asperity");
    let s = d.join("s.npy");
    surface(&s, "256", "32");
    let m = d.join("m.csv");
    let pd = d.join("pd.csv");
    let o = run(tool("asperity-model")
        .arg(&s)
        .args(["--pressure", "1e-5,0.004", "--pressure-dist"])
        .arg(&pd)
        .args(["--bins", "400", "-o"])
        .arg(&m));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&m);
    let models: Vec<&str> = rows.iter().map(|r| r["model"].as_str()).collect();
    assert_eq!(models, ["gw", "bgt", "persson", "gw", "bgt", "persson"]);
    let (modulus, slope) = (8.0 / 3.0, 0.031);
    for r in &rows {
        assert!(
            (num(r, "rms_slope") - slope).abs() < 1e-10 * slope,
            "the generator sets ḡ exactly"
        );
        let p = num(r, "mean_pressure");
        assert!((num(r, "reduced_pressure") - p / (modulus * slope)).abs() < 1e-12);
        assert!((num(r, "kappa") - num(r, "area_fraction") * modulus * slope / p).abs() < 1e-9);
        match r["model"].as_str() {
            "bgt" => assert!((num(r, "kappa") - (2.0 * std::f64::consts::PI).sqrt()).abs() < 1e-9),
            "persson" if p < 1e-4 => {
                assert!((num(r, "kappa") - (8.0 / std::f64::consts::PI).sqrt()).abs() < 1e-6)
            }
            "gw" => {
                assert!(num(r, "contacts_per_area") > 0.0 && num(r, "alpha") > 1.5);
                let a = num(r, "area_fraction") / num(r, "contacts_per_area");
                assert!((num(r, "mean_contact_area") - a).abs() < 1e-9 * a);
            }
            _ => assert!(r["contacts_per_area"].is_empty(), "only gw resolves contacts"),
        }
    }
    // P(p) over [0, p̄ + 12 E'ḡ/√8) in 400 bins: midpoint sums of density and p·density give A/A0
    // and p̄ (the tail beyond holds e⁻³⁶ of the peak; the midpoint rule errs by ~1e-5 here).
    let persson =
        rows.iter().find(|r| r["model"] == "persson" && r["mean_pressure"] == "0.004").unwrap();
    let dist: Vec<_> =
        csv_rows(&pd).into_iter().filter(|r| r["mean_pressure"] == "0.004").collect();
    let width = num(&dist[1], "p") - num(&dist[0], "p");
    let area: f64 = dist.iter().map(|r| num(r, "density_nominal") * width).sum();
    let load: f64 = dist.iter().map(|r| num(r, "p") * num(r, "density_nominal") * width).sum();
    assert!((area / num(persson, "area_fraction") - 1.0).abs() < 1e-4, "{area}");
    assert!((load / 0.004 - 1.0).abs() < 1e-4, "{load}");
    // From the PSD table of the same surface: the same rms slope to the binning (a few per cent).
    let psd = d.join("psd.csv");
    assert!(run(tool("surface-stats").arg(&s).arg("--psd").arg(&psd)).status.success());
    let o = run(tool("asperity-model").arg(&psd).args(["--pressure", "0.004"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let g: f64 = rdr.records().next().unwrap().unwrap()
        [h.iter().position(|c| c == "rms_slope").unwrap()]
    .parse()
    .unwrap();
    assert!((g / slope - 1.0).abs() < 0.05, "ḡ from the PSD table: {g}");
}

/// asperity-model refuses bad loads and modulus, a flat surface, a table without q, bins of
/// zero and a missing input, and writes nothing.
#[test]
fn asperity_model_refuses_bad_input() {
    let d = tmp("asperity-bad");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let flat = d.join("flat.npy");
    std::fs::write(&flat, npy_f64(&[0.0; 16], 4, 4)).unwrap();
    let bad_table = d.join("bad.csv");
    std::fs::write(&bad_table, "k,psd\n1,2\n2,3\n").unwrap();
    let out = d.join("never.csv");
    let cases: Vec<Vec<std::ffi::OsString>> = vec![
        vec![s.clone().into(), "--pressure".into(), "-1".into()],
        vec![s.clone().into(), "--pressure".into(), "nan".into()],
        vec![s.clone().into(), "--pressure".into(), "0.01".into(), "--modulus".into(), "0".into()],
        vec![s.clone().into(), "--pressure".into(), "0.01".into(), "--bins".into(), "0".into()],
        vec![flat.into(), "--pressure".into(), "0.01".into()],
        vec![bad_table.into(), "--pressure".into(), "0.01".into()],
        vec![d.join("missing.npy").into(), "--pressure".into(), "0.01".into()],
    ];
    for args in cases {
        let o = run(tool("asperity-model").args(&args).arg("-o").arg(&out));
        assert_refused(&o, 2);
        assert!(!out.exists(), "{args:?} wrote a table");
    }
}

/// ensemble-mean: means and standard errors by key, empty fields left out of a column's mean.
#[test]
fn ensemble_mean_groups_by_key() {
    let d = tmp("ensemble");
    let (a, b, c) = (d.join("a.csv"), d.join("b.csv"), d.join("c.csv"));
    std::fs::write(&a, "x,v,w\n1,2.0,\n2,10,1\n").unwrap();
    std::fs::write(&b, "x,v,w\n1,4.0,3\n2,14,5\n").unwrap();
    std::fs::write(&c, "x,v,w\n1,6.0,5\n").unwrap();
    let out = d.join("m.csv");
    let o = run(tool("ensemble-mean")
        .arg(&a)
        .arg(&b)
        .arg(&c)
        .args(["--by", "x", "--value", "v,w", "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 2);
    // x = 1: v = 2, 4, 6 → mean 4, sd 2, se 2/√3; w = 3, 5 (the empty one left out) → 4, se 1.
    assert_eq!(rows[0]["x"], "1");
    assert_eq!(rows[0]["seeds"], "3");
    assert!(
        (num(&rows[0], "v") - 4.0).abs() < 1e-12
            && (num(&rows[0], "v_se") - 2.0 / 3f64.sqrt()).abs() < 1e-12
    );
    assert!(
        (num(&rows[0], "w") - 4.0).abs() < 1e-12 && (num(&rows[0], "w_se") - 1.0).abs() < 1e-12
    );
    // The 95 % interval of three values: mean ± t(0.975, 2) · se = 4 ± 4.303 · 2/√3.
    let half = 4.303 * 2.0 / 3f64.sqrt();
    assert!(
        (num(&rows[0], "v_ci_low") - (4.0 - half)).abs() < 1e-9
            && (num(&rows[0], "v_ci_high") - (4.0 + half)).abs() < 1e-9
    );
    // x = 2: two seeds.
    assert_eq!(rows[1]["seeds"], "2");
    assert!(
        (num(&rows[1], "v") - 12.0).abs() < 1e-12 && (num(&rows[1], "v_se") - 2.0).abs() < 1e-12
    );
    // KEY=FILE names the group; a single value has no standard error.
    let o = run(tool("ensemble-mean")
        .arg(format!("0.1={}", c.display()))
        .args(["--key", "load", "--value", "v"]));
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "load,seeds,v,v_se,v_ci_low,v_ci_high\n0.1,1,6,,,\n"
    );
    // A histogram bin that one table lacks counts as 0 there with --zero-missing: x = 2 is
    // missing from c.csv, so v = (10 + 14 + 0)/3.
    let o = run(tool("ensemble-mean").arg(&a).arg(&b).arg(&c).args([
        "--by",
        "x",
        "--value",
        "v",
        "--zero-missing",
        "v",
    ]));
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("\n2,2,8,"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    for args in [
        vec![a.display().to_string(), "--value".into(), "nope".into()],
        vec![format!("k={}", a.display()), b.display().to_string(), "--value".into(), "v".into()],
    ] {
        assert_refused(&run(tool("ensemble-mean").args(&args)), 2);
    }
}

/// plot-figure's log axes are labelled 1, 2, 5 of each decade as plain numbers, with a label
/// near both ends of the range (read back from the SVG's text).
#[test]
fn log_axes_are_labelled_one_two_five() {
    let d = tmp("ticks");
    let t = d.join("t.csv");
    std::fs::write(&t, "x,y\n1.7,0.004\n4,0.01\n16,0.03\n64,0.2\n90,0.3\n").unwrap();
    let prefix = d.join("f");
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("t={}", t.display()))
        .args(["--x", "x", "--y", "y", "--log-x", "--log-y", "-o"])
        .arg(&prefix));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(prefix.with_extension("svg")).unwrap();
    let labels: Vec<String> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| {
            t.split_once('>')
                .and_then(|(_, rest)| rest.split_once("</text>"))
                .map(|(l, _)| l.trim().to_string())
        })
        .filter(|l| !l.is_empty())
        .collect();
    for want in ["2", "5", "10", "20", "50", "0.005", "0.01", "0.02", "0.05", "0.1", "0.2"] {
        assert!(labels.iter().any(|l| l == want), "no label {want}: {labels:?}");
    }
    assert!(
        !labels.iter().any(|l| l.contains('e')
            && l.chars().any(|c| c.is_ascii_digit())
            && l != "x"
            && l != "y"),
        "{labels:?}"
    );
}

/// plot-figure: panels, error bars and curves; a table with nothing to draw is refused.
#[test]
fn plot_figure_draws_what_its_tables_hold() {
    let d = tmp("plot");
    let (pts, model, empty) = (d.join("pts.csv"), d.join("model.csv"), d.join("empty.csv"));
    std::fs::write(&pts, "x,a,a_se,b\n1,2,0.5,3\n2,4,0.5,5\n").unwrap();
    std::fs::write(&model, "x,a,b,model\n2,4.5,5.5,m1\n1,2.5,3.5,m1\n1,1,1,m2\n").unwrap();
    std::fs::write(&empty, "x,a,b\n").unwrap();
    let prefix = d.join("f");
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("data={}", pts.display()))
        .arg("--curve")
        .arg(format!("theory={}", model.display()))
        .args(["--group", "model", "--x", "x", "--y", "a", "--y", "b", "--err", "a=a_se", "-o"])
        .arg(&prefix));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for ext in ["png", "svg", "csv"] {
        assert!(d.join(format!("f.{ext}")).exists(), "f.{ext}");
    }
    let data = std::fs::read_to_string(d.join("f.csv")).unwrap();
    let mut lines = data.lines();
    assert_eq!(lines.next(), Some("series,kind,x,a,a_err,b"));
    // Curves come out in x order.
    assert!(
        data.contains(
            "theory model=m1,curve,1e0,2.5e0,,3.5e0\ntheory model=m1,curve,2e0,4.5e0,,5.5e0"
        ),
        "{data}"
    );
    // A series from standard input.
    let o = run(tool("plot-figure")
        .args(["lines", "--input", "piped=-", "--x", "x", "--y", "a", "-o"])
        .arg(d.join("p"))
        .stdin(std::fs::File::open(&pts).unwrap()));
    assert!(
        o.status.success() && d.join("p.png").exists(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("e={}", empty.display()))
        .args(["--x", "x", "--y", "a", "-o"])
        .arg(d.join("g")));
    assert_refused(&o, 2);
    assert!(!d.join("g.png").exists());
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("d={}", pts.display()))
        .args(["--x", "x", "--y", "a", "--err", "c=a_se", "-o"])
        .arg(d.join("g")));
    assert_refused(&o, 2);
}

/// One run through the chain into a folder convergence-table reads; P(p) in units of p_c.
fn refined_run(d: &Path, n: &str) -> PathBuf {
    let s = d.join(format!("s{n}.npy"));
    surface(&s, n, "8");
    let r = d.join(format!("r{n}"));
    let ok = |o: Output| assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    ok(run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.01", "-q", "-o"]).arg(&r)));
    ok(run(tool("hk-label").arg(r.join("pressure.npy")).arg("-o").arg(r.join("labels.npy"))));
    ok(run(tool("cluster-stats")
        .arg(r.join("labels.npy"))
        .arg(r.join("pressure.npy"))
        .arg("-o")
        .arg(r.join("clusters.csv"))
        .arg("--summary")
        .arg(r.join("totals.csv"))
        .args(["--pressure-unit", "contact", "--bins", "50", "--pressure-max", "5"])
        .arg("--pressure-dist")
        .arg(r.join("pressure-dist-pc.csv"))));
    ok(run(tool("hertz-fraction")
        .arg(r.join("clusters.csv"))
        .args(["--allow-too-few", "-o"])
        .arg(r.join("hertz.csv"))));
    r
}

/// cluster-stats' P(p) in units of p_c (`--pressure-unit contact`) integrates to one over the
/// real area, and its mean pressure is p_c.
#[test]
fn pressure_distribution_in_units_of_p_c_integrates_to_one() {
    let d = tmp("pressure-pc");
    let r64 = refined_run(&d, "64");
    let pd = csv_rows(&r64.join("pressure-dist-pc.csv"));
    let width = |b: &std::collections::HashMap<String, String>| num(b, "p_hi") - num(b, "p_lo");
    let integral: f64 = pd.iter().map(|b| num(b, "density") * width(b)).sum();
    // Pressures above 5 p_c are left out: at most a few nodes in a thousand here.
    assert!(integral <= 1.0 + 1e-12 && integral > 0.99, "∫P dp = {integral}");
    // In units of p_c the mean pressure is 1: Σ p·P·Δp over bins of 0.1 p_c, within half a
    // bin of the midpoints and the nodes beyond 5 p_c.
    let mean: f64 = pd.iter().map(|b| num(b, "p") * num(b, "density") * width(b)).sum();
    assert!((mean - 1.0).abs() < 0.05, "mean p / p_c = {mean}");
}

/// `ratio:seed=RUN` pairs of the same surface at two resolutions.
fn pair(ratio: &str, r: &Path) -> String {
    format!("{ratio}:1={}", r.display())
}

/// convergence-table on two resolutions of one surface: one row a resolution; with one seed a
/// mean without an interval, so nothing is said to have settled.
#[test]
fn convergence_table_reads_runs() {
    let d = tmp("convergence");
    let (r32, r64) = (refined_run(&d, "32"), refined_run(&d, "64"));
    let out = d.join("c.csv");
    let o = run(tool("convergence-table")
        .args([pair("4", &r32), pair("8", &r64)])
        .arg("-o")
        .arg(&out)
        .arg("--settled")
        .arg(d.join("settled.csv")));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["qa_over_qs"], "8");
    assert_eq!(rows[1]["seeds"], "1");
    assert_eq!(rows[1]["area_fraction_ci_low"], "");
    let settled = csv_rows(&d.join("settled.csv"));
    assert!(settled.iter().all(|r| r["settled_from_qa_over_qs"].is_empty()));
}

/// convergence-table refuses bad run names, a missing table and an output that is an input,
/// before anything is written.
#[test]
fn convergence_table_refuses_bad_runs() {
    let d = tmp("convergence-bad");
    let r32 = refined_run(&d, "32");
    let summary = r32.join("summary.csv");
    let before = std::fs::read(&summary).unwrap();
    for bad in [
        vec!["4=x".to_string()],
        vec![format!("four:1={}", r32.display())],
        vec![format!("4:1={}", d.join("nowhere").display())],
    ] {
        assert_refused(
            &run(tool("convergence-table").args(&bad).arg("-o").arg(d.join("bad.csv"))),
            2,
        );
        assert!(!d.join("bad.csv").exists());
    }
    assert_refused(&run(tool("convergence-table").arg(pair("4", &r32)).arg("-o").arg(&summary)), 2);
    assert_eq!(std::fs::read(&summary).unwrap(), before);
}
