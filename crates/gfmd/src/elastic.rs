//! The elastic solid in Fourier space: Green's function (pressure → displacement), its
//! inverse, the stiffness (displacement → pressure), for periodic and free boundaries.
//!
//! The solid ([`Solid`]) is its effective modulus E' with a kernel ([`Kernel`]): the continuum
//! half-space (the default), the semi-infinite simple-cubic lattice of the paper's sheet
//! ([`lattice`]), or a continuum layer of finite thickness on a rigid base ([`layer`]).
//!
//! Periodic: ũ(q) = G(q) p̃(q) for q ≠ 0, G = 2/(|q| E') for the half-space; the q = 0 mode
//! (rigid shift) is left out for every kernel, so a displacement computed here has zero mean.
//!
//! Free (non-periodic): the real-space Boussinesq response u(r) = p/(π E' r) integrated exactly
//! over each square pixel of uniform pressure, on a grid doubled in both directions and
//! transformed once (Hockney's zero padding), so that no periodic image interacts.

use crate::fft::{signed_mode, Convolver, Fft2, SeparableFactor};
use crate::slab::Slab;
use rayon::prelude::*;
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

pub use crate::grid::Grid;

pub mod lattice;
pub mod layer;

/// E' in lattice units, the default `--modulus`: Lamé λ = μ = 1 give E = 5/2 and ν = 1/4, so
/// E' = E/(1 − ν²) = 8/3.
pub const LATTICE_MODULUS: f64 = 8.0 / 3.0;

/// ν of the lattice (λ = μ): the default Poisson's ratio of a layer.
pub const LATTICE_POISSON: f64 = 0.25;

/// What lies under the surface: how a pressure mode e^{iq·r} displaces it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kernel {
    /// The continuum half-space, G(q) = 2/(E'|q|) (`--kernel continuum`, the default).
    Continuum,
    /// The semi-infinite simple-cubic lattice with nearest- and next-nearest-neighbour central
    /// springs of equal stiffness (λ = μ, ν = 1/4), its (001) face frictionless, atoms
    /// `spacing` apart (`--kernel lattice`: the grid's spacing); see [`lattice`].
    Lattice {
        /// The lattice constant a, in the grid's length unit.
        spacing: f64,
    },
    /// A continuum layer of thickness T bonded to a rigid base, its top frictionless
    /// (`--thickness`, `--poisson`); see [`layer`].
    Layer {
        /// T, in the grid's length unit; positive and finite.
        thickness: f64,
        /// Poisson's ratio ν of the layer, in (−1, 1/2].
        poisson: f64,
    },
}

impl Kernel {
    /// The layer's thickness, summary.csv's `thickness`; None for the other kernels.
    pub fn thickness(&self) -> Option<f64> {
        match self {
            Kernel::Layer { thickness, .. } => Some(*thickness),
            _ => None,
        }
    }

    /// The name `--kernel` takes and `summary.csv` records: `continuum`, `lattice`, `layer`.
    pub fn name(&self) -> &'static str {
        match self {
            Kernel::Continuum => "continuum",
            Kernel::Lattice { .. } => "lattice",
            Kernel::Layer { .. } => "layer",
        }
    }
}

/// The elastic solid: effective modulus E' = E/(1 − ν²) and kernel, one value that every
/// layer of a solve passes on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solid {
    /// E', in the unit of the pressure.
    pub modulus: f64,
    /// How the solid responds per mode.
    pub kernel: Kernel,
}

impl Solid {
    /// The continuum half-space of effective modulus E'.
    pub fn half_space(modulus: f64) -> Solid {
        Solid { modulus, kernel: Kernel::Continuum }
    }

