//! Every reader against the values of an independent reader (tests/fixtures/measured/
//! reference.json): grid, physical size, undefined points, mean and rms height, rms gradient and,
//! where given, the heights at three corners, all to 1e-6 relative; every format has a fixture.

use gfmd::grid::Grid;
use gfmd::stats::{moments, rms_slope_fd};
use gfmd_import::{read, Hints, FORMATS};
use serde_json::Value;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;

/// The system allocator, counting what this thread asks of it: the largest single request
/// (granted or not) and the peak of the bytes live, from [`Watch::start`] on.
struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn asked(size: usize) {
    let _ = LARGEST.try_with(|l| l.set(l.get().max(size)));
}

fn moved(delta: isize) {
    let _ = LIVE.try_with(|live| {
        live.set(live.get() + delta);
        let _ = PEAK.try_with(|p| p.set(p.get().max(live.get())));
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        asked(layout.size());
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            moved(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        asked(layout.size());
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            moved(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        moved(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        asked(new_size);
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            moved(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// What this thread allocated between [`Watch::start`] and [`Watch::stop`].
struct Watch {
    live: isize,
}

impl Watch {
    fn start() -> Watch {
        let live = LIVE.with(Cell::get);
        PEAK.with(|p| p.set(live));
        LARGEST.with(|l| l.set(0));
        Watch { live }
    }
    /// (largest single request, peak live bytes above the start) in bytes.
    fn stop(self) -> (usize, usize) {
        (LARGEST.with(Cell::get), (PEAK.with(Cell::get) - self.live).max(0) as usize)
    }
}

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
        let c = &m.channels[gfmd_import::default_channel(&m)];
        let names: Vec<&str> = m.channels.iter().map(|c| c.name.as_str()).collect();
        let want_names: Vec<&str> = want["overrides"]["channels"]["value"]
            .as_array()
            .or(want["channels"].as_array())
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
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
        // Undefined points in edge rows or columns only: the gradient over the box without them.
        if let Some(w) = want.get("rms_gradient_window") {
            let span = |k: &str| {
                let r = w[k].as_array().unwrap();
                r[0].as_u64().unwrap() as usize..r[1].as_u64().unwrap() as usize
            };
            let (rows, cols) = (span("rows"), span("columns"));
            let (wy, wx) = (rows.len(), cols.len());
            let part = c.heights.slice(ndarray::s![rows, cols]).to_owned();
            let got = rms_slope_fd(
                part.as_slice().unwrap(),
                Grid { nx: wx, ny: wy, dx: c.dx, dy: c.dy, periodic: false },
            );
            let g = w["value"].as_f64().unwrap();
            assert!(close(got, g), "{name} rms gradient over {wx}x{wy} {got} vs {g}");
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

/// The most a reader may allocate for an input of `len` bytes, in one request and live at once:
/// 16 bytes per input byte and 1 MiB. On the intact fixtures the readers need at most 12.3 times
/// the input (the Mitutoyo spreadsheets, whose XML inflates about elevenfold), the binary formats
/// at most 7.8 times (zon-1.zon: zstd layers decoded, then float64 heights and three colour
/// channels; mnt-2.mnt 7.2: int32 counts inflated from zlib, then as float64 heights) and 4
/// times where 16-bit counts become float64 heights; the 1 MiB covers fixed buffers (up to 64 KiB)
/// and the smallest files. A count from a corrupt header taken on trust asks for far more at once.
/// Deflated data can hold about 1032 times its bytes; the readers cap that by the grid the header
/// gives (X3P) and by that ratio (MNT); zstd (ZON) keeps only the bytes a frame yields and
/// refuses a window beyond 8 MiB and 4 times the file; the mutations here keep within 16 times.
fn allocation_bound(len: usize) -> usize {
    16 * len + (1 << 20)
}

/// Mutants of each fixture in [`readers_survive_corrupted_inputs`]: 20 of each of the five kinds.
const MUTANTS: usize = 100;

/// Mutated fixtures (truncations, flipped and overwritten bytes, inserted digits, inflated binary
/// header numbers) never make a reader panic, and no reader allocates more than
/// [`allocation_bound`] of the bytes it is given: each gives a map or an error.
/// [`MUTANTS`] cases per fixture, every kind of mutation in turn; the wider sweep through
/// import-surface, thousands of cases per reader, is scripts/mutate-fixtures.py.
#[test]
fn readers_survive_corrupted_inputs() {
    use rand::{Rng, SeedableRng};
    let dir = fixtures();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut runs = 0;
    let names: Vec<String> = reference().keys().cloned().collect();
    // A read of `b` under the allocation bound; false where it panicked.
    let bounded_read = |b: &[u8], path: &std::path::Path, what: &str| {
        let watch = Watch::start();
        let result = std::panic::catch_unwind(|| {
            gfmd_import::read_bytes(b, path, &Hints::default()).map(|m| m.channels.len())
        });
        let (largest, peak) = watch.stop();
        let bound = allocation_bound(b.len());
        assert!(
            largest <= bound && peak <= bound,
            "{what}: {largest} bytes in one allocation, {peak} live, for {} bytes of input \
             (bound {bound})",
            b.len()
        );
        result.is_ok()
    };
    for name in &names {
        let path = dir.join(name);
        let original = std::fs::read(&path).unwrap();
        assert!(bounded_read(&original, &path, name), "{name} panicked");
        for trial in 0..MUTANTS {
            let mut b = original.clone();
            match trial % 5 {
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
                3 => {
                    let i = rng.random_range(0..b.len());
                    b.splice(i..i, std::iter::repeat_n(b'9', rng.random_range(1..8)));
                }
                _ => {
                    // A binary count or size in the header inflated: a 2-, 4- or 8-byte integer,
                    // either byte order, set to a large power of two or all ones.
                    let width = [2, 4, 8][rng.random_range(0..3)];
                    let i = rng.random_range(0..b.len().min(600)) & !1;
                    let bits = rng.random_range(4 * width..=8 * width);
                    let v = if bits == 8 * width { u64::MAX } else { 1u64 << (bits - 1) };
                    let mut field = v.to_le_bytes()[..width].to_vec();
                    if rng.random() {
                        field.reverse();
                    }
                    let end = (i + width).min(b.len());
                    b[i..end].copy_from_slice(&field[..end - i]);
                }
            }
            let what = format!("{name}: trial {trial}");
            assert!(bounded_read(&b, &path, &what), "{what} panicked");
            runs += 1;
        }
    }
    assert_eq!(runs, MUTANTS * names.len());
}

#[test]
fn bad_files_get_clear_errors() {
    let p = std::path::Path::new("x.bin");
    let err = |b: &[u8], h: &Hints| gfmd_import::read_bytes(b, p, h).unwrap_err().to_string();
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
    let e = gfmd_import::read_bytes(&tif, std::path::Path::new("x.tif"), &Hints::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("TIFF without Park Systems"), "{e}");
    // A TIFF with JPK's file format version and grid tags is a JPK scan: without its v length
    // it is refused saying so, and with the grid but no channel directory too.
    let jpk = |tags: &[u16]| {
        let n = 1 + tags.len();
        let values = 8 + 2 + 12 * n + 4;
        let mut b = b"II*\0\x08\0\0\0".to_vec();
        b.extend_from_slice(&(n as u16).to_le_bytes());
        b.extend_from_slice(&[0x00, 0x80, 2, 0, 4, 0, 0, 0, b'6', b'.', b'0', 0]);
        for (i, tag) in tags.iter().enumerate() {
            b.extend_from_slice(&tag.to_le_bytes());
            b.extend_from_slice(&[12, 0, 1, 0, 0, 0]);
            b.extend_from_slice(&((values + 8 * i) as u32).to_le_bytes());
        }
        b.extend_from_slice(&[0; 4]);
        for _ in tags {
            b.extend_from_slice(&1e-6f64.to_le_bytes());
        }
        err(&b, &Hints::default())
    };
    let e = jpk(&[0x8042]);
    assert!(e.contains("JPK scan without its grid v length"), "{e}");
    let e = jpk(&[0x8042, 0x8043]);
    assert!(e.contains("JPK scan without channels"), "{e}");
    // Containers of other files, and HDF5: refused, saying what they are.
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let stored =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    z.start_file("heights.npy", stored).unwrap();
    std::io::Write::write_all(&mut z, b"\x93NUMPY").unwrap();
    let npz = z.finish().unwrap().into_inner();
    let e = err(&npz, &Hints::default());
    assert!(e.contains("not X3P") && e.contains(".npz"), "{e}");
    let e = err(b"\x89HDF\r\n\x1a\n\0\0\0\0", &Hints::default());
    assert!(e.contains("HDF5") && e.contains("not read"), "{e}");
    let e = err(b"KPK0\x10\0\0\0BM", &Hints::default());
    assert!(e.contains("Keyence") && e.contains("truncated"), "{e}");
    // A Keyence ZAG: the ZON header, a thumbnail, and a zip of ZON measurements.
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for name in ["a.zon", "b.zon"] {
        z.start_file(name, stored).unwrap();
        std::io::Write::write_all(&mut z, b"KPK0\x02\0\0\0BM").unwrap();
    }
    let mut zag = b"KPK0\x02\0\0\0BM".to_vec();
    zag.extend(z.finish().unwrap().into_inner());
    let e = err(&zag, &Hints::default());
    assert!(e.contains("ZAG container") && e.contains("2 ZON measurements"), "{e}");
    let e = err(b"GWYOGwyContainer\0", &Hints::default());
    assert!(e.contains("Gwyddion 1") && e.contains("not read"), "{e}");
    let e = err(b"MATLAB 5.0 MAT-file, Platform: GLNXA64\0\0", &Hints::default());
    assert!(e.contains("MATLAB") && e.contains("not read"), "{e}");
    // Truncated binary: a SUR header cut short.
    let sur = std::fs::read(fixtures().join("sur-2.sur")).unwrap();
    assert!(err(&sur[..300], &Hints::default()).contains("truncated"));
}

/// Text headers: `key=value` lines (several on one line), units and the height conversion factor;
/// a line that is not understood names itself and the way out; --skip-header passes over it.
#[test]
fn text_headers_are_read_or_refused_by_line() {
    let p = std::path::Path::new("x.txt");
    let read = |b: &str, h: &Hints| gfmd_import::read_bytes(b.as_bytes(), p, h);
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

/// Four points that are both XYZ columns and a text matrix.
const XYZ_OR_MATRIX: &str = "0 0 1\n1 0 2\n0 1 3\n1 1 4\n";

/// Unnamed, the four points are XYZ columns; named `text`, a 4x3 matrix.
#[test]
fn a_format_named_overrides_recognition() {
    let p = std::path::Path::new("points.txt");
    let rows = XYZ_OR_MATRIX.as_bytes();
    let as_is = gfmd_import::read_bytes(rows, p, &Hints::default()).unwrap();
    assert_eq!((as_is.format, as_is.channels[0].heights.dim()), ("xyz", (2, 2)));
    let forced = Hints { format: Some("text".into()), pixel_size: Some(1.0), ..Hints::default() };
    let m = gfmd_import::read_bytes(rows, p, &forced).unwrap();
    assert_eq!((m.format, m.channels[0].heights.dim()), ("text", (4, 3)));
}

/// A file that is not the format named is refused with every format's name.
#[test]
fn a_format_named_that_does_not_fit_lists_the_formats() {
    let p = std::path::Path::new("points.txt");
    let tiff = Hints { format: Some("tiff".into()), ..Hints::default() };
    let e = gfmd_import::read_bytes(XYZ_OR_MATRIX.as_bytes(), p, &tiff).unwrap_err().to_string();
    for f in FORMATS {
        assert!(e.contains(f.name), "{e}");
    }
}

/// No two formats share a name.
#[test]
fn format_names_are_unique() {
    let mut names: Vec<&str> = FORMATS.iter().map(|f| f.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), FORMATS.len());
}

/// The table that --help and --formats show has every format's name and description.
#[test]
fn the_formats_table_has_every_format() {
    let table = gfmd_import::formats_table();
    assert!(FORMATS.iter().all(|f| table.contains(f.name) && table.contains(f.description)));
}

fn read_ibw(b: &[u8]) -> gfmd::Result<gfmd_import::Measured> {
    gfmd_import::read_bytes(b, std::path::Path::new("x.ibw"), &Hints::default())
}

/// Offset of the version 5 wave header.
const IBW_WAVE: usize = 64;

/// A big-endian version 5 wave "topo": 3 x 2 float64 points 0 … 5 in nm, pixels 0.5 by
/// 0.25 um.
fn ibw_big_endian_map() -> Vec<u8> {
    let mut b = vec![0u8; 64 + 320];
    b[..2].copy_from_slice(&5i16.to_be_bytes());
    b[4..8].copy_from_slice(&(320 + 6 * 8i32).to_be_bytes());
    let w = IBW_WAVE;
    b[w + 12..w + 16].copy_from_slice(&6i32.to_be_bytes());
    b[w + 16..w + 18].copy_from_slice(&4i16.to_be_bytes());
    b[w + 28..w + 32].copy_from_slice(b"topo");
    b[w + 68..w + 72].copy_from_slice(&3i32.to_be_bytes());
    b[w + 72..w + 76].copy_from_slice(&2i32.to_be_bytes());
    b[w + 84..w + 92].copy_from_slice(&0.5f64.to_be_bytes());
    b[w + 92..w + 100].copy_from_slice(&0.25f64.to_be_bytes());
    b[w + 148..w + 150].copy_from_slice(b"nm");
    b[w + 152..w + 154].copy_from_slice(b"um");
    b[w + 156..w + 158].copy_from_slice(b"um");
    for v in 0..6 {
        b.extend_from_slice(&(v as f64).to_be_bytes());
    }
    b
}

/// A version 2 wave is one-dimensional: refused as a line scan of its points.
#[test]
fn igor_version_2_waves_are_refused_as_line_scans() {
    let mut v2 = vec![0u8; 16 + 110 + 40];
    v2[0] = 2;
    v2[16 + 42] = 10;
    let e = read_ibw(&v2).unwrap_err().to_string();
    assert!(e.contains("line scan of 10 points"), "{e}");
}

/// A big-endian 2-D version 5 wave is read in metres, its channel named after the wave, row 0
/// the wave's last column.
#[test]
fn igor_big_endian_maps_are_read() {
    let m = read_ibw(&ibw_big_endian_map()).unwrap();
    let c = &m.channels[0];
    assert_eq!((m.format, c.name.as_str(), c.unit.as_str()), ("ibw", "topo", "m"));
    assert_eq!((c.heights.dim(), c.dx, c.dy), ((2, 3), 0.5e-6, 0.25e-6));
    assert!(close(c.heights[[0, 0]], 3e-9) && close(c.heights[[1, 2]], 2e-9));
}

/// The same wave with its second dimension empty is refused as a line scan.
#[test]
fn igor_version_5_one_dimensional_waves_are_refused_as_line_scans() {
    let mut b = ibw_big_endian_map();
    let w = IBW_WAVE;
    b[w + 72..w + 76].copy_from_slice(&0i32.to_be_bytes());
    b[w + 12..w + 16].copy_from_slice(&3i32.to_be_bytes());
    let e = read_ibw(&b).unwrap_err().to_string();
    assert!(e.contains("line scan of 3 points"), "{e}");
}

/// A NetCDF classic file (version 1, 2 or 5): dimensions, and variables of doubles with text
/// attributes and their values (record variables have the record dimension, length 0, first).
fn netcdf(version: u8, numrecs: u64, dims: &[(&str, u64)], vars: &[NcVar]) -> Vec<u8> {
    let wide = version == 5;
    let mut b = b"CDF".to_vec();
    b.push(version);
    let non_neg = |b: &mut Vec<u8>, v: u64| {
        if wide {
            b.extend_from_slice(&v.to_be_bytes())
        } else {
            b.extend_from_slice(&(v as u32).to_be_bytes())
        }
    };
    let name = |b: &mut Vec<u8>, s: &str| {
        non_neg(b, s.len() as u64);
        b.extend_from_slice(s.as_bytes());
        b.resize(b.len().div_ceil(4) * 4, 0);
    };
    non_neg(&mut b, numrecs);
    b.extend_from_slice(&10u32.to_be_bytes());
    non_neg(&mut b, dims.len() as u64);
    for (n, l) in dims {
        name(&mut b, n);
        non_neg(&mut b, *l);
    }
    b.extend_from_slice(&[0; 4]);
    non_neg(&mut b, 0);
    b.extend_from_slice(&11u32.to_be_bytes());
    non_neg(&mut b, vars.len() as u64);
    let mut begins = Vec::new();
    for v in vars {
        name(&mut b, v.name);
        non_neg(&mut b, v.dims.len() as u64);
        for d in &v.dims {
            non_neg(&mut b, *d as u64);
        }
        b.extend_from_slice(&12u32.to_be_bytes());
        non_neg(&mut b, v.attrs.len() as u64);
        for (k, t) in &v.attrs {
            name(&mut b, k);
            b.extend_from_slice(&2u32.to_be_bytes());
            name(&mut b, t);
        }
        b.extend_from_slice(&6u32.to_be_bytes());
        non_neg(&mut b, v.record_slab.unwrap_or(v.values.len()) as u64 * 8);
        begins.push(b.len());
        if version == 1 {
            b.extend_from_slice(&[0; 4]);
        } else {
            b.extend_from_slice(&[0; 8]);
        }
    }
    // Fixed-size variables back to back, then the records (of one record variable).
    for (v, at) in vars.iter().zip(&begins) {
        let begin = b.len() as u64;
        if version == 1 {
            b[*at..*at + 4].copy_from_slice(&(begin as u32).to_be_bytes());
        } else {
            b[*at..*at + 8].copy_from_slice(&begin.to_be_bytes());
        }
        for x in &v.values {
            b.extend_from_slice(&x.to_be_bytes());
        }
    }
    b
}

struct NcVar {
    name: &'static str,
    dims: Vec<usize>,
    attrs: Vec<(&'static str, &'static str)>,
    values: Vec<f64>,
    record_slab: Option<usize>,
}

fn read_nc(b: &[u8], hints: &Hints) -> gfmd::Result<gfmd_import::Measured> {
    gfmd_import::read_bytes(b, std::path::Path::new("t.nc"), hints)
}

/// A CDF-5 file: heights(y, x), 2 rows of 3 in nm (1 … 6), x 3 um long and y 1 um, the last
/// point masked.
fn netcdf_y_x_map() -> Vec<u8> {
    let axis = |name: &'static str, dim: usize, n: usize, len: &'static str| NcVar {
        name,
        dims: vec![dim],
        attrs: vec![("length", len), ("unit", "um")],
        values: (0..n).map(|k| k as f64).collect(),
        record_slab: None,
    };
    let heights = NcVar {
        name: "heights",
        dims: vec![1, 0],
        attrs: vec![("unit", "nm")],
        values: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        record_slab: None,
    };
    let mask = NcVar {
        name: "mask",
        dims: vec![1, 0],
        attrs: vec![],
        values: vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        record_slab: None,
    };
    let vars = [axis("x", 0, 3, "3"), axis("y", 1, 2, "1"), heights, mask];
    netcdf(5, 0, &[("x", 3), ("y", 2)], &vars)
}

/// A CDF-1 file: heights(x, y) as a record variable (x the record dimension), in nm, without
/// the physical size.
fn netcdf_record_map() -> Vec<u8> {
    let rec = NcVar {
        name: "heights",
        dims: vec![0, 1],
        attrs: vec![("unit", "nm")],
        values: vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0],
        record_slab: Some(2),
    };
    netcdf(1, 3, &[("x", 0), ("y", 2)], &[rec])
}

/// CDF-5, dimensions (y, x): rows of x, lengths and heights in metres.
#[test]
fn netcdf_y_x_maps_are_read_in_metres() {
    let m = read_nc(&netcdf_y_x_map(), &Hints::default()).unwrap();
    let c = &m.channels[0];
    assert_eq!((m.format, c.heights.dim(), c.unit.as_str()), ("nc", (2, 3), "m"));
    assert!(close(c.dx, 1e-6) && close(c.dy, 0.5e-6), "{} {}", c.dx, c.dy);
    assert!(close(c.heights[[0, 2]], 3e-9) && close(c.heights[[1, 0]], 4e-9));
}

/// A non-zero `mask` makes its point undefined.
#[test]
fn netcdf_masks_mark_undefined_points() {
    let m = read_nc(&netcdf_y_x_map(), &Hints::default()).unwrap();
    let h = &m.channels[0].heights;
    assert!(h[[1, 2]].is_nan());
    assert_eq!(h.iter().filter(|v| v.is_nan()).count(), 1);
}

/// A file without x:length is refused, naming it, unless a pixel size is given.
#[test]
fn netcdf_files_without_their_size_need_a_pixel_size() {
    let e = read_nc(&netcdf_record_map(), &Hints::default()).unwrap_err().to_string();
    assert!(e.contains("x:length"), "{e}");
}

/// CDF-1 record variables with dimensions (x, y): the first index is x.
#[test]
fn netcdf_record_variables_are_read() {
    let hints = Hints { pixel_size: Some(2.0), unit: Some("um".into()), ..Hints::default() };
    let m = read_nc(&netcdf_record_map(), &hints).unwrap();
    let c = &m.channels[0];
    assert_eq!((c.heights.dim(), c.dx, c.unit.as_str()), ((2, 3), 2e-6, "m"));
    assert!(close(c.heights[[0, 2]], 3e-9) && close(c.heights[[1, 0]], 4e-9));
}

/// A one-dimensional `heights` is refused as a line scan.
#[test]
fn netcdf_line_scans_are_refused() {
    let line = NcVar {
        name: "heights",
        dims: vec![0],
        attrs: vec![],
        values: vec![1.0, 2.0],
        record_slab: None,
    };
    let file = netcdf(2, 0, &[("x", 2)], &[line]);
    let e = read_nc(&file, &Hints::default()).unwrap_err().to_string();
    assert!(e.contains("line scan of 2 points"), "{e}");
}

/// NetCDF-4 (HDF5) is refused with the command that converts it.
#[test]
fn netcdf_4_files_are_refused_with_the_conversion() {
    let e = read_nc(b"\x89HDF\r\n\x1a\n\0\0\0\0", &Hints::default()).unwrap_err().to_string();
    assert!(e.contains("HDF5") && e.contains("nccopy -k classic"), "{e}");
}

fn read_mi(b: &[u8]) -> gfmd::Result<gfmd_import::Measured> {
    gfmd_import::read_bytes(b, std::path::Path::new("x.mi"), &Hints::default())
}

/// An MI image's header: 3 x 2 pixels over 3 x 1 um, bufferRange 2 nm, binary data.
const MI_HEAD: &str = "fileType      Image\nxPixels       3\nyPixels       2\nxLength       3e-6\n\
                       yLength       1e-6\nbufferLabel   Topography\nbufferRange   2\n\
                       bufferUnit    nm\ndata          BINARY\n";

/// The MI image: the header and six counts.
fn mi_image() -> Vec<u8> {
    let mut b = MI_HEAD.as_bytes().to_vec();
    for v in [1i16, 2, 3, 4, 5, 16384] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

/// Rows of xPixels points, the last row of the image first, count / 2^15 × bufferRange in
/// bufferUnit, in metres.
#[test]
fn mi_rows_are_read_last_first_in_metres() {
    let m = read_mi(&mi_image()).unwrap();
    let c = &m.channels[0];
    assert_eq!((c.name.as_str(), c.heights.dim(), c.unit.as_str()), ("Topography", (2, 3), "m"));
    assert!(close(c.dx, 1e-6) && close(c.dy, 0.5e-6));
    assert!(close(c.heights[[0, 2]], 1e-9) && close(c.heights[[1, 0]], 2.0 / 32768.0 * 1e-9));
}

/// An image one count short is refused as truncated.
#[test]
fn mi_truncated_images_are_refused() {
    let b = mi_image();
    let e = read_mi(&b[..b.len() - 2]).unwrap_err().to_string();
    assert!(e.contains("truncated"), "{e}");
}

/// ASCII data are refused, naming them.
#[test]
fn mi_ascii_data_are_refused() {
    let e = read_mi(MI_HEAD.replace("BINARY", "ASCII").as_bytes()).unwrap_err().to_string();
    assert!(e.contains("ASCII"), "{e}");
}

/// A spectroscopy file is refused, naming what it is.
#[test]
fn mi_spectroscopy_files_are_refused() {
    let e = read_mi(b"fileType      Spectroscopy\ndata          BINARY\n").unwrap_err().to_string();
    assert!(e.contains("spectroscopy"), "{e}");
}

fn read_nid(b: &[u8]) -> gfmd::Result<gfmd_import::Measured> {
    gfmd_import::read_bytes(b, std::path::Path::new("x.nid"), &Hints::default())
}

/// A NID file of two data sets: one over time (Dim0Unit s, 4 points a line), then a map of
/// 3 x 2 points over 3 x 1 um, 16-bit counts over Dim2Range 65536 nm from Dim2Min 100 nm.
fn nid_file() -> Vec<u8> {
    let set = |name: &str, d0: &str, points: u32| {
        format!(
            "[{name}]\r\nPoints={points}\r\nLines=2\r\nFrame=Scan forward\r\nDim0Unit={d0}\r\n\
             Dim0Range=3e-6\r\nDim1Unit=m\r\nDim1Range=1e-6\r\nDim2Name=Z\r\nDim2Unit=nm\r\n\
             Dim2Range=65536\r\nDim2Min=100\r\nSaveMode=Binary\r\nSaveBits=16\r\n\
             SaveSign=Unsigned\r\nSaveOrder=Intel\r\n\r\n"
        )
    };
    let head = format!(
        "[DataSet]\r\nGroupCount=1\r\nGr0-Count=2\r\nGr0-Ch0=DataSet-0:0\r\nGr0-Ch1=DataSet-0:1\r\n\r\n{}{}#!",
        set("DataSet-0:0", "s", 4),
        set("DataSet-0:1", "m", 3)
    );
    let mut b = head.into_bytes();
    for v in [9u16, 9, 9, 9, 9, 9, 9, 9, 1, 2, 3, 4, 5, 6] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

/// Lines of `Points`, the last line first, `Dim2Min + (count - lowest) / 2^bits · Dim2Range`,
/// in metres.
#[test]
fn nanosurf_lines_are_read_last_first_in_metres() {
    let m = read_nid(&nid_file()).unwrap();
    let c = &m.channels[0];
    assert_eq!(
        (c.name.as_str(), c.heights.dim(), c.unit.as_str()),
        ("Scan forward (Z)", (2, 3), "m")
    );
    assert!(close(c.dx, 1e-6) && close(c.dy, 0.5e-6));
    assert!(close(c.heights[[0, 0]], 104e-9) && close(c.heights[[1, 2]], 103e-9));
}

/// The data set without lateral lengths (over time) is passed over.
#[test]
fn nanosurf_sets_without_lateral_lengths_are_passed_over() {
    assert_eq!(read_nid(&nid_file()).unwrap().channels.len(), 1);
}

/// A file one byte short is refused as truncated.
#[test]
fn nanosurf_truncated_files_are_refused() {
    let b = nid_file();
    let e = read_nid(&b[..b.len() - 1]).unwrap_err().to_string();
    assert!(e.contains("truncated"), "{e}");
}

/// A file of only data sets without lateral lengths is refused.
#[test]
fn nanosurf_files_without_a_map_are_refused() {
    let only_time = String::from_utf8_lossy(&nid_file()).replace("Dim0Unit=m", "Dim0Unit=s");
    let e = read_nid(only_time.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("no 2-D map"), "{e}");
}

/// The manual's format table (docs/measured-surfaces.md, "Formats") is the registry's, row for
/// row, as `import-surface --formats` prints it. The coverage table of SurfaceTopography's
/// formats names only `--format` names of the registry (in code marks, in its last column), and
/// every one of them.
#[test]
fn the_manual_lists_the_formats_read() {
    let page = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/measured-surfaces.md"),
    )
    .unwrap();
    // The body rows of the first table after `heading`, cell by cell.
    let table = |heading: &str| -> Vec<Vec<String>> {
        let at = page.find(heading).unwrap_or_else(|| panic!("no {heading:?} in the manual"));
        page[at..]
            .lines()
            .skip_while(|l| !l.starts_with('|'))
            .take_while(|l| l.starts_with('|'))
            .skip(2)
            .map(|l| {
                let l = l.trim().trim_start_matches('|').trim_end_matches('|');
                l.split(" | ").map(|c| c.trim().to_string()).collect()
            })
            .collect()
    };
    let plain = |row: &[String]| row.iter().map(|c| c.replace('`', "")).collect::<Vec<_>>();
    let rows: Vec<Vec<String>> = table("\n## Formats\n").iter().map(|r| plain(r)).collect();
    let want: Vec<Vec<String>> = FORMATS
        .iter()
        .map(|f| {
            let ext = f.extensions.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(" ");
            vec![f.name.to_string(), ext, f.description.replace('`', "")]
        })
        .collect();
    assert_eq!(rows, want, "the manual's format table differs from import-surface --formats");

    let names: Vec<&str> = FORMATS.iter().map(|f| f.name).collect();
    let mut named = std::collections::BTreeSet::new();
    let coverage = table("\n## Coverage of SurfaceTopography's formats\n");
    assert!(coverage.len() >= 40, "{} rows", coverage.len());
    for row in &coverage {
        let here = row.last().unwrap();
        for code in here.split('`').skip(1).step_by(2) {
            assert!(names.contains(&code), "coverage table: `{code}` is not a --format name");
            named.insert(code);
        }
    }
    for n in names {
        assert!(named.contains(n), "coverage table: format {n} is not named");
    }
}
