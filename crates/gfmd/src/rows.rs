//! Fields read one row at a time, for the tools that sweep over rows (`hk-label`,
//! `cluster-stats`) and so never need a whole field in memory.
//!
//! A regular file of little-endian float64 (or uint32) in C order, what the tools write, is
//! streamed: one row of bytes and one row of values are held, and the sweep can be run again
//! from the first row ([`Rows::rewind`]). Anything else (standard input, a pipe, another dtype,
//! Fortran order) is read whole, converted as [`crate::npy`] converts it, and handed out row by
//! row from memory.

use crate::error::{Error, Result};
use crate::npy::{Header, Kind};
use ndarray::Array2;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// A value a row can hold, with the `.npy` type that is streamed for it.
pub trait RowValue: Copy + Default {
    /// The kind of the streamed dtype.
    const KIND: Kind;
    /// Bytes per value of the streamed dtype.
    const SIZE: usize;
    /// The value of `Self::SIZE` little-endian bytes.
    fn from_le(bytes: &[u8]) -> Self;
}

impl RowValue for f64 {
    const KIND: Kind = Kind::Float;
    const SIZE: usize = 8;
    fn from_le(b: &[u8]) -> Self {
        f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
    }
}

impl RowValue for u32 {
    const KIND: Kind = Kind::Unsigned;
    const SIZE: usize = 4;
    fn from_le(b: &[u8]) -> Self {
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

/// Where the rows come from.
enum Source<T> {
    /// A regular file, read row by row: (reader, offset of the data, bytes of one row, values of
    /// one row).
    File { reader: BufReader<File>, start: u64, bytes: Vec<u8>, row: Vec<T> },
    /// The whole array, row-major.
    Memory(Array2<T>),
}

/// The rows of a 2D field, first to last, as many times over as [`Rows::rewind`] asks.
///
/// Memory: a streamed file holds one row of bytes and one row of values, `nx · (SIZE + size of
/// T)` bytes, plus a 1 MiB read buffer; an array read whole holds all of it.
pub struct Rows<T> {
    source: Source<T>,
    nx: usize,
    ny: usize,
    /// The row [`Rows::next_row`] gives next.
    next: usize,
    path: PathBuf,
}

/// The read buffer of a streamed file.
const BUFFER: usize = 1 << 20;

impl<T: RowValue> Rows<T> {
    /// The rows of an array in memory (any layout; copied to row-major if it is not).
    pub fn in_memory(a: Array2<T>, path: &Path) -> Self {
        let a = if a.is_standard_layout() { a } else { a.as_standard_layout().into_owned() };
        let (ny, nx) = a.dim();
        Rows { source: Source::Memory(a), nx, ny, next: 0, path: path.to_path_buf() }
    }

    /// Whether a file of this header is streamed: little-endian values of type T in C order,
    /// with two axes.
    pub(crate) fn streams(header: &Header) -> bool {
        let d = header.dtype;
        d.kind == T::KIND
            && d.size == T::SIZE
            && !d.big_endian
            && !header.fortran_order
            && header.shape.len() == 2
            && header.shape.iter().all(|n| usize::try_from(*n).is_ok())
    }

    /// Stream the data of `file` as `header` (one that [`Rows::streams`]) describes.
    pub(crate) fn streamed(file: File, header: &Header, path: &Path) -> Result<Self> {
        let (ny, nx) = (header.shape[0] as usize, header.shape[1] as usize);
        let source = Source::File {
            reader: BufReader::with_capacity(BUFFER, file),
            start: header.data_start,
            bytes: vec![0; nx * T::SIZE],
            row: vec![T::default(); nx],
        };
        let mut rows = Rows { source, nx, ny, next: 0, path: path.to_path_buf() };
        rows.rewind()?;
        Ok(rows)
    }

    /// Nodes along x (values in a row).
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Rows (nodes along y).
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Whether the rows are read from the file as they are asked for (not held in memory).
    pub fn is_streamed(&self) -> bool {
        matches!(self.source, Source::File { .. })
    }

    /// The next row; an error past the last one or when the file cannot be read.
    pub fn next_row(&mut self) -> Result<&[T]> {
        let y = self.next;
        if y >= self.ny {
            return Err(Error::Failed(format!(
                "row {y} of {} asked for ({})",
                self.ny,
                self.path.display()
            )));
        }
        self.next += 1;
        match &mut self.source {
            Source::Memory(a) => {
                let all = a.as_slice().expect("row-major");
                Ok(&all[y * self.nx..(y + 1) * self.nx])
            }
            Source::File { reader, bytes, row, .. } => {
                reader.read_exact(bytes).map_err(|e| Error::io("cannot read", &self.path, e))?;
                for (v, b) in row.iter_mut().zip(bytes.chunks_exact(T::SIZE)) {
                    *v = T::from_le(b);
                }
                Ok(row)
            }
        }
    }

    /// Start again from the first row.
    pub fn rewind(&mut self) -> Result<()> {
        self.next = 0;
        if let Source::File { reader, start, .. } = &mut self.source {
            reader
                .seek(SeekFrom::Start(*start))
                .map_err(|e| Error::io("cannot read", &self.path, e))?;
        }
        Ok(())
    }
}
