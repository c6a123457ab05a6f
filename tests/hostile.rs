//! Hostile inputs and outputs from the outside: `.npy` headers that lie, outputs that would
//! land on an input or its sidecar, outputs that cannot all be written, values out of range.
//! Every case runs the binary as a user would, on files made here in a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

mod common;
use common::{f64_bytes, npy, npy_with_header, run, stderr, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("hostile", name)
}

/// Exit `code` with one `TOOL: error: …` line and no panic or abort.
fn assert_refused(out: &Output, code: i32) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains("error:"), "{err}");
    assert!(!err.contains("panicked") && !err.contains("memory allocation"), "{err}");
}

fn assert_ok(out: &Output) {
    assert!(out.status.success(), "{}", stderr(out));
}

fn surface(path: &Path, n: &str) {
    assert_ok(&run(tool("gen-surface")
        .args(["--n", n, "--hurst", "0.3", "--qs", "4", "--rms-slope", "0.031", "-o"])
        .arg(path)));
}

/// A pressure field, its labels, and the surface they came from, in `d`.
fn contact(d: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let s = d.join("s.npy");
    surface(&s, "32");
    let run_dir = d.join("run");
    assert_ok(&run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.01", "-o"]).arg(&run_dir)));
    let p = run_dir.join("pressure.npy");
    let l = d.join("labels.npy");
    assert_ok(&run(tool("hk-label").arg(&p).arg("-o").arg(&l)));
    (s, p, l)
}

/// The command lines that read one `.npy` field given as FIELD (labels where a tool wants them).
fn npy_readers(field: &Path, d: &Path) -> Vec<Command> {
    let mut cmds = Vec::new();
    let mut c = tool("hk-label");
    c.arg(field).arg("-o").arg(d.join("l.npy"));
    cmds.push(c);
    let mut c = tool("gfmd-relax");
    c.arg(field).args(["--pressure", "0.01", "-o"]).arg(d.join("r"));
    cmds.push(c);
    let mut c = tool("surface-stats");
    c.arg(field);
    cmds.push(c);
    let mut c = tool("asperity-model");
    c.arg(field).args(["--pressure", "0.01", "-o"]).arg(d.join("a.csv"));
    cmds.push(c);
    let mut c = tool("cluster-stats");
    c.arg(field).arg(field).arg("-o").arg(d.join("c.csv"));
    cmds.push(c);
    let mut c = tool("plot-figure");
    c.args(["map", "--heights"]).arg(field).arg("--labels").arg(field).arg("-o").arg(d.join("f"));
    cmds.push(c);
    let mut c = tool("import-surface");
    c.arg(field).args(["--pixel-size", "1", "--unit", "um", "-o"]).arg(d.join("i.npy"));
    cmds.push(c);
    cmds
}

#[test]
fn npy_headers_that_lie_are_refused_in_one_line_by_every_reader() {
    let d = tmp("npy-headers");
    let data = f64_bytes(&[1.0; 4]);
    let cases: &[(&str, &str, &[u8])] = &[
        ("dup-shape", "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), 'shape': (100000, 100000), }", &data),
        ("dup-descr", "{'descr': '<f8', 'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }", &data),
        ("double-quoted-huge", "{\"descr\": \"<f8\", \"fortran_order\": False, \"shape\": (100000, 100000), }", &data),
        ("structured", "{'descr': [('a', '<f8'), ('b', '<f8')], 'fortran_order': False, 'shape': (100000, 100000), }", &data),
        ("huge-declared", "{'descr': '<f8', 'fortran_order': False, 'shape': (100000, 100000), }", &data),
        ("unknown-key", "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), 'x': 1, }", &data),
        ("missing-key", "{'descr': '<f8', 'shape': (2, 2), }", &data),
        ("odd-descr", "{'descr': '<U8', 'fortran_order': False, 'shape': (2, 2), }", &data),
        ("trailing-text", "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), } x", &data),
        ("extra-data", "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }", &data),
        ("one-axis", "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }", &data),
    ];
    for (name, dict, bytes) in cases {
        let f = d.join(format!("{name}.npy"));
        std::fs::write(&f, npy_with_header(dict, bytes)).unwrap();
        for mut cmd in npy_readers(&f, &d) {
            let o = run(&mut cmd);
            assert_refused(&o, 2);
            assert_eq!(stderr(&o).lines().count(), 1, "{name}: {cmd:?}: {}", stderr(&o));
        }
        // The same from standard input.
        let mut child = tool("hk-label")
            .args(["-", "-o"])
            .arg(d.join("l.npy"))
            .stdin(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let _ = std::io::Write::write_all(
            &mut child.stdin.take().unwrap(),
            &npy_with_header(dict, bytes),
        );
        assert_refused(&child.wait_with_output().unwrap(), 2);
        assert!(!d.join("l.npy").exists(), "{name}");
    }
    // gfmd-bench reads a pressure field to label.
    let f = d.join("dup-shape.npy");
    let o = run(tool("gfmd-bench").args(["--n", "16", "--label-n", "0", "--label-map"]).arg(&f));
    assert_refused(&o, 2);
    // A lying header length: longer than the file, and shorter than the dict.
    let mut long =
        npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", &data);
    long[8..10].copy_from_slice(&60000u16.to_le_bytes());
    let mut short = long.clone();
    short[8..10].copy_from_slice(&20u16.to_le_bytes());
    for (name, b) in [("long", long), ("short", short)] {
        let f = d.join(format!("{name}-len.npy"));
        std::fs::write(&f, b).unwrap();
        let o = run(tool("hk-label").arg(&f).arg("-o").arg(d.join("l.npy")));
        assert_refused(&o, 2);
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    }
}

#[test]
fn npy_headers_numpy_may_write_are_read() {
    let d = tmp("npy-good");
    let data = f64_bytes(&[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]);
    let dicts = [
        "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }",
        "{\"descr\": \"<f8\", \"fortran_order\": False, \"shape\": (3, 3)}",
        "{'shape': (3, 3), 'fortran_order': False, 'descr': '<f8'}",
    ];
    let mut first = None;
    for dict in dicts {
        let f = d.join("ok.npy");
        std::fs::write(&f, npy_with_header(dict, &data)).unwrap();
        let o = run(tool("surface-stats").arg(&f));
        assert_ok(&o);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert_eq!(first.get_or_insert_with(|| out.clone()), &out, "{dict}");
    }
}

#[test]
fn outputs_never_land_on_an_input_or_its_sidecar() {
    let d = tmp("sidecars");
    let (s, p, l) = contact(&d);
    let side = |f: &Path| f.with_extension("json");
    let before: Vec<(PathBuf, Vec<u8>)> = [&s, &p, &l]
        .iter()
        .flat_map(|f| [f.to_path_buf(), side(f)])
        .map(|f| {
            let b = std::fs::read(&f).unwrap();
            (f, b)
        })
        .collect();
    let cases: Vec<Command> = vec![
        {
            let mut c = tool("gfmd-relax");
            c.arg(&s).args(["--pressure", "0.002", "--history"]).arg(side(&s));
            c.arg("-o").arg(d.join("run2"));
            c
        },
        {
            let mut c = tool("asperity-model");
            c.arg(&s).args(["--pressure", "0.01", "-o"]).arg(side(&s));
            c
        },
        {
            let mut c = tool("surface-stats");
            c.arg(&s).arg("--psd").arg(side(&s));
            c
        },
        {
            let mut c = tool("cluster-stats");
            c.arg(&l).arg(&p).arg("-o").arg(side(&l));
            c
        },
        {
            let mut c = tool("cluster-stats");
            c.arg(&l).arg(&p).arg("-o").arg(d.join("c.csv")).arg("--summary").arg(side(&p));
            c
        },
        {
            let mut c = tool("hk-label");
            c.arg(&p).arg("-o").arg(side(&p));
            c
        },
        {
            let mut c = tool("hk-label");
            c.arg(&p).arg("-o").arg(&p);
            c
        },
    ];
    for mut cmd in cases {
        let o = run(&mut cmd);
        assert_refused(&o, 2);
        assert!(stderr(&o).contains("input"), "{cmd:?}: {}", stderr(&o));
        for (f, b) in &before {
            assert_eq!(&std::fs::read(f).unwrap(), b, "{cmd:?} changed {}", f.display());
        }
    }
    assert!(!d.join("run2").exists(), "a refused gfmd-relax left its folder");
    assert!(!d.join("c.csv").exists(), "a refused cluster-stats left a table");
    // A sidecar that does not exist yet is refused too: it would be read with the field next time.
    let bare = d.join("bare.npy");
    std::fs::copy(&s, &bare).unwrap();
    let o = run(tool("hk-label").arg(&bare).arg("-o").arg(side(&bare)));
    assert_refused(&o, 2);
    assert!(!side(&bare).exists());
}

#[test]
fn refused_or_failed_runs_write_no_result() {
    let d = tmp("no-result");
    let (s, p, l) = contact(&d);
    // A table that cannot be written leaves none of the others.
    let c = d.join("c.csv");
    let o = run(tool("cluster-stats")
        .arg(&l)
        .arg(&p)
        .arg("-o")
        .arg(&c)
        .args(["--summary", "/dev/full"]));
    assert_refused(&o, 2);
    assert!(!c.exists(), "c.csv written by a failed run");
    let la = d.join("la.csv");
    let o = run(tool("asperity-model")
        .arg(&s)
        .args(["--pressure", "0.01", "--pressure-dist"])
        .arg(&la)
        .args(["-o", "/dev/full"]));
    assert_refused(&o, 2);
    assert!(!la.exists(), "--pressure-dist written by a failed run");
    // A load sweep whose second folder is in the way writes no load and leaves no folder.
    let r = d.join("sweep");
    std::fs::create_dir(&r).unwrap();
    std::fs::write(r.join("p0.003"), "in the way").unwrap();
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002,0.003", "-o"]).arg(&r));
    assert_refused(&o, 2);
    assert!(!r.join("p0.002").exists(), "the first load was written");
    // A name too long for the file system: refused before the first solve, no empty RUN/.
    let r = d.join("fresh");
    let long = format!("0.00{}1", "0".repeat(300));
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", &format!("0.002,{long}"), "-o"])
        .arg(&r));
    assert_refused(&o, 2);
    assert!(!r.exists(), "a refused run left its folder");
    // A run that does not converge leaves no empty folder either.
    let r = d.join("unconverged");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.01", "--max-iter", "1", "-o"])
        .arg(&r));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!r.exists(), "an unconverged run left its folder");
    // Several loads are written together after the last solve.
    let r = d.join("both");
    assert_ok(&run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002,0.003", "-o"]).arg(&r)));
    for load in ["p0.002", "p0.003"] {
        for f in ["pressure.npy", "pressure.json", "summary.csv"] {
            assert!(r.join(load).join(f).exists(), "{load}/{f}");
        }
    }
}

