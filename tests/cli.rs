//! The tools from the outside: exit codes, messages, no half-written output, shell pipelines.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{f64_bytes, npy, run, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("cli", name)
}

fn assert_refused(out: &Output, code: i32) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains("error:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn surface(path: &Path, n: &str, qs: &str) {
    let o = run(tool("gen-surface")
        .args(["--n", n, "--hurst", "0.3", "--qs", qs, "--rms-slope", "0.031", "-o"])
        .arg(path));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn gen_surface_refuses_impossible_parameters_and_writes_nothing() {
    let d = tmp("gen");
    let out = d.join("s.npy");
    let cases: &[&[&str]] = &[
        &["--n", "64", "--hurst", "0.5", "--qs", "40", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "0.5", "--ql", "8", "--qs", "8", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "0.5", "--ql", "0.5", "--qs", "8", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "1.5", "--qs", "8", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "0.5", "--qs", "8", "--rms-slope", "0"],
        &["--n", "3", "--hurst", "0.5", "--qs", "1.5", "--rms-slope", "0.03"],
    ];
    for args in cases {
        let o = run(tool("gen-surface").args(*args).arg("-o").arg(&out));
        assert_refused(&o, 2);
        assert!(!out.exists(), "{args:?} left an output");
    }
    let o = run(tool("gen-surface").args([
        "--n",
        "16",
        "--hurst",
        "0.5",
        "--qs",
        "4",
        "--rms-slope",
        "0.03",
        "-o",
        "/nonexistent/dir/s.npy",
    ]));
    assert_refused(&o, 2);
}

#[test]
fn same_seed_same_bytes_on_any_thread_count() {
    let d = tmp("seed");
    let mk = |name: &str, threads: &str| {
        let o = run(tool("gen-surface")
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "--n",
                "64",
                "--hurst",
                "0.3",
                "--qs",
                "16",
                "--rms-slope",
                "0.031",
                "--seed",
                "5",
                "-o",
            ])
            .arg(d.join(name)));
        assert!(o.status.success());
        std::fs::read(d.join(name)).unwrap()
    };
    assert_eq!(mk("a.npy", "1"), mk("b.npy", "2"));
}

#[test]
fn whole_chain_through_files_and_pipes() {
    let d = tmp("chain");
    let s = d.join("s.npy");
    surface(&s, "128", "16");
    let stats = run(tool("surface-stats").arg(&s));
    let text = String::from_utf8_lossy(&stats.stdout).to_string();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for col in ["nx", "ny", "dx", "dy", "rms_height", "rms_slope"] {
        assert!(header.contains(&col), "{col} missing from {header:?}");
    }
    let r = d.join("run");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.004", "-q", "--history"])
        .arg(d.join("h.csv"))
        .arg("-o")
        .arg(&r));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(r.join("summary.csv")).unwrap();
    let head = summary.lines().next().unwrap();
    for col in
        ["n", "mean_pressure", "area_fraction", "iterations", "residual", "seconds", "solver"]
    {
        assert!(head.split(',').any(|c| c == col), "{col} missing from summary");
    }
    let hist = std::fs::read_to_string(d.join("h.csv")).unwrap();
    assert!(hist.starts_with("iteration,seconds,residual,area_fraction"));
    let labels = d.join("labels.npy");
    let o = run(tool("hk-label").arg(r.join("pressure.npy")).arg("-o").arg(&labels).arg("--count"));
    assert!(o.status.success());
    let k: usize = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
    assert!(k > 0);
    let clusters = d.join("clusters.csv");
    let o = run(tool("cluster-stats")
        .arg(&labels)
        .arg(r.join("pressure.npy"))
        .arg("--heights")
        .arg(&s)
        .arg("-o")
        .arg(&clusters));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(&clusters).unwrap();
    assert_eq!(table.lines().count(), k + 1);
    // Σ cluster loads = total load = p̄ N².
    let load: f64 =
        table.lines().skip(1).map(|l| l.split(',').nth(3).unwrap().parse::<f64>().unwrap()).sum();
    assert!((load / (0.004 * 128.0 * 128.0) - 1.0).abs() < 1e-9, "{load}");
    // hertz-fraction reads the table from a pipe.
    let o = run(Command::new("sh").arg("-c").arg(format!(
        "cat {} | {} - --min-clusters 2",
        clusters.display(),
        Path::new(env!("CARGO_BIN_EXE_hertz-fraction")).display()
    )));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("estimator,a_star,")
            && out.contains("\ncluster,")
            && out.contains("\nsplit,"),
        "{out} {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn gfmd_relax_refuses_bad_input_and_unconverged_runs_write_nothing() {
    let d = tmp("relax");
    let s = d.join("s.npy");
    surface(&s, "64", "16");
    for p in ["0", "-1", "nan"] {
        let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", p, "-o"]).arg(d.join("r")));
        assert_refused(&o, 2);
    }
    // Not converged within --max-iter: exit 1, nothing that looks like a result.
    let r = d.join("short");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002", "--max-iter", "3", "-q", "-o"])
        .arg(&r));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("residual"));
    assert!(!r.join("pressure.npy").exists() && !r.join("summary.csv").exists());
    // A sidecar that disagrees with the array.
    std::fs::write(
        d.join("s.json"),
        r#"{"dx":1,"dy":1,"unit":"a","periodic":true,"nx":32,"ny":64}"#,
    )
    .unwrap();
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002", "-o"]).arg(d.join("r2")));
    assert_refused(&o, 2);
    // Not a .npy at all.
    std::fs::write(d.join("junk.npy"), b"not an array").unwrap();
    let o = run(tool("gfmd-relax")
        .arg(d.join("junk.npy"))
        .args(["--pressure", "0.002", "-o"])
        .arg(d.join("r3")));
    assert_refused(&o, 2);
}