    /// The solid that gfmd-relax's options (and `gfmd.relax`'s keywords) name: `kernel`
    /// "continuum" (default) or "lattice" (of the grid's spacing `dx`), or a layer of
    /// `thickness` with Poisson's ratio `poisson` (default [`LATTICE_POISSON`]); refuses an
    /// unknown kernel and combinations that name two solids. [`Solid::check`] refuses a solid
    /// the grid cannot take.
    pub fn from_options(
        modulus: f64,
        kernel: Option<&str>,
        thickness: Option<f64>,
        poisson: Option<f64>,
        dx: f64,
    ) -> crate::Result<Solid> {
        let lattice = match kernel {
            None | Some("continuum") => false,
            Some("lattice") => true,
            Some(other) => {
                return Err(crate::Error::input(format!(
                    "--kernel: unknown kernel '{other}' (known: continuum, lattice)"
                )))
            }
        };
        let kernel =
            match (lattice, thickness, poisson) {
                (true, Some(_), _) => return Err(crate::Error::input(
                    "--thickness is a continuum layer: it does not combine with --kernel lattice",
                )),
                (_, None, Some(_)) => {
                    return Err(crate::Error::input(
                        "--poisson is the --thickness layer's: give --thickness too",
                    ))
                }
                (_, Some(thickness), poisson) => {
                    Kernel::Layer { thickness, poisson: poisson.unwrap_or(LATTICE_POISSON) }
                }
                (true, None, None) => Kernel::Lattice { spacing: dx },
                (false, None, None) => Kernel::Continuum,
            };
        Ok(Solid { modulus, kernel })
    }

    /// Refuse a solid that is not one, or one this grid cannot take: a modulus that is not
    /// positive and finite, a layer whose thickness is not from 1e-100 to 1e100 or whose
    /// Poisson's ratio is outside (−1, 1/2], a lattice spacing that is not positive and finite;
    /// and a lattice or layer on a free boundary (their kernels are periodic tables only), a
    /// lattice on pixels that are not square (one atom a node).
    pub fn check(&self, grid: Grid) -> crate::error::Result<()> {
        use crate::error::Error;
        if !(self.modulus > 0.0 && self.modulus.is_finite()) {
            return Err(Error::input(format!(
                "the modulus must be positive and finite, got {}",
                self.modulus
            )));
        }
        match self.kernel {
            Kernel::Continuum => return Ok(()),
            // A layer 1e-300 thick makes a stiffness near the top of the floats and a
            // compliance near its bottom, and the solve stalls at round-off; the bounds leave
            // 200 decades to either side, as the hardness's and the heights' 1e100 do.
            Kernel::Layer { thickness, .. } if !(1e-100..=1e100).contains(&thickness) => {
                return Err(Error::input(format!(
                    "the thickness must be positive and finite (from 1e-100 to 1e100), got {thickness}"
                )))
            }
            Kernel::Layer { poisson, .. } if !(poisson > -1.0 && poisson <= 0.5) => {
                return Err(Error::input(format!(
                    "Poisson's ratio must be in (-1, 0.5], got {poisson}"
                )))
            }
            Kernel::Lattice { spacing } if !(spacing > 0.0 && spacing.is_finite()) => {
                return Err(Error::input(format!(
                    "the lattice spacing must be positive and finite, got {spacing}"
                )))
            }
            Kernel::Lattice { .. } if grid.dx != grid.dy => {
                return Err(Error::input(format!(
                    "--kernel lattice puts one atom on each node and needs square pixels, got dx = {} and dy = {}",
                    grid.dx, grid.dy
                )))
            }
            _ => {}
        }
        if !grid.periodic {
            return Err(Error::input(format!(
                "the {} kernel is solved on periodic grids only: give --boundary periodic, or the continuum half-space",
                self.kernel.name()
            )));
        }
        Ok(())
    }
}

/// The solid's response at every mode of one periodic grid: its compliance G(q) and stiffness
/// K(q) = 1/G(q), both zero at q = 0 (the rigid mode).
#[derive(Clone)]
struct Modes {
    grid: Grid,
    solid: Solid,
    /// The lattice's g(θ) at every mode of the grid (`Kernel::Lattice` only).
    table: Option<Arc<lattice::Table>>,
}

