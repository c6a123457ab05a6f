//! Two-dimensional real FFT on a (ny, nx) row-major grid.
//!
//! Forward: a real-to-complex transform of every row (realfft), then complex transforms of every
//! column (rustfft). The half spectrum is kept row-major, (ny, nx/2+1), which is the layout every
//! tool here works in: no transposes are made. Columns are transformed in blocks of
//! [`COLUMN_BLOCK`] that are gathered into a contiguous buffer, transformed and scattered back,
//! so each cache line of the spectrum is touched once per pass. Rows and column blocks are spread
//! over the rayon pool; the result does not depend on the thread count.
//!
//! [`Convolver`] fuses forward transform, multiplication by a real kernel and inverse transform
//! (the kernel is applied while a column block is still in cache), which is the whole cost of
//! applying the elastic Green's function once.

use crate::slab::Slab;
use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Columns transformed together: 16 complex doubles are four cache lines per row.
pub const COLUMN_BLOCK: usize = 16;

/// Cached plans for one grid shape.
pub struct Fft2 {
    /// Rows of the real grid and of its half spectrum.
    pub ny: usize,
    /// Columns of the real grid (the length of each row transform).
    pub nx: usize,
    /// nx/2 + 1: the number of non-negative x wavenumbers kept.
    pub nkx: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    col_fwd: Arc<dyn Fft<f64>>,
    col_inv: Arc<dyn Fft<f64>>,
}

/// A pointer that rayon tasks may share because each task writes a disjoint set of columns.
#[derive(Clone, Copy)]
struct Columns(*mut Complex64);
unsafe impl Send for Columns {}
unsafe impl Sync for Columns {}

impl Columns {
    /// The pointer, read through a method so that a closure captures the whole (shareable)
    /// `Columns`, not its raw-pointer field.
    fn ptr(self) -> *mut Complex64 {
        self.0
    }
}

/// The plans made so far, one entry per grid shape (ny, nx).
type PlanCache = Mutex<HashMap<(usize, usize), Arc<Fft2>>>;

/// What [`Fft2::column_blocks`] does to one gathered block: (block, first column, width,
/// scratch) → its share of a sum.
type ColumnWork<'a> = dyn Fn(&mut [Complex64], usize, usize, &mut [Complex64]) -> f64 + Sync + 'a;

impl Fft2 {
    fn new(ny: usize, nx: usize) -> Self {
        let mut real = RealFftPlanner::<f64>::new();
        let mut cplx = FftPlanner::<f64>::new();
        Fft2 {
            ny,
            nx,
            nkx: nx / 2 + 1,
            r2c: real.plan_fft_forward(nx),
            c2r: real.plan_fft_inverse(nx),
            col_fwd: cplx.plan_fft_forward(ny),
            col_inv: cplx.plan_fft_inverse(ny),
        }
    }

    /// Plans for a shape, built once per process and shared.
    pub fn cached(ny: usize, nx: usize) -> Arc<Fft2> {
        static CACHE: OnceLock<PlanCache> = OnceLock::new();
        let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
        let mut map = cache.lock().unwrap_or_else(|p| p.into_inner());
        map.entry((ny, nx)).or_insert_with(|| Arc::new(Fft2::new(ny, nx))).clone()
    }

    /// Length of the half spectrum, ny · (nx/2 + 1) complex values, row-major.
    pub fn spectrum_len(&self) -> usize {
        self.ny * self.nkx
    }

    /// Weight of column `kx` in sums over the full spectrum: the columns that stand for a
    /// conjugate pair count twice.
    pub fn hermitian_weight(&self, kx: usize) -> f64 {
        if kx == 0 || (self.nx % 2 == 0 && kx == self.nx / 2) {
            1.0
        } else {
            2.0
        }
    }

    /// Row transforms of `rows` real rows of length nx (input may be shorter than ny rows: the
    /// remaining spectrum rows are zeroed, which is zero padding in y).
    fn rows_forward(&self, input: &[f64], row_len: usize, spec: &mut [Complex64]) {
        let rows_in = input.len() / row_len;
        let nkx = self.nkx;
        let (filled, rest) = spec.split_at_mut(rows_in * nkx);
        filled.par_chunks_mut(nkx).zip(input.par_chunks(row_len)).for_each_init(
            || (vec![0.0; self.nx], self.r2c.make_scratch_vec()),
            |(row, scratch), (out, inp)| {
                row[..row_len].copy_from_slice(inp);
                row[row_len..].fill(0.0);
                // Lengths are right by construction, so realfft cannot fail here.
                let _ = self.r2c.process_with_scratch(row, out, scratch);
            },
        );
        rest.par_iter_mut().for_each(|c| *c = Complex64::new(0.0, 0.0));
    }