#[test]
fn cluster_tools_refuse_bad_input() {
    let d = tmp("clusters");
    let (s, s2) = (d.join("s.npy"), d.join("s2.npy"));
    surface(&s, "64", "16");
    surface(&s2, "32", "8");
    let l = d.join("l.npy");
    assert!(run(tool("hk-label").arg(&s).arg("-o").arg(&l)).status.success());
    // Labels and pressure of different shapes.
    assert_refused(&run(tool("cluster-stats").arg(&l).arg(&s2).arg("-o").arg(d.join("c.csv"))), 2);
    // A float array given as labels.
    assert_refused(&run(tool("cluster-stats").arg(&s).arg(&s).arg("-o").arg(d.join("c.csv"))), 2);
    // An empty table.
    std::fs::write(d.join("empty.csv"), "cluster,area,load\n").unwrap();
    assert_refused(&run(tool("hertz-fraction").arg(d.join("empty.csv"))), 2);
    // A roughness ratio that cannot be q_s/q_l.
    for r in ["0", "-4", "nan", "inf", "0.5"] {
        assert_refused(
            &run(tool("hertz-fraction").arg(d.join("empty.csv")).args(["--roughness-ratio", r])),
            2,
        );
    }
}

/// `--pressure P1,P2,…` solves each load in one process into RUN/p<P>/, the same files and the
/// same solution as separate runs; a bad load in the list is refused before anything is written.
#[test]
fn gfmd_relax_load_sweep_writes_one_folder_per_load() {
    let d = tmp("sweep");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let sweep = d.join("sweep");
    let o =
        run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.001,0.003", "-q", "-o"]).arg(&sweep));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for load in ["0.001", "0.003"] {
        let single = d.join(format!("single{load}"));
        let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", load, "-q", "-o"]).arg(&single));
        assert!(o.status.success());
        let dir = sweep.join(format!("p{load}"));
        assert!(dir.join("summary.csv").exists(), "{} has no summary", dir.display());
        // The second load starts from the first (no multi-resolution start on 64²), so the
        // sweep reaches the same solution by another path: the same contact nodes, the same
        // pressure to well within the tolerance.
        let (a, b) = (
            gfmd::field::read_field(&dir.join("pressure.npy")).unwrap(),
            gfmd::field::read_field(&single.join("pressure.npy")).unwrap(),
        );
        let p_mean: f64 = load.parse().unwrap();
        assert!(
            a.data.iter().zip(b.data.iter()).all(|(x, y)| (*x > 0.0) == (*y > 0.0)),
            "{load}: contact sets differ"
        );
        let worst =
            a.data.iter().zip(b.data.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6 * p_mean, "{load}: pressures differ by {worst:e}");
    }
    let bad = d.join("bad");
    assert_refused(
        &run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.001,-2", "-q", "-o"]).arg(&bad)),
        2,
    );
    assert!(!bad.exists(), "a refused sweep created its folder");
}

