//! The .npy readers under corruption: random byte flips, truncations and header edits never
//! panic or abort (a declared shape is checked against the bytes present before allocating).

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
    let path = dir.join("case.npy");
    let (mut ok, mut refused) = (0, 0);
    for case in 0..3000 {
        let mut b = bytes.clone();
        match case % 4 {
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
            _ => {
                let at = rng.random_range(8..12);
                b[at] = rng.random();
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