#[test]
fn an_output_that_is_a_symlink_loop_is_refused() {
    let d = tmp("loop");
    let (s, p, l) = contact(&d);
    let (la, lb) = (d.join("la"), d.join("lb"));
    std::os::unix::fs::symlink(&lb, &la).unwrap();
    std::os::unix::fs::symlink(&la, &lb).unwrap();
    // plot-figure's -o is a prefix: its PNG is the loop.
    std::os::unix::fs::symlink(d.join("lb.png"), d.join("la.png")).unwrap();
    std::os::unix::fs::symlink(d.join("la.png"), d.join("lb.png")).unwrap();
    let clusters = d.join("clusters.csv");
    assert_ok(&run(tool("cluster-stats").arg(&l).arg(&p).arg("-o").arg(&clusters)));
    let table = d.join("t.csv");
    std::fs::write(&table, "x,v\n1,2\n").unwrap();
    let cases: Vec<Vec<std::ffi::OsString>> = vec![
        vec!["hk-label".into(), p.clone().into(), "-o".into(), la.clone().into()],
        vec![
            "gen-surface".into(),
            "--n".into(),
            "16".into(),
            "--hurst".into(),
            "0.5".into(),
            "--qs".into(),
            "4".into(),
            "--rms-slope".into(),
            "0.03".into(),
            "-o".into(),
            la.clone().into(),
        ],
        vec![
            "cluster-stats".into(),
            l.clone().into(),
            p.clone().into(),
            "-o".into(),
            la.clone().into(),
        ],
        vec![
            "asperity-model".into(),
            s.clone().into(),
            "--pressure".into(),
            "0.01".into(),
            "-o".into(),
            la.clone().into(),
        ],
        vec![
            "ensemble-mean".into(),
            table.clone().into(),
            "--by".into(),
            "x".into(),
            "--value".into(),
            "v".into(),
            "-o".into(),
            la.clone().into(),
        ],
        vec!["hertz-fraction".into(), clusters.clone().into(), "-o".into(), la.clone().into()],
        vec!["surface-stats".into(), s.clone().into(), "--psd".into(), la.clone().into()],
        vec![
            "gfmd-relax".into(),
            s.clone().into(),
            "--pressure".into(),
            "0.01".into(),
            "--history".into(),
            la.clone().into(),
            "-o".into(),
            d.join("r").into(),
        ],
        vec![
            "plot-figure".into(),
            "map".into(),
            "--heights".into(),
            s.clone().into(),
            "--labels".into(),
            l.clone().into(),
            "-o".into(),
            la.clone().into(),
        ],
    ];
    for args in cases {
        let o = run(tool(args[0].to_str().unwrap()).args(&args[1..]));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert_refused(&o, 2);
        assert!(!d.join("r").exists());
    }
}

fn summary_column(run_dir: &Path, col: &str) -> f64 {
    let text = std::fs::read_to_string(run_dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    row[header.iter().position(|h| *h == col).unwrap()].parse().unwrap()
}

#[test]
fn values_beyond_the_supported_range_are_refused() {
    let d = tmp("range");
    // Within the range the answer is scale-free: the same area fraction at rms height 1 and 1e90.
    let mut fractions = Vec::new();
    for (rms, p) in [("1", "0.05"), ("1e90", "5e88"), ("1e-90", "5e-92")] {
        let h = d.join(format!("h{rms}.npy"));
        assert_ok(&run(tool("gen-surface")
            .args(["--n", "64", "--hurst", "0.3", "--qs", "16", "--rms-height", rms, "-o"])
            .arg(&h)));
        let r = d.join(format!("r{rms}"));
        assert_ok(&run(tool("gfmd-relax").arg(&h).args(["--pressure", p, "-q", "-o"]).arg(&r)));
        fractions.push(summary_column(&r, "area_fraction"));
    }
    assert!(fractions.iter().all(|f| *f == fractions[0] && *f > 0.1 && *f < 0.15), "{fractions:?}");
    // Beyond it, every solver refuses instead of reporting a wrong contact.
    let h = d.join("big.npy");
    assert_ok(&run(tool("gen-surface")
        .args(["--n", "64", "--hurst", "0.3", "--qs", "16", "--rms-height", "1e153", "-o"])
        .arg(&h)));
    for solver in ["bccg", "gfmd", "cg", "fire"] {
        let r = d.join(format!("big-{solver}"));
        let o = run(tool("gfmd-relax")
            .arg(&h)
            .args(["--pressure", "5e151", "--solver", solver, "-o"])
            .arg(&r));
        assert_refused(&o, 2);
        assert!(stderr(&o).contains("supported range"), "{}", stderr(&o));
        assert!(!r.exists());
    }
    let extreme: Vec<f64> = (0..64).map(|i| if i % 2 == 0 { 1.7e308 } else { -1.7e308 }).collect();
    let e = d.join("extreme.npy");
    std::fs::write(
        &e,
        npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (8, 8), }",
            &f64_bytes(&extreme),
        ),
    )
    .unwrap();
    let r = d.join("extreme");
    let o =
        run(tool("gfmd-relax").arg(&e).args(["--pressure", "1", "--fields", "gap", "-o"]).arg(&r));
    assert_refused(&o, 2);
    assert!(!r.exists());
    // Pixel sizes whose squares underflow: refused on reading and on writing.
    let tiny = d.join("tiny.npy");
    std::fs::copy(d.join("h1.npy"), &tiny).unwrap();
    std::fs::write(
        d.join("tiny.json"),
        r#"{"dx": 1e-155, "dy": 1e-155, "unit": "m", "periodic": true}"#,
    )
    .unwrap();
    let o = run(tool("surface-stats").arg(&tiny));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("pixel size"), "{}", stderr(&o));
    let o = run(tool("import-surface")
        .arg(d.join("h1.npy"))
        .args(["--pixel-size", "1e-150", "--unit", "um", "-o"])
        .arg(d.join("i.npy")));
    assert_refused(&o, 2);
    assert!(!d.join("i.npy").exists() && !d.join("i.json").exists());
}

#[test]
fn tables_hold_no_nan_or_inf() {
    let d = tmp("non-finite");
    let e = d.join("e.csv");
    std::fs::write(&e, "x,v\n1,1e308\n").unwrap();
    // Two seeds of one value: each table counts once, so the second is a copy.
    let e2 = d.join("e2.csv");
    std::fs::copy(&e, &e2).unwrap();
    let o = run(tool("ensemble-mean").arg(&e).arg(&e2).args(["--by", "x", "--value", "v"]));
    assert_ok(&o);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(out, "x,seeds,v,v_se,v_ci_low,v_ci_high\n1,2,,,,\n");
    let nan = d.join("nan.npy");
    std::fs::write(
        &nan,
        npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (4, 4), }",
            &f64_bytes(&[f64::NAN; 16]),
        ),
    )
    .unwrap();
    let o = run(tool("surface-stats").arg(&nan));
    assert_ok(&o);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    for bad in ["NaN", "inf"] {
        assert!(!out.contains(bad), "{out}");
    }
    assert!(out.ends_with(",16,,,\n"), "{out}");
}

/// Values near the largest double: a PSD (∝ h²) that overflows and loads Σ p·dx·dy that would
/// are refused with nothing written; a P(h) of one contact node has no Gaussian to draw; empty
/// bins of P(A_c) at dx = 1e100 have a finite middle.
#[test]
fn values_near_the_largest_double_give_no_non_finite_table() {
    let d = tmp("overflow");
    let huge = d.join("huge.npy");
    let values: Vec<f64> =
        (0..64).map(|i| if (i * 7) % 3 == 0 { 1.7e308 } else { -1.7e308 }).collect();
    npy_f64(&huge, (8, 8), &values);
    let o = run(tool("surface-stats").arg(&huge).arg("--psd").arg(d.join("psd.csv")));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("beyond the range of a double"), "{}", stderr(&o));
    assert!(!d.join("psd.csv").exists());
    // Pressures of 1e300 on nodes of 1e200: refused at the input.
    let (p, l) = (d.join("p.npy"), d.join("l.npy"));
    let mut field = vec![0.0; 64];
    field[9] = 1e300;
    field[10] = 1e300;
    npy_f64(&p, (8, 8), &field);
    std::fs::write(d.join("p.json"), r#"{"dx": 1e100, "dy": 1e100, "unit": "m"}"#).unwrap();
    assert_ok(&run(tool("hk-label").arg(&p).arg("-o").arg(&l)));
    let o = run(tool("cluster-stats").arg(&l).arg(&p).arg("-o").arg(d.join("c.csv")));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("1e300"), "{}", stderr(&o));
    assert!(!d.join("c.csv").exists());
    // The same nodes at a pressure of 1: every table finite, the single-height P(h) without a fit.
    field[9] = 1.0;
    field[10] = 1.0;
    npy_f64(&p, (8, 8), &field);
    npy_f64(&d.join("h.npy"), (8, 8), &[0.5; 64]);
    std::fs::write(d.join("h.json"), r#"{"dx": 1e100, "dy": 1e100, "unit": "m"}"#).unwrap();
    assert_ok(&run(tool("hk-label").arg(&p).arg("-o").arg(&l)));
    let tables = ["c.csv", "s.csv", "area.csv", "pd.csv", "hd.csv"].map(|f| d.join(f));
    assert_ok(&run(tool("cluster-stats")
        .arg(&l)
        .arg(&p)
        .arg("--heights")
        .arg(d.join("h.npy"))
        .arg("-o")
        .arg(&tables[0])
        .arg("--summary")
        .arg(&tables[1])
        .arg("--area-dist")
        .arg(&tables[2])
        .arg("--pressure-dist")
        .arg(&tables[3])
        .arg("--height-dist")
        .arg(&tables[4])));
    for t in &tables {
        let text = std::fs::read_to_string(t).unwrap();
        assert!(!text.contains("NaN") && !text.contains("inf"), "{}: {text}", t.display());
    }
    let hd = std::fs::read_to_string(&tables[4]).unwrap();
    assert!(hd.lines().nth(1).unwrap().contains(",,"), "{hd}");
}

#[test]
fn ensemble_mean_groups_many_rows_in_linear_time() {
    let d = tmp("many-rows");
    let t = d.join("t.csv");
    let mut text = String::from("x,v\n");
    for i in 0..200_000 {
        text.push_str(&format!("{i},{}\n", i % 7));
    }
    std::fs::write(&t, text).unwrap();
    let t2 = d.join("t2.csv");
    std::fs::copy(&t, &t2).unwrap();
    let start = std::time::Instant::now();
    let o = run(tool("ensemble-mean")
        .arg(&t)
        .arg(&t2)
        .args(["--by", "x", "--value", "v", "-o"])
        .arg(d.join("m.csv")));
    assert_ok(&o);
    assert!(start.elapsed().as_secs_f64() < 20.0, "{:?}", start.elapsed());
    let rows = std::fs::read_to_string(d.join("m.csv")).unwrap().lines().count();
    assert_eq!(rows, 200_001);
}

/// The names in `d` that look like a temporary (`.NAME.tmpPID…`).
fn temporaries(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect()
}

fn npy_f64(path: &Path, (ny, nx): (usize, usize), values: &[f64]) {
    std::fs::write(path, npy("<f8", &format!("({ny}, {nx})"), &f64_bytes(values))).unwrap();
}

