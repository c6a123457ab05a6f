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
    for name in ["gen-surface", "surface-stats", "gfmd-relax", "hk-label", "cluster-stats", "hertz-fraction", "import-surface", "gfmd-study", "gfmd-bench", "plot-figure"] {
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