    /// Inverse row transforms of the first `rows_out` spectrum rows into real rows, keeping the
    /// first `row_len` values of each and multiplying by `scale`.
    fn rows_inverse(&self, spec: &mut [Complex64], out: &mut [f64], row_len: usize, scale: f64) {
        let nkx = self.nkx;
        let even = self.nx % 2 == 0;
        let rows_out = out.len() / row_len;
        spec[..rows_out * nkx].par_chunks_mut(nkx).zip(out.par_chunks_mut(row_len)).for_each_init(
            || (vec![0.0; self.nx], self.c2r.make_scratch_vec()),
            |(row, scratch), (inp, o)| {
                clear_real_parts(inp, even);
                let _ = self.c2r.process_with_scratch(inp, row, scratch);
                for (d, s) in o.iter_mut().zip(row.iter()) {
                    *d = s * scale;
                }
            },
        );
    }

    /// Visit every block of columns: gather, call `work` on the gathered block (columns stored
    /// one after another, each of length ny, `first_column` and width given), scatter back.
    /// Returns the sum of what `work` returned, added in block order whatever the threads.
    fn column_blocks(&self, spec: &mut [Complex64], work: &ColumnWork<'_>) -> f64 {
        let (ny, nkx) = (self.ny, self.nkx);
        assert_eq!(spec.len(), ny * nkx);
        let base = Columns(spec.as_mut_ptr());
        let blocks = nkx.div_ceil(COLUMN_BLOCK);
        let scratch_len =
            self.col_fwd.get_inplace_scratch_len().max(self.col_inv.get_inplace_scratch_len());
        let parts: Vec<f64> = (0..blocks)
            .into_par_iter()
            .map_init(
                || {
                    (
                        vec![Complex64::new(0.0, 0.0); COLUMN_BLOCK * ny],
                        vec![Complex64::new(0.0, 0.0); scratch_len],
                    )
                },
                |(buf, scratch), b| {
                    let c0 = b * COLUMN_BLOCK;
                    let width = COLUMN_BLOCK.min(nkx - c0);
                    let buf = &mut buf[..width * ny];
                    // SAFETY: block b reads and writes only columns c0..c0+width of `spec`, which
                    // no other block touches, and `spec` outlives the parallel loop.
                    unsafe {
                        for y in 0..ny {
                            let row = base.ptr().add(y * nkx + c0);
                            for c in 0..width {
                                buf[c * ny + y] = *row.add(c);
                            }
                        }
                    }
                    let part = work(buf, c0, width, scratch);
                    unsafe {
                        for y in 0..ny {
                            let row = base.ptr().add(y * nkx + c0);
                            for c in 0..width {
                                *row.add(c) = buf[c * ny + y];
                            }
                        }
                    }
                    part
                },
            )
            .collect();
        parts.iter().sum()
    }

    /// Unnormalised forward transform: `spec[y * nkx + kx] = Σ f(x,y) e^{-2πi(kx x/nx + ky y/ny)}`.
    pub fn forward(&self, input: &[f64], spec: &mut [Complex64]) {
        assert_eq!(input.len(), self.ny * self.nx);
        self.rows_forward(input, self.nx, spec);
        let fwd = &self.col_fwd;
        self.column_blocks(spec, &|buf, _, _, scratch| {
            fwd.process_with_scratch(buf, scratch);
            0.0
        });
    }

    /// Inverse transform, normalised so that `inverse(forward(f)) = f`. `spec` is used as
    /// workspace and left undefined.
    pub fn inverse(&self, spec: &mut [Complex64], out: &mut [f64]) {
        assert_eq!(out.len(), self.ny * self.nx);
        let inv = &self.col_inv;
        self.column_blocks(spec, &|buf, _, _, scratch| {
            inv.process_with_scratch(buf, scratch);
            0.0
        });
        self.rows_inverse(spec, out, self.nx, 1.0 / (self.nx * self.ny) as f64);
    }
}

