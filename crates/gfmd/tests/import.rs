//! Every supported measured fixture against the values of an independent reader
//! (../shared/fixtures/measured/reference.json): grid, physical size, undefined points, mean and
//! rms height, rms gradient, all to 1e-6 relative.

use gfmd::import::{read, Hints};
use gfmd::stats::{moments, rms_slope_fd_open};
use serde_json::Value;
use std::path::PathBuf;

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/fixtures/measured")
}

const READ_HERE: &[&str] = &[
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
        let c = &m.channels[0];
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