/// In a pipe: a closed stdout ends a tool quietly; data on stdout stays data; every tool
/// names itself in --version.
#[test]
fn tools_behave_in_pipes() {
    let d = tmp("pipes");
    let s = d.join("s.npy");
    surface(&s, "256", "16");
    let bin = Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap().to_path_buf();
    let r = d.join("r");
    assert!(run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.004", "-q", "-o"]).arg(&r))
        .status
        .success());
    // 256 KB of labels into a pipe that is closed at once; and the stats row likewise.
    for cmd in [
        format!(
            "{} {} -o - | true; echo \"status ${{PIPESTATUS[0]}}\"",
            bin.join("hk-label").display(),
            r.join("pressure.npy").display()
        ),
        format!(
            "{} {} | true; echo \"status ${{PIPESTATUS[0]}}\"",
            bin.join("surface-stats").display(),
            s.display()
        ),
    ] {
        let o = run(Command::new("bash").arg("-c").arg(&cmd));
        let (err, out) = (String::from_utf8_lossy(&o.stderr), String::from_utf8_lossy(&o.stdout));
        assert!(err.is_empty(), "{cmd}: {err}");
        // 0 if the row went out before the reader closed, 141 (SIGPIPE) if not; never 101 (panic).
        assert!(out.contains("status 0") || out.contains("status 141"), "{cmd}: {out}");
    }
    // Labels to stdout: the count goes to stderr, stdout is exactly the .npy.
    let o = run(tool("hk-label").arg(r.join("pressure.npy")).args(["-o", "-", "--count"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.starts_with(b"\x93NUMPY"));
    let k: usize = String::from_utf8_lossy(&o.stderr).trim().parse().expect("the count on stderr");
    let file = d.join("l.npy");
    let o2 = run(tool("hk-label").arg(r.join("pressure.npy")).arg("-o").arg(&file));
    assert!(o2.status.success());
    assert_eq!(
        o.stdout,
        std::fs::read(&file).unwrap(),
        "stdout carried more than the labels ({k} clusters)"
    );
    for name in TOOLS {
        let o = run(tool(name).arg("--version"));
        let v = String::from_utf8_lossy(&o.stdout);
        assert!(v.starts_with(&format!("{name} ")), "{name} --version says {v}");
    }
}

/// Runs that cannot succeed are refused up front (exit 2, nothing written): a tolerance below
/// what float64 reaches or not below 1, an approach at or past full contact, a load far past it.
#[test]
fn gfmd_relax_refuses_impossible_runs() {
    let d = tmp("impossible");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let cases: &[&[&str]] = &[
        &["--pressure", "0.002", "--tol", "1e-16"],
        &["--pressure", "0.002", "--tol", "inf"],
        &["--pressure", "0.002", "--tol", "1"],
        &["--approach", "100"],
        &["--pressure", "1e10"],
        &["--pressure", "0.002", "--modulus", "1e-300"],
    ];
    for args in cases {
        let r = d.join("r");
        let o = run(tool("gfmd-relax").arg(&s).args(*args).arg("-q").arg("-o").arg(&r));
        assert_refused(&o, 2);
        assert!(!r.join("pressure.npy").exists(), "{args:?} wrote a result");
    }
}

fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let headers = rdr.headers().unwrap().clone();
    rdr.records()
        .map(|r| {
            headers
                .iter()
                .zip(r.unwrap().iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &std::collections::HashMap<String, String>, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("{col} = '{}'", row[col]))
}

/// asperity-model from a generated surface and from its PSD table: one row per model and load,
/// the closed-form limits, Persson's P(p) integrating to its area; bad input refused, nothing written.
#[test]
fn asperity_model_rows_limits_and_refusals() {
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
    // Refused: bad loads and modulus, a flat surface, a table without q, bins of zero.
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

/// A float64 .npy of shape (ny, nx).
fn npy_f64(values: &[f64], ny: usize, nx: usize) -> Vec<u8> {
    npy("<f8", &format!("({ny}, {nx})"), &f64_bytes(values))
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
fn plot_figure_panels_errors_and_curves() {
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

/// Sizes from headers and arguments are checked before anything is allocated.
#[test]
fn hostile_sizes_are_refused_before_allocating() {
    let d = tmp("sizes");
    // A header that claims 1e6 x 1e6 float64 in front of 800 bytes.
    let b = npy("<f8", "(1000000, 1000000)", &[0u8; 800]);
    let liar = d.join("liar.npy");
    std::fs::write(&liar, &b).unwrap();
    for t in ["surface-stats", "asperity-model", "hk-label"] {
        let mut c = tool(t);
        c.arg(&liar);
        if t == "asperity-model" {
            c.args(["--pressure", "0.01"]);
        }
        if t == "hk-label" {
            c.args(["-o"]).arg(d.join("l.npy"));
        }
        let o = run(&mut c);
        assert_refused(&o, 2);
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("only 800 bytes of data follow"),
            "{t}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // A label map with one label 4294967295 (a 309 GB table if allocated by label value).
    let labels = d.join("labels.npy");
    let data: Vec<u8> =
        [0u32, u32::MAX, 7, u32::MAX].iter().flat_map(|v| v.to_le_bytes()).collect();
    let b = npy("<u4", "(2, 2)", &data);
    std::fs::write(&labels, &b).unwrap();
    let p = d.join("p.npy");
    std::fs::write(&p, npy_f64(&[0.0, 1.0, 2.0, 3.0], 2, 2)).unwrap();
    let table = d.join("c.csv");
    let o = run(tool("cluster-stats").arg(&labels).arg(&p).arg("-o").arg(&table));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&table);
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0]["cluster"].as_str(), rows[1]["cluster"].as_str()), ("7", "4294967295"));
    assert_eq!(rows[1]["nodes"], "2");
    // Arguments that would need more memory than any machine has, or overflow.
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "gen-surface",
            vec![
                "--n".into(),
                "65536".into(),
                "--qs".into(),
                "8".into(),
                "--hurst".into(),
                "0.3".into(),
                "--rms-slope".into(),
                "0.031".into(),
                "-o".into(),
                d.join("g.npy").display().to_string(),
            ],
        ),
        (
            "gen-surface",
            vec![
                "--n".into(),
                "4611686018427387904".into(),
                "--qs".into(),
                "8".into(),
                "--hurst".into(),
                "0.3".into(),
                "--rms-slope".into(),
                "0.031".into(),
                "-o".into(),
                d.join("g.npy").display().to_string(),
            ],
        ),
        (
            "import-surface",
            vec![
                s.display().to_string(),
                "--pixel-size".into(),
                "1".into(),
                "--unit".into(),
                "um".into(),
                "--resample".into(),
                "1000000".into(),
                "-o".into(),
                d.join("r.npy").display().to_string(),
            ],
        ),
        (
            "gfmd-study",
            vec![
                "stability".into(),
                "--n".into(),
                "1048576".into(),
                "-o".into(),
                d.join("st.csv").display().to_string(),
            ],
        ),
        (
            "cluster-stats",
            vec![
                labels.display().to_string(),
                p.display().to_string(),
                "--bins".into(),
                "4000000000".into(),
                "--pressure-dist".into(),
                d.join("pd.csv").display().to_string(),
            ],
        ),
        ("gfmd-bench", vec!["--n".into(), "0".into()]),
        ("gfmd-bench", vec!["--repeat".into(), "0".into()]),
        ("gfmd-bench", vec!["--fresh-memory".into(), "0".into()]),
        ("gfmd-bench", vec!["--fresh-memory".into(), "100000000".into()]),
        ("gfmd-bench", vec!["--fresh-memory".into(), "18446744073709551615".into()]),
        ("gfmd-bench", vec!["--parts".into(), "0".into()]),
        ("gfmd-bench", vec!["--parts".into(), "4294967296".into()]),
        ("gfmd-bench", vec!["--parts".into(), "100000".into()]),
    ];
    for (t, args) in cases {
        let o = run(tool(t).args(&args));
        assert_refused(&o, 2);
        let err = String::from_utf8_lossy(&o.stderr);
        if args.iter().any(|a| {
            a == "65536" || a == "1000000" || a == "1048576" || a == "100000000" || a == "100000"
        }) {
            assert!(err.contains("of memory"), "{t} {args:?}: {err}");
        }
    }
    assert!(std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .all(|e| !e.file_name().to_string_lossy().contains(".tmp")));
}

fn file_type(p: &Path) -> std::fs::FileType {
    std::fs::symlink_metadata(p).unwrap().file_type()
}

/// An output that is a FIFO or a device is written through, a symlink keeps pointing
/// at its (replaced) target, a directory is refused.
#[test]
fn outputs_that_are_not_regular_files_are_respected() {
    use std::os::unix::fs::FileTypeExt;
    let d = tmp("special");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let model = |out: &Path| {
        run(tool("asperity-model").arg(&s).args(["--pressure", "0.004", "-o"]).arg(out))
    };
    // FIFO: a reader takes what is written; the FIFO is still a FIFO.
    let fifo = d.join("fifo.csv");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = model(&fifo);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(reader.join().unwrap().starts_with("model,mean_pressure,area_fraction,kappa"));
    assert!(file_type(&fifo).is_fifo());
    // Symlinks, to a file and dangling: the link stays, the target gets the table.
    let target = d.join("target.csv");
    std::fs::write(&target, "old").unwrap();
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    assert!(model(&link).status.success());
    assert!(file_type(&link).is_symlink());
    assert!(std::fs::read_to_string(&target).unwrap().starts_with("model,"));
    let dangling = d.join("dangling.csv");
    std::os::unix::fs::symlink("made-by-the-tool.csv", &dangling).unwrap();
    assert!(model(&dangling).status.success());
    assert!(file_type(&dangling).is_symlink() && d.join("made-by-the-tool.csv").exists());
    // A character device made here (only where mknod is allowed: as root).
    let null = d.join("null");
    if Command::new("mknod").arg(&null).args(["c", "1", "3"]).status().is_ok_and(|s| s.success()) {
        assert!(model(&null).status.success());
        assert!(file_type(&null).is_char_device(), "the device node was replaced");
        let labels = run(tool("hk-label").arg(&s).arg("-o").arg(&null));
        assert!(labels.status.success(), "{}", String::from_utf8_lossy(&labels.stderr));
        assert!(file_type(&null).is_char_device());
    }
    // A directory is refused, and nothing is written into it.
    let dir = d.join("dir.csv");
    std::fs::create_dir(&dir).unwrap();
    assert_refused(&model(&dir), 2);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    // And no output is written over an input.
    let labels = d.join("l.npy");
    assert!(run(tool("hk-label").arg(&s).arg("-o").arg(&labels)).status.success());
    let before = std::fs::read(&s).unwrap();
    for (t, args) in [
        (
            "cluster-stats",
            vec![labels.clone().into_os_string(), s.clone().into(), "-o".into(), s.clone().into()],
        ),
        ("hk-label", vec![s.clone().into(), "-o".into(), s.clone().into()]),
        ("surface-stats", vec![s.clone().into(), "--psd".into(), s.clone().into()]),
    ] {
        assert_refused(&run(tool(t).args(&args)), 2);
    }
    assert_eq!(before, std::fs::read(&s).unwrap());
}

/// The files of one result are written together or not at all.
#[test]
fn multi_file_outputs_commit_together() {
    let d = tmp("commit");
    // gen-surface writes s.npy and s.json: with s.json a folder, neither appears.
    std::fs::create_dir(d.join("s.json")).unwrap();
    let o = run(tool("gen-surface")
        .args(["--n", "64", "--hurst", "0.3", "--qs", "8", "--rms-slope", "0.031", "-o"])
        .arg(d.join("s.npy")));
    assert_refused(&o, 2);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("directory"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!d.join("s.npy").exists());
    // gfmd-relax with RUN/summary.csv a folder: refused before the solve, nothing written.
    let s = d.join("t.npy");
    surface(&s, "64", "8");
    let r = d.join("run");
    std::fs::create_dir_all(r.join("summary.csv")).unwrap();
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.004", "-q", "--fields", "gap", "-o"])
        .arg(&r));
    assert_refused(&o, 2);
    let left: Vec<String> = std::fs::read_dir(&r)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["summary.csv"], "{left:?}");
    // plot-figure draws into temporaries: a failed draw (missing folder) leaves nothing.
    let table = d.join("t.csv");
    std::fs::write(&table, "x,y\n1,2\n2,3\n").unwrap();
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("a={}", table.display()))
        .args(["--x", "x", "--y", "y", "-o"])
        .arg(d.join("missing/f")));
    assert_refused(&o, 2);
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("Os {"),
        "a raw debug error: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// An interrupt removes the temporaries; a result is either whole or absent.