/// Mode number of index `i` on an axis of `n` points: 0, 1, …, n/2, −(n−1)/2, …, −1 (for even
/// n the Nyquist index n/2 is counted as +n/2).
pub fn signed_mode(i: usize, n: usize) -> i64 {
    if i <= n / 2 {
        i as i64
    } else {
        i as i64 - n as i64
    }
}

/// Applies a real, even kernel in Fourier space: `out = IFFT(kernel · FFT(input))`.
///
/// On a periodic grid the transform grid is the field's. For a free (non-periodic) boundary the
/// transform grid is twice the field in each direction (Hockney's zero padding): the field fills
/// the first ny rows and nx columns, the rest is zero, and only the physical part of the result
/// is kept, so no row transforms are spent on the padding.
pub struct Convolver {
    fft: Arc<Fft2>,
    /// Field shape (rows, columns); the transform grid may be larger.
    pub ny: usize,
    /// Columns of the field (its rows' length); a free boundary's transform grid has 2 nx.
    pub nx: usize,
    /// Kernel in column-block order: kernel_t[kx * ny_fft + y], with the 1/(nx ny) of the
    /// inverse transform folded in.
    kernel_t: Vec<f64>,
    spec: Vec<Complex64>,
    /// Over several ranks: the spectrum columns this rank transforms, and the exchange buffers.
    slab: Option<SlabColumns>,
}

/// The column half of a slab-decomposed convolver: `spec` holds this rank's rows of the half
/// spectrum; one all-to-all gathers every row of this rank's columns into `columns` (stored
/// column after column, the layout the column transforms take) and one more sends them back.
struct SlabColumns {
    slab: Arc<Slab>,
    /// This rank's columns c0..c1, all ny rows each: columns[(c − c0) · ny + y].
    columns: Vec<Complex64>,
    send: Vec<f64>,
    recv: Vec<f64>,
    /// Wall-clock seconds spent in the all-to-alls (packing and unpacking included).
    exchange_seconds: f64,
}

/// A second kernel made from a convolver's own one, K₂ = K · (by_column\[kx\] + by_row\[y\])
/// on its transform grid (y the row of the spectrum), applied by
/// [`Convolver::convolve_columns_reweighed`]: where K₂ is such a product (the elastic stiffness
/// E'|q|/2 = G̃ · (E'²/4)(q_x² + q_y²)), one spectrum and one kernel table serve both.
pub struct SeparableFactor {
    /// The term of spectrum column kx (0..=nx/2), e.g. (E'²/4) q_x².
    pub by_column: Vec<f64>,
    /// The term of spectrum row y (0..ny, y the row's signed mode number), e.g. (E'²/4) q_y².
    pub by_row: Vec<f64>,
}

/// What the column pass multiplies the spectrum by.
#[derive(Clone, Copy)]
enum Weight<'a> {
    /// Nothing yet (only the energy is taken).
    EnergyOnly,
    Kernel,
    Reweighed(&'a SeparableFactor),
}

impl Convolver {
    /// `kernel(kx_index, ky_signed_index)` on the transform grid of shape (ny_fft, nx_fft).
    pub fn new(
        ny: usize,
        nx: usize,
        ny_fft: usize,
        nx_fft: usize,
        kernel: impl Fn(usize, i64) -> f64 + Sync,
    ) -> Self {
        assert!(ny_fft >= ny && nx_fft >= nx);
        let fft = Fft2::cached(ny_fft, nx_fft);
        let norm = 1.0 / (ny_fft * nx_fft) as f64;
        let mut kernel_t = vec![0.0; fft.nkx * ny_fft];
        kernel_t.par_chunks_mut(ny_fft).enumerate().for_each(|(kx, col)| {
            for (y, k) in col.iter_mut().enumerate() {
                *k = kernel(kx, signed_mode(y, ny_fft)) * norm;
            }
        });
        let spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
        Convolver { fft, ny, nx, kernel_t, spec, slab: None }
    }

