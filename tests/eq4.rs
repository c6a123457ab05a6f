//! hertz-fraction's `eq4` estimator from the outside: its row on a table whose share is known by
//! arithmetic, q_s/q_l read from a field's sidecar, and the refusals.

use std::path::{Path, PathBuf};

mod common;
use common::{assert_refused, csv_rows, num, run, stderr, surface, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("eq4", name)
}

/// Eight clusters, L = 2 A^{3/2} below A = 30 and L = 3 A from 30 on (total area 211).
fn write_table(path: &Path) {
    let mut text = String::from("cluster,area,load\n");
    for (i, a) in [1.0f64, 2.0, 3.0, 10.0, 20.0, 25.0, 50.0, 100.0].iter().enumerate() {
        let load = if *a < 30.0 { 2.0 * a.powf(1.5) } else { 3.0 * a };
        text.push_str(&format!("{},{a},{load}\n", i + 1));
    }
    std::fs::write(path, text).unwrap();
}

fn hertz(table: &Path, args: &[&str], out: &Path) -> std::process::Output {
    let fixed = ["--a-real", "400", "--min-clusters", "2", "--bootstrap", "50"];
    run(tool("hertz-fraction").arg(table).args(fixed).args(args).arg("-o").arg(out))
}

/// A_real = 400, q_s/q_l = 4: A_c* = 2 · 400 / 16 = 50 and the share (61 of the area below 50)
/// 0.1525; with --eq4-c 1, A_c* = 25 and 36/400 = 0.09. The band of a generated surface
/// (q_l = 1, q_s = 4) gives the same row as --roughness-ratio 4.
#[test]
fn eq4_row_of_hertz_fraction() {
    let d = tmp("row");
    let (table, out) = (d.join("clusters.csv"), d.join("hertz.csv"));
    write_table(&table);
    let o = hertz(&table, &["--roughness-ratio", "4"], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = csv_rows(&out);
    let names: Vec<&str> = rows.iter().map(|r| r["estimator"].as_str()).collect();
    assert_eq!(names, ["cluster", "binned", "split", "eq4"]);
    let eq4 = &rows[3];
    assert_eq!(num(eq4, "a_star"), 50.0);
    assert!((num(eq4, "hertz_fraction") - 0.1525).abs() < 1e-12);
    assert_eq!(num(eq4, "c"), 2.0);
    assert!((num(eq4, "alpha") - 2.0).abs() < 1e-9 && (num(eq4, "beta") - 3.0).abs() < 1e-9);
    assert_eq!((num(eq4, "n_small"), num(eq4, "n_large")), (6.0, 2.0));
    assert!(num(eq4, "ci_low") <= 0.1525 && 0.1525 <= num(eq4, "ci_high"));

    let o = hertz(&table, &["--roughness-ratio", "4", "--eq4-c", "1"], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let eq4 = csv_rows(&out).into_iter().find(|r| r["estimator"] == "eq4").unwrap();
    assert_eq!((num(&eq4, "a_star"), num(&eq4, "c")), (25.0, 1.0));
    assert!((num(&eq4, "hertz_fraction") - 0.09).abs() < 1e-12);

    // Without q_s/q_l the three fits alone.
    let o = hertz(&table, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(csv_rows(&out).iter().all(|r| r["estimator"] != "eq4"));

    // q_s/q_l from the surface's sidecar, alone or beside an agreeing --roughness-ratio: the
    // same table as --roughness-ratio 4 alone.
    let s = d.join("s.npy");
    surface(&s, "32", "4");
    let o = hertz(&table, &["--roughness-ratio", "4"], &d.join("flag.csv"));
    assert!(o.status.success(), "{}", stderr(&o));
    let s = s.to_str().unwrap();
    for args in [vec!["--band-of", s], vec!["--band-of", s, "--roughness-ratio", "4"]] {
        let o = hertz(&table, &args, &d.join("band.csv"));
        assert!(o.status.success(), "{}", stderr(&o));
        let band = std::fs::read(d.join("band.csv")).unwrap();
        assert_eq!(band, std::fs::read(d.join("flag.csv")).unwrap(), "{args:?}");
    }
}

/// A c that is not positive and finite, c without q_s/q_l, a field without a band or one whose
/// band disagrees with --roughness-ratio: exit 2, one line, nothing written.
#[test]
fn eq4_refuses_bad_input() {
    let d = tmp("refuse");
    let (table, out) = (d.join("clusters.csv"), d.join("hertz.csv"));
    write_table(&table);
    let s = d.join("s.npy");
    surface(&s, "32", "4");
    let bare = d.join("bare.npy");
    std::fs::copy(&s, &bare).unwrap();
    let s = s.to_str().unwrap();
    let bare = bare.to_str().unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec!["--roughness-ratio", "4", "--eq4-c", "0"],
        vec!["--roughness-ratio", "4", "--eq4-c", "-2"],
        vec!["--roughness-ratio", "4", "--eq4-c", "nan"],
        vec!["--roughness-ratio", "4", "--eq4-c", "inf"],
        vec!["--eq4-c", "2"],
        vec!["--band-of", bare],
        vec!["--band-of", s, "--roughness-ratio", "8"],
    ];
    for args in cases {
        let o = hertz(&table, &args, &out);
        assert_refused(&o, 2);
        assert_eq!(stderr(&o).lines().count(), 1, "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with("hertz-fraction: error: "), "{}", stderr(&o));
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 4, "{args:?} left a file behind");
    }
}

/// plot-figure --reference: the paper's shares of Sec. III D (data/paper-text/fig7.csv) as their
/// own series beside measured points, in the plotted data as kind `reference` and in the
/// figure's legend under their label.
#[test]
fn fig7_marks_the_papers_shares() {
    let d = tmp("reference");
    let ours = d.join("ours.csv");
    std::fs::write(
        &ours,
        "qa_over_qs,hertz_fraction,hertz_fraction_se\n4,0.2,0.01\n64,0.12,0.02\n",
    )
    .unwrap();
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/paper-text/fig7.csv");
    let label = "paper (≈, text of Sec. III D)";
    let o = run(tool("plot-figure")
        .args(["lines", "--input"])
        .arg(format!("ours={}", ours.display()))
        .arg("--reference")
        .arg(format!("{label}={}", paper.display()))
        .args(["--x", "qa_over_qs", "--y", "hertz_fraction", "--err"])
        .args(["hertz_fraction=hertz_fraction_se", "--log-x", "--join", "-o"])
        .arg(d.join("fig7")));
    assert!(o.status.success(), "{}", stderr(&o));
    let data = std::fs::read_to_string(d.join("fig7.csv")).unwrap();
    assert!(data.contains(&format!("\"{label}\",reference,6.4e1,1e-1,\n")), "{data}");
    assert!(data.contains(&format!("\"{label}\",reference,2e0,3e-1,\n")), "{data}");
    assert!(data.contains("ours,points,6.4e1,1.2e-1,2e-2\n"), "{data}");
    let svg = std::fs::read_to_string(d.join("fig7.svg")).unwrap();
    assert!(svg.contains("paper (≈, text of Sec. III D)"), "no legend entry");
    // A reference alone is a figure; one whose table lacks the columns is refused.
    let o = run(tool("plot-figure")
        .args(["lines", "--reference"])
        .arg(format!("p={}", ours.display()))
        .args(["--x", "qa_over_qs", "--y", "share", "-o"])
        .arg(d.join("bad")));
    assert_refused(&o, 2);
    assert!(!d.join("bad.png").exists());
}
