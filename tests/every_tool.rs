//! What every tool does alike, from the outside: pipes, exit codes and messages, help, outputs written whole or not at all, interrupts, hostile sizes and command lines.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{assert_refused, csv_rows, npy, npy_f64, run, surface, tool, TOOLS};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("every-tool", name)
}

#[test]
fn the_tool_chain_connects() {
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

/// An interrupt that arrives mid-run removes the temporaries and leaves no result: exit 130.
/// gen-surface writes its field into a FIFO that the test holds open and never reads, so the
/// run blocks once the pipe is full, while the sidecar's temporary exists (a FIFO is written
/// first when a result is committed): the signal is sent only when that temporary is seen and
/// the run has not ended, so it always lands mid-run.
#[test]
fn interrupts_leave_no_temporaries() {
    use std::os::unix::fs::OpenOptionsExt;
    let d = tmp("interrupt");
    let fifo = d.join("s.npy");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    // Open for reading without waiting for a writer; never read, so 128² float64 (128 KiB)
    // cannot all go through the pipe.
    let _reader =
        std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK).open(&fifo).unwrap();
    let mut child = tool("gen-surface")
        .args(["--n", "128", "--hurst", "0.3", "--qs", "16", "--rms-slope", "0.031", "-o"])
        .arg(&fifo)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let temporaries = || -> Vec<String> {
        std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect()
    };
    let start = std::time::Instant::now();
    while temporaries().is_empty() {
        assert!(child.try_wait().unwrap().is_none(), "gen-surface ended before it blocked");
        assert!(start.elapsed().as_secs() < 60, "no temporary appeared within 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(child.try_wait().unwrap().is_none(), "gen-surface ended before the signal");
    // SAFETY: kill with a child's process id and a valid signal number.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let signalled = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if signalled.elapsed().as_secs() >= 30 {
            child.kill().unwrap();
            panic!("gen-surface still running 30 s after SIGINT");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("gen-surface: interrupted"), "{err}");
    assert_eq!(temporaries(), Vec::<String>::new(), "temporaries left");
    assert!(!d.join("s.json").exists(), "the sidecar of an interrupted result is in place");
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

/// A usage error carries the tool's prefix and exits 2.
#[test]
fn usage_errors_carry_the_tool_s_prefix() {
    let d = tmp("usage");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let o = run(tool("gfmd-relax").arg(&s).arg("--bogus"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("gfmd-relax: error: unexpected argument '--bogus'"), "{err}");
}

/// A negative number after an option reaches the tool as the option's value, which the tool
/// refuses itself (not clap asking for `--`).
#[test]
fn negative_numbers_reach_the_tool() {
    let d = tmp("negative");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "-0.002", "-o"]).arg(d.join("r")));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_refused(&o, 2);
    assert!(err.contains("positive") && !err.contains("-- -0.002"), "{err}");
}

/// A failed write to standard output is a failed run (exit 1) in every tool that writes there.
#[test]
fn a_failed_write_to_standard_output_exits_1() {
    let d = tmp("full");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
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
}

/// A named pipe (process substitution) is read once, not rewound.
#[test]
fn a_named_pipe_is_read_once() {
    let d = tmp("named-pipe");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let cmd =
        format!("{} <(cat {})", tool("surface-stats").get_program().to_string_lossy(), s.display());
    let o = run(Command::new("bash").arg("-c").arg(&cmd));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("nx,ny,dx,dy,unit,periodic,rms_height"));
}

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
fn man_pages_say_what_short_help_says() {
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
