//! Scan-line offsets from the outside: import-surface --align-rows and --scan-axis, the warning
//! of import-surface and surface-stats, and the map's physical axes and colour bar.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{npy, stderr, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("align", name)
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures").join(name)
}

fn ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("tool runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    out
}

fn provenance(npy: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(npy.with_extension("json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["provenance"]["import-surface"].clone()
}

const OFFSETS: &str = "align/di-3-offsets.di";

#[test]
fn align_rows_removes_the_scan_line_offsets_import_warns_of() {
    let d = tmp("import");
    let raw = d.join("raw.npy");
    let out = ok(tool("import-surface")
        .arg(fixture(OFFSETS))
        .args(["--fill", "--detrend", "plane", "-o"])
        .arg(&raw));
    let err = stderr(&out);
    let line = err.lines().find(|l| l.contains("scan-line offsets")).expect(&err);
    assert!(line.starts_with("import-surface: warning: scan-line offsets along x: "), "{line}");
    assert!(line.contains("times the median step") && line.contains("--align-rows median"));
    let ratio = provenance(&raw)["line_offset_ratio"].as_f64().unwrap();
    assert!(ratio > 15.0, "{ratio}");
    assert!(line.contains(&format!("is {ratio:.1} times")), "{line}");
    // surface-stats sees the same offsets in the field.
    let out = ok(tool("surface-stats").arg(&raw));
    assert!(stderr(&out).contains("surface-stats: warning: scan-line offsets along x"));

    let aligned = d.join("aligned.npy");
    let out = ok(tool("import-surface")
        .arg(fixture(OFFSETS))
        .args(["--fill", "--detrend", "plane", "--align-rows", "median", "-o"])
        .arg(&aligned));
    assert!(!stderr(&out).contains("scan-line"), "{}", stderr(&out));
    let p = provenance(&aligned);
    let a = &p["align_rows"];
    assert_eq!(a["method"], "median");
    assert_eq!(a["scan_axis"], "x");
    assert_eq!(a["scan_axis_from"], "file"); // a Nanoscope file stores a scan line per row
    assert!(a["offset_ratio_before"].as_f64().unwrap() > 5.0);
    assert!(p["line_offset_ratio"].as_f64().unwrap() < 1e-9);
    assert!(!stderr(&ok(tool("surface-stats").arg(&aligned))).contains("scan-line"));

    // The other methods and the other axis run too, and say so.
    for (flags, method, axis) in [
        (&["--align-rows", "mean"][..], "mean", "x"),
        (&["--align-rows", "poly", "--align-degree", "2"][..], "poly2", "x"),
        (&["--align-rows", "median", "--scan-axis", "y"][..], "median", "y"),
    ] {
        let o = d.join(format!("{method}-{axis}.npy"));
        ok(tool("import-surface").arg(fixture(OFFSETS)).args(flags).arg("-o").arg(&o));
        let a = &provenance(&o)["align_rows"];
        assert_eq!((a["method"].as_str(), a["scan_axis"].as_str()), (Some(method), Some(axis)));
    }
}

#[test]
fn no_warning_on_the_measured_fixtures_without_offsets() {
    let d = tmp("fixtures");
    for f in ["di-3.di", "x3p-2.x3p", "sdf-1.sdf", "matrix-3.txt", "al3d-1.al3d"] {
        let o = d.join("s.npy");
        let out = ok(tool("import-surface")
            .arg(fixture(&format!("measured/{f}")))
            .args(["--fill", "--detrend", "plane", "-o"])
            .arg(&o));
        assert!(!stderr(&out).contains("scan-line"), "{f}: {}", stderr(&out));
        assert!(!stderr(&ok(tool("surface-stats").arg(&o))).contains("scan-line"), "{f}");
    }
}

#[test]
fn no_warning_on_the_generated_surfaces_of_the_figures() {
    // The tiny and quick scales' surfaces: N 256 and 1024, q_s 8 to 32, H 0.3 and 0.8.
    let d = tmp("generated");
    for (n, qs) in [("256", "8"), ("256", "16"), ("256", "32"), ("1024", "16")] {
        for hurst in ["0.3", "0.8"] {
            let s = d.join(format!("N{n}-qs{qs}-H{hurst}.npy"));
            ok(tool("gen-surface")
                .args(["--n", n, "--hurst", hurst, "--ql", "1", "--qs", qs])
                .args(["--rms-slope", "0.031", "--seed", "1", "-o"])
                .arg(&s));
            let err = stderr(&ok(tool("surface-stats").arg(&s)));
            assert!(!err.contains("scan-line"), "{}: {err}", s.display());
        }
    }
}

#[test]
fn bad_alignment_options_are_refused() {
    let d = tmp("bad");
    let o = d.join("s.npy");
    for flags in [
        &["--align-rows", "poly", "--align-degree", "9"][..],
        &["--align-rows", "sideways"][..],
        &["--align-rows", "median", "--scan-axis", "z"][..],
        &["--align-degree", "-1"][..],
    ] {
        let out =
            tool("import-surface").arg(fixture(OFFSETS)).args(flags).arg("-o").arg(&o).output();
        let out = out.unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.starts_with("import-surface: error: "), "{flags:?}: {err}");
        assert!(!err.contains("panicked"));
        assert!(!o.exists(), "{flags:?} left an output");
    }
}

/// A uint32 label field as .npy: 1 on the nodes `contact` picks, 0 elsewhere.
fn write_labels(path: &Path, (ny, nx): (usize, usize), contact: impl Fn(usize, usize) -> bool) {
    let mut data = Vec::with_capacity(4 * ny * nx);
    for y in 0..ny {
        for x in 0..nx {
            data.extend(u32::from(contact(y, x)).to_le_bytes());
        }
    }
    std::fs::write(path, npy("<u4", &format!("({ny}, {nx})"), &data)).unwrap();
}

fn map_svg(heights: &Path, labels: &Path, prefix: &Path) -> String {
    ok(tool("plot-figure")
        .args(["map", "--heights"])
        .arg(heights)
        .arg("--labels")
        .arg(labels)
        .arg("-o")
        .arg(prefix));
    let csv = std::fs::read_to_string(prefix.with_extension("csv")).unwrap();
    assert!(csv.starts_with("x,y,height,contact\n"), "{}", &csv[..40]);
    std::fs::read_to_string(prefix.with_extension("svg")).unwrap()
}

#[test]
fn the_map_is_labelled_in_physical_units() {
    let d = tmp("map");
    let s = d.join("s.npy");
    ok(tool("import-surface")
        .arg(fixture(OFFSETS))
        .args(["--fill", "--detrend", "plane", "--align-rows", "median", "-o"])
        .arg(&s));
    let labels = d.join("labels.npy");
    write_labels(&labels, (256, 256), |y, x| (x + y) % 17 == 0);
    // 10 µm wide, heights over about 400 nm.
    let svg = map_svg(&s, &labels, &d.join("measured"));
    for text in ["x (µm)", "y (µm)", "height (nm)", "contact"] {
        assert!(svg.contains(text), "the SVG lacks '{text}'");
    }
    assert!(!svg.contains("nodes"));
    // A generated surface, in lattice units: nodes, and heights in a.
    let g = d.join("g.npy");
    ok(tool("gen-surface")
        .args(["--n", "64", "--hurst", "0.3", "--qs", "8", "--rms-slope", "0.031", "-o"])
        .arg(&g));
    let labels = d.join("g-labels.npy");
    write_labels(&labels, (64, 64), |y, x| x < 4 && y < 4);
    let svg = map_svg(&g, &labels, &d.join("generated"));
    for text in ["x (nodes)", "y (nodes)", "height (a)", "contact"] {
        assert!(svg.contains(text), "the SVG lacks '{text}'");
    }
}

/// Of the clusters of at least four nodes in a label map, the share that is one row high.
fn one_row_share(labels: &Path) -> f64 {
    let (labels, _) = gfmd::field::read_labels(labels).unwrap();
    let mut rows: std::collections::HashMap<u32, (usize, usize, usize)> = Default::default();
    for ((y, _), &l) in labels.indexed_iter() {
        if l != 0 {
            let e = rows.entry(l).or_insert((y, y, 0));
            (e.0, e.1, e.2) = (e.0.min(y), e.1.max(y), e.2 + 1);
        }
    }
    let large: Vec<_> = rows.values().filter(|r| r.2 >= 4).collect();
    assert!(large.len() >= 10, "only {} clusters of four nodes or more", large.len());
    large.iter().filter(|r| r.0 == r.1).count() as f64 / large.len() as f64
}

/// The chain of `make measured` on the offset scan: without alignment the contact follows the
/// scan lines (most clusters one row high), with `--align-rows median` it forms patches, as on
/// the scan without offsets.
#[test]
fn aligned_rows_give_contact_patches_not_streaks() {
    let d = tmp("streaks");
    let share = |name: &str, source: &str, align: &[&str]| {
        let surf = d.join(format!("{name}.npy"));
        ok(tool("import-surface")
            .arg(fixture(source))
            .args(["--fill", "--detrend", "plane"])
            .args(align)
            .arg("-o")
            .arg(&surf));
        let run = d.join(name);
        ok(tool("gfmd-relax")
            .arg(&surf)
            .args(["--boundary", "free", "--pressure", "5e8", "--modulus", "1e11", "-q", "-o"])
            .arg(&run));
        let labels = run.join("labels.npy");
        ok(tool("hk-label").arg(run.join("pressure.npy")).arg("--open").arg("-o").arg(&labels));
        one_row_share(&labels)
    };
    let before = share("before", OFFSETS, &[]);
    let after = share("after", OFFSETS, &["--align-rows", "median"]);
    let clean = share("clean", "measured/di-3.di", &[]);
    assert!(before > 0.5, "with offsets {before}");
    assert!(after < 0.15 && clean < 0.15, "aligned {after}, without offsets {clean}");
}