impl Modes {
    fn of(grid: Grid, solid: Solid) -> Modes {
        let table = match solid.kernel {
            Kernel::Lattice { spacing } => {
                Some(lattice::table(grid.nx, grid.ny, spacing / grid.dx, spacing / grid.dy))
            }
            _ => None,
        };
        Modes { grid, solid, table }
    }

    /// G at mode (kx, ky) (signed indices on this grid).
    fn green(&self, kx: i64, ky: i64) -> f64 {
        let (grid, e) = (self.grid, self.solid.modulus);
        let q = grid.q_abs(kx.unsigned_abs() as usize, ky, grid.nx, grid.ny);
        if q == 0.0 {
            return 0.0;
        }
        match (self.solid.kernel, &self.table) {
            (Kernel::Lattice { spacing }, Some(t)) => LATTICE_MODULUS * spacing / e * t.at(kx, ky),
            (Kernel::Layer { thickness, poisson }, _) => {
                2.0 / (e * q) / layer::stiffness_ratio(q * thickness, poisson)
            }
            _ => 2.0 / (e * q),
        }
    }

    /// K at mode (kx, ky) (signed indices on this grid).
    fn stiffness(&self, kx: i64, ky: i64) -> f64 {
        let (grid, e) = (self.grid, self.solid.modulus);
        let q = grid.q_abs(kx.unsigned_abs() as usize, ky, grid.nx, grid.ny);
        match self.solid.kernel {
            Kernel::Continuum => 0.5 * e * q,
            Kernel::Layer { thickness, poisson } if q > 0.0 => {
                0.5 * e * q * layer::stiffness_ratio(q * thickness, poisson)
            }
            Kernel::Lattice { .. } if q > 0.0 => 1.0 / self.green(kx, ky),
            _ => 0.0,
        }
    }

    /// The smallest non-zero and the largest stiffness over the grid's modes: K(q_min) and
    /// K(q_max) of the half-space, a search over the modes of the others.
    fn stiffness_range(&self) -> (f64, f64) {
        let (grid, e) = (self.grid, self.solid.modulus);
        if self.solid.kernel == Kernel::Continuum {
            return (0.5 * e * grid.q_min(), 0.5 * e * grid.q_max());
        }
        let (nx, ny) = (grid.nx as i64, grid.ny as i64);
        (0..=ny / 2)
            .into_par_iter()
            .map(|ky| {
                (0..=nx / 2)
                    .map(|kx| self.stiffness(kx, ky))
                    .filter(|k| *k > 0.0)
                    .fold((f64::INFINITY, 0.0f64), |(lo, hi), k| (lo.min(k), hi.max(k)))
            })
            .reduce(|| (f64::INFINITY, 0.0), |a, b| (a.0.min(b.0), a.1.max(b.1)))
    }
}

/// The smallest non-zero and the largest stiffness K(q) of the solid over the modes of a
/// periodic grid: the softest and the stiffest mode of the dynamics solvers.
pub fn stiffness_range(grid: Grid, solid: Solid) -> (f64, f64) {
    Modes::of(grid, solid).stiffness_range()
}

/// Pressure → displacement (the grid says periodic or free; a free boundary takes the
/// continuum half-space only, see [`Solid::check`]).
pub fn green(grid: Grid, solid: Solid) -> Convolver {
    match grid.periodic {
        true => Convolver::new(grid.ny, grid.nx, grid.ny, grid.nx, periodic_green(grid, solid)),
        false => free_green(grid, solid.modulus),
    }
}

/// The periodic Green's function over the ranks of `slab` (this rank's rows in and out).
pub fn green_on_slab(grid: Grid, solid: Solid, slab: Arc<Slab>) -> Convolver {
    assert!(grid.periodic, "a slab-decomposed solve is periodic");
    Convolver::on_slab(slab, periodic_green(grid, solid))
}

/// ũ/p̃ = G(q) of the solid, zero for the rigid mode q = 0.
fn periodic_green(grid: Grid, solid: Solid) -> impl Fn(usize, i64) -> f64 + Sync {
    let modes = Modes::of(grid, solid);
    move |kx, ky| modes.green(kx as i64, ky)
}