#[test]
fn figures_of_non_finite_or_overflowing_values_are_refused_without_leftovers() {
    let d = tmp("plot-extreme");
    let labels = d.join("l.npy");
    std::fs::write(&labels, npy("<u4", "(4, 4)", &[0; 64])).unwrap();
    let mut nan = vec![0.5; 16];
    nan[5] = f64::NAN;
    let mut inf = vec![0.5; 16];
    inf[0] = f64::INFINITY;
    let wide: Vec<f64> = (0..16).map(|i| if i % 2 == 0 { 1.7e308 } else { -1.7e308 }).collect();
    for (name, values) in [("nan", nan), ("inf", inf), ("wide", wide), ("flat", vec![1.7e308; 16])]
    {
        let h = d.join(format!("{name}.npy"));
        npy_f64(&h, (4, 4), &values);
        let start = std::time::Instant::now();
        let o = run(tool("plot-figure")
            .args(["map", "--heights"])
            .arg(&h)
            .arg("--labels")
            .arg(&labels)
            .arg("-o")
            .arg(d.join(name)));
        assert_refused(&o, 2);
        assert!(start.elapsed().as_secs_f64() < 10.0, "{name}: {:?}", start.elapsed());
        for ext in ["png", "svg", "csv"] {
            assert!(!d.join(format!("{name}.{ext}")).exists(), "{name}.{ext}");
        }
    }
    let tables = [
        ("wide", "x,y\n1,1.7e308\n2,-1.7e308\n", false),
        ("wide-x", "x,y\n1.7e308,1\n-1.7e308,2\n", false),
        ("top", "x,y\n1,1e308\n2,1.79e308\n", false),
        ("log-top", "x,y\n1,1e300\n2,1.7e308\n", true),
    ];
    for (name, text, log) in tables {
        let t = d.join(format!("{name}.csv"));
        std::fs::write(&t, text).unwrap();
        let start = std::time::Instant::now();
        let mut cmd = tool("plot-figure");
        cmd.args(["lines", "--input"]).arg(format!("a={}", t.display()));
        cmd.args(["--x", "x", "--y", "y", "-o"]).arg(d.join(format!("fig-{name}")));
        if log {
            cmd.arg("--log-y");
        }
        let o = run(&mut cmd);
        assert_refused(&o, 2);
        assert!(stderr(&o).contains("not finite"), "{name}: {}", stderr(&o));
        assert!(start.elapsed().as_secs_f64() < 10.0, "{name}: {:?}", start.elapsed());
        assert!(!d.join(format!("fig-{name}.png")).exists(), "{name}");
    }
    assert_eq!(temporaries(&d), Vec::<String>::new());
    // Ordinary values near the top of the range are still drawn.
    let t = d.join("high.csv");
    std::fs::write(&t, "x,y\n1,1e300\n2,2e300\n").unwrap();
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("a={}", t.display()))
        .args(["--x", "x", "--y", "y", "-o"])
        .arg(d.join("fig-high")));
    assert_ok(&o);
}

#[test]
fn a_figure_prefix_naming_a_device_or_a_directory_is_refused() {
    let d = tmp("plot-prefix");
    let t = d.join("t.csv");
    std::fs::write(&t, "x,y\n1,2\n2,3\n").unwrap();
    let folder = d.join("folder");
    std::fs::create_dir(&folder).unwrap();
    for prefix in [Path::new("/dev/full"), Path::new("/dev/null"), folder.as_path()] {
        let o = run(tool("plot-figure")
            .args(["lines", "--input"])
            .arg(format!("a={}", t.display()))
            .args(["--x", "x", "--y", "y", "-o"])
            .arg(prefix));
        assert_refused(&o, 2);
        assert!(stderr(&o).contains("prefix"), "{}", stderr(&o));
        for ext in ["png", "svg", "csv"] {
            assert!(!Path::new(&format!("{}.{ext}", prefix.display())).exists(), "{ext}");
        }
    }
    let s = d.join("s.npy");
    surface(&s, "16");
    let o = run(tool("plot-figure")
        .args(["map", "--heights"])
        .arg(&s)
        .arg("--labels")
        .arg(&s)
        .args(["-o", "/dev/full"]));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("prefix"), "{}", stderr(&o));
    assert!(!Path::new("/dev/full.png").exists());
}

#[test]
fn negative_numbers_in_every_form_reach_the_tool() {
    let d = tmp("negatives");
    let s = d.join("s.npy");
    surface(&s, "16");
    let (_, p, _) = contact(&d);
    // A negative threshold is a valid one; infinite and undefined ones are refused by hk-label.
    for (v, recorded) in [("-1e-3", "-0.001"), ("-.5", "-0.5")] {
        let l = d.join("l2.npy");
        assert_ok(&run(tool("hk-label").arg(&p).args(["--threshold", v, "-o"]).arg(&l)));
        let side = std::fs::read_to_string(l.with_extension("json")).unwrap();
        assert!(side.contains(&format!("\"threshold\": {recorded}")), "{v}: {side}");
    }
    for v in ["-inf", "-nan", "-Infinity"] {
        let o = run(tool("hk-label").arg(&p).args(["--threshold", v, "-o"]).arg(d.join("l3.npy")));
        assert_refused(&o, 2);
        let err = stderr(&o);
        assert!(err.contains("--threshold must be finite"), "{v}: {err}");
        assert_eq!(err.lines().count(), 1, "{v}: {err}");
    }
    for v in ["-nan", "-inf", "-.5", "-1e-3", "0.002,-nan"] {
        let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", v, "-o"]).arg(d.join("r")));
        assert_refused(&o, 2);
        let err = stderr(&o);
        assert!(!err.contains("unexpected argument"), "{v}: {err}");
        assert_eq!(err.lines().count(), 1, "{v}: {err}");
        assert!(!d.join("r").exists());
    }
    // Other usage errors stay usage errors, with the usage.
    let o = run(tool("gfmd-relax").arg(&s).args(["--bogus", "-.5", "-o"]).arg(d.join("r")));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("unexpected argument '--bogus'"), "{}", stderr(&o));
    assert!(stderr(&o).contains("Usage:"), "{}", stderr(&o));
    let o = run(tool("gfmd-relax").arg(&s).args(["-o"]).arg(d.join("r")).arg("--pressure"));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("a value is required"), "{}", stderr(&o));
}

#[test]
fn tables_without_rows_read_back_as_no_clusters() {
    let d = tmp("empty-tables");
    let labels = d.join("l.npy");
    std::fs::write(&labels, npy("<u4", "(4, 4)", &[0; 64])).unwrap();
    let p = d.join("p.npy");
    npy_f64(&p, (4, 4), &[0.0; 16]);
    let (c, la) = (d.join("c.csv"), d.join("la.csv"));
    assert_ok(&run(tool("cluster-stats")
        .arg(&labels)
        .arg(&p)
        .arg("-o")
        .arg(&c)
        .arg("--load-area")
        .arg(&la)));
    let text = std::fs::read_to_string(&c).unwrap();
    assert!(text.starts_with("cluster,nodes,area,load,") && text.lines().count() == 1, "{text}");
    let text = std::fs::read_to_string(&la).unwrap();
    assert!(text.starts_with("area,load,") && text.lines().count() == 1, "{text}");
    let h = d.join("h.csv");
    let o = run(tool("hertz-fraction").arg(&c).arg("--allow-too-few").arg("-o").arg(&h));
    assert_ok(&o);
    assert!(stderr(&o).contains("warning: 0 clusters"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&h).unwrap();
    assert!(text.starts_with("estimator,a_star,") && text.lines().count() == 1, "{text}");
    let o = run(tool("hertz-fraction").arg(&c));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("0 clusters"), "{}", stderr(&o));
}

#[test]
fn a_solve_whose_residual_meets_the_tolerance_is_converged_whatever_the_stagnation_test_says() {
    let d = tmp("stagnated-below-tol");
    let s = d.join("s.npy");
    surface(&s, "64");
    // gfmd's raw iterate stalls above a tightened internal tolerance while the written
    // (cleaned) pressure is already below --tol.
    let r = d.join("r");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002", "--solver", "gfmd", "--tol", "1e-13", "-q", "-o"])
        .arg(&r));
    assert_ok(&o);
    assert!(!stderr(&o).contains("stagnated"), "{}", stderr(&o));
    assert!(summary_column(&r, "residual") <= 1e-13);
    assert!(r.join("pressure.npy").exists());
}

#[test]
fn history_of_several_loads_holds_every_loads_rows() {
    let d = tmp("history-loads");
    let s = d.join("s.npy");
    surface(&s, "32");
    let h = d.join("h.csv");
    let r = d.join("r");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002,0.004", "-q", "--history"])
        .arg(&h)
        .arg("-o")
        .arg(&r));
    assert_ok(&o);
    let text = std::fs::read_to_string(&h).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..4], ["iteration", "seconds", "residual", "area_fraction"]);
    let col = header.iter().position(|c| *c == "mean_pressure").expect("mean_pressure column");
    let loads: Vec<&str> = lines.map(|l| l.split(',').nth(col).unwrap()).collect();
    let first = loads.iter().filter(|l| **l == "0.002").count();
    let second = loads.iter().filter(|l| **l == "0.004").count();
    assert!(first > 1 && second > 1 && first + second == loads.len(), "{text}");
    // The rows of each load are together, in the order of the loads, each from iteration 0.
    assert!(loads[..first].iter().all(|l| *l == "0.002"), "{text}");
    for (load, iterations) in [("p0.002", first), ("p0.004", second)] {
        assert_eq!(summary_column(&r.join(load), "iterations") as usize + 1, iterations, "{load}");
    }
}

#[test]
fn help_text_that_cannot_be_written_fails() {
    let tools = [
        "gen-surface",
        "import-surface",
        "surface-stats",
        "gfmd-relax",
        "hk-label",
        "cluster-stats",
        "hertz-fraction",
        "asperity-model",
        "ensemble-mean",
        "convergence-table",
        "plot-figure",
        "gfmd-study",
        "gfmd-bench",
    ];
    for name in tools {
        for flag in ["--help", "-h", "--version"] {
            let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
            let o = run(tool(name).arg(flag).stdout(full));
            assert_eq!(o.status.code(), Some(1), "{name} {flag}: {}", stderr(&o));
            let err = stderr(&o);
            assert!(err.starts_with(&format!("{name}: error: cannot write")), "{name}: {err}");
            assert_eq!(err.lines().count(), 1, "{err}");
        }
        assert_ok(&run(tool(name).arg("--help")));
    }
}

#[test]
fn imported_pixel_sizes_outside_the_supported_range_are_refused_naming_the_file() {
    let d = tmp("import-spacing");
    for (name, step, unit) in [("subnormal", 5e-324, None), ("underflow", 1e-300, Some("um"))] {
        let f = d.join(format!("{name}.xyz"));
        let mut text = String::new();
        for j in 0..3 {
            for i in 0..3 {
                text.push_str(&format!("{:e} {:e} {}\n", i as f64 * step, j as f64 * step, i + j));
            }
        }
        std::fs::write(&f, text).unwrap();
        let out = d.join(format!("{name}.npy"));
        let mut cmd = tool("import-surface");
        cmd.arg(&f).arg("-o").arg(&out);
        if let Some(u) = unit {
            cmd.args(["--unit", u]);
        }
        let o = run(&mut cmd);
        assert_refused(&o, 2);
        let err = stderr(&o);
        assert!(
            err.contains("pixel size must lie in") && err.contains(&format!("{name}.xyz")),
            "{err}"
        );
        assert!(!out.exists() && !out.with_extension("json").exists());
    }
}