    /// A periodic convolver over the ranks of `slab`: this rank's rows of the field in and out,
    /// `kernel(kx_index, ky_signed_index)` on the whole grid. Each application costs two
    /// all-to-alls and no gather.
    pub fn on_slab(slab: Arc<Slab>, kernel: impl Fn(usize, i64) -> f64 + Sync) -> Self {
        let (ny, nx) = (slab.ny, slab.nx);
        let fft = Fft2::cached(ny, nx);
        let norm = 1.0 / (ny * nx) as f64;
        let (rows, cols) = (slab.my_rows(), slab.my_columns());
        let mut kernel_t = vec![0.0; cols.len() * ny];
        kernel_t.par_chunks_mut(ny).enumerate().for_each(|(c, col)| {
            for (y, k) in col.iter_mut().enumerate() {
                *k = kernel(cols.start + c, signed_mode(y, ny)) * norm;
            }
        });
        let values = 2 * (rows.len() * fft.nkx).max(cols.len() * ny);
        Convolver {
            spec: vec![Complex64::new(0.0, 0.0); rows.len() * fft.nkx],
            ny: rows.len(),
            nx,
            kernel_t,
            slab: Some(SlabColumns {
                columns: vec![Complex64::new(0.0, 0.0); cols.len() * ny],
                send: vec![0.0; values],
                recv: vec![0.0; values],
                exchange_seconds: 0.0,
                slab,
            }),
            fft,
        }
    }

    /// Seconds this rank has spent exchanging the spectrum with the others (0 in one process).
    pub fn exchange_seconds(&self) -> f64 {
        self.slab.as_ref().map_or(0.0, |s| s.exchange_seconds)
    }

    /// The ranks this convolver is shared by, if more than this process.
    pub fn slab(&self) -> Option<&Arc<Slab>> {
        self.slab.as_ref().map(|s| &s.slab)
    }

    /// The plans of the transform grid (the padded one for a free boundary).
    pub fn fft(&self) -> &Fft2 {
        &self.fft
    }

    /// `out = K * input` on the field's grid.
    pub fn apply(&mut self, input: &[f64], out: &mut [f64]) {
        assert_eq!(input.len(), self.ny * self.nx);
        assert_eq!(out.len(), self.ny * self.nx);
        self.fft.rows_forward(input, self.nx, &mut self.spec);
        self.convolve_columns();
        self.fft.rows_inverse(&mut self.spec, out, self.nx, 1.0);
    }

    /// `out = K * input`, and Σ input·out (from the spectrum).
    pub fn apply_energy(&mut self, input: &[f64], out: &mut [f64]) -> f64 {
        assert_eq!(input.len(), self.ny * self.nx);
        assert_eq!(out.len(), self.ny * self.nx);
        self.fft.rows_forward(input, self.nx, &mut self.spec);
        let energy = self.convolve_columns();
        self.fft.rows_inverse(&mut self.spec, out, self.nx, 1.0);
        energy
    }

    /// The first third of an application, for callers that make the input as it is
    /// transformed: `fill(y, aux_row, input_row)` writes row y of the input (and may update
    /// row y of `aux`, a field of the same shape). Returns what the calls returned, in row order.
    pub fn forward_rows<R: Send>(
        &mut self,
        aux: &mut [f64],
        fill: impl Fn(usize, &mut [f64], &mut [f64]) -> R + Sync,
    ) -> Vec<R> {
        assert_eq!(aux.len(), self.ny * self.nx);
        let nx = self.nx;
        self.forward_rows_with(aux.par_chunks_mut(nx), fill)
    }

    /// `forward_rows` with any per-row items beside the input (e.g. rows of two fields zipped):
    /// `fill(y, item_y, input_row)`; `items` must yield one item per row.
    pub fn forward_rows_with<I: Send, R: Send>(
        &mut self,
        items: impl IndexedParallelIterator<Item = I>,
        fill: impl Fn(usize, I, &mut [f64]) -> R + Sync,
    ) -> Vec<R> {
        let (nx, fft) = (self.nx, &self.fft);
        assert_eq!(items.len(), self.ny);
        let (filled, rest) = self.spec.split_at_mut(self.ny * fft.nkx);
        let out = filled
            .par_chunks_mut(fft.nkx)
            .zip(items)
            .enumerate()
            .map_init(
                || (vec![0.0; fft.nx], fft.r2c.make_scratch_vec()),
                |(row, scratch), (y, (spec_row, item))| {
                    let result = fill(y, item, &mut row[..nx]);
                    row[nx..].fill(0.0);
                    let _ = fft.r2c.process_with_scratch(row, spec_row, scratch);
                    result
                },
            )
            .collect();
        rest.par_iter_mut().for_each(|c| *c = Complex64::new(0.0, 0.0));
        out
    }