/// Displacement → pressure on a periodic grid: p̃ = K(q) ũ, |q| E'/2 for the half-space (zero
/// for q = 0).
pub fn stiffness(grid: Grid, solid: Solid) -> Convolver {
    Convolver::new(grid.ny, grid.nx, grid.ny, grid.nx, stiffness_kernel(grid, solid))
}

/// `stiffness` over the ranks of `slab` (this rank's rows in and out).
pub fn stiffness_on_slab(grid: Grid, solid: Solid, slab: Arc<Slab>) -> Convolver {
    Convolver::on_slab(slab, stiffness_kernel(grid, solid))
}

fn stiffness_kernel(grid: Grid, solid: Solid) -> impl Fn(usize, i64) -> f64 + Sync {
    let modes = Modes::of(grid, solid);
    move |kx, ky| modes.stiffness(kx as i64, ky)
}

/// The stiffness of the continuum half-space as a factor of its periodic Green's function:
/// E'|q|/2 = G̃(q) · (E'²/4)(q_x² + q_y²) (both zero at q = 0), so that `green(grid, solid)`
/// applies it through its own spectrum and kernel (`Convolver::convolve_columns_reweighed`).
/// None for the other kernels, whose K/G is not separable.
pub fn stiffness_over_green(grid: Grid, solid: Solid) -> Option<SeparableFactor> {
    assert!(grid.periodic, "the stiffness is a factor of the periodic Green's function only");
    if solid.kernel != Kernel::Continuum {
        return None;
    }
    let modulus = solid.modulus;
    let c = 0.25 * modulus * modulus;
    let (qx, qy) = (2.0 * PI / (grid.nx as f64 * grid.dx), 2.0 * PI / (grid.ny as f64 * grid.dy));
    let by_column = (0..grid.nx / 2 + 1).map(|kx| c * (qx * kx as f64).powi(2)).collect();
    let by_row = (0..grid.ny).map(|y| c * (qy * signed_mode(y, grid.ny) as f64).powi(2)).collect();
    Some(SeparableFactor { by_column, by_row })
}

/// Inverse Fourier-space masses that give every elastic mode the same frequency: 1/max(K(q),
/// K_min), K_min the softest elastic mode's, which the rigid mode q = 0 gets too.
pub fn mass_preconditioner(grid: Grid, solid: Solid) -> Convolver {
    let modes = Modes::of(grid, solid);
    let (k_min, _) = modes.stiffness_range();
    Convolver::new(grid.ny, grid.nx, grid.ny, grid.nx, |kx, ky| {
        1.0 / modes.stiffness(kx as i64, ky).max(k_min)
    })
}

/// ∫∫ dx dy / √(x² + y²) from the origin corner to (x, y), the antiderivative used for the
/// exact pixel integral of the Boussinesq kernel.
fn pixel_antiderivative(x: f64, y: f64) -> f64 {
    // x asinh(y/x) + y asinh(x/y) in the first quadrant; odd in x and in y.
    let (ax, ay) = (x.abs(), y.abs());
    let t = |a: f64, b: f64| if a == 0.0 { 0.0 } else { a * (b / a).asinh() };
    x.signum() * y.signum() * (t(ax, ay) + t(ay, ax))
}

/// Free-surface displacement at offset (x, y) from a square pixel of unit pressure.
fn pixel_response(x: f64, y: f64, dx: f64, dy: f64, modulus: f64) -> f64 {
    let (x1, x2, y1, y2) = (x - dx / 2.0, x + dx / 2.0, y - dy / 2.0, y + dy / 2.0);
    let integral =
        pixel_antiderivative(x2, y2) - pixel_antiderivative(x1, y2) - pixel_antiderivative(x2, y1)
            + pixel_antiderivative(x1, y1);
    integral / (PI * modulus)
}

