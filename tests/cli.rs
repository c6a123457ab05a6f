//! The tools from the outside: exit codes, messages, no half-written output, shell pipelines.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tool(name: &str) -> Command {
    let dir = Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap();
    Command::new(dir.join(name))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gfmd-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("tool runs")
}

fn assert_refused(out: &Output, code: i32) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains("error:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn surface(path: &Path, n: &str, qs: &str) {
    let o = run(tool("gen-surface").args(["--n", n, "--hurst", "0.3", "--qs", qs, "--rms-slope", "0.031", "-o"]).arg(path));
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
    let o = run(tool("gen-surface").args(["--n", "16", "--hurst", "0.5", "--qs", "4", "--rms-slope", "0.03", "-o", "/nonexistent/dir/s.npy"]));
    assert_refused(&o, 2);
}

#[test]
fn same_seed_same_bytes_on_any_thread_count() {
    let d = tmp("seed");
    let mk = |name: &str, threads: &str| {
        let o = run(tool("gen-surface")
            .env("RAYON_NUM_THREADS", threads)
            .args(["--n", "64", "--hurst", "0.3", "--qs", "16", "--rms-slope", "0.031", "--seed", "5", "-o"])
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
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.004", "-q", "--history"]).arg(d.join("h.csv")).arg("-o").arg(&r));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(r.join("summary.csv")).unwrap();
    let head = summary.lines().next().unwrap();
    for col in ["n", "mean_pressure", "area_fraction", "iterations", "residual", "seconds", "solver"] {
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
    let o = run(tool("cluster-stats").arg(&labels).arg(r.join("pressure.npy")).arg("--heights").arg(&s).arg("-o").arg(&clusters));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(&clusters).unwrap();
    assert_eq!(table.lines().count(), k + 1);
    // Σ cluster loads = total load = p̄ N².
    let load: f64 = table.lines().skip(1).map(|l| l.split(',').nth(3).unwrap().parse::<f64>().unwrap()).sum();
    assert!((load / (0.004 * 128.0 * 128.0) - 1.0).abs() < 1e-9, "{load}");
    // hertz-fraction reads the table from a pipe.
    let o = run(Command::new("sh").arg("-c").arg(format!(
        "cat {} | {} - --min-clusters 2",
        clusters.display(),
        Path::new(env!("CARGO_BIN_EXE_hertz-fraction")).display()
    )));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("a_star,hertz_fraction"), "{out} {}", String::from_utf8_lossy(&o.stderr));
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
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002", "--max-iter", "3", "-q", "-o"]).arg(&r));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("residual"));
    assert!(!r.join("pressure.npy").exists() && !r.join("summary.csv").exists());
    // A sidecar that disagrees with the array.
    std::fs::write(d.join("s.json"), r#"{"dx":1,"dy":1,"unit":"a","periodic":true,"nx":32,"ny":64}"#).unwrap();
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002", "-o"]).arg(d.join("r2")));
    assert_refused(&o, 2);
    // Not a .npy at all.
    std::fs::write(d.join("junk.npy"), b"not an array").unwrap();
    let o = run(tool("gfmd-relax").arg(d.join("junk.npy")).args(["--pressure", "0.002", "-o"]).arg(d.join("r3")));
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
        assert_refused(&run(tool("hertz-fraction").arg(d.join("empty.csv")).args(["--roughness-ratio", r])), 2);
    }
}

/// `--pressure P1,P2,…` solves each load in one process into RUN/p<P>/, the same files and the
/// same pressure as separate runs; a bad load in the list is refused before anything is written.
#[test]
fn gfmd_relax_load_sweep_writes_one_folder_per_load() {
    let d = tmp("sweep");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let sweep = d.join("sweep");
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.001,0.003", "-q", "-o"]).arg(&sweep));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for load in ["0.001", "0.003"] {
        let single = d.join(format!("single{load}"));
        let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", load, "-q", "-o"]).arg(&single));
        assert!(o.status.success());
        let dir = sweep.join(format!("p{load}"));
        assert!(dir.join("summary.csv").exists(), "{} has no summary", dir.display());
        assert_eq!(std::fs::read(dir.join("pressure.npy")).unwrap(), std::fs::read(single.join("pressure.npy")).unwrap(), "{load}");
    }
    let bad = d.join("bad");
    assert_refused(&run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.001,-2", "-q", "-o"]).arg(&bad)), 2);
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
    assert!(run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.004", "-q", "-o"]).arg(&r)).status.success());
    // 256 KB of labels into a pipe that is closed at once; and the stats row likewise.
    for cmd in [
        format!("{} {} -o - | true; echo \"status ${{PIPESTATUS[0]}}\"", bin.join("hk-label").display(), r.join("pressure.npy").display()),
        format!("{} {} | true; echo \"status ${{PIPESTATUS[0]}}\"", bin.join("surface-stats").display(), s.display()),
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
    assert_eq!(o.stdout, std::fs::read(&file).unwrap(), "stdout carried more than the labels ({k} clusters)");
    for name in ["gen-surface", "surface-stats", "gfmd-relax", "hk-label", "cluster-stats", "hertz-fraction", "import-surface", "gfmd-study", "gfmd-bench", "plot-figure", "asperity-model", "ensemble-mean"] {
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
    rdr.records().map(|r| headers.iter().zip(r.unwrap().iter()).map(|(h, v)| (h.to_string(), v.to_string())).collect()).collect()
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
    let o = run(tool("asperity-model").arg(&s).args(["--pressure", "1e-5,0.004", "--pressure-dist"]).arg(&pd).args(["--bins", "400", "-o"]).arg(&m));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&m);
    let models: Vec<&str> = rows.iter().map(|r| r["model"].as_str()).collect();
    assert_eq!(models, ["gw", "bgt", "persson", "gw", "bgt", "persson"]);
    let (modulus, slope) = (8.0 / 3.0, 0.031);
    for r in &rows {
        assert!((num(r, "rms_slope") - slope).abs() < 1e-10 * slope, "the generator sets ḡ exactly");
        let p = num(r, "mean_pressure");
        assert!((num(r, "reduced_pressure") - p / (modulus * slope)).abs() < 1e-12);
        assert!((num(r, "kappa") - num(r, "area_fraction") * modulus * slope / p).abs() < 1e-9);
        match r["model"].as_str() {
            "bgt" => assert!((num(r, "kappa") - (2.0 * std::f64::consts::PI).sqrt()).abs() < 1e-9),
            "persson" if p < 1e-4 => assert!((num(r, "kappa") - (8.0 / std::f64::consts::PI).sqrt()).abs() < 1e-6),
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
    let persson = rows.iter().find(|r| r["model"] == "persson" && r["mean_pressure"] == "0.004").unwrap();
    let dist: Vec<_> = csv_rows(&pd).into_iter().filter(|r| r["mean_pressure"] == "0.004").collect();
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
    let g: f64 = rdr.records().next().unwrap().unwrap()[h.iter().position(|c| c == "rms_slope").unwrap()].parse().unwrap();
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
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({ny}, {nx}), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend((header.len() as u16).to_le_bytes());
    b.extend(header.as_bytes());
    for v in values {
        b.extend(v.to_le_bytes());
    }
    b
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
    let o = run(tool("ensemble-mean").arg(&a).arg(&b).arg(&c).args(["--by", "x", "--value", "v,w", "-o"]).arg(&out));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 2);
    // x = 1: v = 2, 4, 6 → mean 4, sd 2, se 2/√3; w = 3, 5 (the empty one left out) → 4, se 1.
    assert_eq!(rows[0]["x"], "1");
    assert_eq!(rows[0]["seeds"], "3");
    assert!((num(&rows[0], "v") - 4.0).abs() < 1e-12 && (num(&rows[0], "v_se") - 2.0 / 3f64.sqrt()).abs() < 1e-12);
    assert!((num(&rows[0], "w") - 4.0).abs() < 1e-12 && (num(&rows[0], "w_se") - 1.0).abs() < 1e-12);
    // x = 2: two seeds.
    assert_eq!(rows[1]["seeds"], "2");
    assert!((num(&rows[1], "v") - 12.0).abs() < 1e-12 && (num(&rows[1], "v_se") - 2.0).abs() < 1e-12);
    // KEY=FILE names the group; a single value has no standard error.
    let o = run(tool("ensemble-mean").arg(format!("0.1={}", c.display())).args(["--key", "load", "--value", "v"]));
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout), "load,seeds,v,v_se\n0.1,1,6,\n");
    for args in [vec![a.display().to_string(), "--value".into(), "nope".into()], vec![format!("k={}", a.display()), b.display().to_string(), "--value".into(), "v".into()]] {
        assert_refused(&run(tool("ensemble-mean").args(&args)), 2);
    }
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
    let o = run(tool("plot-figure").args(["lines", "--input"]).arg(format!("data={}", pts.display())).arg("--curve").arg(format!("theory={}", model.display()))
        .args(["--group", "model", "--x", "x", "--y", "a", "--y", "b", "--err", "a=a_se", "-o"]).arg(&prefix));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for ext in ["png", "svg", "csv"] {
        assert!(d.join(format!("f.{ext}")).exists(), "f.{ext}");
    }
    let data = std::fs::read_to_string(d.join("f.csv")).unwrap();
    let mut lines = data.lines();
    assert_eq!(lines.next(), Some("series,kind,x,a,a_err,b"));
    // Curves come out in x order.
    assert!(data.contains("theory model=m1,curve,1e0,2.5e0,,3.5e0\ntheory model=m1,curve,2e0,4.5e0,,5.5e0"), "{data}");
    let o = run(tool("plot-figure").args(["lines", "--input"]).arg(format!("e={}", empty.display())).args(["--x", "x", "--y", "a", "-o"]).arg(d.join("g")));
    assert_refused(&o, 2);
    assert!(!d.join("g.png").exists());
    let o = run(tool("plot-figure").args(["lines", "--input"]).arg(format!("d={}", pts.display())).args(["--x", "x", "--y", "a", "--err", "c=a_se", "-o"]).arg(d.join("g")));
    assert_refused(&o, 2);
}