    /// The middle third: column transforms and the kernel. Returns Σ f·(K*f) for the input f,
    /// taken from the spectrum while it is in cache (Parseval: Σ_q K̃ |f̃|² / (ny nx) on the
    /// transform grid; with zero padding f vanishes where the kept output ends, so the sum is
    /// the same).
    pub fn convolve_columns(&mut self) -> f64 {
        self.convolve_columns_by(Weight::Kernel)
    }

    /// `convolve_columns` with the kernel K · `factor` instead of K (the factor's tables must
    /// span this convolver's transform grid).
    pub fn convolve_columns_reweighed(&mut self, factor: &SeparableFactor) -> f64 {
        assert!(factor.by_column.len() >= self.fft.nkx && factor.by_row.len() >= self.fft.ny);
        self.convolve_columns_by(Weight::Reweighed(factor))
    }

    fn convolve_columns_by(&mut self, weight: Weight) -> f64 {
        let (fft, kernel_t, k0) = (&self.fft, &self.kernel_t, self.kernel_first_column());
        column_pass(fft, &mut self.spec, self.slab.as_mut(), &|buf, c0, width, scratch| {
            fft.col_fwd.process_with_scratch(buf, scratch);
            let energy = weigh_columns(fft, kernel_t, k0, buf, c0, width, weight);
            fft.col_inv.process_with_scratch(buf, scratch);
            energy
        })
    }

    /// The spectrum column that `kernel_t` starts at: this rank's first on a slab.
    fn kernel_first_column(&self) -> usize {
        self.slab.as_ref().map_or(0, |s| s.slab.my_columns().start)
    }

    /// The middle third split in two, for callers that need Σ f·(K*f) before they know whether
    /// they want K*f at all: the column transforms and the energy (no kernel applied yet) ...
    pub fn forward_columns_energy(&mut self) -> f64 {
        let (fft, kernel_t, k0) = (&self.fft, &self.kernel_t, self.kernel_first_column());
        column_pass(fft, &mut self.spec, self.slab.as_mut(), &|buf, c0, width, scratch| {
            fft.col_fwd.process_with_scratch(buf, scratch);
            weigh_columns(fft, kernel_t, k0, buf, c0, width, Weight::EnergyOnly)
        })
    }

    /// ... and, after `forward_columns_energy`, the kernel and the inverse column transforms,
    /// so that `inverse_rows` gives K*f as after `convolve_columns`.
    pub fn finish_columns(&mut self) {
        let (fft, kernel_t, k0) = (&self.fft, &self.kernel_t, self.kernel_first_column());
        column_pass(fft, &mut self.spec, self.slab.as_mut(), &|buf, c0, width, scratch| {
            weigh_columns(fft, kernel_t, k0, buf, c0, width, Weight::Kernel);
            fft.col_inv.process_with_scratch(buf, scratch);
            0.0
        });
    }

    /// The last third into a field of the input's shape.
    pub fn inverse_into(&mut self, out: &mut [f64]) {
        assert_eq!(out.len(), self.ny * self.nx);
        self.fft.rows_inverse(&mut self.spec, out, self.nx, 1.0);
    }

    /// The last third, for callers that use the result as it appears: `take(y, a_row, b_row,
    /// result_row)` gets row y of K*f and rows y of two fields it may update. Returns what the
    /// calls returned, in row order.
    pub fn inverse_rows<R: Send>(
        &mut self,
        a: &mut [f64],
        b: &mut [f64],
        take: impl Fn(usize, &mut [f64], &mut [f64], &[f64]) -> R + Sync,
    ) -> Vec<R> {
        let nx = self.nx;
        assert_eq!(a.len(), self.ny * nx);
        assert_eq!(b.len(), self.ny * nx);
        self.inverse_rows_with(
            a.par_chunks_mut(nx).zip(b.par_chunks_mut(nx)),
            |y, (a_row, b_row), row| take(y, a_row, b_row, row),
        )
    }

    /// `inverse_rows` with any per-row items: `take(y, item_y, result_row)`; `items` must yield
    /// one item per row.
    pub fn inverse_rows_with<I: Send, R: Send>(
        &mut self,
        items: impl IndexedParallelIterator<Item = I>,
        take: impl Fn(usize, I, &[f64]) -> R + Sync,
    ) -> Vec<R> {
        let (nx, fft) = (self.nx, &self.fft);
        assert_eq!(items.len(), self.ny);
        let (nkx, even) = (fft.nkx, fft.nx % 2 == 0);
        self.spec[..self.ny * nkx]
            .par_chunks_mut(nkx)
            .zip(items)
            .enumerate()
            .map_init(
                || (vec![0.0; fft.nx], fft.c2r.make_scratch_vec()),
                |(row, scratch), (y, (spec_row, item))| {
                    clear_real_parts(spec_row, even);
                    let _ = fft.c2r.process_with_scratch(spec_row, row, scratch);
                    take(y, item, &row[..nx])
                },
            )
            .collect()
    }
}