fn free_green(grid: Grid, modulus: f64) -> Convolver {
    let (my, mx) = (2 * grid.ny, 2 * grid.nx);
    let (dx, dy) = (grid.dx, grid.dy);
    let mut real = vec![0.0; my * mx];
    real.par_chunks_mut(mx).enumerate().for_each(|(iy, row)| {
        let y = signed_mode(iy, my) as f64 * dy;
        for (ix, v) in row.iter_mut().enumerate() {
            *v = pixel_response(signed_mode(ix, mx) as f64 * dx, y, dx, dy, modulus);
        }
    });
    let fft = Fft2::cached(my, mx);
    let mut spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
    fft.forward(&real, &mut spec);
    drop(real);
    let nkx = fft.nkx;
    // The kernel is real and even, so its transform is real.
    Convolver::new(grid.ny, grid.nx, my, mx, |kx, ky| {
        spec[(ky.rem_euclid(my as i64) as usize) * nkx + kx].re
    })
}

/// Displacement of a node under unit pressure on that node alone: the diagonal of the
/// Green's operator, used as a safe first step where no better one is known.
pub fn self_compliance(grid: Grid, solid: Solid) -> f64 {
    match grid.periodic {
        false => pixel_response(0.0, 0.0, grid.dx, grid.dy, solid.modulus),
        true => PointResponse::new(grid, solid).table[0],
    }
}

/// |Σ_{k<b} e^{ikθ}|² = sin²(bθ/2)/sin²(θ/2) for θ = 2π m/n: the spectrum of b neighbouring
/// unit values, b² at m = 0.
fn block_spectrum(b: usize, m: i64, n: usize) -> f64 {
    let half = PI * m as f64 / n as f64;
    if m.rem_euclid(n as i64) == 0 {
        (b * b) as f64
    } else {
        ((b as f64 * half).sin() / half.sin()).powi(2)
    }
}

/// Σ over node pairs (i, j) of a b × b block of the displacement at i under unit pressure on
/// j: the compliance of the block loaded uniformly (b = 1: the self-compliance). Periodic,
/// from the kernel weighted by the block's spectrum in each direction (no transform); free,
/// from the pixel responses at the b⁴ offsets.
pub fn block_compliance(grid: Grid, solid: Solid, b: usize) -> f64 {
    let modulus = solid.modulus;
    if !grid.periodic {
        let offsets = |d: usize, h: f64| (0..b).map(move |i| (i as f64 - d as f64) * h);
        return (0..b)
            .flat_map(|y| (0..b).map(move |x| (y, x)))
            .map(|(y, x)| {
                offsets(y, grid.dy)
                    .flat_map(|dy| {
                        offsets(x, grid.dx)
                            .map(move |dx| pixel_response(dx, dy, grid.dx, grid.dy, modulus))
                    })
                    .sum::<f64>()
            })
            .sum();
    }
    let (nx, ny) = (grid.nx, grid.ny);
    let modes = Modes::of(grid, solid);
    let wx: Vec<f64> = (0..nx).map(|k| block_spectrum(b, signed_mode(k, nx), nx)).collect();
    let rows: Vec<f64> = (0..ny)
        .into_par_iter()
        .map(|ky| {
            let ky = signed_mode(ky, ny);
            let wy = block_spectrum(b, ky, ny);
            (0..nx).map(|kx| modes.green(signed_mode(kx, nx), ky) * wx[kx] * wy).sum::<f64>()
        })
        .collect();
    rows.iter().sum::<f64>() / grid.len() as f64
}

/// On a periodic grid whose sides b divides: the mean compliance between two uniformly loaded
/// b × b blocks, as a convolution on the grid of blocks (its modes gather the fine modes they
/// alias, each weighted by both blocks' spectra), so that blocks of full contact interact
/// exactly.
pub fn block_green(grid: Grid, solid: Solid, b: usize) -> Convolver {
    let (cx, cy) = (grid.nx / b, grid.ny / b);
    Convolver::new(cy, cx, cy, cx, block_green_kernel(grid, solid, b))
}