#[test]
fn grids_beyond_memory_are_refused_before_allocating() {
    let d = tmp("bench-memory");
    for args in [
        &["--n", "100000"][..],
        &["--n", "16", "--label-n", "100000000"],
        &["--table", "--table-max", "1000000"],
    ] {
        let o = run(tool("gfmd-bench").args(args));
        assert_refused(&o, 2);
        assert!(stderr(&o).contains("would need about"), "{args:?}: {}", stderr(&o));
    }
    let s = d.join("s.npy");
    surface(&s, "16");
    let out = d.join("r.npy");
    let o = run(tool("import-surface")
        .arg(&s)
        .args(["--pixel-size", "1", "--unit", "um", "--resample", "100000", "-o"])
        .arg(&out));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("available"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// `hertz-fraction --bootstrap` is capped where its run time stays within a minute on a large
/// table (10 000 resamples of 20 000 clusters); above the cap it refuses before reading.
#[test]
fn a_bootstrap_beyond_its_cap_is_refused() {
    let d = tmp("bootstrap");
    let table = d.join("c.csv");
    std::fs::write(&table, "cluster,area,load\n1,1,1\n").unwrap();
    let out = run(tool("hertz-fraction").arg(&table).args(["--bootstrap", "10001"]));
    assert_refused(&out, 2);
    assert!(stderr(&out).contains("at most 10000"), "{}", stderr(&out));
}

/// An X3P archive for a 2×2 map of float64 points whose data entry holds `data`, its declared
/// (uncompressed) size patched to `declared` in the local and central headers where given.
fn x3p_archive(data: &[u8], declared: Option<u32>) -> Vec<u8> {
    use std::io::Write;
    let xml = "<?xml version=\"1.0\"?><p:ISO5436_2 xmlns:p=\"http://www.opengps.eu/2008/ISO5436_2\">\
        <Record1><Revision>ISO5436 - 2000</Revision><FeatureType>SUR</FeatureType><Axes>\
        <CX><AxisType>I</AxisType><DataType>D</DataType><Increment>1e-6</Increment><Offset>0</Offset></CX>\
        <CY><AxisType>I</AxisType><DataType>D</DataType><Increment>1e-6</Increment><Offset>0</Offset></CY>\
        <CZ><AxisType>A</AxisType><DataType>D</DataType><Increment>1</Increment><Offset>0</Offset></CZ>\
        </Axes></Record1><Record3><MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY><SizeZ>1</SizeZ>\
        </MatrixDimension><DataLink><PointDataLink>bindata/data.bin</PointDataLink></DataLink></Record3>\
        </p:ISO5436_2>";
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    w.start_file("main.xml", opts).unwrap();
    w.write_all(xml.as_bytes()).unwrap();
    w.start_file("bindata/data.bin", opts).unwrap();
    w.write_all(data).unwrap();
    let mut b = w.finish().unwrap().into_inner();
    if let Some(size) = declared {
        let name = b"bindata/data.bin";
        for (sig, at, name_at) in [(&b"PK\x03\x04"[..], 22, 30), (&b"PK\x01\x02"[..], 24, 46)] {
            let h = (0..b.len() - name_at)
                .find(|&i| b[i..].starts_with(sig) && b[i + name_at..].starts_with(name))
                .unwrap();
            b[h + at..h + at + 4].copy_from_slice(&size.to_le_bytes());
        }
    }
    b
}

/// An X3P whose point data inflates far beyond the 2×2 grid its main.xml declares (64 MB of
/// zeros, deflated to about 64 kB) is refused in one line, whether the entry declares its true
/// size or lies that it holds the 32 bytes the grid needs, and no more than the grid is
/// inflated: the peak memory stays far below the inflated size.
#[test]
fn an_x3p_whose_point_data_inflates_beyond_its_grid_is_refused_without_inflating_it() {
    let d = tmp("x3p-bomb");
    let good = d.join("good.x3p");
    std::fs::write(&good, x3p_archive(&f64_bytes(&[1e-9, 2e-9, 3e-9, 4e-9]), None)).unwrap();
    assert_ok(&run(tool("import-surface").arg(&good).arg("-o").arg(d.join("good.npy"))));
    let zeros = vec![0u8; 64 << 20];
    for (name, declared, says) in [
        ("honest", None, "declares 67108864 bytes"),
        ("lying", Some(32), "inflates beyond the 32 bytes"),
    ] {
        let f = d.join(format!("{name}.x3p"));
        let archive = x3p_archive(&zeros, declared);
        assert!(archive.len() < 1 << 20, "{}", archive.len());
        std::fs::write(&f, archive).unwrap();
        let out = d.join(format!("{name}.npy"));
        let peak = d.join(format!("{name}.peak"));
        let timed = Path::new("/usr/bin/time").exists();
        let mut cmd = if timed {
            let mut c = Command::new("/usr/bin/time");
            c.args(["-f", "%M", "-o"]).arg(&peak).arg(tool("import-surface").get_program());
            c
        } else {
            tool("import-surface")
        };
        let o = run(cmd.arg(&f).arg("-o").arg(&out));
        assert_refused(&o, 2);
        let err = stderr(&o);
        assert!(
            err.contains(says) && err.contains("2x2") && err.contains(&format!("{name}.x3p")),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out.exists() && !out.with_extension("json").exists());
        if timed {
            let kb: u64 = std::fs::read_to_string(&peak)
                .unwrap()
                .lines()
                .last()
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            assert!(kb < 32 << 10, "{name}: peak {kb} kB");
        }
    }
}

/// `import-surface` run with an address-space limit of 512 MiB (`ulimit -v`), so that it reads
/// at most 256 MiB of one input.
fn import_surface_in_512_mib() -> Command {
    let mut c = Command::new("sh");
    c.args(["-c", "ulimit -v 524288 && exec \"$0\" \"$@\""])
        .arg(tool("import-surface").get_program());
    c
}

/// An endless stream (`/dev/zero` named, or as standard input) given to a format that reads the
/// whole input is refused once it passes the input limit, before memory runs out; a regular file
/// beyond the limit is refused before it is read. The limit is made small here by an
/// address-space limit.
#[test]
fn endless_or_oversized_inputs_are_refused_at_the_input_limit() {
    let d = tmp("endless");
    let out = d.join("z.npy");
    for format in ["text", "xyz"] {
        let o = run(import_surface_in_512_mib()
            .args(["/dev/zero", "--format", format, "-o"])
            .arg(&out));
        assert_refused(&o, 2);
        let err = stderr(&o);
        assert!(err.contains("the input exceeds") && err.contains("(/dev/zero)"), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        let o = run(import_surface_in_512_mib()
            .args(["-", "--format", format, "-o"])
            .arg(&out)
            .stdin(std::fs::File::open("/dev/zero").unwrap()));
        assert_refused(&o, 2);
        assert!(stderr(&o).contains("the input exceeds"), "{}", stderr(&o));
    }
    let big = d.join("big.txt");
    std::fs::File::create(&big).unwrap().set_len(1 << 30).unwrap();
    let o = run(import_surface_in_512_mib().arg(&big).arg("-o").arg(&out));
    assert_refused(&o, 2);
    let err = stderr(&o);
    assert!(
        err.contains("the file has 1073741824 bytes, more than") && err.contains("big.txt"),
        "{err}"
    );
    assert!(!out.exists() && !out.with_extension("json").exists());
}

// Inflation bombs in the readers (issue 40.3)

/// `import-surface` with an address-space limit of 2 GiB (`ulimit -v`), peak resident memory
/// written to `peak` (kB) where /usr/bin/time exists.
fn import_surface_in_2_gib(peak: &Path) -> Command {
    let mut c = Command::new("sh");
    let timed = Path::new("/usr/bin/time").exists();
    let script = if timed {
        "ulimit -v 2097152 && exec /usr/bin/time -f %M -o \"$0\" \"$@\""
    } else {
        "ulimit -v 2097152 && exec \"$@\""
    };
    c.args(["-c", script]).arg(peak).arg(tool("import-surface").get_program());
    c
}

/// The peak resident memory in bytes a run of [`import_surface_in_2_gib`] wrote, if measured.
fn peak_bytes(peak: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(peak).ok()?;
    text.lines().last()?.trim().parse::<u64>().ok().map(|kb| kb << 10)
}

/// A hostile `file` (bytes `b`, under `name` in `d`) read under a 2 GiB address-space limit is
/// refused with exit 2 and one line holding `says`, within `seconds`, with no output left and a
/// peak resident memory below `most` bytes where it is measured.
fn assert_bomb_refused(d: &Path, name: &str, b: &[u8], says: &str, seconds: u64, most: u64) {
    let f = d.join(name);
    std::fs::write(&f, b).unwrap();
    let (out, peak) = (d.join(format!("{name}.npy")), d.join(format!("{name}.peak")));
    let start = std::time::Instant::now();
    let o = run(import_surface_in_2_gib(&peak).arg(&f).arg("-o").arg(&out));
    let took = start.elapsed().as_secs_f64();
    assert_refused(&o, 2);
    let err = stderr(&o);
    assert!(err.contains(says) && err.contains(name), "{name}: {err}");
    assert_eq!(err.lines().count(), 1, "{name}: {err}");
    assert!(took < seconds as f64, "{name}: {took:.1} s");
    assert!(!out.exists() && !out.with_extension("json").exists(), "{name}");
    if let Some(p) = peak_bytes(&peak) {
        assert!(p < most, "{name}: peak {p} bytes");
    }
}

/// A zstd frame (8 MiB window, no checksum) of `head` as a raw block, then RLE blocks of 128 KiB
/// of zeros, `rle` of them.
fn zstd_rle_frame(head: &[u8], rle: usize) -> Vec<u8> {
    let mut f = vec![0x28, 0xb5, 0x2f, 0xfd, 0x00, 13 << 3];
    let block = |last: bool, kind: u32, size: u32| {
        let h = u32::from(last) | (kind << 1) | (size << 3);
        h.to_le_bytes()[..3].to_vec()
    };
    f.extend(block(rle == 0, 0, head.len() as u32));
    f.extend_from_slice(head);
    for k in 0..rle {
        f.extend(block(k + 1 == rle, 1, 128 << 10));
        f.push(0);
    }
    f
}

/// A Keyence ZON (KPK1, no thumbnail) whose height member is `member`, deflated in the zip.
fn zon_file(member: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    w.start_file("4cdb0c75-5706-48cc-a9a1-adf395d609ae", opts).unwrap();
    w.write_all(member).unwrap();
    let mut b = b"KPK1\0\0\0\0".to_vec();
    b.extend(w.finish().unwrap().into_inner());
    b
}

/// The 16-byte header of a ZON layer of int32 heights.
fn zon_layer_header(nx: u32, ny: u32) -> Vec<u8> {
    [nx, ny, 4, 4 * nx].iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A ZON whose height layer, a zstd frame of RLE blocks, declares 32768 × 16384 points in a few
/// hundred bytes is refused before it is inflated (the layer and its heights need more than the
/// 2 GiB there are); one that declares 64 × 64 points and inflates to 64 MiB is refused once it
/// passes the 16 KiB its grid needs, without holding the rest; XML members that inflate to
/// more than 16 MiB in all are refused.
#[test]
fn zon_layers_that_inflate_beyond_memory_or_their_grid_are_refused() {
    let d = tmp("zon-bomb");
    let big = zon_file(&zstd_rle_frame(&zon_layer_header(32768, 16384), 16384));
    assert!(big.len() < 64 << 10, "{}", big.len());
    assert_bomb_refused(&d, "big.zon", &big, "would need about", 30, 256 << 20);
    let long = zon_file(&zstd_rle_frame(&zon_layer_header(64, 64), 512));
    let says = "inflates beyond the 16384 bytes";
    assert_bomb_refused(&d, "long.zon", &long, says, 30, 256 << 20);
    // 64 XML members of 1 MiB each, about 1 kB each deflated: no more than 16 MiB is kept.
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut xml = b"<Calibration>".to_vec();
    xml.resize(1 << 20, b' ');
    for k in 0..64 {
        use std::io::Write;
        w.start_file(format!("x{k}"), opts).unwrap();
        w.write_all(&xml).unwrap();
    }
    let mut b = b"KPK1\0\0\0\0".to_vec();
    b.extend(w.finish().unwrap().into_inner());
    assert!(b.len() < 1 << 20, "{}", b.len());
    let says = "XML descriptions inflate beyond 16777216 bytes";
    assert_bomb_refused(&d, "xml.zon", &b, says, 30, 256 << 20);
}

/// A TIFF of 4096 chained directories of 65 535 entries each, every one 12 bytes after the last
/// (835 kB in all), is refused at the second directory, which overlaps the first: no entry is
/// listed twice, so neither the JPK nor the Park reader holds more than the file's entries.
#[test]
fn tiff_directories_that_overlap_are_refused() {
    let d = tmp("tiff-bomb");
    let (n, count) = (65_535usize, 4096usize);
    let size = 2 + 12 * n + 4;
    let mut b = b"II*\0".to_vec();
    b.extend(8u32.to_le_bytes());
    b.resize(8 + 12 * count + size, 0);
    // Every 12 bytes from offset 10 an entry (ImageWidth, one SHORT), then each directory's
    // count and the offset of the next one over them.
    for p in (10..b.len() - 12).step_by(12) {
        b[p..p + 8].copy_from_slice(&[0, 1, 3, 0, 1, 0, 0, 0]);
    }
    for k in 0..count {
        let at = 8 + 12 * k;
        b[at..at + 2].copy_from_slice(&(n as u16).to_le_bytes());
        let next = if k + 1 == count { 0 } else { at as u32 + 12 };
        b[at + 2 + 12 * n..at + 6 + 12 * n].copy_from_slice(&next.to_le_bytes());
    }
    assert!(b.len() < 900_000, "{}", b.len());
    assert_bomb_refused(&d, "chain.tiff", &b, "overlaps the one at 8", 10, 128 << 20);
}

/// A GWY container of 12 million one-byte components (48 MB) is read in a small multiple of
/// its size (each component was kept at about 27 times it): it holds no channel, which is
/// what is said.
#[test]
fn gwy_containers_of_millions_of_components_cost_no_more_than_the_file() {
    let d = tmp("gwy-bomb");
    let n = 12_000_000usize;
    let mut body = Vec::with_capacity(4 * n);
    for _ in 0..n {
        body.extend_from_slice(b"a\0b\x01");
    }
    let mut b = b"GWYPGwyContainer\0".to_vec();
    b.extend((body.len() as u32).to_le_bytes());
    b.extend(body);
    let says = "holds no image channel";
    assert_bomb_refused(&d, "many.gwy", &b, says, 60, 4 * b.len() as u64);
}

/// An OLE file (a .mnt) whose DIFAT lists one sector as every FAT sector, 4 million times in
/// 17 MB, makes a FAT no larger than the file (it was 2 GB); the directory then says it is not
/// a document.
#[test]
fn ole_fat_sectors_repeated_cost_no_more_than_the_file() {
    let d = tmp("ole-bomb");
    let (sector, difat) = (512usize, 33_000usize);
    let mut b = vec![0u8; sector * (2 + difat)];
    b[..8].copy_from_slice(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1");
    b[0x1e..0x20].copy_from_slice(&9u16.to_le_bytes());
    b[0x20..0x22].copy_from_slice(&6u16.to_le_bytes());
    let word = |b: &mut Vec<u8>, at: usize, v: u32| b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    word(&mut b, 0x2c, u32::MAX);
    word(&mut b, 0x38, 4096);
    word(&mut b, 0x3c, 0xffff_fffe);
    word(&mut b, 0x44, 1);
    word(&mut b, 0x48, difat as u32);
    // Sector 0 (the FAT, every entry end of chain, and the directory); sectors 1… the DIFAT.
    for at in (sector..2 * sector).step_by(4) {
        word(&mut b, at, 0xffff_fffe);
    }
    for k in 0..difat {
        let at = sector * (2 + k);
        let next = if k + 1 == difat { 0xffff_fffe } else { k as u32 + 2 };
        word(&mut b, at + sector - 4, next);
    }
    let says = "without its root entry";
    assert_bomb_refused(&d, "fat.mnt", &b, says, 30, 4 * b.len() as u64);
}

/// A NetCDF header with a global attribute of 64 million bytes (64 MB) keeps their count, not
/// 64 million float64s (512 MB); the file has no `heights`, which is what is said.
#[test]
fn netcdf_attributes_of_millions_of_numbers_cost_no_more_than_the_file() {
    let d = tmp("nc-bomb");
    let n = 64usize << 20;
    let mut b = b"CDF\x01".to_vec();
    for v in [0u32, 0, 0, 12, 1, 1] {
        b.extend(v.to_be_bytes());
    }
    b.extend(b"a\0\0\0");
    b.extend(1u32.to_be_bytes());
    b.extend((n as u32).to_be_bytes());
    b.resize(b.len() + n, 7);
    b.extend([0u8; 8]);
    let says = "without a variable 'heights'";
    assert_bomb_refused(&d, "attr.nc", &b, says, 30, 3 * b.len() as u64);
}

// Alignment (issue 40.6)

/// import-surface on a float64 .npy of `rows` (in nm, pixel size 1 nm) written in `d`, with
/// `flags`; the output is `d/out.npy`.
fn import_rows(d: &Path, rows: &[Vec<f64>], flags: &[&str]) -> Output {
    let input = d.join("in.npy");
    let values: Vec<f64> = rows.concat();
    npy_f64(&input, (rows.len(), rows[0].len()), &values);
    run(tool("import-surface")
        .arg(&input)
        .args(["--pixel-size", "1", "--unit", "nm"])
        .args(flags)
        .arg("-o")
        .arg(d.join("out.npy")))
}

/// Refused with exit 2 in one line that says `what`, and nothing written.
fn assert_refused_alignment(out: &Output, d: &Path, what: &str) {
    assert_refused(out, 2);
    let err = stderr(out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(what), "{err}");
    assert!(!d.join("out.npy").exists() && !d.join("out.json").exists(), "{err}");
}

#[test]
fn polynomial_alignment_that_would_flatten_every_line_is_refused() {
    let d = tmp("align-poly");
    // Lines of 3 points: degree 2 goes through all three, degree 1 leaves a residual.
    let rows: Vec<Vec<f64>> = (0..4).map(|y| vec![y as f64, 1.0 + 2.0 * y as f64, 0.5]).collect();
    for degree in ["2", "3", "5"] {
        let out = import_rows(&d, &rows, &["--align-rows", "poly", "--align-degree", degree]);
        assert_refused_alignment(&out, &d, "constant");
    }
    assert_ok(&import_rows(&d, &rows, &["--align-rows", "poly", "--align-degree", "1"]));
    // Along y the lines are the columns, of 4 points: degree 2 can be fitted there.
    let flags = ["--align-rows", "poly", "--align-degree", "2", "--scan-axis", "y"];
    assert_ok(&import_rows(&d, &rows, &flags));
}

#[test]
fn alignment_of_lines_of_one_point_is_refused() {
    let d = tmp("align-one-point");
    let rows: Vec<Vec<f64>> = (0..5).map(|y| vec![(y * y) as f64]).collect();
    for method in ["median", "mean", "poly"] {
        let out = import_rows(&d, &rows, &["--align-rows", method]);
        assert_refused_alignment(&out, &d, "one point");
    }
    // Scanned along y, the map is one line of 5 points, which median alignment leaves as is.
    assert_ok(&import_rows(&d, &rows, &["--align-rows", "median", "--scan-axis", "y"]));
}

#[test]
fn an_align_degree_without_polynomial_alignment_is_refused() {
    let d = tmp("align-degree");
    let rows: Vec<Vec<f64>> = (0..4).map(|y| (0..4).map(|x| (x * y) as f64).collect()).collect();
    for flags in [&["--align-degree", "2"][..], &["--align-rows", "median", "--align-degree", "1"]]
    {
        let out = import_rows(&d, &rows, flags);
        assert_refused_alignment(&out, &d, "--align-degree has no effect");
    }
}

/// Two blocks of one profile, the second 10 nm higher, with an undefined line between: the
/// profile, the offsets of its lines, and the map of those rows.
fn offset_blocks() -> ([f64; 6], [f64; 6], Vec<Vec<f64>>) {
    let profile = [0.0, 3.0, 1.0, 4.0, 1.0, 5.0];
    let offsets = [0.0, 0.0, 0.0, f64::NAN, 10.0, 10.0];
    let rows = offsets.iter().map(|o| profile.iter().map(|p| p + o).collect()).collect();
    (profile, offsets, rows)
}

#[test]
fn an_undefined_line_between_offset_blocks_is_aligned_across_it() {
    let d = tmp("align-bridge");
    let (profile, offsets, rows) = offset_blocks();
    for method in ["median", "mean"] {
        assert_ok(&import_rows(&d, &rows, &["--align-rows", method]));
        let f = gfmd::field::read_field(&d.join("out.npy")).unwrap();
        // Every defined line is the profile plus the offsets' mean over the defined lines, 4 nm.
        for (y, o) in offsets.iter().enumerate() {
            for (x, p) in profile.iter().enumerate() {
                let got = f.data[[y, x]];
                if o.is_nan() {
                    assert!(got.is_nan(), "{method}: line {y}");
                } else {
                    assert!((got - (p + 4.0) * 1e-9).abs() < 1e-21, "{method}: [{y}, {x}] {got}");
                }
            }
        }
    }
}

#[test]
fn the_provenance_gives_the_rms_of_the_offsets_removed_across_an_undefined_line() {
    let d = tmp("align-bridge-provenance");
    let (_, _, rows) = offset_blocks();
    for method in ["median", "mean"] {
        assert_ok(&import_rows(&d, &rows, &["--align-rows", method]));
        // The offsets removed: -4 nm on three lines, +6 nm on two, none on the undefined one.
        let text = std::fs::read_to_string(d.join("out.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let rms = v["provenance"]["import-surface"]["align_rows"]["offset_rms"].as_f64().unwrap();
        let want = ((3.0 * 16.0 + 2.0 * 36.0) / 6.0f64).sqrt() * 1e-9;
        assert!((rms - want).abs() < 1e-12 * want, "{method}: {rms:e}, want {want:e}");
    }
}

// make measured (issue 40.1–2)

/// `make measured` on `file` with the extra variables `vars`, building into `dir`.
fn make_measured(dir: &Path, file: &Path, vars: &[&str]) -> Output {
    let bins = Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap();
    assert!(bins.join("plot-figure").exists(), "plot-figure is not built: run `make test`");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut c = Command::new("make");
    c.current_dir(&repo)
        .args(["-s", "measured", "CARGO_BUILD=true"])
        .arg(format!("BUILD={}", dir.join("build").display()))
        .arg(format!("FIG={}", dir.join("figures").display()))
        .arg(format!("BIN={}", bins.display()))
        .arg(format!("FILE={}", file.display()))
        .args(vars);
    run(&mut c)
}

/// The measured maps `make measured` drew into `dir`, by name.
fn measured_figures(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .map(|r| r.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    names.retain(|n| n.ends_with(".png"));
    names.sort();
    names
}

/// A FILE whose folder holds a backquoted command, and flags and a pressure that hold shell
/// syntax: nothing runs; the file is imported from its folder as it is named.
#[test]
fn make_measured_passes_no_value_to_a_shell() {
    let dir = common::temp_folder("hostile", "measured-quoting");
    let folder = dir.join("`>canary`$'x'");
    std::fs::create_dir_all(&folder).unwrap();
    let file = folder.join("scan.txt");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/measured/matrix-3.txt"),
        &file,
    )
    .unwrap();
    // '$' is what make itself expands: refused before anything runs.
    let out = make_measured(&dir, &file, &["PRESSURE=5e8"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("FILE holds a '$'"), "{}", stderr(&out));
    let folder = dir.join("`>canary`'\"&<x>");
    std::fs::create_dir_all(&folder).unwrap();
    let file = folder.join("scan.txt");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/measured/matrix-3.txt"),
        &file,
    )
    .unwrap();
    let out =
        make_measured(&dir, &file, &["PRESSURE=5e8", "MODULUS=1e11", "TIP_RADIUS=`>canary2`"]);
    // The tip radius reaches import-surface as one argument, which refuses it.
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("`>canary2`"), "{}", stderr(&out));
    let out = make_measured(
        &dir,
        &file,
        &["PRESSURE=5e8", "MODULUS=1e11", "IMPORT_FLAGS=--align-rows median"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for place in [&repo, &dir, &folder] {
        for name in ["canary", "canary2", ">canary"] {
            assert!(!place.join(name).exists(), "{} made", place.join(name).display());
        }
    }
    for (var, value) in [("FILE", "a b.txt"), ("FILE", "a:b.txt"), ("FILE", "a(b).txt")] {
        let out = make_measured(&dir, Path::new(value), &[]);
        assert_eq!(out.status.code(), Some(2), "{var}={value}: {}", stderr(&out));
        assert_eq!(stderr(&out).lines().count(), 1, "{}", stderr(&out));
    }
}

/// A new PRESSURE, a new MODULUS and a file of the same name in another folder are each solved
/// anew, each with a map of its own; the same values again are answered from the build.
#[test]
fn make_measured_keys_its_results_by_everything_they_depend_on() {
    let dir = common::temp_folder("hostile", "measured-keys");
    let source =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/measured/matrix-3.txt");
    let (a, b) = (dir.join("a/scan.txt"), dir.join("b/scan.txt"));
    for f in [&a, &b] {
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
    }
    std::fs::copy(&source, &a).unwrap();
    // The same name, other heights: the second file is the first shifted by a column.
    let text = std::fs::read_to_string(&source).unwrap();
    let shifted: String = text
        .lines()
        .map(|l| match l.starts_with('#') {
            true => format!("{l}\n"),
            false => {
                let mut v: Vec<&str> = l.split_whitespace().collect();
                v.rotate_left(1);
                format!("{}\n", v.join(" "))
            }
        })
        .collect();
    std::fs::write(&b, shifted).unwrap();
    let summary = |file: &Path, vars: &[&str]| {
        let out = make_measured(&dir, file, vars);
        assert!(out.status.success(), "{}", stderr(&out));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let first = summary(&a, &["PRESSURE=1e6"]);
    let again = summary(&a, &["PRESSURE=1e6"]);
    assert_eq!(first, again);
    assert_eq!(measured_figures(&dir).len(), 1);
    let runs = [
        summary(&a, &["PRESSURE=2e6"]),
        summary(&a, &["PRESSURE=1e6", "MODULUS=2e11"]),
        summary(&b, &["PRESSURE=1e6"]),
    ];
    assert_eq!(measured_figures(&dir).len(), 4, "{:?}", measured_figures(&dir));
    // Each is solved in a folder of its own (its tables line names it), not answered from the
    // first one's; a new load or modulus also gives another contact area (the shifted file
    // may touch at as many nodes).
    let tables =
        |s: &str| s.lines().find(|l| l.trim_start().starts_with("tables")).map(String::from);
    for s in &runs {
        assert!(s.contains("contact area") && s.contains("band"), "{s}");
        assert!(tables(s).is_some(), "{s}");
        assert_ne!(tables(s), tables(&first), "answered from the cache:\n{s}");
    }
    for s in &runs[..2] {
        assert_ne!(s.lines().nth(1), first.lines().nth(1), "the same solution:\n{s}");
    }
}

// Make variables (issue 40.1)

/// The repository, where `make` runs.
fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// `make ARGS` in the repository at the tiny scale, with the built tools and the folders in `d`
/// (each of BUILD, FIG, BIN given unless `args` gives it).
fn make_in(d: &Path, args: &[String]) -> Output {
    let bin = Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap().to_path_buf();
    let mut c = Command::new("make");
    c.current_dir(repo()).args(["--no-print-directory", "SCALE=tiny", "CARGO_BUILD=true"]);
    for (var, value) in [("BUILD", d.join("build")), ("FIG", d.join("figures")), ("BIN", bin)] {
        if !args.iter().any(|a| a.starts_with(&format!("{var}="))) {
            c.arg(format!("{var}={}", value.display()));
        }
    }
    run(c.args(args))
}

/// A value that would run a command in a shell (a backquoted command, `$(…)`, `$'…'`, a glob,
/// a space that splits a word) is refused by make itself with a message naming the variable,
/// before any recipe or `$(shell …)` runs: the canary file never appears and no folder is made.
#[test]
fn make_variables_a_shell_would_act_on_are_refused_before_anything_runs() {
    let d = tmp("make-hostile");
    let canary = d.join("canary");
    let c = canary.display().to_string();
    let cases: Vec<(&str, String, &str)> = vec![
        ("BUILD", format!("{}/x/`>{c}`", d.display()), "one path"),
        ("FIG", format!("{}/`touch {c}`", d.display()), "one path"),
        ("BIN", format!("`touch {c}`"), "one path"),
        ("FIG", format!("{}/a b", d.display()), "one path"),
        ("SEEDS", format!("1 `touch {c}`"), "integers"),
        ("SEEDS", "1 1".into(), "twice"),
        ("SEEDS", "1 2 1".into(), "twice"),
        ("SEEDS", "1 x".into(), "integers"),
        ("SEED", format!("$(shell touch {c})"), "integers"),
        ("SCALE", "../tiny".into(), "one name"),
        ("SCALE", "nowhere".into(), "names no scale"),
        ("SOLVER", "$'bccg'".into(), "one name"),
        ("ESTIMATOR", format!("cluster;touch {c}"), "one name"),
        ("TOL", "1e-8 --max-iter 1".into(), "numbers"),
        ("TOL", "1e-8 1e-9".into(), "one number"),
        ("SLOPE", "*".into(), "numbers"),
        ("P_FIG9", format!("$$(touch {c})"), "numbers"),
        ("LOADS", "0.002 [0-9]".into(), "numbers"),
        ("N", format!("256`touch {c}`"), "integers"),
        ("RUN", format!("nice `touch {c}`"), "a command"),
        ("RUN", format!("env X=1 > {c}"), "a command"),
        ("CARGO_BUILD", format!("true | touch {c}"), "a command"),
    ];
    for (var, value, says) in cases {
        for goal in ["fig1", "fig9"] {
            let o = make_in(&d, &["-n".into(), goal.into(), format!("{var}={value}")]);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{var}={value}: {err}");
            assert!(err.contains(&format!("make: {var}=")) && err.contains(says), "{err}");
            assert!(!canary.exists(), "{var}={value} ran a command");
            assert!(!d.join("build").exists(), "{var}={value}: make made the build folder");
        }
    }
    // From the environment as from the command line.
    let o = run(Command::new("make")
        .current_dir(repo())
        .args(["-n", "fig1", "SCALE=tiny"])
        .env("BUILD", format!("{}/`touch {c}`", d.display())));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!canary.exists());
}

/// Values that are safe pass: a dry run plans the figure, and a real run of Fig. 1 at the tiny
/// scale, in folders named with every character a path may have, through a RUN prefix, writes
/// the figure's three files.
#[test]
fn make_runs_with_safe_variables_at_the_tiny_scale() {
    let d = tmp("make-safe");
    let o = make_in(&d, &["-n".into(), "fig9".into(), "SEEDS=1 2".into(), "TOL=1e-8".into()]);
    assert_ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("ensemble-mean"));
    let (build, figs) = (d.join("b-1.x_y+z"), d.join("f/g-2"));
    let o = make_in(
        &d,
        &[
            "fig1".into(),
            format!("BUILD={}", build.display()),
            format!("FIG={}", figs.display()),
            "RUN=env GFMD_UNUSED=1,2:3@4".into(),
            "SEEDS=1".into(),
            "SOLVER=bccg".into(),
        ],
    );
    assert_ok(&o);
    for ext in ["png", "svg", "csv"] {
        assert!(figs.join(format!("fig1.{ext}")).exists(), "fig1.{ext}");
    }
}

/// The solid's variables (KERNEL, THICKNESS, POISSON) follow the rules of the others (a
/// name, one number each), and a solid gfmd-relax cannot run is refused by make before any
/// surface is made or any folder named after it: an unknown kernel, a layer under the
/// lattice, a Poisson's ratio without a layer. A layer with its ratio, and the lattice, pass.
#[test]
fn make_solid_variables_are_checked_before_anything_is_made() {
    let d = tmp("make-solid");
    let canary = d.join("canary");
    let c = canary.display().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![format!("KERNEL=lattice;touch {c}")], "KERNEL='lattice;touch"),
        (vec![format!("KERNEL=$(shell touch {c})")], "must be one name"),
        (vec![format!("THICKNESS=`touch {c}`")], "THICKNESS='`touch"),
        (vec!["THICKNESS=5 6".into()], "must be one number"),
        (vec!["THICKNESS=5".into(), format!("POISSON=0.3;touch {c}")], "must be numbers"),
        (vec!["POISSON=$'0.3'".into()], "must be numbers"),
        (vec!["KERNEL=foo".into()], "KERNEL='foo' names no kernel: continuum or lattice"),
        (
            vec!["KERNEL=lattice".into(), "THICKNESS=5".into()],
            "does not combine with KERNEL=lattice",
        ),
        (vec!["POISSON=0.3".into()], "POISSON='0.3' is the THICKNESS layer's"),
        (vec!["KERNEL=continuum".into(), "POISSON=0.3".into()], "give THICKNESS too"),
    ];
    for (vars, says) in cases {
        let o =
            make_in(&d, &[["-n".to_string(), "fig1".into()].as_slice(), vars.as_slice()].concat());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{vars:?}: {err}");
        assert!(err.contains("make: ") && err.contains(says), "{vars:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!canary.exists(), "{vars:?} ran a command");
        assert!(!d.join("build").exists(), "{vars:?}: make made the build folder");
    }
    for (vars, folder) in [
        (vec!["THICKNESS=5", "POISSON=0.3"], "solid-layer-T5-nu0.3"),
        (vec!["KERNEL=lattice"], "solid-lattice"),
    ] {
        let args: Vec<String> =
            ["-n", "fig1"].iter().chain(vars.iter()).map(|s| s.to_string()).collect();
        let o = make_in(&d, &args);
        assert!(o.status.success(), "{vars:?}: {}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains(folder), "{vars:?}");
    }
}

/// A copy of the Makefile and the scale files in `d/repo`, with a file in each of a few source
/// folders: what `make clean` must never remove, and where a real `make clean` may run.
fn makefile_copy(d: &Path) -> PathBuf {
    let copy = d.join("repo");
    std::fs::create_dir_all(copy.join("data/scales")).unwrap();
    std::fs::copy(repo().join("Makefile"), copy.join("Makefile")).unwrap();
    for e in std::fs::read_dir(repo().join("data/scales")).unwrap().flatten() {
        std::fs::copy(e.path(), copy.join("data/scales").join(e.file_name())).unwrap();
    }
    for src in ["crates", "tests", "docs"] {
        std::fs::create_dir_all(copy.join(src)).unwrap();
        std::fs::write(copy.join(src).join("keep"), "source").unwrap();
    }
    copy
}

/// `make clean` (or a dry run of it) in the copy, with `var=value`.
fn make_clean(copy: &Path, dry: bool, var: &str, value: &str) -> Output {
    let mut c = Command::new("make");
    c.current_dir(copy).args(["--no-print-directory", "SCALE=tiny"]);
    if dry {
        c.arg("-n");
    }
    run(c.arg("clean").arg(format!("{var}={value}")))
}

/// A BUILD, FIG (or another folder a recipe writes into) that would make `make clean`'s
/// `rm -rf` remove anything outside the project's build folders is refused by make with one
/// line before anything runs: `..`, `/`, `.`, a `..` component, a trailing `/` (which makes rm
/// follow a link), the repository or a folder above it, a source folder, an absolute path or a
/// link out of the tree. Real runs happen only in a copy of the Makefile in a temporary folder,
/// and only for values that point inside that folder; the others are dry runs. What is safe
/// still cleans: the build and figure folders go, the sources and the folder outside stay.
#[test]
fn make_clean_never_removes_outside_the_build_folders() {
    let d = tmp("make-clean");
    let copy = makefile_copy(&d);
    let outside = d.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("keep"), "not the project's").unwrap();
    std::os::unix::fs::symlink(&outside, copy.join("link")).unwrap();
    let path = |p: &Path| p.display().to_string();
    // (variable, value, what the message says, whether a real run stays inside `d`)
    let cases: Vec<(&str, String, &str, bool)> = vec![
        ("BUILD", "..".into(), "has a .. component", true),
        ("FIG", "..".into(), "has a .. component", true),
        ("BUILD", "build/../..".into(), "has a .. component", false),
        ("FIG", "figures/../../outside".into(), "has a .. component", true),
        ("BUILD", "/".into(), "has an empty component", false),
        ("BUILD", "//".into(), "has an empty component", false),
        ("BUILD", "build/".into(), "has an empty component", true),
        ("FIG", "link/".into(), "has an empty component", true),
        ("BUILD", ".".into(), "is the repository or a folder above it", true),
        ("FIG", "./.".into(), "is the repository or a folder above it", true),
        ("BUILD", path(&copy), "is the repository or a folder above it", true),
        ("BUILD", path(&d), "is the repository or a folder above it", true),
        ("BUILD", "/usr".into(), "is outside the repository", false),
        ("FIG", path(&outside), "is outside the repository", true),
        ("BUILD", "link/x".into(), "is outside the repository", true),
        ("BUILD", "crates".into(), "is one of the repository's sources", true),
        ("FIG", "tests/figures".into(), "is one of the repository's sources", true),
        ("BUILD", "./docs".into(), "is one of the repository's sources", true),
        ("FIG", path(&copy.join("crates")), "is one of the repository's sources", true),
        ("BUILD", "Makefile".into(), "is one of the repository's sources", true),
        ("MAN", ".".into(), "is the repository or a folder above it", true),
        ("PY_VENV", "..".into(), "has a .. component", true),
        ("MPI_TARGET", "/".into(), "has an empty component", false),
    ];
    let intact = || {
        assert!(outside.join("keep").exists(), "the folder outside the tree was touched");
        for src in ["crates", "tests", "docs"] {
            assert!(copy.join(src).join("keep").exists(), "{src} was removed");
        }
        assert!(copy.join("Makefile").exists());
    };
    for (var, value, says, real) in cases {
        for dry in [true, false] {
            if !dry && !real {
                continue;
            }
            let o = make_clean(&copy, dry, var, &value);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{var}={value}: {err}");
            assert!(err.contains(&format!("make: {var}='{value}' {says}")), "{var}={value}: {err}");
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(!String::from_utf8_lossy(&o.stdout).contains("rm "), "{var}={value}");
            intact();
        }
    }
    for (var, value) in [("BUILD", "build"), ("FIG", "figures/solid-lattice")] {
        std::fs::create_dir_all(copy.join(value).join("sub")).unwrap();
        std::fs::write(copy.join(value).join("sub/f"), "made").unwrap();
        let o = make_clean(&copy, false, var, value);
        assert!(o.status.success(), "{var}={value}: {}", stderr(&o));
        assert!(!copy.join(value).exists(), "{var}={value} was not cleaned");
        intact();
    }
}

// Paths that are not UTF-8 (issue 40.4)

/// Every tool given input and output paths that are not UTF-8 (a Latin-1 `ü`, a lone 0xff)
/// either works, writing the file under that very name, or refuses with exit 2: never a panic.
#[test]
fn every_tool_takes_paths_that_are_not_utf8() {
    use std::ffi::OsString;
    use std::os::unix::ffi::OsStringExt;
    let d = tmp("not-utf8");
    let name = |s: &[u8]| d.join(OsString::from_vec(s.to_vec()));
    let (s, p, l) = contact(&d);
    let surf = name(b"Messung_\xfc.npy");
    std::fs::copy(&s, &surf).unwrap();
    std::fs::copy(s.with_extension("json"), surf.with_extension("json")).unwrap();
    let clusters = name(b"c\xff.csv");
    let mut cases: Vec<(Command, Option<PathBuf>)> = Vec::new();
    let mut add = |name: &str, f: &dyn Fn(&mut Command), out: Option<PathBuf>| {
        let mut c = tool(name);
        f(&mut c);
        cases.push((c, out));
    };
    let out = name(b"\xff.npy");
    add(
        "gen-surface",
        &|c| {
            c.args(["--n", "16", "--hurst", "0.5", "--qs", "4", "--rms-slope", "0.03", "-o"])
                .arg(&out);
        },
        Some(out.clone()),
    );
    let imported = name(b"imp\xff.npy");
    add(
        "import-surface",
        &|c| {
            c.arg(&surf).args(["--pixel-size", "1", "--unit", "um", "-o"]).arg(&imported);
        },
        Some(imported.clone()),
    );
    let psd = name(b"psd\xfc.csv");
    add(
        "surface-stats",
        &|c| {
            c.arg(&surf).arg("--psd").arg(&psd);
        },
        Some(psd.clone()),
    );
    let r = name(b"run\xff");
    let history = name(b"h\xfc.csv");
    add(
        "gfmd-relax",
        &|c| {
            c.arg(&surf).args(["--pressure", "0.01", "-q", "--history"]).arg(&history);
            c.arg("-o").arg(&r);
        },
        Some(r.join("summary.csv")),
    );
    let labels = name(b"l\xff.npy");
    add(
        "hk-label",
        &|c| {
            c.arg(&p).arg("-o").arg(&labels);
        },
        Some(labels.clone()),
    );
    add(
        "cluster-stats",
        &|c| {
            c.arg(&l).arg(&p).arg("-o").arg(&clusters);
        },
        Some(clusters.clone()),
    );
    let hertz = name(b"hz\xff.csv");
    add(
        "hertz-fraction",
        &|c| {
            c.arg(&clusters).arg("--allow-too-few").arg("-o").arg(&hertz);
        },
        Some(hertz.clone()),
    );
    let models = name(b"m\xfc.csv");
    add(
        "asperity-model",
        &|c| {
            c.arg(&surf).args(["--pressure", "0.01", "-o"]).arg(&models);
        },
        Some(models.clone()),
    );
    let mean = name(b"mean\xff.csv");
    let mut keyed = OsString::from("0.01=");
    keyed.push(&clusters);
    add(
        "ensemble-mean",
        &|c| {
            c.arg(&keyed)
                .args(["--key", "load", "--value", "area", "--by", "cluster", "-o"])
                .arg(&mean);
        },
        Some(mean.clone()),
    );
    let figure = name(b"fig\xff");
    let mut labelled = OsString::from("a=");
    labelled.push(&clusters);
    add(
        "plot-figure",
        &|c| {
            c.args(["lines", "--input"]).arg(&labelled).args(["--x", "area", "--y", "load", "-o"]);
            c.arg(&figure);
        },
        Some(figure.with_extension("png")),
    );
    let map = name(b"map\xfc");
    add(
        "plot-figure",
        &|c| {
            c.args(["map", "--heights"]).arg(&s).arg("--labels").arg(&l).arg("-o").arg(&map);
        },
        Some(map.with_extension("png")),
    );
    // A run folder that is not there: refused, by its name.
    let mut run_spec = OsString::from("2:1=");
    run_spec.push(name(b"nowhere\xff"));
    add(
        "convergence-table",
        &|c| {
            c.arg(&run_spec).arg("-o").arg(name(b"t\xff.csv"));
        },
        None,
    );
    add(
        "gfmd-bench",
        &|c| {
            c.args(["--n", "16", "--label-n", "0", "--label-map"]).arg(name(b"none\xff.npy"));
        },
        None,
    );
    add(
        "gfmd-study",
        &|c| {
            c.args(["stability", "--n", "0", "-o"]).arg(name(b"st\xff.csv"));
        },
        None,
    );
    for (mut cmd, made) in cases {
        let o = run(&mut cmd);
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{cmd:?}: {err}");
        match made {
            Some(f) => {
                assert_ok(&o);
                assert!(f.exists(), "{cmd:?} did not write {}", f.display());
            }
            None => assert_refused(&o, 2),
        }
    }
    // The name is in the provenance, lossily.
    let side = std::fs::read_to_string(imported.with_extension("json")).unwrap();
    assert!(side.contains("Messung_\u{fffd}.npy"), "{side}");
}

// Outputs that clobber each other (issue 40.5)

/// An output that is another output's sidecar (or the same file), a load given twice, and a
/// history that is one of the run's files are refused before anything is solved or written.
#[test]
fn outputs_that_land_on_each_other_are_refused_before_anything_is_written() {
    let d = tmp("clobber");
    let (s, p, l) = contact(&d);
    let json = d.join("a.json");
    let run_dir = d.join("r");
    let mut cases: Vec<(Command, &str)> = Vec::new();
    let mut c = tool("gen-surface");
    c.args(["--n", "16", "--hurst", "0.5", "--qs", "4", "--rms-slope", "0.03", "-o"]).arg(&json);
    cases.push((c, "sidecar"));
    let mut c = tool("hk-label");
    c.arg(&p).arg("-o").arg(&json);
    cases.push((c, "sidecar"));
    let mut c = tool("import-surface");
    c.arg(&s).args(["--pixel-size", "1", "--unit", "um", "-o"]).arg(&json);
    cases.push((c, "sidecar"));
    for loads in ["0.002,0.002", "0.002,0.004,2e-3"] {
        let mut c = tool("gfmd-relax");
        c.arg(&s).args(["--pressure", loads, "-q", "-o"]).arg(&run_dir);
        cases.push((c, "twice"));
    }
    for (loads, history) in [
        ("0.002", run_dir.join("summary.csv")),
        ("0.002", run_dir.join("pressure.json")),
        ("0.002,0.004", run_dir.join("p0.002/pressure.npy")),
        ("0.002,0.004", run_dir.join("./p0.004/../p0.004/summary.csv")),
    ] {
        let mut c = tool("gfmd-relax");
        c.arg(&s).args(["--pressure", loads, "-q", "--history"]).arg(history);
        c.arg("-o").arg(&run_dir);
        cases.push((c, "refusing to write one over the other"));
    }
    let table = d.join("t.csv");
    let mut c = tool("cluster-stats");
    c.arg(&l).arg(&p).arg("-o").arg(&table).arg("--summary").arg(d.join(".").join("t.csv"));
    cases.push((c, "refusing to write one over the other"));
    let mut c = tool("asperity-model");
    c.arg(&s).args(["--pressure", "0.01", "-o"]).arg(&table).arg("--pressure-dist").arg(&table);
    cases.push((c, "refusing to write one over the other"));
    let clusters = d.join("clusters.csv");
    assert_ok(&run(tool("cluster-stats").arg(&l).arg(&p).arg("-o").arg(&clusters)));
    let mut c = tool("plot-figure");
    c.arg("lines").arg("--input").arg(format!("a={}", clusters.display()));
    c.args(["--x", "area", "--y", "load", "-o"]).arg(d.join("fig"));
    c.arg("--data").arg(d.join("fig.png"));
    cases.push((c, "refusing to write one over the other"));
    let mut c = tool("convergence-table");
    c.arg(format!("2:1={}", d.display())).arg("-o").arg(&table).arg("--settled").arg(&table);
    cases.push((c, "refusing to write one over the other"));
    for (mut cmd, says) in cases {
        let start = std::time::Instant::now();
        let o = run(&mut cmd);
        assert_refused(&o, 2);
        assert!(stderr(&o).contains(says), "{cmd:?}: {}", stderr(&o));
        assert!(start.elapsed().as_secs_f64() < 5.0, "{cmd:?}: not refused at once");
        assert!(!json.exists() && !table.exists(), "{cmd:?} wrote an output");
        assert!(!run_dir.exists(), "{cmd:?} left its folder");
        assert!(!d.join("fig.png").exists() && !d.join("fig.svg").exists());
    }
    // Two outputs that are devices are written through, not compared.
    assert_ok(&run(tool("cluster-stats").arg(&l).arg(&p).args([
        "-o",
        "/dev/null",
        "--summary",
        "/dev/null",
    ])));
}

// Ensembles that count seeds, not rows (issue 40.7)

/// ensemble-mean counts each table once and each group once per table (and seed, with
/// --seed-column), and refuses text in a value column; convergence-table refuses one run folder
/// given as two runs.
#[test]
fn ensembles_count_each_seed_once() {
    let d = tmp("ensemble-seeds");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    std::fs::write(&a, "x,v\n1,2\n2,3\n").unwrap();
    std::fs::write(&b, "x,v\n1,4\n2,5\n").unwrap();
    let mean = |args: &[std::ffi::OsString]| {
        run(tool("ensemble-mean").args(args).args(["--by", "x", "--value", "v"]))
    };
    let os = |p: &Path| p.as_os_str().to_owned();
    let dotted = d.join(".").join("a.csv");
    let keyed = |k: &str, p: &Path| format!("{k}={}", p.display()).into();
    for (args, says) in [
        (vec![os(&a), os(&a)], "given twice"),
        (vec![os(&a), os(&b), os(&dotted)], "given twice"),
        (vec![keyed("k", &a), keyed("k", &a)], "given twice"),
    ] {
        let o = mean(&args);
        assert_refused(&o, 2);
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
    // The same table under two keys is two groups, one seed each.
    let o = mean(&[keyed("k1", &a), keyed("k2", &a)]);
    assert_ok(&o);
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().nth(1).unwrap(), "k1,1,1,2,,,");
    // A group twice in one table, and a cell that is not a number.
    let twice = d.join("twice.csv");
    std::fs::write(&twice, "x,v,seed\n1,2,1\n1,4,1\n").unwrap();
    let o = mean(&[os(&twice)]);
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("rows 2 and 3 are one group"), "{}", stderr(&o));
    let o = run(tool("ensemble-mean").arg(&twice).args([
        "--by",
        "x",
        "--value",
        "v",
        "--seed-column",
        "seed",
    ]));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("and seed \"1\""), "{}", stderr(&o));
    let seeds = d.join("seeds.csv");
    std::fs::write(&seeds, "x,v,seed\n1,2,1\n1,4,2\n").unwrap();
    let o = run(tool("ensemble-mean").arg(&seeds).args([
        "--by",
        "x",
        "--value",
        "v",
        "--seed-column",
        "seed",
    ]));
    assert_ok(&o);
    // Two seeds, 2 and 4: mean 3, standard error 1.
    assert_eq!(
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .take(4)
            .collect::<Vec<_>>(),
        ["1", "2", "3", "1"]
    );
    let text = d.join("text.csv");
    std::fs::write(&text, "x,v\n1,2\n2,abc\n").unwrap();
    let o = mean(&[os(&a), os(&text)]);
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("row 3: v = \"abc\" is not a number"), "{}", stderr(&o));
    // Empty cells, flags and non-finite values stay as documented.
    let flags = d.join("flags.csv");
    std::fs::write(&flags, "x,v\n1,true\n2,\n").unwrap();
    assert_ok(&mean(&[os(&a), os(&flags)]));
    // convergence-table: one folder under two seeds is one run.
    let o = run(tool("convergence-table")
        .arg(format!("2:1={}", d.display()))
        .arg(format!("2:2={}/.", d.display()))
        .arg("-o")
        .arg(d.join("t.csv")));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("given twice"), "{}", stderr(&o));
}

// Heights an import cannot pass on (issue 40.9)

/// import-surface refuses heights beyond ±1e100 with the range gfmd-relax names, and a map
/// without one defined point; nothing is written.
#[test]
fn imports_of_heights_beyond_the_range_or_without_a_defined_point_are_refused() {
    let d = tmp("import-heights");
    let out = d.join("o.npy");
    let huge = d.join("huge.npy");
    npy_f64(&huge, (2, 2), &[0.0, 1e-6, 2e-6, 3e200]);
    let nan = d.join("nan.npy");
    npy_f64(&nan, (2, 2), &[f64::NAN; 4]);
    for (f, says) in [
        (&huge, "outside the supported range (|h| ≤ 1e100"),
        (&nan, "every point of the 2x2 map is undefined"),
    ] {
        let o = run(tool("import-surface")
            .arg(f)
            .args(["--pixel-size", "1", "--unit", "um", "-o"])
            .arg(&out));
        assert_refused(&o, 2);
        let err = stderr(&o);
        assert!(err.contains(says) && err.contains(&f.display().to_string()), "{err}");
        assert!(!out.exists() && !out.with_extension("json").exists());
    }
    // gfmd-relax names the same range for the same heights.
    let o = run(tool("gfmd-relax").arg(&huge).args(["--pressure", "0.01", "-o"]).arg(d.join("r")));
    assert_refused(&o, 2);
    assert!(stderr(&o).contains("outside the supported range (|h| ≤ 1e100"), "{}", stderr(&o));
    // Within the range, and with one defined point, the import is written.
    npy_f64(&huge, (2, 2), &[0.0, 1e-6, 2e-6, 1e99]);
    npy_f64(&nan, (2, 2), &[f64::NAN, f64::NAN, 1e-6, f64::NAN]);
    for f in [&huge, &nan] {
        assert_ok(&run(tool("import-surface")
            .arg(f)
            .args(["--pixel-size", "1", "--unit", "um", "-o"])
            .arg(&out)));
    }
}

// Interrupted runs (issue 40.8)

/// An interrupt during a load list's solves leaves no result and none of the folders the run
/// made: the run's own folder, its load folders and its staged files are removed before exit 130.
#[test]
fn an_interrupted_load_list_leaves_no_folder() {
    let d = tmp("interrupted");
    let s = d.join("s.npy");
    surface(&s, "1024");
    let out = d.join("new/run");
    let job = tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002,0.004,0.006", "--tol", "1e-12", "-q", "-o"])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !out.join("p0.006").exists() {
        assert!(start.elapsed().as_secs() < 60, "the run made no folder");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let pid = job.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let o = job.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    assert!(!d.join("new").exists(), "an interrupted run left its folders");
}

// Messages that quote a file (the mutation pass)

/// An error that quotes what a file or an argument holds escapes its control characters: a
/// token with an escape sequence, a carriage return or a record separator (as a flipped byte
/// makes one) gives one line of printable text, never a control sequence to the terminal.
#[test]
fn messages_quote_control_characters_escaped() {
    let d = tmp("control");
    let f = d.join("m.txt");
    std::fs::write(&f, b"1 2 3\n4 \x1b[2J5\r6 7\n8 9\x1e1 2\n").unwrap();
    let o = run(tool("import-surface")
        .arg(&f)
        .args(["--pixel-size", "1", "--unit", "nm", "-o"])
        .arg(d.join("o.npy")));
    let channel = run(tool("import-surface")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/measured/nc-1.nc"))
        .args(["--channel", "h\x1b]0;title\x07", "-o"])
        .arg(d.join("c.npy")));
    for o in [o, channel] {
        assert_refused(&o, 2);
        let err = stderr(&o);
        let body = err.strip_suffix('\n').unwrap_or(&err);
        assert!(!body.chars().any(char::is_control), "a control character: {err:?}");
        assert!(body.contains("\\u{1b}"), "{err:?}");
    }
    assert!(!d.join("o.npy").exists() && !d.join("c.npy").exists());
}