#[test]
fn interrupts_leave_no_temporaries() {
    let d = tmp("interrupt");
    for (k, delay_ms) in [40u64, 120, 250, 400, 600, 900].into_iter().enumerate() {
        let out = d.join(format!("s{k}.npy"));
        let mut child = tool("gen-surface")
            .args(["--n", "2048", "--hurst", "0.3", "--qs", "64", "--rms-slope", "0.031", "-o"])
            .arg(&out)
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        unsafe {
            libc::kill(child.id() as i32, libc::SIGINT);
        }
        let status = child.wait().unwrap();
        assert!(matches!(status.code(), Some(0) | Some(130)), "after {delay_ms} ms: {status:?}");
        let (npy, json) = (out.exists(), out.with_extension("json").exists());
        assert_eq!(npy, json, "after {delay_ms} ms: the field and its sidecar must land together");
        // A signal after the renames finds the result in place; then it is whole.
        if npy {
            let o = run(tool("surface-stats").arg(&out));
            assert!(
                o.status.success(),
                "after {delay_ms} ms ({status:?}): {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    let temps: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(temps.is_empty(), "temporaries left: {temps:?}");
}

/// Values that cannot be right get a message and exit 2 instead of a result.
#[test]
fn bad_values_are_refused() {
    let d = tmp("values");
    let s = d.join("s.npy");
    surface(&s, "128", "16");
    let r = d.join("r");
    assert!(run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.004", "-q", "-o"]).arg(&r))
        .status
        .success());
    let labels = d.join("l.npy");
    assert!(run(tool("hk-label").arg(r.join("pressure.npy")).arg("-o").arg(&labels))
        .status
        .success());
    let table = d.join("c.csv");
    assert!(run(tool("cluster-stats")
        .arg(&labels)
        .arg(r.join("pressure.npy"))
        .arg("-o")
        .arg(&table))
    .status
    .success());
    let good = std::fs::read_to_string(&table).unwrap();
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let hostile = |row: &str| {
        let mut l = lines.clone();
        l[1] = row.to_string();
        l.join("\n") + "\n"
    };
    let n_cols = lines[0].split(',').count();
    let row = |area: &str, load: &str| {
        let mut f: Vec<String> = lines[1].split(',').map(String::from).collect();
        f[2] = area.into();
        f[3] = load.into();
        assert_eq!(f.len(), n_cols);
        f.join(",")
    };
    for (area, load) in [("-3", "0.1"), ("inf", "0.1"), ("NaN", "0.1"), ("3", "-1")] {
        let bad = d.join("bad.csv");
        std::fs::write(&bad, hostile(&row(area, load))).unwrap();
        let o = run(tool("hertz-fraction").arg(&bad).args(["--min-clusters", "2"]));
        assert_refused(&o, 2);
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("row 2"),
            "{area},{load}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    lines.truncate(lines.len());
    assert_refused(
        &run(tool("hertz-fraction").arg(&table).args(["--a-real", "10", "--min-clusters", "2"])),
        2,
    );
    for rr in ["0", "-4", "nan"] {
        assert_refused(&run(tool("hertz-fraction").arg(&table).args(["--roughness-ratio", rr])), 2);
    }
    // cluster-stats: a band that cannot normalise.
    for (ql, qs) in [("0", "16"), ("16", "4"), ("1", "inf")] {
        let o = run(tool("cluster-stats")
            .arg(&labels)
            .arg(r.join("pressure.npy"))
            .args(["--ql", ql, "--qs", qs, "--load-area"])
            .arg(d.join("la.csv")));
        assert_refused(&o, 2);
    }
    // import-surface: a crop whose end overflows, decimal commas, a truncated matrix.
    let m = d.join("m.txt");
    std::fs::write(&m, "1 2 3\n4 5 6\n7 8 9\n").unwrap();
    let imp = |file: &Path, extra: &[&str]| {
        run(tool("import-surface")
            .arg(file)
            .args(["--pixel-size", "1", "--unit", "um"])
            .args(extra)
            .arg("-o")
            .arg(d.join("i.npy")))
    };
    assert_refused(&imp(&m, &["--crop", "18446744073709551615,0,10,10"]), 2);
    assert!(
        imp(&m, &["--crop", "0,0,2,2"]).status.success(),
        "the comma form of --crop is accepted"
    );
    assert!(imp(&m, &["--crop", "0", "0", "2", "2"]).status.success());
    let comma = d.join("comma.txt");
    std::fs::write(&comma, "1,5 2,5\n3,5 4,5\n").unwrap();
    let o = imp(&comma, &[]);
    assert_refused(&o, 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("decimal commas"));
    let cut = d.join("cut.txt");
    std::fs::write(&cut, "1 2 3\n4 5 6\n7 8").unwrap();
    assert_refused(&imp(&cut, &[]), 2);
    // plot-figure: a slope that is not a number, a map of zero pixels.
    let t = d.join("t.csv");
    std::fs::write(&t, "x,y\n1,2\n2,3\n").unwrap();
    assert_refused(
        &run(tool("plot-figure")
            .args(["lines", "--input"])
            .arg(format!("a={}", t.display()))
            .args(["--x", "x", "--y", "y", "--slope", "NaN", "-o"])
            .arg(d.join("f"))),
        2,
    );
    assert_refused(
        &run(tool("plot-figure")
            .args(["map", "--heights"])
            .arg(&s)
            .arg("--labels")
            .arg(&labels)
            .args(["--pixels", "0", "-o"])
            .arg(d.join("f"))),
        2,
    );
    assert!(!d.join("f.png").exists() && !d.join("i.npy.tmp").exists());
}

/// Usage errors carry the tool's prefix, negative numbers reach the tool, a failed
/// write to standard output is a failed run (exit 1) in every tool.
#[test]
fn messages_and_exit_codes_are_uniform() {
    let d = tmp("messages");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let o = run(tool("gfmd-relax").arg(&s).arg("--bogus"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("gfmd-relax: error: unexpected argument '--bogus'"), "{err}");
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "-0.002", "-o"]).arg(d.join("r")));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_refused(&o, 2);
    assert!(err.contains("positive") && !err.contains("-- -0.002"), "{err}");
    for (t, args) in [
        ("surface-stats", vec![s.display().to_string()]),
        ("asperity-model", vec![s.display().to_string(), "--pressure".into(), "0.01".into()]),
        ("hk-label", vec![s.display().to_string(), "-o".into(), "-".into()]),
        ("import-surface", vec!["--formats".into()]),
    ] {
        let cmd =
            format!("{} {} > /dev/full", tool(t).get_program().to_string_lossy(), args.join(" "));
        let o = run(Command::new("bash").arg("-c").arg(&cmd));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(err.contains(&format!("{t}: error:")) && !err.contains("panicked"), "{cmd}: {err}");
    }
    // A named pipe (process substitution) is read once, not rewound.
    let cmd =
        format!("{} <(cat {})", tool("surface-stats").get_program().to_string_lossy(), s.display());
    let o = run(Command::new("bash").arg("-c").arg(&cmd));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("nx,ny,dx,dy,unit,periodic,rms_height"));
}

const TOOLS: [&str; 13] = [
    "gen-surface",
    "surface-stats",
    "gfmd-relax",
    "hk-label",
    "cluster-stats",
    "hertz-fraction",
    "import-surface",
    "gfmd-study",
    "gfmd-bench",
    "asperity-model",
    "ensemble-mean",
    "convergence-table",
    "plot-figure",
];

/// Every option of every tool says what it is in --help.
#[test]
fn every_option_is_described_in_help() {
    let mut missing = Vec::new();
    let commands: Vec<Vec<&str>> = TOOLS
        .iter()
        .flat_map(|t| match *t {
            "gfmd-study" => vec![vec![*t, "error-vs-time"], vec![*t, "stability"]],
            "plot-figure" => vec![vec![*t, "lines"], vec![*t, "map"]],
            _ => vec![vec![*t]],
        })
        .collect();
    for cmd in commands {
        let o = run(tool(cmd[0]).args(&cmd[1..]).arg("--help"));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let indent = l.len() - l.trim_start().len();
            let t = l.trim_start();
            if !(2..=6).contains(&indent)
                || !(t.starts_with('-') || t.starts_with('<') || t.starts_with('['))
                || t.contains("--help")
                || t.contains("--version")
            {
                continue;
            }
            // The description: after two spaces on the same line, or on the next, indented line;
            // a bare "[default: …]" does not count.
            let same = t.split_once("  ").map(|(_, r)| r.trim()).unwrap_or("");
            let next = lines
                .get(i + 1)
                .filter(|n| n.starts_with("          "))
                .map(|n| n.trim())
                .unwrap_or("");
            let desc = if same.is_empty() { next } else { same };
            if desc.is_empty() || desc.starts_with("[default") || desc.starts_with("[possible") {
                missing.push(format!("{}: {}", cmd.join(" "), t));
            }
        }
        assert!(text.contains("Usage:"), "{cmd:?}");
    }
    assert!(missing.is_empty(), "options without a description:\n{}", missing.join("\n"));
}