/// `block_green` over the ranks of `slab`, a slab of the grid of blocks.
pub fn block_green_on_slab(grid: Grid, solid: Solid, b: usize, slab: Arc<Slab>) -> Convolver {
    assert_eq!((slab.ny, slab.nx), (grid.ny / b, grid.nx / b), "a slab of the grid of blocks");
    Convolver::on_slab(slab, block_green_kernel(grid, solid, b))
}

fn block_green_kernel(grid: Grid, solid: Solid, b: usize) -> impl Fn(usize, i64) -> f64 + Sync {
    assert!(grid.periodic && grid.nx % b == 0 && grid.ny % b == 0);
    let modes = Modes::of(grid, solid);
    let (cx, cy) = (grid.nx / b, grid.ny / b);
    let norm = 1.0 / (b as f64).powi(6);
    move |kx, ky| {
        let mut sum = 0.0;
        for my in 0..b as i64 {
            let fy =
                signed_mode((ky + my * cy as i64).rem_euclid(grid.ny as i64) as usize, grid.ny);
            let wy = block_spectrum(b, fy, grid.ny);
            for mx in 0..b as i64 {
                let fx = signed_mode(
                    (kx as i64 + mx * cx as i64).rem_euclid(grid.nx as i64) as usize,
                    grid.nx,
                );
                sum += modes.green(fx, fy) * block_spectrum(b, fx, grid.nx) * wy;
            }
        }
        sum * norm
    }
}

/// The displacement field of unit pressure on one node, in real space, so that a change of
/// pressure on a few nodes updates the displacement in a few streaming passes instead of a
/// transform. The operator is translation invariant and even in both directions, so the table
/// holds the response at offsets (|Δy|, |Δx|) only: periodic, with the offsets taken around the
/// ring and folded (min(Δ, n − Δ), a quarter of the grid: 2 B a node instead of 8); free, the
/// whole grid of offsets.
pub struct PointResponse {
    nx: usize,
    ny: usize,
    periodic: bool,
    /// Row length of the table: nx/2 + 1 periodic, nx free.
    width: usize,
    table: Vec<f64>,
}

impl PointResponse {
    /// The table for this grid and solid: periodic from the grid's Green's function, free
    /// from the closed-form response of a uniformly loaded rectangular pixel of the half-space.
    pub fn new(grid: Grid, solid: Solid) -> Self {
        if grid.periodic {
            return PointResponse::from_green(&mut green(grid, solid), grid, solid);
        }
        let modulus = solid.modulus;
        let nx = grid.nx;
        let mut table = vec![0.0; grid.len()];
        table.par_chunks_mut(nx).enumerate().for_each(|(iy, row)| {
            for (ix, v) in row.iter_mut().enumerate() {
                *v = pixel_response(
                    ix as f64 * grid.dx,
                    iy as f64 * grid.dy,
                    grid.dx,
                    grid.dy,
                    modulus,
                );
            }
        });
        PointResponse { nx, ny: grid.ny, periodic: false, width: nx, table }
    }

    /// The same table, made on a periodic grid with the Green's function convolver the caller
    /// already has (`green(grid, solid)`): the response to a unit load on node 0, of which
    /// the inverse row transforms keep only the folded quarter, so that no second convolver
    /// and no whole field are built beside it.
    pub fn from_green(green: &mut Convolver, grid: Grid, solid: Solid) -> Self {
        if !grid.periodic {
            return PointResponse::new(grid, solid);
        }
        let (nx, ny) = (grid.nx, grid.ny);
        let (width, rows) = (nx / 2 + 1, ny / 2 + 1);
        if let Some(slab) = green.slab().cloned() {
            return PointResponse::on_slab(green, &slab, grid);
        }
        let mut table = vec![0.0; width * rows];
        green.forward_rows_with((0..ny).into_par_iter(), |y, _, input| {
            input.fill(0.0);
            if y == 0 {
                input[0] = 1.0;
            }
        });
        green.convolve_columns();
        let kept =
            table.par_chunks_mut(width).map(Some).chain((rows..ny).into_par_iter().map(|_| None));
        green.inverse_rows_with(kept, |_, row, response| {
            if let Some(row) = row {
                row.copy_from_slice(&response[..width]);
            }
        });
        PointResponse { nx, ny, periodic: true, width, table }
    }

