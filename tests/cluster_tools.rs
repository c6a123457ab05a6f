//! hk-label and cluster-stats from the outside: refusals, pooled runs, streamed inputs.

use std::path::{Path, PathBuf};

mod common;
use common::{assert_refused, csv_rows, f64_bytes, npy, npy_f64, num, run, surface, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("cluster-tools", name)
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

/// hk-label and cluster-stats stream a little-endian float64 (uint32) file in C order row by
/// row, and read standard input or any other layout whole: both give the same bytes, and the
/// labels are the in-memory labeller's. Single rows and columns, odd sizes, no contact, all in
/// contact, clusters across both edges, periodic and open.
#[test]
fn streamed_inputs_give_the_bytes_of_whole_inputs() {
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