/// `-h` starts with what the tool does, and `GFMD_MAN_DIR` (what `make man` sets) writes a man
/// page per tool and subcommand whose NAME line says the same, then exits 0 without running.
#[test]
fn short_help_and_man_pages_say_what_each_tool_does() {
    let dir = tmp("man");
    for t in TOOLS {
        let o = run(tool(t).arg("-h"));
        let about = String::from_utf8_lossy(&o.stdout).lines().next().unwrap_or("").to_string();
        assert!(
            about.len() > 20 && !about.contains("front ends") && !about.starts_with("Usage"),
            "{t} -h begins {about:?}"
        );
        let o = run(tool(t).env("GFMD_MAN_DIR", &dir));
        assert!(o.status.success(), "{t}: {}", String::from_utf8_lossy(&o.stderr));
        // roff writes a hyphen as `\-`.
        let page = std::fs::read_to_string(dir.join(format!("{t}.1"))).unwrap().replace("\\-", "-");
        let first_words: String = about.split_whitespace().take(3).collect::<Vec<_>>().join(" ");
        assert!(
            page.contains(".SH NAME") && page.contains(&first_words),
            "{t}.1: no {first_words:?}"
        );
    }
    for sub in
        ["gfmd-study-stability", "gfmd-study-error-vs-time", "plot-figure-lines", "plot-figure-map"]
    {
        assert!(dir.join(format!("{sub}.1")).exists(), "{sub}.1 missing");
    }
}

