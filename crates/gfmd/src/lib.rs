#![warn(missing_docs)]
// `!(x > 0.0)` is how this crate refuses NaN along with the values out of range.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
//! gfmd: the physics and numerics of gfmd-tools.
//!
//! The modules, in the order they are declared:
//!
//! - [`adhesion_theory`]: analytic references of adhesive contact (JKR, DMT, Maugis–Dugdale,
//!   Johnson's wavy surface).
//! - [`asperity`]: the asperity models and Persson's theory the simulations are compared with.
//! - [`cluster_tables`]: the tables of the labelled clusters: the per-cluster table (one
//!   [`cluster_tables::Cluster`] a cluster), load against area, P(A_c), P(h), P(p) and totals.
//! - [`clusters`]: Hoshen–Kopelman labelling of the contact clusters.
//! - [`contact`]: the contact solvers, and what they return.
//! - [`elastic`]: the elastic half-space in Fourier space (Green's function, stiffness).
//! - [`error`]: the one error type, shared by every module.
//! - [`fft`]: the two-dimensional real FFTs under the elastic half-space.
//! - [`filter`]: low-pass filtering of height maps in Fourier space.
//! - [`field`]: fields on disk (`.npy` with a JSON sidecar) and CSV tables.
//! - [`grid`]: the grid every field lives on (size, spacing, periodicity).
//! - [`hertz`]: the Hertzian share of the contact area and its crossover A*.
//! - [`memory`]: the memory a computation needs, checked before it allocates.
//! - [`npy`]: the `.npy` reader every tool uses.
//! - [`output`]: outputs through a temporary file and a rename.
//! - [`refinement`]: one surface solved at several resolutions, and what each run gives.
//! - [`rows`]: fields read one row at a time, for the sweeps over rows.
//! - [`slab`]: one field over several processes, each holding a band of rows.
//! - [`stats`]: statistics of height fields and samples, and histograms.
//! - [`study`]: studies of the solvers themselves (error against run time, stability).
//! - [`surface`]: self-affine random surfaces by Fourier filtering.
//!
//! Nothing here parses command lines or instrument formats: the readers of measured files are
//! the crate `gfmd-import`, and the binaries in `gfmd-cli` are thin wrappers.
//!
//! # Example: a Hertz contact
//!
//! A paraboloid of radius R = 200 pressed into the elastic half-space (lattice units,
//! E' = 8/3) with a force F that Hertz's a³ = 3FR/(4E') gives a contact radius of 8 nodes:
//! the solved contact area is πa² to within 5 %, and the peak pressure 3F/(2πa²) to 2 %.
//!
//! ```
//! use gfmd::contact::{solve, Control, Interface, Options, Problem};
//! use gfmd::elastic::{Solid, LATTICE_MODULUS as E};
//! use gfmd::grid::Grid;
//! use std::f64::consts::PI;
//!
//! let (n, radius, a) = (96, 200.0, 8.0_f64);
//! let force = 4.0 * E * a.powi(3) / (3.0 * radius);
//! // The apex between nodes, so that the contact is not pinned to the lattice.
//! let heights: Vec<f64> = (0..n * n)
//!     .map(|i| {
//!         let (x, y) = ((i % n) as f64 - 48.3, (i / n) as f64 - 47.6);
//!         -(x * x + y * y) / (2.0 * radius)
//!     })
//!     .collect();
//! let problem = Problem {
//!     heights: &heights,
//!     grid: Grid::lattice(n, n),
//!     solid: Solid::half_space(E),
//!     control: Control::Pressure(force / (n * n) as f64),
//!     interface: Interface::HardWall,
//! };
//! let sol = solve(&problem, &Options { tol: 1e-10, ..Default::default() })?;
//! assert!(sol.converged);
//! let area = sol.contact_nodes as f64;
//! assert!((area / (PI * a * a) - 1.0).abs() < 0.05, "area {area}");
//! let peak = sol.pressure.iter().cloned().fold(0.0, f64::max);
//! let p0 = 3.0 * force / (2.0 * PI * a * a);
//! assert!((peak / p0 - 1.0).abs() < 0.02, "peak {peak} against {p0}");
//! # Ok::<(), gfmd::Error>(())
//! ```

pub mod adhesion_theory;
pub mod asperity;
pub mod cluster_tables;
pub mod clusters;
pub mod contact;
pub mod elastic;
pub mod error;
pub mod fft;
pub mod field;
pub mod filter;
pub mod grid;
pub mod hertz;
pub mod memory;
pub mod npy;
pub mod output;
pub mod refinement;
pub mod rows;
pub mod slab;
pub mod stats;
pub mod study;
pub mod surface;

pub use error::{Error, Result};
