#![warn(missing_docs)]
// `!(x > 0.0)` is how this crate refuses NaN along with the values out of range.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
//! gfmd: the physics and numerics of gfmd-tools.
//!
//! Surfaces ([`surface`]), their statistics ([`stats`]), the grid they live on ([`grid`]), the
//! elastic half-space ([`elastic`]) and the FFTs under it ([`fft`]), the contact solvers
//! ([`contact`]) and studies of them ([`study`]), contact clusters ([`clusters`]) and the
//! Hertzian share of the contact area ([`hertz`]), the asperity models beside them
//! ([`asperity`]), and the file formats ([`field`], [`npy`], [`import`], [`output`]), with the memory
//! check ([`memory`]) and the error type ([`error`]) they share.
//! Nothing here parses command lines; the binaries in `gfmd-cli` are thin wrappers.
//!
//! # Example: a Hertz contact
//!
//! A paraboloid of radius R = 200 pressed into the elastic half-space (lattice units,
//! E' = 8/3) with a force F that Hertz's a³ = 3FR/(4E') gives a contact radius of 8 nodes:
//! the solved contact area is πa² to within 5 %, and the peak pressure 3F/(2πa²) to 2 %.
//!
//! ```
//! use gfmd::contact::{solve, Control, Options, Problem};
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

pub mod error;
pub mod fft;
pub mod field;
pub mod grid;
pub mod memory;
pub mod npy;
pub mod output;
pub mod rows;
pub mod stats;
pub mod surface;

pub use error::{Error, Result};
pub mod asperity;
pub mod cluster_tables;
pub mod clusters;
pub mod contact;
pub mod elastic;
pub mod hertz;
pub mod import;
pub mod refinement;
pub mod slab;
pub mod study;
