//! gfmd-relax with --adhesion: a path of approaches (path.csv, one folder per step, negative
//! approaches), the summary's adhesive columns and fields, and every refusal (exit 2, or exit 1
//! for a step that does not converge) leaving nothing behind.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// A paraboloid of radius 50 on a 48 × 48 periodic cell of unit spacing.
fn paraboloid(dir: &Path) -> PathBuf {
    let n = 48;
    let c = (n / 2) as f64;
    let h: Vec<f64> = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64 - c, (i / n) as f64 - c);
            -(x * x + y * y) / 100.0
        })
        .collect();
    let path = dir.join("sphere.npy");
    std::fs::write(&path, npy_f64(&h, n, n)).unwrap();
    path
}

fn relax(surface: &Path, out: &Path, args: &[&str]) -> std::process::Output {
    run(tool("gfmd-relax").arg(surface).arg("-o").arg(out).arg("-q").args(args))
}

const EXP: [&str; 7] = ["--adhesion", "exp", "--work", "0.02", "--range", "0.5", "--modulus"];

/// A path writes path.csv with its columns in order, one row per step, the steps' folders in
/// order (a repeated value too), and takes a negative first approach both ways of writing it.
#[test]
fn a_path_writes_its_steps_in_order() {
    let dir = temp_folder("adhesion", "path");
    let s = paraboloid(&dir);
    for (name, form) in
        [("eq", vec!["--approach=-1,0.4,1,0.4,-1"]), ("sp", vec!["--approach", "-1,0.4,1,0.4,-1"])]
    {
        let out = dir.join(name);
        let mut args: Vec<&str> = EXP.to_vec();
        args.extend(["1", "--fields", "repulsive,attractive"]);
        args.extend(form.iter());
        let o = relax(&s, &out, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(out.join("path.csv")).unwrap();
        assert_eq!(
            text.lines().next().unwrap(),
            "step,approach,mean_pressure,repulsive_fraction,attractive_fraction,iterations,residual"
        );
        let rows = csv_rows(&out.join("path.csv"));
        let approaches: Vec<f64> = rows.iter().map(|r| num(r, "approach")).collect();
        assert_eq!(approaches, [-1.0, 0.4, 1.0, 0.4, -1.0]);
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(num(row, "step") as usize, k);
            let summary = &csv_rows(&out.join(format!("step{k:03}/summary.csv")))[0];
            assert_eq!(summary["mean_pressure"], row["mean_pressure"]);
            assert_eq!(summary["adhesion"], "exp");
            assert_eq!(num(summary, "work"), 0.02);
            assert_eq!(num(summary, "range"), 0.5);
            assert_eq!(summary["attractive_fraction"], row["attractive_fraction"]);
            assert!(num(row, "residual") <= 1e-8);
            assert!(out.join(format!("step{k:03}/repulsive.npy")).exists());
        }
        // Above the apex: attraction only, a tensile force and no repulsive contact.
        assert_eq!(num(&rows[0], "repulsive_fraction"), 0.0);
        assert!(num(&rows[0], "mean_pressure") < 0.0 && num(&rows[0], "attractive_fraction") > 0.0);
        assert!(num(&rows[2], "repulsive_fraction") > 0.0);
        let mut names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["path.csv", "step000", "step001", "step002", "step003", "step004"]);
    }
}