/// Random command lines never make a tool panic or abort (a fuzz over the arguments:
/// flags of every tool, numbers at the edges, files that are not what they claim).
#[test]
fn fuzz_command_lines() {
    use rand::{Rng, SeedableRng};
    let d = tmp("fuzz");
    let s = d.join("s.npy");
    surface(&s, "32", "4");
    let empty = d.join("empty.npy");
    std::fs::write(&empty, b"").unwrap();
    let text = d.join("t.csv");
    std::fs::write(&text, "area,load,q,psd,x,y\n1,2,0.1,1,1,1\n-1,nan,0.2,2,2,2\n").unwrap();
    let values: Vec<String> = [
        "0",
        "-1",
        "1",
        "2",
        "3",
        "1e308",
        "-1e308",
        "nan",
        "inf",
        "-inf",
        "1e-320",
        "18446744073709551616",
        "4294967295",
        "0.004",
        "64",
        "",
        ",",
        "a,b",
        "1,2,3,4",
        "-",
        "bccg",
        "gfmd",
        "cg",
        "fire",
        "free",
        "plane",
        "x",
    ]
    .iter()
    .map(|v| v.to_string())
    .chain([
        s.display().to_string(),
        empty.display().to_string(),
        text.display().to_string(),
        d.display().to_string(),
    ])
    .collect();
    let flags = [
        "--n",
        "--nx",
        "--ny",
        "--hurst",
        "--ql",
        "--qs",
        "--rms-slope",
        "--rms-height",
        "--seed",
        "--pressure",
        "--approach",
        "--solver",
        "--tol",
        "--max-iter",
        "--modulus",
        "--boundary",
        "--threshold",
        "--open",
        "--count",
        "--bins",
        "--pressure-max",
        "--summary",
        "--group",
        "--roughness-ratio",
        "--min-clusters",
        "--a-real",
        "--format",
        "--crop",
        "--resample",
        "--fill",
        "--detrend",
        "--pixel-size",
        "--unit",
        "--repeat",
        "--label-n",
        "--by",
        "--value",
        "--x",
        "--y",
        "--models",
        "--pressure-dist",
        "--step-factor",
        "--fields",
        "-o",
        "--psd",
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let mut runs = 0;
    for round in 0..16 {
        for t in TOOLS {
            let mut args: Vec<String> = Vec::new();
            if t == "gfmd-study" {
                args.push(["stability", "error-vs-time"][round % 2].into());
            }
            if t == "plot-figure" {
                args.push(["lines", "map"][round % 2].into());
            }
            for _ in 0..rng.random_range(0..6) {
                if rng.random_bool(0.6) {
                    args.push(flags[rng.random_range(0..flags.len())].into());
                }
                // Relative names land in the fuzz folder (the working directory).
                args.push(values[rng.random_range(0..values.len())].clone());
            }
            // Never a grid large enough to take time: --n, --nx, --ny stay small when given.
            for i in 0..args.len().saturating_sub(1) {
                if ["--n", "--nx", "--ny", "--label-n"].contains(&args[i].as_str())
                    && args[i + 1].parse::<f64>().is_ok_and(|v| v > 64.0)
                {
                    args[i + 1] = "16".into();
                }
            }
            let mut child = tool(t)
                .args(&args)
                .current_dir(&d)
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            // A combination that starts a real computation is stopped after 5 s (not a failure).
            let start = std::time::Instant::now();
            let status = loop {
                if let Some(st) = child.try_wait().unwrap() {
                    break Some(st);
                }
                if start.elapsed().as_secs() > 5 {
                    let _ = child.kill();
                    let _ = child.wait();
                    break None;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            };
            let mut err = String::new();
            use std::io::Read;
            let _ = child.stderr.take().unwrap().read_to_string(&mut err);
            if let Some(st) = status {
                assert!(
                    !err.contains("panicked")
                        && !matches!(st.code(), Some(101) | Some(134))
                        && st.code().is_some(),
                    "{t} {args:?}: {st:?}\n{err}"
                );
                if !st.success() {
                    assert!(
                        err.contains(&format!("{t}: ")),
                        "{t} {args:?}: a message without the tool's name:\n{err}"
                    );
                }
            }
            runs += 1;
        }
    }
    assert_eq!(runs, 16 * TOOLS.len());
}

/// A tolerance at the round-off floor ends as stagnated (exit 1, nothing written) in a
/// few hundred iterations, not at --max-iter.
#[test]
fn stagnation_ends_a_run_early() {
    let d = tmp("stagnation");
    let s = d.join("s.npy");
    surface(&s, "128", "16");
    for solver in ["bccg", "cg"] {
        let r = d.join(solver);
        let o = run(tool("gfmd-relax")
            .arg(&s)
            .args(["--pressure", "0.004", "--tol", "1e-15", "--solver", solver, "-q", "-o"])
            .arg(&r));
        let err = String::from_utf8_lossy(&o.stderr);
        match o.status.code() {
            Some(0) => assert!(r.join("pressure.npy").exists()),
            Some(1) => {
                assert!(
                    err.contains("stagnated") && !r.join("pressure.npy").exists(),
                    "{solver}: {err}"
                );
                let its: usize = err
                    .split(" after ")
                    .nth(1)
                    .and_then(|t| t.split(' ').next())
                    .and_then(|t| t.parse().ok())
                    .unwrap();
                assert!(its < 5000, "{solver}: {its} iterations before stopping");
            }
            other => panic!("{solver}: {other:?} {err}"),
        }
    }
}

/// Several LABELS PRESSURE pairs pool their clusters. Two seeds pooled hold every
/// cluster of both (counts add up), a seed twice over gives its own normalised load–area points
/// with no scatter between the copies, and per-run tables refuse an ensemble.
#[test]
fn cluster_stats_pools_runs() {
    let d = tmp("pool");
    let mut pairs = Vec::new();
    for seed in ["1", "2"] {
        let s = d.join(format!("s{seed}.npy"));
        assert!(run(tool("gen-surface")
            .args([
                "--n",
                "128",
                "--hurst",
                "0.3",
                "--qs",
                "16",
                "--rms-slope",
                "0.031",
                "--seed",
                seed,
                "-o"
            ])
            .arg(&s))
        .status
        .success());
        let r = d.join(format!("r{seed}"));
        assert!(run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.004", "-q", "-o"]).arg(&r))
            .status
            .success());
        let l = r.join("labels.npy");
        assert!(run(tool("hk-label").arg(r.join("pressure.npy")).arg("-o").arg(&l))
            .status
            .success());
        pairs.push((l, r.join("pressure.npy"), s));
    }
    let stats = |runs: &[&(PathBuf, PathBuf, PathBuf)], extra: &[&str], out: &Path| {
        let mut c = tool("cluster-stats");
        for (l, p, h) in runs {
            c.arg(l).arg(p);
            c.arg("--heights").arg(h);
        }
        run(c.args(extra).arg(out))
    };
    let total = |f: &Path| csv_rows(f).iter().map(|r| num(r, "count")).sum::<f64>();
    let (one, two, both) = (d.join("a1.csv"), d.join("a2.csv"), d.join("a12.csv"));
    for (runs, out) in
        [(vec![&pairs[0]], &one), (vec![&pairs[1]], &two), (vec![&pairs[0], &pairs[1]], &both)]
    {
        assert!(stats(&runs, &["--area-dist"], out).status.success());
    }
    assert_eq!(total(&both), total(&one) + total(&two));
    let rows = csv_rows(&both);
    assert!(
        rows.iter().all(|r| r["runs"] == "2") && rows.iter().any(|r| num(r, "density_se") > 0.0)
    );
    // Heights pooled: every contact node of both runs, densities integrating to one.
    let h = d.join("h.csv");
    assert!(stats(&[&pairs[0], &pairs[1]], &["--height-dist"], &h).status.success());
    let integral: f64 =
        csv_rows(&h).iter().map(|r| num(r, "density") * (num(r, "h_hi") - num(r, "h_lo"))).sum();
    assert!((integral - 1.0).abs() < 1e-9, "∫P(h) = {integral}");
    // The same run twice: the single run's points, groups of twice the size, no scatter.
    let (single, twice) = (d.join("la1.csv"), d.join("la11.csv"));
    assert!(stats(&[&pairs[0]], &["--group", "1", "--load-area"], &single).status.success());
    assert!(stats(&[&pairs[0], &pairs[0]], &["--group", "2", "--load-area"], &twice)
        .status
        .success());
    let (s, t) = (csv_rows(&single), csv_rows(&twice));
    assert_eq!(s.len(), t.len());
    for (a, b) in s.iter().zip(&t) {
        assert!(
            (num(a, "area_norm") - num(b, "area_norm")).abs() < 1e-12
                && (num(a, "load_norm") - num(b, "load_norm")).abs() < 1e-9
        );
        assert!(num(b, "load_norm_se") < 1e-9);
    }
    // Refused: an odd number of files, -o or --summary for an ensemble, a --heights per run missing.
    let (l, p, _) = &pairs[0];
    assert_refused(
        &run(tool("cluster-stats").arg(l).arg(p).arg(l).args(["--area-dist"]).arg(d.join("x.csv"))),
        2,
    );
    assert_refused(
        &run(tool("cluster-stats").arg(l).arg(p).arg(l).arg(p).arg("-o").arg(d.join("x.csv"))),
        2,
    );
    assert_refused(
        &run(tool("cluster-stats")
            .arg(l)
            .arg(p)
            .arg(l)
            .arg(p)
            .arg("--heights")
            .arg(&pairs[0].2)
            .arg("--height-dist")
            .arg(d.join("x.csv"))),
        2,
    );
    // hertz-fraction --allow-too-few: a table of three clusters gives a warning and the header.
    let few = d.join("few.csv");
    std::fs::write(&few, "cluster,area,load\n1,1,0.1\n2,4,0.5\n3,9,1.2\n").unwrap();
    assert_refused(&run(tool("hertz-fraction").arg(&few)), 2);
    let o = run(tool("hertz-fraction").arg(&few).arg("--allow-too-few"));
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("too few"));
    assert!(
        String::from_utf8_lossy(&o.stdout).starts_with("estimator,a_star,")
            && String::from_utf8_lossy(&o.stdout).lines().count() == 1
    );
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

/// convergence-table on two resolutions of one surface; P(p) per p_c integrates to one over
/// the real area; bad run names, a missing table and an output that is an input are refused
/// before anything is written.
#[test]
fn convergence_table_reads_runs_and_refuses_bad_ones() {
    let d = tmp("convergence");
    let (r32, r64) = (refined_run(&d, "32"), refined_run(&d, "64"));
    let pd = csv_rows(&r64.join("pressure-dist-pc.csv"));
    let width = |b: &std::collections::HashMap<String, String>| num(b, "p_hi") - num(b, "p_lo");
    let integral: f64 = pd.iter().map(|b| num(b, "density") * width(b)).sum();
    // Pressures above 5 p_c are left out: at most a few nodes in a thousand here.
    assert!(integral <= 1.0 + 1e-12 && integral > 0.99, "∫P dp = {integral}");
    // In units of p_c the mean pressure is 1: Σ p·P·Δp over bins of 0.1 p_c, within half a
    // bin of the midpoints and the nodes beyond 5 p_c.
    let mean: f64 = pd.iter().map(|b| num(b, "p") * num(b, "density") * width(b)).sum();
    assert!((mean - 1.0).abs() < 0.05, "mean p / p_c = {mean}");
    let out = d.join("c.csv");
    let pair = |ratio: &str, r: &Path| format!("{ratio}:1={}", r.display());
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
    // One seed: a mean without an interval, so nothing can be said to have settled.
    assert_eq!(rows[1]["area_fraction_ci_low"], "");
    let settled = csv_rows(&d.join("settled.csv"));
    assert!(settled.iter().all(|r| r["settled_from_qa_over_qs"].is_empty()));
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

/// hk-label and cluster-stats stream a little-endian float64 (uint32) file in C order row by
/// row, and read standard input or any other layout whole: both give the same bytes, and the
/// labels are the in-memory labeller's. Single rows and columns, odd sizes, no contact, all in
/// contact, clusters across both edges, periodic and open.
#[test]
fn streamed_and_whole_inputs_give_the_same_bytes() {
    use gfmd::clusters::hoshen_kopelman;
    use gfmd::grid::Grid;
    let d = tmp("stream");
    let fortran = |v: &[f64], nx: usize, ny: usize| -> Vec<u8> {
        let cols: Vec<f64> = (0..nx * ny).map(|i| v[(i % ny) * nx + i / ny]).collect();
        common::npy_with_header(
            &format!("{{'descr': '<f8', 'fortran_order': True, 'shape': ({ny}, {nx}), }}"),
            &f64_bytes(&cols),
        )
    };
    let tables = ["c.csv", "la.csv", "ad.csv", "hd.csv", "pd.csv", "s.csv"];
    let mut case = 0;
    for (nx, ny) in [(1, 1), (9, 1), (1, 9), (7, 5), (33, 31), (64, 64)] {
        let tau = 2.0 * std::f64::consts::PI;
        let wave = |i: usize| {
            let (x, y) = ((i % nx) as f64 / nx as f64, (i / nx) as f64 / ny as f64);
            (tau * x).cos() + (tau * y + 1.0).cos() + 0.1 * ((i * 7919) % 13) as f64
        };
        let kinds: [Box<dyn Fn(usize) -> f64>; 4] = [
            Box::new(|_| 0.0),
            Box::new(|i| 1.0 + (i % 3) as f64),
            Box::new(|i| if (i * 2_654_435_761) % 10 < 6 { 0.5 + (i % 5) as f64 } else { 0.0 }),
            Box::new(move |i| (wave(i) - 0.5).max(0.0)),
        ];
        for kind in &kinds {
            for periodic in [false, true] {
                case += 1;
                let p: Vec<f64> = (0..nx * ny).map(kind).collect();
                let h: Vec<f64> =
                    (0..nx * ny).map(|i| ((i * 31) % 17) as f64 * 0.1 - 0.8).collect();
                let side = format!(
                    "{{\"dx\": 0.5, \"dy\": 2.0, \"periodic\": {periodic}, \"provenance\": {{\"gen-surface\": {{\"ql\": 1.0, \"qs\": 4.0}}}}}}"
                );
                // The same fields in C order (streamed) and in Fortran order (read whole), under
                // the same names in two folders, so that the sidecars name the same source.
                let (c, f) = (d.join(format!("c{case}")), d.join(format!("f{case}")));
                for dir in [&c, &f] {
                    std::fs::create_dir_all(dir).unwrap();
                    std::fs::write(dir.join("p.json"), &side).unwrap();
                }
                std::fs::write(c.join("p.npy"), npy_f64(&p, ny, nx)).unwrap();
                std::fs::write(c.join("h.npy"), npy_f64(&h, ny, nx)).unwrap();
                std::fs::write(f.join("p.npy"), fortran(&p, nx, ny)).unwrap();
                std::fs::write(f.join("h.npy"), fortran(&h, nx, ny)).unwrap();
                let mut counts = Vec::new();
                for dir in [&c, &f] {
                    let o = run(tool("hk-label")
                        .current_dir(dir)
                        .args(["p.npy", "-o", "l.npy", "--count"]));
                    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                    counts.push(o.stdout);
                }
                assert_eq!(counts[0], counts[1]);
                let labels = std::fs::read(c.join("l.npy")).unwrap();
                assert!(labels == std::fs::read(f.join("l.npy")).unwrap(), "case {case}: labels");
                let sidecar = std::fs::read(c.join("l.json")).unwrap();
                assert_eq!(sidecar, std::fs::read(f.join("l.json")).unwrap(), "case {case}");
                // From standard input (no sidecar: periodic unless --open).
                let mut cmd = tool("hk-label");
                cmd.args(["-", "-o"]).arg(d.join("stdin.npy"));
                if !periodic {
                    cmd.arg("--open");
                }
                let o = run(cmd.stdin(std::fs::File::open(c.join("p.npy")).unwrap()));
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                assert!(
                    labels == std::fs::read(d.join("stdin.npy")).unwrap(),
                    "case {case}: stdin"
                );
                // The in-memory labeller's labels.
                let (want, _) =
                    hoshen_kopelman(&p, Grid::lattice(nx, ny).with_periodic(periodic), 0.0);
                let (got, _) = gfmd::field::read_labels(&c.join("l.npy")).unwrap();
                assert_eq!(got.as_slice().unwrap(), &want[..], "case {case}");
                // The labels as int64 beside the Fortran-order fields: all read whole.
                let wide: Vec<u8> = want.iter().flat_map(|l| (*l as i64).to_le_bytes()).collect();
                std::fs::write(f.join("l.npy"), npy("<i8", &format!("({ny}, {nx})"), &wide))
                    .unwrap();
                for dir in [&c, &f] {
                    let mut cmd = tool("cluster-stats");
                    cmd.current_dir(dir).args([
                        "l.npy",
                        "p.npy",
                        "--heights",
                        "h.npy",
                        "--bins",
                        "6",
                    ]);
                    for (opt, t) in [
                        "-o",
                        "--load-area",
                        "--area-dist",
                        "--height-dist",
                        "--pressure-dist",
                        "--summary",
                    ]
                    .iter()
                    .zip(tables)
                    {
                        cmd.args([opt, t]);
                    }
                    if case % 2 == 0 {
                        cmd.args(["--pressure-unit", "contact"]);
                    }
                    let o = run(&mut cmd);
                    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                }
                for t in tables {
                    let (a, b) =
                        (std::fs::read(c.join(t)).unwrap(), std::fs::read(f.join(t)).unwrap());
                    assert!(a == b, "case {case} ({nx}x{ny}, periodic {periodic}): {t} differs");
                }
            }
        }
    }
}
