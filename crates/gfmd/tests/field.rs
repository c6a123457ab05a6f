//! The .npy readers under corruption: random byte flips, truncations, header edits and header
//! rewrites (keys twice or reordered, both quote styles, structured and odd `descr`, lying
//! header lengths) never panic or abort (a declared shape is checked against the bytes present
//! before allocating).

use gfmd::field::{read_array_f64, read_labels, write_field, Field, Sidecar};
use ndarray::Array2;
use rand::{Rng, SeedableRng};

#[test]
fn fuzz_npy_readers() {
    let dir = std::env::temp_dir().join(format!("gfmd-npy-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.npy");
    write_field(
        &good,
        &Field::new(Array2::from_shape_fn((6, 5), |(y, x)| (x * 7 + y) as f64), Sidecar::default()),
    )
    .unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let header_end = 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = String::from_utf8_lossy(&bytes[10..header_end]).into_owned();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let edits = ["(6, 5)", "'<f8'", "False"];
    let replacements = [
        "(1000000, 1000000)",
        "(18446744073709551615, 2)",
        "(0, 5)",
        "(5,)",
        "(2, 3, 5)",
        "(-1, 5)",
        "(6, 5, )",
        "'<f4'",
        "'<u4'",
        "'|u1'",
        "'<c16'",
        "'>f8'",
        "'<f999999999999999999999'",
        "True",
        "()",
        "(6 5)",
    ];
    let rewrites = header_rewrites();
    let path = dir.join("case.npy");
    let (mut ok, mut refused) = (0, 0);
    for case in 0..4800 {
        let mut b = bytes.clone();
        match case % 6 {
            0 => {
                for _ in 0..rng.random_range(1..4) {
                    let i = rng.random_range(0..b.len());
                    b[i] = rng.random();
                }
            }
            1 => b.truncate(rng.random_range(0..b.len())),
            2 => {
                let (from, to) = (
                    edits[rng.random_range(0..edits.len())],
                    replacements[rng.random_range(0..replacements.len())],
                );
                let mut h = header.replace(from, to);
                h = h.trim_end().to_string();
                while (10 + h.len() + 1) % 64 != 0 {
                    h.push(' ');
                }
                h.push('\n');
                let mut out = bytes[..8].to_vec();
                out.extend((h.len() as u16).to_le_bytes());
                out.extend(h.as_bytes());
                out.extend(&bytes[header_end..]);
                b = out;
            }
            3 => {
                let at = rng.random_range(8..12);
                b[at] = rng.random();
            }
            4 => {
                b = with_header(
                    &rewrites[rng.random_range(0..rewrites.len())],
                    &bytes[header_end..],
                )
            }
            _ => {
                // A lying header length: the dict stays, the length says otherwise.
                let len = rng.random_range(0..(bytes.len() as u16 + 200));
                b[8..10].copy_from_slice(&len.to_le_bytes());
            }
        }
        std::fs::write(&path, &b).unwrap();
        let r = std::panic::catch_unwind(|| {
            (read_array_f64(&path).is_ok(), read_labels(&path).is_ok())
        });
        let (f, _) = r.unwrap_or_else(|_| {
            panic!(
                "case {case}: a reader panicked on {:?}",
                String::from_utf8_lossy(&b[..b.len().min(128)])
            )
        });
        if f {
            ok += 1;
        } else {
            refused += 1;
        }
    }
    // Most corruptions are refused; flips in the data bytes read as other numbers.
    assert!(refused > 1000 && ok > 100, "ok {ok}, refused {refused}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Header dicts in the shapes a writer may produce or a hostile file may hold, all declaring a
/// 6 x 5 array (or a huge one where a duplicate key could hide it).
fn header_rewrites() -> Vec<String> {
    let keys = [("descr", "'<f8'"), ("fortran_order", "False"), ("shape", "(6, 5)")];
    let mut out = Vec::new();
    for order in [[0, 1, 2], [2, 1, 0], [1, 2, 0]] {
        for q in ['\'', '"'] {
            let items: Vec<String> = order
                .iter()
                .map(|&i| {
                    let (k, v) = keys[i];
                    let v = if q == '"' { v.replace('\'', "\"") } else { v.to_string() };
                    format!("{q}{k}{q}: {v}")
                })
                .collect();
            out.push(format!("{{{}, }}", items.join(", ")));
            out.push(format!("{{{}}}", items.join(", ")));
        }
    }
    for extra in [
        "'shape': (100000, 100000)",
        "'shape': (6, 5)",
        "'descr': '<f4'",
        "'fortran_order': True",
        "'other': 1",
    ] {
        out.push(format!("{{'descr': '<f8', 'fortran_order': False, 'shape': (6, 5), {extra}, }}"));
        out.push(format!("{{{extra}, 'descr': '<f8', 'fortran_order': False, 'shape': (6, 5), }}"));
    }
    for descr in [
        "[('a', '<f8')]",
        "[('a', '<f8'), ('b', '<i4')]",
        "'<U8'",
        "'|S8'",
        "'|b1'",
        "'<f2'",
        "'<i3'",
        "'f8'",
        "'=f8'",
        "'<f8",
        "<f8",
        "''",
        "'<f8\\'",
    ] {
        out.push(format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (6, 5), }}"));
    }
    for broken in [
        "{'descr': '<f8', 'fortran_order': False, 'shape': (6, 5), } trailing",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (6, 5)",
        "'descr': '<f8', 'fortran_order': False, 'shape': (6, 5)}",
        "{'descr': '<f8' 'fortran_order': False, 'shape': (6, 5)}",
        "{'descr': '<f8', 'fortran_order': false, 'shape': (6, 5)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (6L, 5L)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': [6, 5]}",
        "{}",
        "",
    ] {
        out.push(broken.to_string());
    }
    out
}

/// A version 1 .npy with this header dict, padded as numpy pads it, and these data bytes.
fn with_header(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.to_string();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    out.extend(data);
    out
}

#[test]
fn npy_header_rewrites_read_the_same_values_or_are_refused() {
    let dir = std::env::temp_dir().join(format!("gfmd-npy-rewrite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let values = Array2::from_shape_fn((6, 5), |(y, x)| (x * 7 + y) as f64);
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let path = dir.join("case.npy");
    let mut read = 0;
    for dict in header_rewrites() {
        std::fs::write(&path, with_header(&dict, &data)).unwrap();
        match read_array_f64(&path) {
            Ok(a) => {
                assert_eq!(a, values, "{dict}");
                read += 1;
            }
            Err(e) => {
                let msg = e.to_string();
                assert_eq!(msg.lines().count(), 1, "{dict}: {msg}");
            }
        }
    }
    // Every order of the three keys, in both quote styles, with and without a trailing comma;
    // 'f8', '=f8', and Python 2's 6L.
    assert_eq!(read, 12 + 3, "read {read}");
    let _ = std::fs::remove_dir_all(&dir);
}
