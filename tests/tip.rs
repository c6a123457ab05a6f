//! The tip's reliability cutoff and the low-pass filter through the tools: surface-stats
//! --tip-radius, import-surface --lowpass / --tip-radius / --reliable-only, and the line-noise
//! warning.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

mod common;
use common::{f64_bytes, npy, run, stderr, temp_folder, tool};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures").join(name)
}

/// The heights of a float64 .npy the tools wrote (the header is padded to a multiple of 64).
fn read_heights(path: &Path) -> Vec<f64> {
    let b = std::fs::read(path).unwrap();
    let header = u16::from_le_bytes([b[8], b[9]]) as usize;
    b[10 + header..].chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
}

fn sidecar(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path.with_extension("json")).unwrap()).unwrap()
}

/// Without a filter flag, import-surface writes what it wrote before the filter existed: the
/// heights byte for byte, and the sidecar key for key but the command line (which names the
/// binary). The reference was written by import-surface as of the commit before the filter.
#[test]
fn no_filter_leaves_the_output_unchanged() {
    let dir = temp_folder("tip", "unchanged");
    std::fs::copy(fixture("measured/di-3.di"), dir.join("di-3.di")).unwrap();
    let out = run(tool("import-surface").current_dir(&dir).args([
        "di-3.di",
        "-o",
        "tip-plain.npy",
        "--fill",
        "--detrend",
        "plane",
        "--crop",
        "0,0,64,48",
    ]));
    assert!(out.status.success(), "{}", stderr(&out));
    let want = fixture("tip/tip-plain.npy");
    assert_eq!(std::fs::read(dir.join("tip-plain.npy")).unwrap(), std::fs::read(&want).unwrap());
    let strip = |mut v: serde_json::Value| {
        v["provenance"]["import-surface"].as_object_mut().unwrap().remove("command");
        v
    };
    assert_eq!(strip(sidecar(&dir.join("tip-plain.npy"))), strip(sidecar(&want)));
}

/// A map of cosine modes cos(πk(x+½)/n_x) cos(πm(y+½)/n_y), the modes of the mirrored map the
/// filter works on, of wavelengths (2L_x/k, 2L_y/m combined) above and below λ = 8 nm,
/// imported into `dir` with --lowpass 8e-9 as out.npy; returns the sum of the modes above λ
/// (in nm), which is what the filter should leave.
fn lowpass_cosines(dir: &Path) -> Vec<f64> {
    let (nx, ny) = (48usize, 40usize);
    let modes = [(1, 0, 3.0), (2, 3, 1.0), (6, 1, 0.5), (13, 0, 0.4), (0, 17, 0.3), (20, 20, 0.2)];
    // Pixels of 1 nm: a mode's wavelength is 1 / √((k/2L_x)² + (m/2L_y)²) nm.
    let long = |k: usize, m: usize| {
        let f = ((k as f64 / (2.0 * nx as f64)).powi(2) + (m as f64 / (2.0 * ny as f64)).powi(2))
            .sqrt();
        1.0 / f > 8.0
    };
    let map = |only_long: bool| -> Vec<f64> {
        (0..ny * nx)
            .map(|i| {
                let (x, y) = ((i % nx) as f64 + 0.5, (i / nx) as f64 + 0.5);
                modes
                    .iter()
                    .filter(|(k, m, _)| !only_long || long(*k, *m))
                    .map(|(k, m, a)| {
                        a * (PI * *k as f64 * x / nx as f64).cos()
                            * (PI * *m as f64 * y / ny as f64).cos()
                    })
                    .sum()
            })
            .collect()
    };
    assert_eq!(modes.iter().filter(|(k, m, _)| long(*k, *m)).count(), 3);
    std::fs::write(
        dir.join("in.npy"),
        npy("<f8", &format!("({ny}, {nx})"), &f64_bytes(&map(false))),
    )
    .unwrap();
    let out = run(tool("import-surface").current_dir(dir).args([
        "in.npy",
        "-o",
        "out.npy",
        "--pixel-size",
        "1",
        "--unit",
        "nm",
        "--lowpass",
        "8e-9",
    ]));
    assert!(out.status.success(), "{}", stderr(&out));
    map(true)
}

/// The filtered map is the sum of the modes longer than the wavelength, to round-off.
#[test]
fn lowpass_leaves_exactly_the_modes_longer_than_its_wavelength() {
    let dir = temp_folder("tip", "lowpass");
    let want = lowpass_cosines(&dir);
    let got = read_heights(&dir.join("out.npy"));
    let err = got.iter().zip(&want).map(|(g, w)| (g * 1e9 - w).abs()).fold(0.0, f64::max);
    assert!(err < 1e-12, "largest difference {err} nm");
}