    /// `from_green` on a slab-decomposed convolver: every rank computes the response on its
    /// rows, and the folded quarter is gathered onto every rank (a quarter of the field each).
    fn on_slab(green: &mut Convolver, slab: &Slab, grid: Grid) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let (width, rows) = (nx / 2 + 1, ny / 2 + 1);
        let mine = slab.my_rows();
        let local_rows = mine.len();
        green.forward_rows_with((0..local_rows).into_par_iter(), |y, _, input| {
            input.fill(0.0);
            if mine.start + y == 0 {
                input[0] = 1.0;
            }
        });
        green.convolve_columns();
        // Each rank's rows of the quarter (global rows below ny/2 + 1), padded to the longest
        // band so that one gather of equal parts carries them.
        let longest = slab.rows.iter().map(|r| r.len()).max().unwrap_or(0);
        let mut part = vec![0.0; longest * width];
        let kept = part.par_chunks_mut(width).take(local_rows).map(Some);
        green.inverse_rows_with(kept, |y, row, response| {
            if mine.start + y < rows {
                if let Some(row) = row {
                    row.copy_from_slice(&response[..width]);
                }
            }
        });
        let all = slab.comm().all_gather(&part);
        let mut table = vec![0.0; width * rows];
        for (band, got) in slab.rows.iter().zip(all.chunks_exact(longest * width)) {
            for (y, row) in band.clone().zip(got.chunks_exact(width)) {
                if y < rows {
                    table[y * width..(y + 1) * width].copy_from_slice(row);
                }
            }
        }
        PointResponse { nx, ny, periodic: true, width, table }
    }

    /// `u += Σ δ · (response to unit pressure on node j)` over `points` = (j, δ).
    pub fn add(&self, u: &mut [f64], points: &[(usize, f64)]) {
        assert_eq!(u.len(), self.nx * self.ny);
        self.add_to_rows(u, 0, points);
    }

    /// `add` on the rows from `first_row` on that `u` holds (a rank's band); `points` are
    /// nodes of the whole grid.
    pub fn add_to_rows(&self, u: &mut [f64], first_row: usize, points: &[(usize, f64)]) {
        let (nx, ny, width) = (self.nx, self.ny, self.width);
        assert!(u.len() % nx == 0 && first_row + u.len() / nx <= ny);
        u.par_chunks_mut(nx).enumerate().for_each_init(
            || vec![0.0; if self.periodic { nx } else { 0 }],
            |ring, (local_y, row)| {
                let iy = first_row + local_y;
                for &(j, delta) in points {
                    let (jy, jx) = (j / nx, j % nx);
                    let dy = match self.periodic {
                        true => {
                            let d = (iy + ny - jy) % ny;
                            d.min(ny - d)
                        }
                        false => iy.abs_diff(jy),
                    };
                    let k = &self.table[dy * width..(dy + 1) * width];
                    // Columns at and right of jx see offsets 0, 1, …; those left of it see the
                    // wrapped offsets (periodic: the table row unfolded onto the ring) or the
                    // mirrored ones (free).
                    let (left, right) = row.split_at_mut(jx);
                    if self.periodic {
                        ring[..width].copy_from_slice(k);
                        for (o, v) in ring.iter_mut().enumerate().skip(width) {
                            *v = k[nx - o];
                        }
                        for (v, kv) in right.iter_mut().zip(ring.iter()) {
                            *v += delta * kv;
                        }
                        for (v, kv) in left.iter_mut().zip(&ring[nx - jx..]) {
                            *v += delta * kv;
                        }
                    } else {
                        for (v, kv) in right.iter_mut().zip(k) {
                            *v += delta * kv;
                        }
                        for (v, kv) in left.iter_mut().zip(k[1..=jx].iter().rev()) {
                            *v += delta * kv;
                        }
                    }
                }
            },
        );
    }
}