/// The column pass of an application: over the whole spectrum in one process, or, on a slab,
/// over this rank's columns between the two all-to-alls; `work`'s sums are added in column
/// order and then over the ranks in rank order.
fn column_pass(
    fft: &Fft2,
    spec: &mut [Complex64],
    slab: Option<&mut SlabColumns>,
    work: &ColumnWork<'_>,
) -> f64 {
    let Some(s) = slab else {
        return fft.column_blocks(spec, work);
    };
    let clock = std::time::Instant::now();
    s.rows_to_columns(spec);
    s.exchange_seconds += clock.elapsed().as_secs_f64();
    let ny = fft.ny;
    let c0 = s.slab.my_columns().start;
    let scratch_len =
        fft.col_fwd.get_inplace_scratch_len().max(fft.col_inv.get_inplace_scratch_len());
    let parts: Vec<f64> = s
        .columns
        .par_chunks_mut(COLUMN_BLOCK * ny)
        .enumerate()
        .map_init(
            || vec![Complex64::new(0.0, 0.0); scratch_len],
            |scratch, (b, buf)| work(buf, c0 + b * COLUMN_BLOCK, buf.len() / ny, scratch),
        )
        .collect();
    let clock = std::time::Instant::now();
    s.columns_to_rows(spec);
    s.exchange_seconds += clock.elapsed().as_secs_f64();
    s.slab.gather_column_blocks(&parts).iter().sum()
}

impl SlabColumns {
    /// This rank's rows of every column → every row of this rank's columns. The send buffer
    /// holds column after column (rank d's columns are the d-th stretch of it), each column
    /// this rank's rows as (re, im); the receive buffer rank after rank, each its rows of every
    /// column of this rank.
    fn rows_to_columns(&mut self, spec: &[Complex64]) {
        let slab = &self.slab;
        let (me, ny, nkx) = (slab.rank(), slab.ny, slab.nx / 2 + 1);
        let rows = slab.my_rows().len();
        let sent = 2 * nkx * rows;
        // A block of COLUMN_BLOCK columns at a time, so that each row's stretch of the block is
        // read whole (four cache lines) rather than one value per line.
        self.send[..sent].par_chunks_mut(2 * rows * COLUMN_BLOCK).enumerate().for_each(
            |(b, block)| {
                let c0 = b * COLUMN_BLOCK;
                let width = block.len() / (2 * rows);
                for y in 0..rows {
                    let row = &spec[y * nkx + c0..][..width];
                    for (k, z) in row.iter().enumerate() {
                        let at = 2 * (k * rows + y);
                        block[at] = z.re;
                        block[at + 1] = z.im;
                    }
                }
            },
        );
        let send_counts: Vec<usize> = slab.columns.iter().map(|c| 2 * c.len() * rows).collect();
        let mine = slab.columns[me].len();
        let recv_counts: Vec<usize> = slab.rows.iter().map(|r| 2 * mine * r.len()).collect();
        debug_assert_eq!(sent, send_counts.iter().sum::<usize>());
        self.exchange(&send_counts, &recv_counts);
        let slab = &self.slab;
        let recv = &self.recv;
        let starts = offsets(&recv_counts);
        self.columns.par_chunks_mut(ny).enumerate().for_each(|(c, column)| {
            for (from, at) in slab.rows.iter().zip(&starts) {
                let part = &recv[at + 2 * c * from.len()..][..2 * from.len()];
                for (z, v) in column[from.clone()].iter_mut().zip(part.chunks_exact(2)) {
                    *z = Complex64::new(v[0], v[1]);
                }
            }
        });
    }