/// The summary of a run without adhesion ends in four empty adhesive columns.
#[test]
fn the_hard_wall_leaves_the_adhesive_columns_empty() {
    let dir = temp_folder("adhesion", "wall");
    let s = paraboloid(&dir);
    let out = dir.join("run");
    let o = relax(&s, &out, &["--approach", "0.5", "--modulus", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.ends_with(",hardness,plastic_fraction,adhesion,work,range,attractive_fraction"),
        "{header}"
    );
    assert!(text.lines().nth(1).unwrap().ends_with(",,,,,,"));
    assert!(!out.join("path.csv").exists());
}

/// Every bad input exits 2 with one line and writes nothing.
#[test]
fn bad_adhesive_input_is_refused() {
    let dir = temp_folder("adhesion", "bad");
    let s = paraboloid(&dir);
    let d = ["--approach", "0.5"];
    let cases: Vec<Vec<&str>> = vec![
        vec!["--adhesion", "exp", "--work", "-1", "--range", "0.5"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "0"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "-2"],
        vec!["--adhesion", "dugdale", "--work", "nan", "--range", "0.5"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "inf"],
        vec!["--adhesion", "lj", "--work", "0.1", "--range", "0.5"],
        vec!["--adhesion", "exp", "--work", "0.1"],
        vec!["--work", "0.1", "--range", "0.5"],
        vec!["--range", "0.5"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "0.5", "--hardness", "1"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "0.5", "--solver", "cg"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "0.5", "--solver", "fire"],
        vec!["--adhesion", "exp", "--work", "0.1", "--range", "0.5", "--boundary", "free"],
    ];
    for (k, case) in cases.iter().enumerate() {
        let out = dir.join(format!("run{k}"));
        let mut args = case.clone();
        args.extend(d);
        let o = relax(&s, &out, &args);
        assert_refused(&o, 2);
        assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{case:?}: {}", stderr(&o));
        assert!(!out.exists(), "{case:?} wrote {}", out.display());
    }
    for load in ["nan", "-inf", "0.01,inf"] {
        let out = dir.join("pressure");
        let o = relax(
            &s,
            &out,
            &["--adhesion", "exp", "--work", "0.1", "--range", "0.5", "--pressure", load],
        );
        assert_refused(&o, 2);
        assert!(!out.exists(), "--pressure {load} wrote {}", out.display());
    }
    let out = dir.join("inf");
    let o = relax(
        &s,
        &out,
        &["--adhesion", "exp", "--work", "0.1", "--range", "0.5", "--approach", "0.5,inf"],
    );
    assert_refused(&o, 2);
    assert!(!out.exists());
}

/// A step of a path that does not converge fails the run (exit 1) and writes nothing of it.
#[test]
fn a_failed_step_leaves_nothing() {
    let dir = temp_folder("adhesion", "fail");
    let s = paraboloid(&dir);
    let out = dir.join("run");
    let mut args: Vec<&str> = EXP.to_vec();
    args.extend(["1", "--approach", "0.2,0.8", "--max-iter", "1"]);
    let o = relax(&s, &out, &args);
    assert_refused(&o, 1);
    assert!(stderr(&o).contains("step 0 (approach 0.2): "), "{}", stderr(&o));
    assert!(!out.exists());
}

/// A path of loads (--pressure with --adhesion) writes what a path of approaches does: its
/// steps' folders in order (a repeated load too), path.csv with the same columns, the approach
/// each load is found at; every load is met to the tolerance on the residual's pressure scale
/// (at least W/ρ = 0.04), compressions and tensions alike.
#[test]
fn a_path_of_loads_writes_its_steps_in_order() {
    let dir = temp_folder("adhesion", "loads");
    let s = paraboloid(&dir);
    let out = dir.join("run");
    let loads = [0.002, -0.0005, -0.0005];
    let mut args: Vec<&str> = EXP.to_vec();
    args.extend(["1", "--tol", "1e-7", "--pressure=0.002,-0.0005,-0.0005"]);
    let o = relax(&s, &out, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("path.csv")).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "step,approach,mean_pressure,repulsive_fraction,attractive_fraction,iterations,residual"
    );
    let rows = csv_rows(&out.join("path.csv"));
    assert_eq!(rows.len(), loads.len());
    for (k, (row, p)) in rows.iter().zip(loads).enumerate() {
        assert_eq!(num(row, "step") as usize, k);
        let mean = num(row, "mean_pressure");
        assert!((mean - p).abs() <= 1e-7 * 0.04, "step {k}: {mean} for {p}");
        assert!(num(row, "residual") <= 1e-7);
        let summary = &csv_rows(&out.join(format!("step{k:03}/summary.csv")))[0];
        assert_eq!(summary["approach"], row["approach"]);
        assert_eq!(summary["mean_pressure"], row["mean_pressure"]);
        assert!(num(row, "repulsive_fraction") > 0.0);
    }
    // Pulled out from the compression to the tension; the repeated load stays where it is.
    let d: Vec<f64> = rows.iter().map(|r| num(r, "approach")).collect();
    assert!(d[1] < d[0] && (d[2] - d[1]).abs() < 1e-6, "{d:?}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["path.csv", "step000", "step001", "step002"]);
}

/// A tension beyond the pull-off (about 1.4e-3 here) stops the run at that step with exit 1
/// and one line naming the step and the load, and nothing of the run is written.
#[test]
fn a_tension_beyond_pull_off_fails_the_run() {
    let dir = temp_folder("adhesion", "pull-off");
    let s = paraboloid(&dir);
    let out = dir.join("run");
    let mut args: Vec<&str> = EXP.to_vec();
    args.extend(["1", "--tol", "1e-7", "--pressure=0.002,-0.005"]);
    let o = relax(&s, &out, &args);
    assert_refused(&o, 1);
    let message = stderr(&o);
    assert_eq!(message.trim_end().lines().count(), 1, "{message}");
    assert!(message.contains("step 1 (load -0.005): "), "{message}");
    assert!(message.contains("beyond the pull-off"), "{message}");
    assert!(!out.exists());
}
