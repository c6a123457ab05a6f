//! Readers' smaller wrong successes and a format users bring: Igor waves' ±inf, NetCDF data
//! offsets inside the header, and Gwyddion's text export written in German.

use gfmd_import::Hints;
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/measured")
}

/// A version 5 little-endian Igor wave of 2 × 2 float32 points in metres over 1 µm pixels.
fn igor_wave(points: [f32; 4]) -> Vec<u8> {
    let mut b = vec![0u8; 64 + 320];
    b[..2].copy_from_slice(&5i16.to_le_bytes());
    b[4..8].copy_from_slice(&(320 + 4 * 4i32).to_le_bytes());
    let w = 64;
    b[w + 12..w + 16].copy_from_slice(&4i32.to_le_bytes());
    b[w + 16..w + 18].copy_from_slice(&2i16.to_le_bytes());
    b[w + 28..w + 32].copy_from_slice(b"topo");
    b[w + 68..w + 72].copy_from_slice(&2i32.to_le_bytes());
    b[w + 72..w + 76].copy_from_slice(&2i32.to_le_bytes());
    b[w + 84..w + 92].copy_from_slice(&1e-6f64.to_le_bytes());
    b[w + 92..w + 100].copy_from_slice(&1e-6f64.to_le_bytes());
    b[w + 148] = b'm';
    b[w + 152] = b'm';
    b[w + 156] = b'm';
    for v in points {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

/// Stored ±inf in an Igor wave is undefined, as NaN is: the heights hold NaN there and no inf,
/// which is what import-surface's warning ("undefined points kept as NaN") says of them.
#[test]
fn igor_infinities_are_undefined_points() {
    let b = igor_wave([1.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN]);
    let m = gfmd_import::read_bytes(&b, Path::new("x.ibw"), &Hints::default()).unwrap();
    let h = &m.channels[0].heights;
    assert!(h.iter().all(|v| !v.is_infinite()), "{h:?}");
    assert_eq!(h.iter().filter(|v| v.is_nan()).count(), 3, "{h:?}");
    // Row 0 is the wave's last column: the finite point (x 0, y 0) is in the last row.
    assert_eq!(h[[1, 0]], 1.0);
}

/// A NetCDF-1 file with one variable `heights(x, y)` of 2 × 2 doubles whose data offset is
/// `begin`, or the true one (right after the header) where None.
fn netcdf(begin: Option<u32>) -> Vec<u8> {
    let int = |b: &mut Vec<u8>, v: u32| b.extend_from_slice(&v.to_be_bytes());
    let name = |b: &mut Vec<u8>, s: &str| {
        b.extend_from_slice(&(s.len() as u32).to_be_bytes());
        b.extend_from_slice(s.as_bytes());
        b.resize(b.len().div_ceil(4) * 4, 0);
    };
    let mut b = b"CDF\x01".to_vec();
    int(&mut b, 0);
    int(&mut b, 10);
    int(&mut b, 2);
    for d in ["x", "y"] {
        name(&mut b, d);
        int(&mut b, 2);
    }
    b.extend_from_slice(&[0; 8]);
    int(&mut b, 11);
    int(&mut b, 1);
    name(&mut b, "heights");
    int(&mut b, 2);
    int(&mut b, 0);
    int(&mut b, 1);
    b.extend_from_slice(&[0; 8]);
    int(&mut b, 6);
    int(&mut b, 32);
    let end = b.len() as u32 + 4;
    int(&mut b, begin.unwrap_or(end));
    for v in [1.0f64, 2.0, 3.0, 4.0] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    b
}

/// A variable's data offset must lie at or after the header's end; one inside the header (which
/// would read the header's bytes as heights) is refused, naming both.
#[test]
fn netcdf_data_inside_the_header_is_refused() {
    let hints = Hints { pixel_size: Some(1.0), unit: Some("um".into()), ..Hints::default() };
    let p = Path::new("t.nc");
    let good = netcdf(None);
    let m = gfmd_import::read_bytes(&good, p, &hints).unwrap();
    assert_eq!(m.channels[0].heights.dim(), (2, 2));
    let end = good.len() - 32;
    for begin in [0, 8, end as u32 - 4] {
        let e = gfmd_import::read_bytes(&netcdf(Some(begin)), p, &hints).unwrap_err().to_string();
        assert!(
            e.contains(&format!("data offset {begin} lies in the header, which ends at {end}")),
            "{e}"
        );
    }
}

/// The field `scripts/gwyddion-export-de.c` gives Gwyddion to export, in metres: row i (top
/// first), column j.
fn exported_field(i: usize, j: usize) -> f64 {
    let (i, j) = (i as f64, j as f64);
    1e-9 * (1.25 * j - 2.5 * i + 0.125 * i * j) + if (i, j) == (3.0, 4.0) { 1.5e-6 } else { 0.0 }
}

/// Gwyddion's text export in German (`# Kanal:`, `# Breite:`, `# Höhe:`, `# Einheiten:`),
/// written by Gwyddion 2.62 itself, with decimal commas (sizes and data) and with decimal points,
/// is read as its English form is: the channel's name, the pixel size from width and height in
/// µm, heights in metres to the 5 significant digits the export writes.
#[test]
fn gwyddion_german_exports_are_read() {
    let mut seen = Vec::new();
    for name in ["gwyddion-export-german-comma.txt", "gwyddion-export-german.txt"] {
        let m = gfmd_import::read(&fixtures().join(name), &Hints::default()).unwrap();
        assert_eq!(m.format, "text");
        let c = &m.channels[0];
        assert_eq!((c.name.as_str(), c.unit.as_str()), ("Höhe (vorwärts)", "m"), "{name}");
        assert_eq!(c.heights.dim(), (4, 5), "{name}");
        // 2,5 µm over 5 columns and 2,0 µm over 4 rows.
        assert!((c.dx - 0.5e-6).abs() < 1e-18 && (c.dy - 0.5e-6).abs() < 1e-18, "{name}");
        for ((i, j), &h) in c.heights.indexed_iter() {
            let want = exported_field(i, j);
            assert!((h - want).abs() <= 1e-5 * want.abs() + 1e-24, "{name} [{i},{j}]: {h} {want}");
        }
        assert_eq!(
            m.metadata.get("Breite").and_then(|v| v.as_str()),
            Some(if name.contains("comma") { "2,5 µm" } else { "2.5 µm" })
        );
        seen.push(c.heights.clone());
    }
    assert_eq!(seen[0], seen[1]);
}

/// Decimal commas are read only under a Gwyddion (`#`) header in tab-separated data, as
/// Gwyddion writes them; elsewhere "1,5 2,5" is ambiguous and stays refused with the way out,
/// and a `#` header over comma-separated columns keeps them columns.
#[test]
fn decimal_commas_without_a_gwyddion_header_stay_refused() {
    let p = Path::new("x.txt");
    let hints = Hints { pixel_size: Some(1.0), unit: Some("um".into()), ..Hints::default() };
    let e = gfmd_import::read_bytes(b"1,5 2,5\n3,5 4,5\n", p, &hints).unwrap_err().to_string();
    assert!(e.contains("decimal commas"), "{e}");
    let gwy =
        "# Kanal: Z\n# Breite: 2,0 µm\n# Höhe: 1,0 µm\n# Einheiten: nm\n1,5\t2,5\n3,5\t-4,5e1\n";
    let c = &gfmd_import::read_bytes(gwy.as_bytes(), p, &Hints::default()).unwrap().channels[0];
    assert_eq!((c.heights.dim(), c.dx, c.dy), ((2, 2), 1e-6, 0.5e-6));
    assert!(
        (c.heights[[1, 1]] + 45e-9).abs() < 1e-22 && (c.heights[[0, 0]] - 1.5e-9).abs() < 1e-22
    );
}