/// The sidecar records the low-pass filter: its wavelength, shape and extension, no tip.
#[test]
fn the_sidecar_records_the_lowpass_filter() {
    let dir = temp_folder("tip", "lowpass-sidecar");
    lowpass_cosines(&dir);
    let filter = &sidecar(&dir.join("out.npy"))["provenance"]["import-surface"]["filter"];
    assert_eq!(filter["lowpass"]["wavelength"], 8e-9);
    assert_eq!(filter["lowpass"]["shape"], "sharp");
    assert_eq!(filter["lowpass"]["extension"], "mirror");
    assert!(filter["tip_radius"].is_null());
}

/// --tip-radius R --reliable-only filters at the cutoff surface-stats --tip-radius reports for
/// the same map, and the sidecar records R and the cutoff.
#[test]
fn reliable_only_filters_at_the_cutoff_surface_stats_reports() {
    let dir = temp_folder("tip", "reliable");
    let di = fixture("measured/di-3.di");
    let plain = dir.join("plain.npy");
    let out = run(tool("import-surface").arg(&di).arg("-o").arg(&plain).args([
        "--fill",
        "--detrend",
        "plane",
    ]));
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(tool("surface-stats").arg(&plain).args(["--tip-radius", "2e-8"]));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let (head, row) = text.split_once('\n').unwrap();
    let col = head.split(',').position(|c| c == "reliability_cutoff").unwrap();
    let cutoff: f64 = row.trim().split(',').nth(col).unwrap().parse().unwrap();
    // SurfaceTopography 1.27.1 gives 107.7 nm for this channel (docs/measured-surfaces.md).
    assert!((cutoff / 1.077e-7 - 1.0).abs() < 1e-3, "{cutoff}");
    let filtered = dir.join("filtered.npy");
    let out = run(tool("import-surface").arg(&di).arg("-o").arg(&filtered).args([
        "--fill",
        "--detrend",
        "plane",
        "--tip-radius",
        "2e-8",
        "--reliable-only",
    ]));
    assert!(out.status.success(), "{}", stderr(&out));
    let filter = &sidecar(&filtered)["provenance"]["import-surface"]["filter"];
    assert_eq!(filter["tip_radius"], 2e-8);
    assert_eq!(filter["reliability_cutoff"].as_f64().unwrap(), cutoff);
    assert_eq!(filter["lowpass"]["wavelength"].as_f64().unwrap(), cutoff);
    // The filtered map is smoother: removing the short wavelengths lowers its rms slope.
    let slope = |p: &Path| -> f64 {
        let out = run(tool("surface-stats").arg(p));
        let t = String::from_utf8_lossy(&out.stdout).into_owned();
        let (h, r) = t.split_once('\n').unwrap();
        let c = h.split(',').position(|c| c == "rms_slope").unwrap();
        r.trim().split(',').nth(c).unwrap().parse().unwrap()
    };
    let (after, before) = (slope(&filtered), slope(&plain));
    assert!(after < before, "rms slope {before} before, {after} after");
}

/// Each bad tip radius, wavelength or flag combination of import-surface exits 2 with one
/// line and writes nothing.
#[test]
fn import_surface_refuses_bad_filter_flags() {
    let dir = temp_folder("tip", "bad");
    let di = fixture("measured/di-3.di");
    let out_path = dir.join("out.npy");
    // di-3.di: 256 pixels of 39 nm, 10 µm wide.
    for args in [
        vec!["--tip-radius", "0"],
        vec!["--tip-radius", "-1e-8"],
        vec!["--tip-radius", "inf"],
        vec!["--tip-radius", "nan"],
        vec!["--tip-radius", "0", "--reliable-only"],
        vec!["--reliable-only"],
        vec!["--lowpass", "7e-8"],
        vec!["--lowpass", "1.1e-5"],
        vec!["--lowpass", "0"],
        vec!["--lowpass", "1e-7", "--tip-radius", "2e-8", "--reliable-only"],
    ] {
        let out =
            run(tool("import-surface").arg(&di).arg("-o").arg(&out_path).arg("--fill").args(&args));
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert_eq!(stderr(&out).lines().count(), 1, "{args:?}: {}", stderr(&out));
        assert!(std::fs::read_dir(&dir).unwrap().next().is_none(), "{args:?} wrote something");
    }
}