    /// Every row of this rank's columns → this rank's rows of every column (the inverse of
    /// `rows_to_columns`).
    fn columns_to_rows(&mut self, spec: &mut [Complex64]) {
        let slab = &self.slab;
        let (me, ny, nkx) = (slab.rank(), slab.ny, slab.nx / 2 + 1);
        let mine = slab.columns[me].len();
        let send_counts: Vec<usize> = slab.rows.iter().map(|r| 2 * mine * r.len()).collect();
        let columns = &self.columns;
        let mut rest = &mut self.send[..];
        for to in &slab.rows {
            let (part, tail) = rest.split_at_mut(2 * mine * to.len());
            part.par_chunks_mut(2 * to.len().max(1)).enumerate().for_each(|(c, v)| {
                for (z, v) in columns[c * ny..][to.clone()].iter().zip(v.chunks_exact_mut(2)) {
                    v[0] = z.re;
                    v[1] = z.im;
                }
            });
            rest = tail;
        }
        let rows = slab.my_rows().len();
        let recv_counts: Vec<usize> = slab.columns.iter().map(|c| 2 * c.len() * rows).collect();
        self.exchange(&send_counts, &recv_counts);
        // Rank s's part holds its columns one after another, each this rank's rows: together,
        // every column in order, as `rows_to_columns` sent them. They are unpacked COLUMN_BLOCK
        // rows at a time, so that each column's stretch of them is read whole.
        let recv = &self.recv;
        spec[..rows * nkx].par_chunks_mut(nkx * COLUMN_BLOCK).enumerate().for_each(|(b, band)| {
            let y0 = b * COLUMN_BLOCK;
            let height = band.len() / nkx;
            for c in 0..nkx {
                let column = &recv[2 * (c * rows + y0)..][..2 * height];
                for (dy, v) in column.chunks_exact(2).enumerate() {
                    band[dy * nkx + c] = Complex64::new(v[0], v[1]);
                }
            }
        });
    }

    /// The all-to-all itself: the first Σ send_counts values of `send` out, Σ recv_counts
    /// values into `recv`.
    fn exchange(&mut self, send_counts: &[usize], recv_counts: &[usize]) {
        let (sent, total): (usize, usize) = (send_counts.iter().sum(), recv_counts.iter().sum());
        self.slab.comm().all_to_all(
            &self.send[..sent],
            send_counts,
            &mut self.recv[..total],
            recv_counts,
        );
    }
}

/// Where each part starts in a buffer of parts of these lengths.
fn offsets(counts: &[usize]) -> Vec<usize> {
    counts
        .iter()
        .scan(0, |at, n| {
            let start = *at;
            *at += n;
            Some(start)
        })
        .collect()
}

/// Σ K |f̃|² over a block of `width` transformed columns from column c0 (with the weights of
/// the columns a half spectrum stands for; K the kernel `weight` applies, or the convolver's
/// own where it applies none), and the block multiplied by that kernel. `kernel_t` holds the
/// columns from `k0` on.
fn weigh_columns(
    fft: &Fft2,
    kernel_t: &[f64],
    k0: usize,
    buf: &mut [Complex64],
    c0: usize,
    width: usize,
    weight: Weight,
) -> f64 {
    let ny = fft.ny;
    let mut energy = 0.0;
    for c in 0..width {
        let column = &mut buf[c * ny..(c + 1) * ny];
        let k = &kernel_t[(c0 + c - k0) * ny..(c0 + c - k0 + 1) * ny];
        let mut column_energy = 0.0;
        match weight {
            Weight::EnergyOnly => {
                for (z, kv) in column.iter().zip(k) {
                    column_energy += kv * z.norm_sqr();
                }
            }
            Weight::Kernel => {
                for (z, kv) in column.iter_mut().zip(k) {
                    column_energy += kv * z.norm_sqr();
                    *z *= *kv;
                }
            }
            Weight::Reweighed(f) => {
                let a = f.by_column[c0 + c];
                for ((z, kv), b) in column.iter_mut().zip(k).zip(&f.by_row) {
                    let kv = kv * (a + b);
                    column_energy += kv * z.norm_sqr();
                    *z *= kv;
                }
            }
        }
        energy += fft.hermitian_weight(c0 + c) * column_energy;
    }
    energy
}

/// The imaginary parts of the kx = 0 (and Nyquist) terms are round-off of a real field; c2r
/// requires them to be exactly zero.
fn clear_real_parts(spec_row: &mut [Complex64], even: bool) {
    spec_row[0].im = 0.0;
    if even {
        let last = spec_row.len() - 1;
        spec_row[last].im = 0.0;
    }
}
