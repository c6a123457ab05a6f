//! Every supported measured fixture against the values of an independent reader
//! (../shared/fixtures/measured/reference.json): grid, physical size, undefined points, mean and
//! rms height, rms gradient, all to 1e-6 relative.

use gfmd::import::{read, Hints};
use gfmd::stats::{moments, rms_slope_fd_open};
use serde_json::Value;
use std::path::PathBuf;

/// The measured fixtures: $GFMD_FIXTURES, else shared/fixtures/measured in the nearest folder
/// above the repository that has one (CI lays shared/ beside the clone).
fn fixtures() -> PathBuf {
    if let Some(dir) = std::env::var_os("GFMD_FIXTURES") {
        return PathBuf::from(dir);
    }
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .map(|a| a.join("shared/fixtures/measured"))
        .find(|p| p.join("reference.json").exists())
        .expect("the measured fixtures (shared/fixtures/measured beside the repository, or $GFMD_FIXTURES)")
}

const READ_HERE: &[&str] = &[
    "opd-1.opd",
    "di-3.di",
    "plu-1.plu",
    "metropro-1.dat",
    "al3d-1.al3d",
    "x3p-2.x3p",
    "sur-2.sur",
    "sdf-1.sdf",
    "matrix-3.txt",
    "txt_example.txt",
    "gwyddion-export-english.txt",
    "xyz-1.txt",
];

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-300)
}

#[test]
fn fixtures_agree_with_the_reference_reader() {
    let dir = fixtures();
    let reference: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("reference.json")).expect("shared fixtures beside the repo")).unwrap();
    for name in READ_HERE {
        let want = &reference[*name];
        let m = read(&dir.join(name), &Hints::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let c = &m.channels[gfmd::import::default_channel(&m)];
        let names: Vec<&str> = m.channels.iter().map(|c| c.name.as_str()).collect();
        let want_names: Vec<&str> = want["channels"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert_eq!(names, want_names, "{name} channels");
        let (ny, nx) = c.heights.dim();
        assert_eq!(nx as u64, want["nx"].as_u64().unwrap(), "{name} nx");
        assert_eq!(ny as u64, want["ny"].as_u64().unwrap(), "{name} ny");
        assert!(close(nx as f64 * c.dx, want["size_x_m"].as_f64().unwrap()), "{name} size x {}", nx as f64 * c.dx);
        assert!(close(ny as f64 * c.dy, want["size_y_m"].as_f64().unwrap()), "{name} size y {}", ny as f64 * c.dy);
        let mo = moments(c.heights.iter());
        assert_eq!(mo.undefined as u64, want["undefined_points"].as_u64().unwrap(), "{name} undefined");
        assert!(close(mo.rms, want["rms_height_m"].as_f64().unwrap()), "{name} rms {}", mo.rms);
        assert!(close(mo.mean, want["mean_height_m"].as_f64().unwrap()), "{name} mean {}", mo.mean);
        if let Some(g) = want["rms_gradient"].as_f64() {
            let got = rms_slope_fd_open(c.heights.as_slice().unwrap(), nx, ny, c.dx, c.dy);
            assert!(close(got, g), "{name} rms gradient {got} vs {g}");
        }
    }
}

/// Mutated fixtures (truncations, flipped and overwritten bytes, inflated header numbers) never
/// make a reader panic: each gives a map or an error.
#[test]
fn readers_survive_corrupted_inputs() {
    use rand::{Rng, SeedableRng};
    let dir = fixtures();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut runs = 0;
    for name in READ_HERE {
        let path = dir.join(name);
        let original = std::fs::read(&path).unwrap();
        for trial in 0..300 {
            let mut b = original.clone();
            match trial % 4 {
                0 => b.truncate(rng.random_range(0..b.len().max(1))),
                1 => {
                    for _ in 0..rng.random_range(1..16) {
                        let i = rng.random_range(0..b.len());
                        b[i] ^= 1 << rng.random_range(0..8);
                    }
                }
                2 => {
                    // Overwrite bytes in the header region, where sizes and scales live.
                    let end = b.len().min(600);
                    for _ in 0..4 {
                        let i = rng.random_range(0..end);
                        b[i] = rng.random();
                    }
                }
                _ => {
                    let i = rng.random_range(0..b.len());
                    b.splice(i..i, std::iter::repeat_n(b'9', rng.random_range(1..8)));
                }
            }
            let result = std::panic::catch_unwind(|| gfmd::import::read_bytes(&b, &path, &Hints::default()).map(|m| m.channels.len()));
            assert!(result.is_ok(), "{name}: trial {trial} panicked");
            runs += 1;
        }
    }
    assert_eq!(runs, 300 * READ_HERE.len());
}

#[test]
fn bad_files_get_clear_errors() {
    let p = std::path::Path::new("x.bin");
    let err = |b: &[u8], h: &Hints| gfmd::import::read_bytes(b, p, h).unwrap_err().to_string();
    assert!(err(&[0xff, 0x00, 0x13, 0x37], &Hints::default()).contains("supported"));
    assert!(err(b"", &Hints::default()).contains("empty"));
    // A header that promises more data than the file holds.
    let sdf = b"aISO-1.0\nNumPoints = 3\nNumProfiles = 2\nXscale = 1e-6\nYscale = 1e-6\nZscale = 1e-6\n*\n1 2 3 4\n*\n";
    assert!(err(sdf, &Hints::default()).contains("promises"));
    // Zero pixel size.
    let sdf0 = b"aISO-1.0\nNumPoints = 2\nNumProfiles = 1\nXscale = 0\nYscale = 1e-6\nZscale = 1e-6\n*\n1 2\n*\n";
    assert!(err(sdf0, &Hints::default()).contains("positive"));
    let m = b"1 2\n3 4\n";
    assert!(err(m, &Hints::default()).contains("pixel size"));
    assert!(err(m, &Hints { pixel_size: Some(-1.0), unit: None }).contains("positive"));
    // Truncated binary: a SUR header cut short.
    let sur = std::fs::read(fixtures().join("sur-2.sur")).unwrap();
    assert!(err(&sur[..300], &Hints::default()).contains("truncated"));
}
