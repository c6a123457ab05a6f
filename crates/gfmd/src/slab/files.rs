//! One `.npy` file, read and written by every rank at its own rows.
//!
//! A field shared by the ranks stays one float64 file in C order, as the other tools write it:
//! every rank reads its band of rows at its byte offset; to write, rank 0 makes the temporary
//! with the header at its full length, every rank writes its rows into it at their offset, and
//! after a barrier rank 0 moves it (and the sidecar beside it) into place, so that a failed or
//! interrupted job leaves nothing that looks like a result.

use super::Slab;
use crate::error::{Error, Result};
use crate::field::{check_shape, read_sidecar, Sidecar};
use crate::output::Commit;
use ndarray::Array2;
use std::fs::{File, OpenOptions};
use std::io::BufReader;
use std::ops::Range;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

/// This rank's rows of a float64 field and its sidecar. The file must be little-endian
/// float64 in C order (what the tools write); the sidecar must agree with its shape.
pub fn read_rows(path: &Path, slab: &Slab) -> Result<(Array2<f64>, Sidecar)> {
    let outcome = read_my_rows(path, slab.my_rows(), (slab.ny, slab.nx));
    slab.agree(outcome, "another rank could not read its rows of the input")
}

/// The shape (ny, nx) of a float64 `.npy` field, read from its header.
pub fn field_shape(path: &Path) -> Result<(usize, usize)> {
    let (header, _) = header_of(path)?;
    Ok((header.shape[0] as usize, header.shape[1] as usize))
}

fn header_of(path: &Path) -> Result<(crate::npy::Header, File)> {
    let file = File::open(path).map_err(|e| Error::io("cannot open", path, e))?;
    let total = file.metadata().map_err(|e| Error::io("cannot read", path, e))?.len();
    let header =
        crate::npy::read_header(&mut BufReader::new(&file), Some(total)).map_err(|e| e.at(path))?;
    let f64_le = header.dtype.kind == crate::npy::Kind::Float
        && header.dtype.size == 8
        && !header.dtype.big_endian;
    if !f64_le || header.fortran_order || header.shape.len() != 2 {
        return Err(Error::input_at(
            "a field shared by several ranks is read from a 2-D little-endian float64 .npy in C order \
             (as gen-surface and import-surface write it)",
            path,
        ));
    }
    Ok((header, file))
}

fn read_my_rows(
    path: &Path,
    rows: Range<usize>,
    shape: (usize, usize),
) -> Result<(Array2<f64>, Sidecar)> {
    let (header, file) = header_of(path)?;
    let (ny, nx) = (header.shape[0] as usize, header.shape[1] as usize);
    if (ny, nx) != shape {
        return Err(Error::input_at(
            format!("the field is {ny}x{nx}, the ranks were set up for {}x{}", shape.0, shape.1),
            path,
        ));
    }
    let meta = read_sidecar(path)?;
    check_shape(&meta, ny, nx, path)?;
    let mut bytes = vec![0u8; rows.len() * nx * 8];
    let offset = header.data_start + (rows.start * nx * 8) as u64;
    file.read_exact_at(&mut bytes, offset).map_err(|e| Error::io("cannot read", path, e))?;
    let values = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap_or_default()))
        .collect();
    let data = Array2::from_shape_vec((rows.len(), nx), values)
        .map_err(|e| Error::Failed(e.to_string()))?;
    Ok((data, meta))
}

/// The `.npy` header of a (ny, nx) little-endian float64 array in C order, padded as numpy and
/// ndarray-npy pad it: to a multiple of 64 bytes, ending in a newline.
pub fn npy_header(ny: usize, nx: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({ny}, {nx})}}");
    let total = (10 + dict.len() + 1).div_ceil(64) * 64;
    let mut h = b"\x93NUMPY\x01\x00".to_vec();
    h.extend_from_slice(&((total - 10) as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h.resize(total - 1, b' ');
    h.push(b'\n');
    h
}

/// Write this rank's `rows` (shape (my rows, nx)) of a field into `path`, and rank 0 its sidecar
/// `meta`, staged in rank 0's `commit` (moved into place by its `finish`). Every rank returns
/// when all have written; an error on any rank is an error on all.
pub fn stage_rows(
    slab: &Slab,
    commit: &mut Commit,
    path: &Path,
    rows: &[f64],
    meta: &Sidecar,
) -> Result<()> {
    let (ny, nx) = (slab.ny, slab.nx);
    let header = npy_header(ny, nx);
    // Rank 0 makes the temporary at full length; the others learn its name from its process id.
    let made = if slab.rank() == 0 {
        make_temporary(commit, path, &header, ny * nx)
    } else {
        Ok(PathBuf::new())
    };
    let made = slab.agree(made, "rank 0 could not create the output");
    let id = slab.comm().all_gather(&[f64::from(std::process::id())])[0] as u32;
    let tmp = made?;
    let tmp = if slab.rank() == 0 { tmp } else { crate::output::temporary_name(path, id) };
    let offset = header.len() as u64 + (slab.my_rows().start * nx * 8) as u64;
    let written = write_at(&tmp, rows, offset);
    slab.agree(written, "another rank could not write its rows")?;
    if slab.rank() == 0 {
        let mut meta = meta.clone();
        meta.ny = Some(ny);
        meta.nx = Some(nx);
        crate::field::stage_sidecar(commit, path, &meta)?;
    }
    Ok(())
}

fn make_temporary(
    commit: &mut Commit,
    path: &Path,
    header: &[u8],
    values: usize,
) -> Result<PathBuf> {
    let tmp = commit.stage_path(path)?;
    let file = OpenOptions::new()
        .write(true)
        .open(&tmp)
        .map_err(|e| Error::io("cannot write output", path, e))?;
    file.write_all_at(header, 0).map_err(|e| Error::io("cannot write output", path, e))?;
    file.set_len(header.len() as u64 + values as u64 * 8)
        .map_err(|e| Error::io("cannot write output", path, e))?;
    Ok(tmp)
}

fn write_at(tmp: &Path, rows: &[f64], offset: u64) -> Result<()> {
    let file = OpenOptions::new()
        .write(true)
        .open(tmp)
        .map_err(|e| Error::io("cannot write output", tmp, e))?;
    let bytes: Vec<u8> = rows.iter().flat_map(|v| v.to_le_bytes()).collect();
    file.write_all_at(&bytes, offset).map_err(|e| Error::io("cannot write output", tmp, e))?;
    file.sync_data().map_err(|e| Error::io("cannot write output", tmp, e))
}
