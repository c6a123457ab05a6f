//! Every reader against the values of an independent reader (tests/fixtures/measured/
//! reference.json): grid, physical size, undefined points, mean and rms height, rms gradient and,
//! where given, the heights at three corners, all to 1e-6 relative; every format has a fixture.

use gfmd::grid::Grid;
use gfmd::import::{read, Hints, FORMATS};
use gfmd::stats::{moments, rms_slope_fd};
use serde_json::Value;
use std::path::PathBuf;

/// The measured fixtures, kept in the repository.
fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/measured")
}

fn reference() -> serde_json::Map<String, Value> {
    let text = std::fs::read_to_string(fixtures().join("reference.json"))
        .expect("tests/fixtures/measured/reference.json");
    serde_json::from_str::<Value>(&text).unwrap().as_object().unwrap().clone()
}

/// A reference value: the `overrides` entry where the reference reader departs from the format's
/// description (with the reason beside it; null where it is), else the reader's own.
fn wanted(want: &Value, key: &str) -> Value {
    match want["overrides"][key].get("value") {
        Some(v) => v.clone(),
        None => want[key].clone(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-300)
}

#[test]
fn fixtures_agree_with_the_reference_reader() {
    let dir = fixtures();
    let mut formats_seen = std::collections::BTreeSet::new();
    for (name, want) in reference() {
        // A file the format holds but gfmd refuses (a line scan): the error must say why, both
        // when the format is recognised and when it is named.
        if let Some(why) = want["refused"].as_str() {
            let format = want["format"].as_str().unwrap_or_else(|| panic!("{name}: format"));
            for hints in
                [Hints::default(), Hints { format: Some(format.into()), ..Hints::default() }]
            {
                let e = read(&dir.join(&name), &hints).err();
                let e = e.unwrap_or_else(|| panic!("{name}: read, should be refused")).to_string();
                assert!(e.contains(why), "{name}: {e}");
            }
            formats_seen.insert(format.to_string());
            continue;
        }
        let hints = Hints {
            pixel_size: want["hints"]["pixel_size"].as_f64(),
            unit: want["hints"]["unit"].as_str().map(str::to_string),
            ..Hints::default()
        };
        let m = read(&dir.join(&name), &hints).unwrap_or_else(|e| panic!("{name}: {e}"));
        formats_seen.insert(m.format.to_string());
        let c = &m.channels[gfmd::import::default_channel(&m)];
        let names: Vec<&str> = m.channels.iter().map(|c| c.name.as_str()).collect();
        let want_names: Vec<&str> =
            want["channels"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert_eq!(names, want_names, "{name} channels");
        let (ny, nx) = c.heights.dim();
        assert_eq!(nx as u64, want["nx"].as_u64().unwrap(), "{name} nx");
        assert_eq!(ny as u64, want["ny"].as_u64().unwrap(), "{name} ny");
        assert!(
            close(nx as f64 * c.dx, wanted(&want, "size_x_m").as_f64().unwrap()),
            "{name} size x {}",
            nx as f64 * c.dx
        );
        assert!(
            close(ny as f64 * c.dy, wanted(&want, "size_y_m").as_f64().unwrap()),
            "{name} size y {}",
            ny as f64 * c.dy
        );
        let mo = moments(c.heights.iter());
        assert_eq!(
            mo.undefined as u64,
            wanted(&want, "undefined_points").as_u64().unwrap(),
            "{name} undefined"
        );
        assert!(
            close(mo.rms, wanted(&want, "rms_height_m").as_f64().unwrap()),
            "{name} rms {}",
            mo.rms
        );
        let mean = wanted(&want, "mean_height_m").as_f64().unwrap();
        assert!(close(mo.mean, mean), "{name} mean {} vs {mean}", mo.mean);
        if let Some(g) = wanted(&want, "rms_gradient").as_f64() {
            let got = rms_slope_fd(
                c.heights.as_slice().unwrap(),
                Grid { nx, ny, dx: c.dx, dy: c.dy, periodic: false },
            );
            assert!(close(got, g), "{name} rms gradient {got} vs {g}");
        }
        if let Some(corners) = want["corner_heights_m"].as_array() {
            let got = [c.heights[[0, 0]], c.heights[[0, nx - 1]], c.heights[[ny - 1, 0]]];
            for (g, w) in got.iter().zip(corners) {
                assert!(close(*g, w.as_f64().unwrap()), "{name} corners {got:?} vs {corners:?}");
            }
        }
    }
    for f in FORMATS {
        assert!(
            formats_seen.contains(f.name),
            "format {} has no fixture in reference.json",
            f.name
        );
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
    let names: Vec<String> = reference().keys().cloned().collect();
    for name in &names {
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
            let result = std::panic::catch_unwind(|| {
                gfmd::import::read_bytes(&b, &path, &Hints::default()).map(|m| m.channels.len())
            });
            assert!(result.is_ok(), "{name}: trial {trial} panicked");
            runs += 1;
        }
    }
    assert_eq!(runs, 300 * names.len());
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
    assert!(err(m, &Hints { pixel_size: Some(-1.0), ..Hints::default() }).contains("positive"));
    // A TIFF without Park Systems' private tags: refused as what it is, not as unknown.
    let mut tif = b"II*\0\x08\0\0\0\x01\0".to_vec();
    tif.extend_from_slice(&[0x00, 0x01, 0x03, 0x00, 1, 0, 0, 0, 4, 0, 0, 0, 0, 0, 0, 0]);
    let e = gfmd::import::read_bytes(&tif, std::path::Path::new("x.tif"), &Hints::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("TIFF without Park Systems"), "{e}");
    // Truncated binary: a SUR header cut short.
    let sur = std::fs::read(fixtures().join("sur-2.sur")).unwrap();
    assert!(err(&sur[..300], &Hints::default()).contains("truncated"));
}

/// Text headers: `key=value` lines (several on one line), units and the height conversion factor;
/// a line that is not understood names itself and the way out; --skip-header passes over it.
#[test]
fn text_headers_are_read_or_refused_by_line() {
    let p = std::path::Path::new("x.txt");
    let read = |b: &str, h: &Hints| gfmd::import::read_bytes(b.as_bytes(), p, h);
    let koala = "h=2 w=3\npixel size=2.5e-007 m\ndata unit=rad\nheight conversion factor (-> nm)=4\n1 2 3\n4 5 6\n";
    let m = read(koala, &Hints::default()).unwrap();
    let c = &m.channels[0];
    assert_eq!(c.heights.dim(), (2, 3));
    assert_eq!((c.dx, c.dy, c.unit.as_str()), (2.5e-7, 2.5e-7, "m"));
    assert!((c.heights[[1, 2]] - 24e-9).abs() < 1e-22);
    // The header's grid must match the data.
    let short = koala.replace("h=2", "h=3");
    assert!(read(&short, &Hints::default()).unwrap_err().to_string().contains("promises 3 rows"));
    // A value unit that is not a length and no conversion factor.
    let phase = "w=2 h=1\npixel size=1 um\ndata unit=rad\n1 2\n";
    assert!(read(phase, &Hints::default()).unwrap_err().to_string().contains("not a length"));
    // An unknown header line: the error names the line and the way out.
    let odd = "Sample: steel\nmagnification=50x\n1 2\n3 4\n";
    let e = read(odd, &Hints::default()).unwrap_err().to_string();
    assert!(
        e.contains("line 2") && e.contains("magnification") && e.contains("--skip-header"),
        "{e}"
    );
    let skip = Hints {
        skip_header: Some(2),
        pixel_size: Some(1.0),
        unit: Some("µm".into()),
        ..Hints::default()
    };
    let m = read(odd, &skip).unwrap();
    assert_eq!((m.channels[0].heights[[1, 0]], m.channels[0].dx), (3e-6, 1e-6));
    // Gwyddion style with units on the sizes.
    let gwy = "# Channel: Z\n# Width: 3 um\n# Height: 2 um\n# Value units: nm\n1 2 3\n4 5 6\n";
    let c = &read(gwy, &Hints::default()).unwrap().channels[0];
    assert_eq!((c.name.as_str(), c.dx, c.dy), ("Z", 1e-6, 1e-6));
    assert!((c.heights[[0, 1]] - 2e-9).abs() < 1e-24);
}

/// `--format` reads an ambiguous file as the named format; an unknown name lists the formats.
#[test]
fn format_override_and_registry() {
    let p = std::path::Path::new("points.txt");
    let rows = "0 0 1\n1 0 2\n0 1 3\n1 1 4\n";
    let as_is = gfmd::import::read_bytes(rows.as_bytes(), p, &Hints::default()).unwrap();
    assert_eq!((as_is.format, as_is.channels[0].heights.dim()), ("xyz", (2, 2)));
    let forced = Hints { format: Some("text".into()), pixel_size: Some(1.0), ..Hints::default() };
    let m = gfmd::import::read_bytes(rows.as_bytes(), p, &forced).unwrap();
    assert_eq!((m.format, m.channels[0].heights.dim()), ("text", (4, 3)));
    let e = gfmd::import::read_bytes(
        rows.as_bytes(),
        p,
        &Hints { format: Some("tiff".into()), ..Hints::default() },
    )
    .unwrap_err()
    .to_string();
    for f in FORMATS {
        assert!(e.contains(f.name), "{e}");
    }
    // Names are unique, and the table that --help shows has every one.
    let table = gfmd::import::formats_table();
    let mut names: Vec<&str> = FORMATS.iter().map(|f| f.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), FORMATS.len());
    assert!(FORMATS.iter().all(|f| table.contains(f.name) && table.contains(f.description)));
}