/// Each bad tip radius of surface-stats exits 2 with one line and prints no table.
#[test]
fn surface_stats_refuses_bad_tip_radii() {
    let dir = temp_folder("tip", "bad-stats");
    let di = fixture("measured/di-3.di");
    let map = dir.join("map.npy");
    let out = run(tool("import-surface").arg(&di).arg("-o").arg(&map));
    assert!(out.status.success());
    for r in ["0", "-2", "inf", "nan"] {
        let out = run(tool("surface-stats").arg(&map).args(["--tip-radius", r]));
        assert_eq!(out.status.code(), Some(2), "{r}: {}", stderr(&out));
        assert_eq!(stderr(&out).lines().count(), 1, "{r}: {}", stderr(&out));
        assert!(out.stdout.is_empty());
    }
}

/// di-3.di with line noise added: each scan line a noise of its own, smooth along it (a moving
/// average of 25 uniform samples), of 8 times the map's median step between neighbours in rms.
/// import-surface and surface-stats warn and name the filter; on the clean fixtures and on
/// generated surfaces they do not.
#[test]
fn line_noise_is_named_on_noisy_scans_only() {
    use rand::{Rng, SeedableRng};
    let dir = temp_folder("tip", "noise");
    let plain = dir.join("plain.npy");
    let out = run(tool("import-surface")
        .arg(fixture("measured/di-3.di"))
        .arg("-o")
        .arg(&plain)
        .args(["--fill", "--detrend", "plane"]));
    assert!(out.status.success(), "{}", stderr(&out));
    let mut h = read_heights(&plain);
    let n = 256;
    let mut steps: Vec<f64> =
        h.chunks(n).flat_map(|r| r.windows(2).map(|w| (w[1] - w[0]).abs())).collect();
    steps.sort_by(f64::total_cmp);
    let step = steps[steps.len() / 2];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
    for line in h.chunks_mut(n) {
        let white: Vec<f64> = (0..n + 24).map(|_| rng.random_range(-1.0..1.0)).collect();
        // A moving average of 25 uniform samples of variance 1/3 has variance 1/75.
        let scale = 8.0 * step * 75f64.sqrt();
        for (i, v) in line.iter_mut().enumerate() {
            *v += scale * white[i..i + 25].iter().sum::<f64>() / 25.0;
        }
    }
    let noisy = dir.join("noisy.npy");
    std::fs::write(
        &noisy,
        npy("<f8", "(256, 256)", &f64_bytes(&h.iter().map(|v| v * 1e9).collect::<Vec<_>>())),
    )
    .unwrap();
    let out = run(tool("import-surface").arg(&noisy).arg("-o").arg(dir.join("n.npy")).args([
        "--pixel-size",
        "39.0625",
        "--unit",
        "nm",
    ]));
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("line noise along x") && err.contains("--tip-radius R --reliable-only"),
        "{err}"
    );
    let out = run(tool("surface-stats").arg(dir.join("n.npy")));
    assert!(stderr(&out).contains("line noise along x"), "{}", stderr(&out));
    // Filtered at the reliability cutoff, the warning is not given.
    let out = run(tool("import-surface").arg(&noisy).arg("-o").arg(dir.join("f.npy")).args([
        "--pixel-size",
        "39.0625",
        "--unit",
        "nm",
        "--tip-radius",
        "2e-8",
        "--reliable-only",
    ]));
    assert!(out.status.success() && !stderr(&out).contains("line noise"), "{}", stderr(&out));
    for name in [
        "di-3.di",
        "example_ps.tiff",
        "topostats.jpk",
        "spot_1-1000nm.ibw",
        "stp-1.stp",
        "x3p-2.x3p",
        "mnt-1.mnt",
    ] {
        let out = run(tool("import-surface")
            .arg(fixture(&format!("measured/{name}")))
            .arg("-o")
            .arg(dir.join("c.npy"))
            .args(["--fill", "--detrend", "plane"]));
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        assert!(!stderr(&out).contains("line noise"), "{name}: {}", stderr(&out));
    }
    for (hurst, qs) in [("0.3", "128"), ("0.8", "8"), ("0.8", "64")] {
        let g = dir.join("g.npy");
        let out = run(tool("gen-surface")
            .args([
                "--n",
                "256",
                "--hurst",
                hurst,
                "--ql",
                "1",
                "--qs",
                qs,
                "--rms-slope",
                "0.031",
                "-o",
            ])
            .arg(&g));
        assert!(out.status.success(), "{}", stderr(&out));
        let out = run(tool("surface-stats").arg(&g));
        assert!(!stderr(&out).contains("line noise"), "H {hurst} q_s {qs}: {}", stderr(&out));
    }
}
